// Two equal spheres in a head-on elastic impact, built from an engine::Setup and advanced by the
// installed library, against Hertz's closed forms (Johnson, Contact Mechanics, section 11.1):
// peak overlap and peak force within 1% at 1/100 of the contact time, rebound speed = approach
// speed. Exit 0 when all hold.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "granite/contact/hertz.hpp"
#include "granite/engine/simulation.hpp"

int main() {
  using namespace granite;
  const double radius = 1e-4, speed = 0.1;  // m, m/s (relative approach speed)
  const contact::Material rock{"rock", 4.903325e10, 0.2, 2650.0, 0.466};
  const double e_star = rock.young / (2.0 * (1.0 - rock.poisson * rock.poisson));
  const double r_star = radius / 2.0;
  const double m_star = rock.density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius / 2.0;
  const double peak_overlap = std::pow(15.0 * m_star * speed * speed / (16.0 * e_star * std::sqrt(r_star)), 0.4);
  const double peak_force = contact::hertz::normal_force(e_star, r_star, peak_overlap);
  const double contact_time = 2.94 * peak_overlap / speed;  // 2 sqrt(pi) Gamma(7/5) / Gamma(9/10) = 2.9432

  engine::Setup setup;
  setup.name = "consumer-impact";
  setup.materials = {rock};
  setup.law = engine::LawSetup("hertz-mindlin");
  setup.integration.time_step = contact_time / 100.0;
  setup.particles.push_back({.position = {-radius * 1.005, 0, 0}, .velocity = {speed / 2, 0, 0}, .radius = radius});
  setup.particles.push_back({.position = {radius * 1.005, 0, 0}, .velocity = {-speed / 2, 0, 0}, .radius = radius});
  engine::Simulation sim(setup);
  const engine::ParticleStore& p = sim.world().particles;
  const auto gap = [&] { return p.position(1).x - p.position(0).x - 2.0 * radius; };

  double overlap = 0.0, force = 0.0;
  bool touched = false;
  for (int step = 0; step < 10000 && !(touched && gap() > 0.0); ++step) {
    sim.advance(1);
    touched = touched || gap() < 0.0;
    overlap = std::max(overlap, -gap());
    force = std::max(force, std::abs(p.force(0).x));
  }
  const double rebound = p.velocity(1).x - p.velocity(0).x;
  std::printf("peak overlap %.6g m (Hertz %.6g), peak force %.6g N (Hertz %.6g), rebound %.6g m/s (approach %.6g)\n",
              overlap, peak_overlap, force, peak_force, rebound, speed);
  const bool ok = std::abs(overlap / peak_overlap - 1.0) < 0.01 && std::abs(force / peak_force - 1.0) < 0.01 &&
                  std::abs(rebound / speed - 1.0) < 0.01;
  if (!ok) std::printf("consumer: the impact does not match Hertz's closed forms\n");
  return ok ? 0 : 1;
}
