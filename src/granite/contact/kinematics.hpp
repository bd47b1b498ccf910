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
#include <cstdint>

#include "granite/core/vec3.hpp"

namespace granite::contact {

// The work of a normal dashpot force over a step, J: the force times the step's mean approach
// rate. The law sees the rate of the half step before (the leapfrog's); the pair's own normal
// force changes it by -F dt / m* over the step, so the mean is rate - F dt / (2 m*): exact for an
// isolated pair, which a dashpot strong enough to stop an impact in a few steps needs (rate x F
// alone books up to twice the energy the impact had).
[[gnu::always_inline]] inline double dashpot_work(double dashpot_force, double total_force, double rate, double mass, double dt) {
  return dashpot_force * (rate - 0.5 * total_force * dt / mass) * dt;
}

struct ContactKinematics {
  double overlap = 0.0;
  Vec3 normal;
  Vec3 velocity;
  double twist = 0.0;
  double dt = 0.0;

  double normal_speed() const { return dot(velocity, normal); }
  Vec3 tangential_displacement() const { return (velocity - normal * normal_speed()) * dt; }
};

// The kinematics of a contact from the bodies' motion, for sphere pairs and walls alike: the
// relative velocity at the contact point is that of the centres (i's minus j's, fluctuating parts)
// plus the spins' moments about the contact point, sum over the bodies of w x (arm n)
// (`spin_moment`: w_i a_i + w_j a_j, a the centre-to-contact arms), minus the cell's affine flow
// across the branch (L l; zero for a wall); the twist is the mean spin about the normal over the
// step (`spin_sum`: w_i + w_j; a wall does not spin).
[[gnu::always_inline]] inline ContactKinematics contact_kinematics(const Vec3& normal, double overlap,
                                                                   const Vec3& centre_velocity, const Vec3& spin_moment,
                                                                   const Vec3& affine_velocity, const Vec3& spin_sum, double dt) {
  ContactKinematics k;
  k.normal = normal;
  k.overlap = overlap;
  k.velocity = centre_velocity + cross(spin_moment, normal) - affine_velocity;
  k.twist = 0.5 * dot(spin_sum, normal) * dt;
  k.dt = dt;
  return k;
}

struct ContactResult {
  double normal_force = 0.0;    // N, total (elastic + damping), >= 0; acts on i along -normal
  double normal_elastic = 0.0;  // N, elastic part, >= 0
  Vec3 tangential_force;        // N, on i, in the tangent plane
  bool sliding = false;         // the tangential force is at the Coulomb limit this step
  double friction_work = 0.0;   // J: the tangential work of this step not stored in the spring
  double damping_work = 0.0;    // J dissipated by the contact's dashpots during this step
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

// Which normal force bounds friction, |T| <= mu N (docs/theory.md, "Coulomb limit"): the total
// normal force, elastic plus dashpot and clamped at zero (the default: no friction while no
// normal force is transmitted), or its elastic part alone (the bound of Cundall & Strack's and
// of earlier Granite versions, which keeps friction independent of the damping model).
enum class FrictionBound : std::uint8_t { total, elastic };

[[gnu::always_inline]] inline double friction_normal_force(FrictionBound bound, double elastic, double total) {
  return bound == FrictionBound::total ? total : elastic;
}

// Coulomb limit on a tangential force: brings `force` back to `limit` and returns the factor it
// was scaled by (1 when it holds). Branch-free (the contact pass vectorises it); sliding implies
// |force| > limit >= 0, so the division is safe.
[[gnu::always_inline]] inline double clamp_to_coulomb(Vec3& force, double limit, bool& sliding) {
  const double magnitude = norm(force);
  sliding = magnitude > limit;
  const double scale = sliding ? limit / magnitude : 1.0;
  force *= scale;
  return scale;
}

// The energy ledger of a tangential spring over one step: what it stored before, plus the work
// the step's displacement du did on it, minus what it stores after. The work is the trapezoid
// between the force of the previous step (carried into this step's tangent plane) and the force
// now: with the leapfrog, du is the motion between the two force evaluations, so this is exactly
// the kinetic energy the force takes from the particles over the step. Whatever is not stored is
// dissipated (slip, or the release of a shrinking contact's edge), so the balance closes and the
// laws differ only in what they store.
[[gnu::always_inline]] inline double tangential_dissipation(double stored_before, const Vec3& start, const Vec3& end, const Vec3& du,
                                                            double stored_after) {
  return stored_before + 0.5 * dot(start + end, du) - stored_after;
}

}  // namespace granite::contact
