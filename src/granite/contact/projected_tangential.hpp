#pragma once
// The 3-D treatment that the `mindlin` and `mindlin-deresiewicz` laws share: how a 1-D Mindlin
// curve (masing.hpp) drives a tangential force that turns in the tangent plane, under a normal
// force that changes. Granite's choice, documented in docs/theory.md ("Mindlin-Deresiewicz in
// 3-D"), in the line of Vu-Quoc & Zhang (Mech. Mater. 31, 1999) and Thornton (J. Appl. Mech.
// 58, 1991):
//  1. The stored force S and a loading axis e (unit, in the tangent plane) are carried into the
//     new tangent plane (rotation with the pair's twist, projection, length kept).
//  N is the normal force that bounds friction (FrictionBound: the total force by default).
//  2. Normal force change. The contact's size follows the elastic force N_el: when N_el falls, S
//     and every turning point scale with it (the state keeps its place on the normalised curve
//     and the stored energy falls); when it grows, S and the turning points keep their absolute
//     values (the new annulus of contact sticks), so their ratios to mu N fall and the contact
//     stiffens. A change of N alone (the dashpot's part) moves the limit, not the state: the
//     turning points keep their absolute values, and S beyond the new limit slides.
//  3. The displacement increment is split along e and across it. The part along e moves the
//     signed force xi = S.e / (mu N) along the 1-D curve exactly (loading, unloading, reloading,
//     turning points). The part across e adds k_s du_perp, with k_s the virgin curve's secant
//     stiffness at |xi| (masing::secant_factor): turning the displacement then turns the force by
//     the same angle, and a sliding contact's force swings towards a new slip direction (the
//     tangent stiffness, which vanishes at slip, would pin it to the old one).
//  4. Coulomb: |S| <= mu N; a contact that reaches it slides and forgets its turning points.
//  5. e turns with S (keeping its sense), so a force that rotates in the plane keeps its memory.
// At constant N and for collinear loading this is exactly the closed-form curve, whatever the step.
// Energy: the spring is taken to store |S|^2 / (2 k_t0), what an unloading at the initial
// stiffness returns; the tangential work not so stored is booked as friction
// (tangential_dissipation), so the ledger closes and over a closed cycle or a whole impact the
// friction is the exact dissipation (within a cycle the split runs ahead on loading and back on
// unloading, since the Masing branches return more than |S|^2 / (2 k_t0)).
#include <algorithm>
#include <cmath>

#include "granite/contact/damping.hpp"
#include "granite/contact/kinematics.hpp"
#include "granite/contact/law_schema.hpp"
#include "granite/contact/masing.hpp"
#include "granite/contact/normal_force.hpp"
#include "granite/contact/pair.hpp"

namespace granite::contact {

struct ProjectedSpring {
  Vec3 spring;                // N, tangential spring force (force on i is -spring)
  Vec3 axis;                  // unit loading axis in the tangent plane (zero before any loading)
  double normal_force = 0.0;  // elastic normal force at the previous step, N
  double limit = 0.0;         // mu N at the previous step, N
  double stiffness = 0.0;     // k_t0 at the previous step, N/m

  // What the spring stores, |S|^2 / (2 k_t0), J.
  double stored_energy() const { return stiffness > 0.0 ? dot(spring, spring) / (2.0 * stiffness) : 0.0; }
};

// Its fields (law_schema.hpp), for the laws whose history is or begins with it.
constexpr auto projected_spring_schema() {
  return std::tuple{
      history_field("spring", &ProjectedSpring::spring, HistoryTransform::tangent_vector, "N, the tangential spring force"),
      history_field("axis", &ProjectedSpring::axis, HistoryTransform::tangent_vector, "the unit loading axis"),
      history_field("normal_force", &ProjectedSpring::normal_force, HistoryTransform::scalar,
                    "N, the elastic normal force at the previous step"),
      history_field("limit", &ProjectedSpring::limit, HistoryTransform::scalar, "N, mu N at the previous step"),
      history_field("stiffness", &ProjectedSpring::stiffness, HistoryTransform::scalar, "N/m, k_t0 at the previous step")};
}

// Memory is the 1-D curve with its turning points: it provides
//   void scale(double factor)                     multiply every stored turning point
//   double advance(double& xi, double dz)         move along the curve; returns the slip |dz|
//   void forget()                                 drop every turning point (sliding, separation)
template <class Memory>
ContactResult projected_mindlin_step(const ContactKinematics& k, const PairProperties& pair, double damping_coefficient,
                                     FrictionBound bound, ProjectedSpring& s, Memory& memory) {
  ContactResult r;
  const double stored_before = s.stored_energy();
  if (k.overlap <= 0.0) {  // an opening contact releases what its spring stored
    r.friction_work = stored_before;
    s = {};
    memory.forget();
    return r;
  }
  const HertzNormal n(k, pair, damping_coefficient);
  r = n.result(pair);
  const double k0 = r.tangential_stiffness;

  const double limit = pair.friction * friction_normal_force(bound, n.elastic, n.total);
  if (!(limit > 0.0)) {  // no friction (or no normal force): Mindlin's k_t vanishes with mu N
    r.friction_work = stored_before;
    s = ProjectedSpring{{}, {}, n.elastic, 0.0, k0};
    memory.forget();
    return r;
  }
  s.spring = carry_into_tangent_plane(s.spring, k.normal, k.twist);
  s.axis = carry_into_tangent_plane(s.axis, k.normal, k.twist);
  const Vec3 start = s.spring;  // the force of the previous step, carried into this plane
  if (s.normal_force > 0.0 && s.limit > 0.0) {
    const double shrink = std::min(n.elastic / s.normal_force, 1.0);
    s.spring *= shrink;
    memory.scale(shrink * s.limit / limit);  // turning points are stored as T / (mu N)
  }
  s.normal_force = n.elastic;
  s.limit = limit;
  s.stiffness = k0;
  bool sliding = false;
  clamp_to_coulomb(s.spring, limit, sliding);  // a limit that fell below S (the dashpot's part)
  if (sliding) memory.forget();

  const Vec3 du = k.tangential_displacement();
  if (dot(s.axis, s.axis) == 0.0) {
    const double length = norm(du);
    if (length == 0.0) {
      r.friction_work = stored_before - s.stored_energy();
      return r;
    }
    s.axis = du / length;
  }
  const double du_along = dot(du, s.axis);
  const Vec3 du_across = du - s.axis * du_along;

  double xi = dot(s.spring, s.axis) / limit;
  const double slip = memory.advance(xi, k0 * du_along / limit);
  const double across_stiffness = k0 * masing::secant_factor(xi);
  s.spring = s.axis * (xi * limit) + du_across * across_stiffness;

  bool clamped = false;
  clamp_to_coulomb(s.spring, limit, clamped);
  r.sliding = sliding || clamped || slip > 0.0;
  if (r.sliding) memory.forget();
  r.friction_work = tangential_dissipation(stored_before, start, s.spring, du, s.stored_energy());

  const double length = norm(s.spring);
  if (length > 0.0) s.axis = s.spring * ((dot(s.spring, s.axis) >= 0.0 ? 1.0 : -1.0) / length);
  r.tangential_force = -s.spring;
  return r;
}

}  // namespace granite::contact
