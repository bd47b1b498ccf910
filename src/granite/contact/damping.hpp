#pragma once
// Normal contact damping. Two models, each tied to the normal spring it damps (normal_force.hpp
// composes each with its spring):
//
// Linear springs: a dashpot c = 2 zeta sqrt(m* k_n) with zeta the ratio to critical damping.
//   Undamped-clamp restitution e = exp(-pi zeta / sqrt(1 - zeta^2)).
//
// Hertz springs: the Tsuji form (Tsuji, Tanaka & Ishida, Powder Technol. 71, 1992),
//   F_d = eta sqrt(m* k_n(delta)) d(delta)/dt,  k_n = 2 E* a the Hertz tangent stiffness,
//   so the dashpot grows as delta^(1/4). In the variables x = delta/delta_0,
//   delta_0 = (m* v0^2 / ((4/3) E* sqrt(R*)))^(2/5), time in units of delta_0/v0, an impact obeys
//     x'' = -max(0, x^(3/2) + sqrt(3/2) eta x^(1/4) x'),   x(0) = 0, x'(0) = 1,
//   which holds no v0, R* or E*: the restitution coefficient depends on eta alone (Tsuji 1992;
//   Antypov & Elliott, EPL 94, 2011, derive the relation in closed form for the unclamped force).
//   Granite solves this equation numerically for the eta that gives the restitution asked for,
//   with the total force clamped at zero (no attraction) exactly as the law applies it, so the
//   asked-for e is met by construction rather than through an approximate fit.
//   e = 0 needs eta -> infinity; Granite takes the dashpot that stops the pair's approach in one
//   step, c = m* / dt (the deadbeat dashpot of the explicit integrator), so a binary impact
//   comes to rest at first contact and never rebounds.
#include <cmath>
#include <limits>

namespace granite::contact {

// The Tsuji coefficient eta for a restitution coefficient e in [0, 1]; 0 for e = 1, infinity for
// e = 0 (the deadbeat dashpot, `dashpot_coefficient`).
double hertz_damping_coefficient(double restitution);

// The dashpot c = eta sqrt(m* k), N s/m, for a tangent stiffness k; m*/dt for eta = infinity.
[[gnu::always_inline]] inline double dashpot_coefficient(double eta, double mass, double stiffness, double dt) {
  return eta == std::numeric_limits<double>::infinity() ? mass / dt : eta * std::sqrt(mass * stiffness);
}

// The restitution coefficient a Tsuji coefficient eta gives (the inverse of the above).
double hertz_restitution(double damping_coefficient);

}  // namespace granite::contact
