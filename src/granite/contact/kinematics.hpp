#pragma once
// What every contact law receives and returns. Conventions (docs/theory.md, "Conventions"):
//  - body i is a sphere; body j a sphere or a wall; `normal` is the unit vector from i towards j;
//  - `overlap` delta = R_i + R_j - |x_j - x_i| (> 0 in contact), m;
//  - `velocity` is the velocity of i relative to j at the contact point, m/s, so the overlap
//    grows at the rate dot(velocity, normal) and the tangential displacement increment of i
//    relative to j over the step is (velocity - (velocity . n) n) dt;
//  - `twist` is the rigid rotation of the contact pair about the normal during the step
//    (mean spin of i and j about n, times dt, rad), so a stored tangential spring turns with it;
//  - forces are returned as the force ON i; j receives the opposite. Stored tangential springs are
//    kept in "spring" sense (along the displacement of i relative to j): the force on i is -spring.
#include "granite/core/vec3.hpp"

namespace granite::contact {

struct ContactKinematics {
  double overlap = 0.0;
  Vec3 normal;
  Vec3 velocity;
  double twist = 0.0;
  double dt = 0.0;

  double normal_speed() const { return dot(velocity, normal); }
  Vec3 tangential_displacement() const { return (velocity - normal * normal_speed()) * dt; }
};

struct ContactResult {
  double normal_force = 0.0;    // N, total (elastic + damping), >= 0; acts on i along -normal
  double normal_elastic = 0.0;  // N, elastic part, >= 0: the force the Coulomb limit uses
  Vec3 tangential_force;        // N, on i, in the tangent plane
  bool sliding = false;         // the tangential force is at the Coulomb limit this step
  double friction_work = 0.0;   // J dissipated by sliding during this step
  double damping_work = 0.0;    // J dissipated by the contact dashpot during this step
  double normal_stiffness = 0.0;      // N/m, tangent k_n now (for stress-servo gain estimates)
  double tangential_stiffness = 0.0;  // N/m, k_t now (its no-slip value for the Mindlin laws)

  Vec3 force_on_i(const Vec3& normal) const { return -(normal * normal_force) + tangential_force; }
};

// Carries a stored tangential vector into the current tangent plane: turn it with the pair's
// twist about the normal, drop its normal component, and restore its length (a rotation, not a
// projection, so the spring neither gains nor loses energy as the contact rolls). In two parts:
// the turn (rotate_about), then `restore_in_tangent_plane` with the length before the turn; the
// engine's vectorised contact pass does the turn for a whole batch first (vec3.hpp). Lengths go
// in squared: one square root instead of two.
[[gnu::always_inline]] inline Vec3 restore_in_tangent_plane(const Vec3& turned, const Vec3& normal, double length2) {
  const Vec3 t = turned - normal * dot(turned, normal);
  const double projected2 = dot(t, t);
  return projected2 > 0.0 ? t * std::sqrt(length2 / projected2) : Vec3{};
}
inline Vec3 carry_into_tangent_plane(const Vec3& stored, const Vec3& normal, double twist) {
  return restore_in_tangent_plane(rotate_about(stored, normal, twist), normal, dot(stored, stored));
}

// Coulomb limit on a spring force: brings `spring` back to `limit` and returns the factor it was
// scaled by (1 when it holds); `work` is the work done against friction by the slip that takes,
// given the tangent stiffness that built the spring. Branch-free (the contact pass vectorises
// it); sliding implies |spring| > limit >= 0, so the division is safe.
[[gnu::always_inline]] inline double clamp_to_coulomb(Vec3& spring, double limit, double stiffness, bool& sliding, double& work) {
  const double magnitude = norm(spring);
  sliding = magnitude > limit;
  const double scale = sliding ? limit / magnitude : 1.0;
  spring *= scale;
  const double slip = stiffness > 0.0 ? (magnitude - limit) / stiffness : 0.0;
  work = sliding ? limit * slip : 0.0;
  return scale;
}

}  // namespace granite::contact
