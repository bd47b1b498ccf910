#pragma once
// What the four Hertz laws (hertz-mindlin, mindlin, mindlin-deresiewicz, mindlin-mdr) describe
// alike: the restitution and friction-bound parameters, and the critical time step.
#include <cmath>
#include <numbers>

#include "granite/contact/kinematics.hpp"
#include "granite/contact/law_schema.hpp"
#include "granite/contact/material.hpp"

namespace granite::contact {

template <class P>
constexpr auto restitution_parameter() {
  return number("restitution", &P::restitution, Quantity::dimensionless, unit_interval,
                "coefficient of restitution of a normal impact (1: no damping, 0: none rebounds)");
}
template <class P>
constexpr auto friction_bound_parameter() {
  return choice("friction_bound", &P::friction_bound, friction_bound_names,
                "the normal force that bounds friction: the total (with the dashpot) or its elastic part");
}

// The Rayleigh-wave time step of a sphere, pi r sqrt(rho / G) / (0.1631 nu + 0.8766) (the usual
// bound of Hertzian DEM: the time a Rayleigh wave takes to cross the sphere).
inline double rayleigh_time_step(double radius, double mass, const Material& m) {
  const double density = mass / (4.0 / 3.0 * std::numbers::pi * std::pow(radius, 3));
  return std::numbers::pi * radius * std::sqrt(density / m.shear_modulus()) / (0.1631 * m.poisson + 0.8766);
}

}  // namespace granite::contact
