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
#include <algorithm>
#include <cmath>

namespace granite::contact::masing {

// u^(2/3) on a branch from reference xi_r, direction d, scale c.
inline double branch_u23(double xi, double xi_r, double d, double c) {
  return std::cbrt(std::pow(std::clamp(1.0 - d * (xi - xi_r) / c, 0.0, 1.0), 2.0));
}
inline double xi_from_u23(double u23, double xi_r, double d, double c) {
  const double u = std::pow(std::max(u23, 0.0), 1.5);
  return xi_r + d * c * (1.0 - u);
}

// Moves along a branch by dz (d * dz >= 0). Stops early at `target` (a turning point ahead, or
// none when has_target is false) or at the branch's end u = 0. Returns the dz not consumed.
inline double advance(double& xi, double xi_r, double d, double c, double dz, bool has_target, double target) {
  const double u23 = branch_u23(xi, xi_r, d, c);
  const double step = std::abs(dz);
  double stop_u23 = 0.0;  // the end of the branch (full slip)
  if (has_target) stop_u23 = branch_u23(target, xi_r, d, c);
  const double reach = (u23 - stop_u23) * 1.5 * c;  // |dz| needed to get there
  if (step < reach) {
    xi = xi_from_u23(u23 - 2.0 * step / (3.0 * c), xi_r, d, c);
    return 0.0;
  }
  xi = has_target ? target : xi_r + d * c;
  return (step - reach) * d;
}

// The virgin curve of eq (5) alone, followed in both directions with no memory (the `mindlin`
// law): moving towards zero retraces the curve. Returns the slip, |dz| beyond full sliding.
inline double advance_virgin_without_memory(double& xi, double dz) {
  if (dz == 0.0) return 0.0;
  const double d = dz > 0.0 ? 1.0 : -1.0;
  if (xi * d < 0.0) {  // unloading towards zero along the same curve
    const double u23 = branch_u23(-d * xi, 0.0, 1.0, 1.0) + 2.0 * std::abs(dz) / 3.0;
    if (u23 <= 1.0) {
      xi = -d * xi_from_u23(u23, 0.0, 1.0, 1.0);
      return 0.0;
    }
    dz = d * (u23 - 1.0) * 1.5;
    xi = 0.0;
  }
  const double rest = advance(xi, 0.0, d, 1.0, dz, false, 0.0);
  return std::abs(rest);
}

// The virgin curve's secant stiffness at |xi|, over k_t0: xi / z(xi) = xi / (1.5 (1 - (1 - |xi|)^(2/3))).
// It goes from 1 (no load) to 2/3 (full slip) without the tangent's infinite slope at slip.
inline double secant_factor(double xi) {
  const double x = std::min(std::abs(xi), 1.0);
  if (x < 1e-300) return 1.0;
  return x / (-1.5 * std::expm1((2.0 / 3.0) * std::log1p(-x)));
}

// The energy one full cycle between -T* and T* dissipates at constant N, over (mu N)^2 / k_t0,
// t = T* / (mu N): the loop's area 4 s* T* - 8 times the integral of s(T) dT on the virgin curve
// (Mindlin & Deresiewicz 1953; Johnson, Contact Mechanics, eq 7.59). For small t it is
// (2/9) t^3, Johnson's cubic law.
inline double cycle_energy(double t) {
  return 36.0 / 5.0 * (1.0 - std::pow(1.0 - t, 5.0 / 3.0)) - 6.0 * t * (1.0 + std::pow(1.0 - t, 2.0 / 3.0));
}

}  // namespace granite::contact::masing
