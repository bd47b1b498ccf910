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
#include <array>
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
//   void forget_if(bool c)                        drop every turning point (sliding, separation) when c
// and, for the branch-free step (exact = false), advance_common(xi, dz, done), which clears `done`
// where it cannot finish the move.
//
// The step once the spring and the axis have been turned with the pair's twist (`lengths`: their
// squared lengths before the turn). exact: the law's scalar step, every case; otherwise the engine's
// vectorised step, branch-free (selects), which sets `redo` to 1 for a touching lane it cannot finish
// (no friction, no loading axis yet, a move past a second turning point: `evaluate` then redoes it). Both
// do the same arithmetic, so a lane gets the same bits on either path.
template <bool exact, class Memory>
[[gnu::always_inline]] inline ContactResult projected_mindlin_turned(const ContactKinematics& k, const PairProperties& pair,
                                                                     double damping_coefficient, FrictionBound bound,
                                                                     ProjectedSpring& s, Memory& memory,
                                                                     const std::array<double, 2>& lengths, double& redo) {
  const double stored_before = s.stiffness > 0.0 ? lengths[0] / (2.0 * s.stiffness) : 0.0;
  const bool touching = k.overlap > 0.0;
  if constexpr (exact) {
    if (!touching) {  // an opening contact releases what its spring stored
      ContactResult r;
      r.friction_work = stored_before;
      s = {};
      memory.forget_if(true);
      return r;
    }
  }
  const HertzNormal n(k, pair, damping_coefficient);
  ContactResult r = n.result(pair);
  const double k0 = r.tangential_stiffness;

  const double limit = pair.friction * friction_normal_force(bound, n.elastic, n.total);
  const bool no_friction = !(limit > 0.0);
  if constexpr (exact) {
    if (no_friction) {  // no friction (or no normal force): Mindlin's k_t vanishes with mu N
      r.friction_work = stored_before;
      s = ProjectedSpring{{}, {}, n.elastic, 0.0, k0};
      memory.forget_if(true);
      return r;
    }
  }
  s.spring = restore_in_tangent_plane(s.spring, k.normal, lengths[0]);
  s.axis = restore_in_tangent_plane(s.axis, k.normal, lengths[1]);
  // One division for the ratios to mu N: the vectorised pass is bound by its divider.
  const double per_limit = 1.0 / limit;
  const Vec3 start = s.spring;  // the force of the previous step, carried into this plane
  const bool previous = (s.normal_force > 0.0) & (s.limit > 0.0);
  const double shrink = previous ? std::min(n.elastic / s.normal_force, 1.0) : 1.0;
  s.spring *= shrink;
  memory.scale(previous ? shrink * s.limit * per_limit : 1.0);  // turning points are stored as T / (mu N)
  s.normal_force = n.elastic;
  s.limit = limit;
  s.stiffness = k0;
  bool sliding = false;
  clamp_to_coulomb(s.spring, limit, sliding);  // a limit that fell below S (the dashpot's part)
  memory.forget_if(sliding);

  const Vec3 du = k.tangential_displacement();
  const bool no_axis = dot(s.axis, s.axis) == 0.0;
  if constexpr (exact) {
    if (no_axis) {
      const double length = norm(du);
      if (length == 0.0) {
        r.friction_work = stored_before - s.stored_energy();
        return r;
      }
      s.axis = du / length;
    }
  }
  const double du_along = dot(du, s.axis);
  const Vec3 du_across = du - s.axis * du_along;

  double xi = dot(s.spring, s.axis) * per_limit;
  double slip;
  if constexpr (exact) {
    slip = memory.advance(xi, k0 * du_along * per_limit);
  } else {
    double done = 0.0;
    slip = memory.advance_common(xi, k0 * du_along * per_limit, done);
    // 1 or 0 in a double: a boolean flag combined from these masks is beyond GCC 12's vectoriser.
    redo = touching ? (no_friction ? 1.0 : no_axis ? 1.0 : 1.0 - done) : 0.0;
  }
  const double across_stiffness = k0 * masing::secant_factor(xi);
  s.spring = s.axis * (xi * limit) + du_across * across_stiffness;

  bool clamped = false;
  clamp_to_coulomb(s.spring, limit, clamped);
  r.sliding = sliding | clamped | (slip > 0.0);
  memory.forget_if(r.sliding | !touching);  // (a lane that does not touch: the vectorised step only)
  r.friction_work = tangential_dissipation(stored_before, start, s.spring, du, s.stored_energy());

  const double length = norm(s.spring);
  s.axis = select(length > 0.0, s.spring * ((dot(s.spring, s.axis) >= 0.0 ? 1.0 : -1.0) / length), s.axis);
  r.tangential_force = -s.spring;
  if constexpr (!exact) {  // a pair that does not touch: no force, its history cleared
    r.normal_force = touching ? r.normal_force : 0.0;
    r.normal_elastic = touching ? r.normal_elastic : 0.0;
    r.tangential_force = select(touching, r.tangential_force, Vec3{});
    r.sliding = r.sliding & touching;
    r.friction_work = touching ? r.friction_work : stored_before;
    r.damping_work = touching ? r.damping_work : 0.0;
    r.normal_stiffness = touching ? r.normal_stiffness : 0.0;
    r.tangential_stiffness = touching ? r.tangential_stiffness : 0.0;
    s.spring = select(touching, s.spring, Vec3{});
    s.axis = select(touching, s.axis, Vec3{});
    s.normal_force = touching ? s.normal_force : 0.0;
    s.limit = touching ? s.limit : 0.0;
    s.stiffness = touching ? s.stiffness : 0.0;
  }
  return r;
}

// The scalar step from the history as stored: the spring and the axis turned with the pair first.
template <class Memory>
ContactResult projected_mindlin_step(const ContactKinematics& k, const PairProperties& pair, double damping_coefficient,
                                     FrictionBound bound, ProjectedSpring& s, Memory& memory) {
  const std::array<double, 2> lengths{dot(s.spring, s.spring), dot(s.axis, s.axis)};
  s.spring = rotate_about(s.spring, k.normal, k.twist);
  s.axis = rotate_about(s.axis, k.normal, k.twist);
  double redo = 0.0;
  return projected_mindlin_turned<true>(k, pair, damping_coefficient, bound, s, memory, lengths, redo);
}

}  // namespace granite::contact
