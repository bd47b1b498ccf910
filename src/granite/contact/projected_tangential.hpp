#pragma once
// The 3-D treatment that the `mindlin` and `mindlin-deresiewicz` laws share: how a 1-D Mindlin
// curve (masing.hpp) drives a tangential force that turns in the tangent plane, under a normal
// force that changes. Granite's choice, documented in docs/theory.md ("Mindlin-Deresiewicz in
// 3-D"), in the line of Vu-Quoc & Zhang (Mech. Mater. 31, 1999) and Thornton (J. Appl. Mech.
// 58, 1991):
//  1. The stored force S and a loading axis e (unit, in the tangent plane) are carried into the
//     new tangent plane (rotation with the pair's twist, projection, length kept).
//  2. Normal force change, from N_old to N: when N falls, S and every turning point scale with
//     N (the state keeps its place on the normalised curve, so |S| <= mu N still holds and the
//     stored energy falls); when N grows, S and the turning points keep their absolute values
//     (the new annulus of contact sticks), so their ratios to mu N fall and the contact stiffens.
//  3. The displacement increment is split along e and across it. The part along e moves the
//     signed force xi = S.e / (mu N) along the 1-D curve exactly (loading, unloading, reloading,
//     turning points). The part across e adds k_s du_perp, with k_s the virgin curve's secant
//     stiffness at |xi| (masing::secant_factor): turning the displacement then turns the force by
//     the same angle, and a sliding contact's force swings towards a new slip direction (the
//     tangent stiffness, which vanishes at slip, would pin it to the old one).
//  4. Coulomb: |S| <= mu N; a contact that reaches it slides and forgets its turning points.
//  5. e turns with S (keeping its sense), so a force that rotates in the plane keeps its memory.
// At constant N and for collinear loading this is exactly the closed-form curve, whatever the step.
#include <cmath>

#include "granite/contact/damping.hpp"
#include "granite/contact/kinematics.hpp"
#include "granite/contact/masing.hpp"
#include "granite/contact/pair.hpp"

namespace granite::contact {

struct ProjectedSpring {
  Vec3 spring;                // N, tangential spring force (force on i is -spring)
  Vec3 axis;                  // unit loading axis in the tangent plane (zero before any loading)
  double normal_force = 0.0;  // N_el at the previous step, N
};

// Memory is the 1-D curve with its turning points: it provides
//   void scale(double factor)                     multiply every stored turning point
//   double advance(double& xi, double dz)         move along the curve; returns the slip |dz|
//   void forget()                                 drop every turning point (sliding, separation)
template <class Memory>
ContactResult projected_mindlin_step(const ContactKinematics& k, const PairProperties& pair, double damping_coefficient,
                                     ProjectedSpring& s, Memory& memory) {
  ContactResult r;
  if (k.overlap <= 0.0) {
    s = {};
    memory.forget();
    return r;
  }
  const HertzNormal n(k, pair, damping_coefficient);
  r.normal_elastic = n.elastic;
  r.normal_force = n.total;
  r.damping_work = n.damping_work;
  r.normal_stiffness = n.stiffness;
  r.tangential_stiffness = hertz::tangential_stiffness(pair.shear, n.contact_radius);

  const double limit = pair.friction * n.elastic;
  if (!(limit > 0.0)) {  // frictionless: Mindlin's tangential stiffness vanishes with mu N
    s = ProjectedSpring{{}, {}, n.elastic};
    memory.forget();
    return r;
  }
  s.spring = carry_into_tangent_plane(s.spring, k.normal, k.twist);
  s.axis = carry_into_tangent_plane(s.axis, k.normal, k.twist);
  if (s.normal_force > 0.0) {
    const double ratio = n.elastic / s.normal_force;
    if (ratio < 1.0) s.spring *= ratio;
    else memory.scale(1.0 / ratio);
  }
  s.normal_force = n.elastic;

  const Vec3 du = k.tangential_displacement();
  if (dot(s.axis, s.axis) == 0.0) {
    const double length = norm(du);
    if (length == 0.0) return r;
    s.axis = du / length;
  }
  const double k0 = r.tangential_stiffness;
  const double du_along = dot(du, s.axis);
  const Vec3 du_across = du - s.axis * du_along;

  double xi = dot(s.spring, s.axis) / limit;
  const double slip = memory.advance(xi, k0 * du_along / limit);
  const double across_stiffness = k0 * masing::secant_factor(xi);
  s.spring = s.axis * (xi * limit) + du_across * across_stiffness;
  r.friction_work = limit * slip * limit / k0;

  bool sliding = false;
  double clamp_work = 0.0;
  clamp_to_coulomb(s.spring, limit, across_stiffness, sliding, clamp_work);
  r.friction_work += clamp_work;
  r.sliding = sliding || slip > 0.0;
  if (r.sliding) memory.forget();

  const double length = norm(s.spring);
  if (length > 0.0) s.axis = s.spring * ((dot(s.spring, s.axis) >= 0.0 ? 1.0 : -1.0) / length);
  r.tangential_force = -s.spring;
  return r;
}

// Recoverable tangential energy, |S|^2 / (2 k_t0): exact without slip, an upper bound with it.
inline double projected_spring_energy(double overlap, const PairProperties& pair, const ProjectedSpring& s) {
  if (overlap <= 0.0) return 0.0;
  const double k0 = hertz::tangential_stiffness(pair.shear, hertz::contact_radius_from_overlap(pair.radius, overlap));
  return dot(s.spring, s.spring) / (2.0 * k0);
}

}  // namespace granite::contact
