// Binary impacts through the whole engine against Hertz's closed forms (Johnson, Contact
// Mechanics, section 11.1): peak overlap, peak force and contact time within 0.5% for a time step
// of 1/50 of the contact time; the restitution asked for; and energy conservation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "granite/engine/simulation.hpp"
#include "support/contact_harness.hpp"
#include "support/law_setup.hpp"

using namespace granite;
using namespace granite::engine;

namespace {
constexpr double radius = 1e-4, speed = 0.1;  // m, m/s (relative approach speed)

// Int_0^1 (1 - x^(5/2))^(-1/2) dx = sqrt(pi) Gamma(7/5) / Gamma(9/10): t_c = 2 (that) delta_max / v0.
const double contact_time_factor = 2.0 * std::sqrt(std::numbers::pi) * std::tgamma(1.4) / std::tgamma(0.9);

struct Hertz {
  double overlap, force, time;
};
Hertz closed_form(const contact::PairProperties& p, double v0) {
  const double overlap = std::pow(15.0 * p.mass * v0 * v0 / (16.0 * p.young * std::sqrt(p.radius)), 0.4);
  return {overlap, 4.0 / 3.0 * p.young * std::sqrt(p.radius) * std::pow(overlap, 1.5), contact_time_factor * overlap / v0};
}

Setup two_spheres(const std::string& law, double restitution) {
  Setup s;
  s.name = "two-sphere-impact";
  s.materials = {test::paper_rock()};
  s.law = engine::LawSetup(law);
  test::set_if_any(s.law, "restitution", restitution);
  // Approaching along x at +-v0/2, starting 1% of a radius apart.
  s.particles.push_back({{-radius * 1.005, 0, 0}, {speed / 2, 0, 0}, {}, radius, 0, true});
  s.particles.push_back({{radius * 1.005, 0, 0}, {-speed / 2, 0, 0}, {}, radius, 0, true});
  return s;
}

struct Observed {
  double peak_overlap = 0.0, peak_force = 0.0, contact_time = 0.0, rebound_speed = 0.0, energy_error = 0.0;
};

// Runs until the spheres separate; contact start and end are found by linear interpolation of
// the gap between steps (the motion is free flight on either side).
Observed run(Setup s, double dt) {
  s.integration.time_step = dt;
  Simulation sim(s);
  const ParticleStore& ps = sim.world().particles;
  auto gap = [&] { return ps.body[1].x.x - ps.body[0].x.x - 2.0 * radius; };
  Observed o;
  double previous = gap(), start = -1.0;
  for (int step = 0; step < 100000; ++step) {
    const double t0 = sim.world().time;
    sim.advance(1);
    const double now = gap();
    o.peak_overlap = std::max(o.peak_overlap, -gap());
    o.peak_force = std::max(o.peak_force, std::abs(ps.load[0].f.x));
    if (start < 0 && now < 0 && previous >= 0) start = t0 + dt * previous / (previous - now);
    if (start >= 0 && now >= 0 && previous < 0) {
      o.contact_time = t0 + dt * previous / (previous - now) - start;
      o.rebound_speed = ps.body[1].v.x - ps.body[0].v.x;
      o.energy_error = sim.step_and_measure().energy.balance_error;  // both in free flight again
      break;
    }
    previous = now;
  }
  return o;
}
}  // namespace

TEST(Impact, TwoSpheresMatchHertz) {
  const contact::PairProperties pair = test::equal_spheres(test::paper_rock(), radius);
  const Hertz h = closed_form(pair, speed);
  for (const char* law : {"hertz-mindlin", "mindlin", "mindlin-deresiewicz"}) {
    const Observed o = run(two_spheres(law, 1.0), h.time / 50.0);
    EXPECT_NEAR(o.peak_overlap / h.overlap, 1.0, 0.005) << law;
    EXPECT_NEAR(o.peak_force / h.force, 1.0, 0.005) << law;
    EXPECT_NEAR(o.contact_time / h.time, 1.0, 0.005) << law;
    // Without damping the rebound keeps the impact energy: leapfrog is symplectic, so the error
    // left after the contact is of order (dt / t_c)^2 / 10.
    EXPECT_NEAR(o.rebound_speed / speed, 1.0, 1e-4) << law;
    EXPECT_LT(std::abs(o.energy_error), 1e-4) << law;
  }
}

TEST(Impact, RestitutionIsTheOneAskedFor) {
  const contact::PairProperties pair = test::equal_spheres(test::paper_rock(), radius);
  const Hertz h = closed_form(pair, speed);
  for (double e : {0.3, 0.5, 0.9}) {
    const Observed o = run(two_spheres("hertz-mindlin", e), h.time / 200.0);
    EXPECT_NEAR(o.rebound_speed / speed, e, 0.005) << "e = " << e;
  }
}
