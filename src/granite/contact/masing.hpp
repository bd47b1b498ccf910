#pragma once
// The one-dimensional Mindlin and Mindlin-Deresiewicz curves, integrated exactly.
//
// Normalised variables: xi = T / (mu N) (tangential force), z = k_t0 s / (mu N) (tangential
// displacement), k_t0 = 8 G* a. At constant N, Mindlin's eq (5), dT/ds = k_t0 (1 - T/(mu N))^(1/3),
// has the closed form (Mindlin 1949; Johnson, Contact Mechanics, eq 7.44)
//     xi = 1 - (1 - 2 z / 3)^(3/2)            for 0 <= z <= 3/2 (full slip at z = 3/2),
// and every unloading or reloading branch that starts at a turning point xi_r in direction d = +-1
// is the virgin curve doubled (Mindlin & Deresiewicz 1953; Masing's rule):
//     xi = xi_r + d c (1 - u),  u^(2/3) = u_r^(2/3) - 2 d (z - z_r) / (3 c),  c = 2,
// with the tangent stiffness k_t = k_t0 u^(1/3), u = 1 - |xi - xi_r| / c (c = 1, xi_r = 0 for the
// virgin curve). Advancing u^(2/3) linearly in z is exact, so a step of any size lands on the
// closed-form curve: there is no integration error to control.
// Branch-free and free of libm calls (u^(2/3) by core/cube_root.hpp, u^(3/2) = u sqrt(u)), so that
// the contact pass vectorises a step along a branch and its scalar walk gives the same bits.
#include <algorithm>
#include <cmath>

#include "granite/core/cube_root.hpp"

namespace granite::contact::masing {

// u on a branch from reference xi_r in direction d (1/c: 1 on the virgin curve, 1/2 on a Masing branch).
[[gnu::always_inline]] inline double branch_u(double xi, double xi_r, double d, double inverse_c) {
  return std::min(std::max(1.0 - d * (xi - xi_r) * inverse_c, 0.0), 1.0);
}
[[gnu::always_inline]] inline double u23_of(double u) { return cube_root(u * u); }
[[gnu::always_inline]] inline double xi_from_u23(double u23, double xi_r, double d, double c) {
  const double u23_clamped = std::max(u23, 0.0);
  return xi_r + d * c * (1.0 - u23_clamped * std::sqrt(u23_clamped));
}

// One move along a branch by |dz| = step (c = 2 on a Masing branch, 1 on the virgin curve): it stops
// at `target` (a turning point ahead, or none when has_target is false) or at the branch's end
// u = 0 (full slip), and then `reached` is set.
struct BranchStep {
  double xi;      // where it lands
  double u23;     // u^(2/3) where it started
  double stop_u;  // u at the stop (0: the branch's end)
  bool reached;
};
[[gnu::always_inline]] inline BranchStep branch_step(double xi, double xi_r, double d, bool masing, double step, bool has_target,
                                                     double target) {
  const double c = masing ? 2.0 : 1.0, inverse_c = masing ? 0.5 : 1.0;
  BranchStep s;
  s.u23 = u23_of(branch_u(xi, xi_r, d, inverse_c));
  s.stop_u = has_target ? branch_u(target, xi_r, d, inverse_c) : 0.0;
  const double next = std::max(s.u23 - step * (2.0 / 3.0) * inverse_c, 0.0);
  s.reached = !(next * std::sqrt(next) > s.stop_u);  // compared in u: no second cube root on the way
  s.xi = s.reached ? (has_target ? target : xi_r + d * c) : xi_from_u23(next, xi_r, d, c);
  return s;
}
// The |dz| a step that reached its stop did not use (stop_u23: u^(2/3) at the stop, 0 at the end).
[[gnu::always_inline]] inline double overshoot(const BranchStep& s, double step, double stop_u23, double c) {
  return std::max(step - (s.u23 - stop_u23) * 1.5 * c, 0.0);
}

// The virgin curve of eq (5) alone, followed in both directions with no memory (the `mindlin`
// law): moving towards zero retraces the curve. Returns the slip, |dz| beyond full sliding.
inline double advance_virgin_without_memory(double& xi, double dz) {
  if (dz == 0.0) return 0.0;
  const double d = dz > 0.0 ? 1.0 : -1.0;
  if (xi * d < 0.0) {  // unloading towards zero along the same curve
    const double u23 = u23_of(branch_u(-d * xi, 0.0, 1.0, 1.0)) + 2.0 * std::abs(dz) / 3.0;
    if (u23 <= 1.0) {
      xi = -d * xi_from_u23(u23, 0.0, 1.0, 1.0);
      return 0.0;
    }
    dz = d * (u23 - 1.0) * 1.5;
    xi = 0.0;
  }
  const BranchStep s = branch_step(xi, 0.0, d, false, std::abs(dz), false, 0.0);
  xi = s.xi;
  return s.reached ? overshoot(s, std::abs(dz), 0.0, 1.0) : 0.0;
}

// The virgin curve's secant stiffness at |xi|, over k_t0: xi / z(xi) = xi / (1.5 (1 - w^2)) with
// w = (1 - |xi|)^(1/3); as 1 - w^2 = |xi| (1 + w) / (1 + w + w^2), it is (1 + w + w^2) / (1.5 (1 + w)),
// free of the cancellation at small |xi|. It goes from 1 (no load) to 2/3 (full slip) without the
// tangent's infinite slope at slip.
[[gnu::always_inline]] inline double secant_factor(double xi) {
  const double w = cube_root(1.0 - std::min(std::abs(xi), 1.0));
  return (1.0 + w + w * w) / (1.5 * (1.0 + w));
}

// The energy one full cycle between -T* and T* dissipates at constant N, over (mu N)^2 / k_t0,
// t = T* / (mu N): the loop's area 4 s* T* - 8 times the integral of s(T) dT on the virgin curve
// (Mindlin & Deresiewicz 1953; Johnson, Contact Mechanics, eq 7.59). For small t it is
// (2/9) t^3, Johnson's cubic law.
inline double cycle_energy(double t) {
  return 36.0 / 5.0 * (1.0 - std::pow(1.0 - t, 5.0 / 3.0)) - 6.0 * t * (1.0 + std::pow(1.0 - t, 2.0 / 3.0));
}

}  // namespace granite::contact::masing
