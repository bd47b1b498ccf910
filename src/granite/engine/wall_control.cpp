#include "granite/engine/wall_control.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granite::engine {

namespace {
// The default cap: a strain of 1e-5 per step (docs/case-file.md, `wall_servo`).
constexpr double default_strain_per_step = 1e-5;
}  // namespace

WallServoControl::WallServoControl(const World& w, const WallServoSetup& setup, Ending ending, const double& unbalanced)
    : setup_(setup),
      cap_(setup.max_strain_rate > 0.0 ? setup.max_strain_rate : default_strain_per_step / w.time_step),
      ending_(ending),
      unbalanced_(unbalanced) {
  for (const WallStress& s : setup_.walls) {
    const boundary::Wall& wall = w.walls[s.wall];
    const int k = normal_axis(wall.normal);
    if (k < 0 || !w.bounds[k].walled() || !std::isfinite(wall_area(w, s.wall)))
      throw std::invalid_argument(
          fmt::format("wall '{}': a servoed wall needs its axis bounded by two walls and its plane bounded", wall.name));
    const std::size_t opposite = *w.bounds[k].low == s.wall ? *w.bounds[k].high : *w.bounds[k].low;
    const bool both =
        std::any_of(setup_.walls.begin(), setup_.walls.end(), [&](const WallStress& o) { return o.wall == opposite; });
    axis_.push_back(k);
    share_.push_back(both ? 0.5 : 1.0);
  }
}

double WallServoControl::error_of(const std::vector<double>& stresses) const {
  double worst = 0.0;
  for (std::size_t s = 0; s < setup_.walls.size(); ++s)
    worst = std::max(worst, std::abs(stresses[s] - setup_.walls[s].stress) / setup_.walls[s].stress);
  return worst;
}

double WallServoControl::stress_error(const World& w) const {
  std::vector<double> stresses;
  for (const WallStress& s : setup_.walls) stresses.push_back(wall_stress(w, s.wall));
  return error_of(stresses);
}

void WallServoControl::after_step(World& w, const measure::ContactSums& sums, const measure::Measurement* measured) {
  const double unbalanced = measured ? measured->unbalanced_force : unbalanced_;
  stresses_.clear();
  for (const WallStress& s : setup_.walls) stresses_.push_back(wall_stress(w, s.wall));
  const bool on_target = ending_.on_target && error_of(stresses_) < setup_.stress_tolerance &&
                         (!ending_.unbalanced_force || unbalanced < *ending_.unbalanced_force);
  const double volume = domain_volume(w);
  const double tau = setup_.relaxation_steps * w.time_step;
  for (std::size_t s = 0; s < setup_.walls.size(); ++s) {
    boundary::Wall& wall = w.walls[setup_.walls[s].wall];
    const int k = axis_[s];
    double rate = 0.0;  // compression positive
    if (!on_target) {
      const double gap = setup_.walls[s].stress - stresses_[s];
      const double modulus = volume > 0.0 ? sums.stiffness(k, k) / volume : 0.0;
      rate = modulus > 0.0 ? std::clamp(gap / (modulus * tau), -cap_, cap_) : gap > 0.0 ? cap_ : 0.0;
    }
    const double speed = rate * extent(w, k) * share_[s];  // into the domain
    wall.velocity = wall.in_plane(wall.velocity) + wall.normal * speed;
  }
  reached_ = on_target;
}

}  // namespace granite::engine
