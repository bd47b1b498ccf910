#pragma once
// The normal role of a contact law: a spring and the dashpot that damps it (damping.hpp), the
// total force clamped at zero (no attraction), the dashpot's work over the step and the tangent
// stiffness. Two: LinearNormal (k_n delta, c = 2 zeta sqrt(m* k_n); Cundall & Strack 1979) and
// HertzNormal ((4/3) E* sqrt(R*) delta^(3/2) with Tsuji's dashpot). A law composes one with a
// tangential role (tangential_spring.hpp, projected_tangential.hpp).
#include <algorithm>
#include <cmath>

#include "granite/contact/damping.hpp"
#include "granite/contact/hertz.hpp"
#include "granite/contact/kinematics.hpp"
#include "granite/contact/pair.hpp"

namespace granite::contact {

// A constant spring k_n with a dashpot at a fraction zeta of critical damping.
struct LinearNormal {
  double stiffness = 0.0;     // k_n, N/m
  double elastic = 0.0;       // k_n delta, N
  double total = 0.0;         // elastic + dashpot, clamped at zero, N
  double damping_work = 0.0;  // J over the step

  [[gnu::always_inline]] LinearNormal(const ContactKinematics& k, const PairProperties& pair, double normal_stiffness,
                                      double damping_ratio)
      : stiffness(normal_stiffness) {
    const double rate = k.normal_speed();
    elastic = normal_stiffness * k.overlap;
    const double dashpot = 2.0 * damping_ratio * std::sqrt(pair.mass * normal_stiffness);
    total = std::max(0.0, elastic + dashpot * rate);
    damping_work = dashpot_work(total - elastic, total, rate, pair.mass, k.dt);
  }
};

// Hertz's spring with the Tsuji dashpot (damping.hpp), for the Hertz-based laws.
struct HertzNormal {
  double contact_radius = 0.0;  // a, m
  double stiffness = 0.0;       // tangent k_n = 2 E* a, N/m
  double elastic = 0.0;         // (4/3) E* sqrt(R*) delta^(3/2), N
  double total = 0.0;           // elastic + dashpot, clamped at zero, N
  double damping_work = 0.0;    // J over the step

  [[gnu::always_inline]] HertzNormal(const ContactKinematics& k, const PairProperties& pair, double damping_coefficient) {
    contact_radius = hertz::contact_radius_from_overlap(pair.radius, k.overlap);
    stiffness = hertz::normal_stiffness(pair.young, contact_radius);
    elastic = (4.0 / 3.0) * pair.young * contact_radius * k.overlap;
    const double rate = k.normal_speed();
    total = std::max(0.0, elastic + dashpot_coefficient(damping_coefficient, pair.mass, stiffness, k.dt) * rate);
    damping_work = dashpot_work(total - elastic, total, rate, pair.mass, k.dt);
  }

  // The normal part of a result, and Mindlin's no-slip k_t = 8 G* a, for the Mindlin laws.
  ContactResult result(const PairProperties& pair) const {
    ContactResult r;
    r.normal_elastic = elastic;
    r.normal_force = total;
    r.damping_work = damping_work;
    r.normal_stiffness = stiffness;
    r.tangential_stiffness = hertz::tangential_stiffness(pair.shear, contact_radius);
    return r;
  }
};

}  // namespace granite::contact
