#include "granite/control/stress_path.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granite::control {

CellServo::CellServo(const StressPath& path) : path_(path) {
  if (path.kind != StressPath::Kind::mixed && !(path.mean_stress > 0.0))
    throw std::invalid_argument("stress path: the mean stress must be > 0");
  if (path.kind == StressPath::Kind::constant_mean && !(path.driven >= 0 && path.driven < 3))
    throw std::invalid_argument("stress path: constant_mean drives a normal component, 0..2");
  if (path.kind == StressPath::Kind::lode_shear && !(path.lode >= -1.0 && path.lode <= 1.0))
    throw std::invalid_argument("stress path: the Lode parameter must lie in [-1, 1]");
  if (!(path.relaxation_steps >= 1.0)) throw std::invalid_argument("stress path: relaxation_steps must be >= 1");
}

std::array<ComponentTarget, 6> CellServo::targets(const Mat3& stress) const {
  using K = ComponentTarget::Kind;
  switch (path_.kind) {
    case StressPath::Kind::mixed: return path_.components;
    case StressPath::Kind::isotropic: {
      const double p = path_.mean_stress;
      return {{{K::stress, p}, {K::stress, p}, {K::stress, p}, {K::stress, 0.0}, {K::stress, 0.0}, {K::stress, 0.0}}};
    }
    case StressPath::Kind::lode_shear: {
      const double p = path_.mean_stress, mu = path_.lode, s1 = stress(0, 0);
      const double s2 = (2.0 * mu * s1 + 3.0 * p * (1.0 - mu)) / (3.0 - mu);
      return {{{K::strain_rate, path_.axial_strain_rate},
               {K::stress, s2},
               {K::stress, 3.0 * p - s1 - s2},
               {K::stress, 0.0},
               {K::stress, 0.0},
               {K::stress, 0.0}}};
    }
    case StressPath::Kind::constant_mean: {
      const double lateral = 0.5 * (3.0 * path_.mean_stress - stress(path_.driven, path_.driven));
      std::array<ComponentTarget, 6> t = path_.components;  // the shear ones as a mixed control's
      for (int c = 0; c < 3; ++c) t[c] = {K::stress, lateral};
      t[path_.driven] = {K::strain_rate, path_.axial_strain_rate};
      return t;
    }
  }
  return {};
}

Mat3 CellServo::velocity_gradient(const Mat3& stress, const Mat3& modulus, double dt) const {
  const double tau = path_.relaxation_steps * dt;
  // Targets that follow sigma_xx are taken from its value one relaxation time ahead (its modulus
  // times the driven strain over tau): a servo with time constant tau chasing a ramp lags it by
  // tau, and aiming at the ramp's value tau ahead cancels that lag.
  Mat3 ahead = stress;
  if (path_.kind == StressPath::Kind::lode_shear) ahead(0, 0) += modulus(0, 0) * path_.axial_strain_rate * tau;
  if (path_.kind == StressPath::Kind::constant_mean)
    ahead(path_.driven, path_.driven) += modulus(path_.driven, path_.driven) * path_.axial_strain_rate * tau;
  const auto t = targets(ahead);
  Mat3 L;
  for (int c = 0; c < 6; ++c) {
    const int k = component_row[c], l = component_column[c];
    double rate = t[c].value;  // compression positive
    if (t[c].kind == ComponentTarget::stress) {
      const double m = modulus(k, l);
      // Without contacts (a gas) there is no modulus: a stress still to be reached by compression
      // is approached at the cap, as the wall servo does (engine/wall_control.hpp).
      const double gap = t[c].value - stress(k, l);
      rate = m > 0.0 ? gap / (m * tau) : gap > 0.0 ? path_.max_strain_rate : 0.0;
      if (path_.max_strain_rate > 0.0) rate = std::clamp(rate, -path_.max_strain_rate, path_.max_strain_rate);
    }
    L(k, l) = -rate;
    L(l, k) = -rate;
  }
  return L;
}

double CellServo::stress_error(const Mat3& stress) const {
  const auto t = targets(stress);
  double reference = path_.mean_stress, worst = 0.0;
  for (const auto& c : t)
    if (c.kind == ComponentTarget::stress) reference = std::max(reference, std::abs(c.value));
  for (int c = 0; c < 6; ++c)
    if (t[c].kind == ComponentTarget::stress)
      worst = std::max(worst, std::abs(stress(component_row[c], component_column[c]) - t[c].value));
  return reference > 0.0 ? worst / reference : worst;
}

}  // namespace granite::control
