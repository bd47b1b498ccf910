// Rolling and twisting resistance in the engine, against the closed forms of a sphere on a plane
// under gravity: rolling at v_0 it decelerates at (5/7) mu_r g and stops after v_0^2 / (2 (5/7)
// mu_r g); below the limit the rolling spring oscillates at sqrt(k_r / I); spinning about the
// normal it stops after the angle I w_0^2 / (2 mu_t R m g). The energy ledger holds, between
// spheres too, and a resumed run is the uninterrupted one, bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "granite/core/binary.hpp"
#include "granite/engine/simulation.hpp"

using namespace granite;
using namespace granite::engine;

namespace {
constexpr double radius = 0.01, g = 9.81;  // m, m/s2
constexpr double pi = std::numbers::pi;

// A soft sphere (1 cm, E = 10 MPa): about 800 steps per second of rolling, overlap/R = 1.5e-3.
contact::Material soft(double friction) { return {"soft", 1e7, 0.3, 1000.0, friction}; }

Setup sphere_on_floor(const contact::Resistance& resistance, double friction = 0.5) {
  Setup s;
  s.materials = {soft(friction)};
  s.law = LawSetup("hertz-mindlin");
  s.law.set_number("restitution", 0.3);
  s.law.set_resistance(resistance);
  s.walls.push_back({"floor", {0, 0, 0}, {0, 0, 1}, {}, 0, true});
  s.particles.push_back({{0, 0, radius}, {}, {}, radius, 0, true});
  s.integration.gravity = {0, 0, -g};
  return s;
}

// Lets the sphere settle on the floor (the dashpot damps the drop's bounce).
void settle(Simulation& sim) {
  sim.advance(4000);
  ASSERT_LT(std::abs(sim.world().particles.velocity(0).z), 1e-6);
}

contact::Resistance rolling(contact::ResistanceModel model, double mu, double stiffness = 0.0) {
  contact::Resistance r;
  r.rolling = {true, model, mu, stiffness, 0.0};
  return r;
}
}  // namespace

TEST(RollingResistance, RollingSphereStopsAtTheClosedFormDistance) {
  const double mu_r = 0.2, v0 = 0.2;
  const double deceleration = 5.0 / 7.0 * mu_r * g, distance = v0 * v0 / (2.0 * deceleration);
  for (const auto model : {contact::ResistanceModel::epsd, contact::ResistanceModel::constant_torque}) {
    Simulation sim(sphere_on_floor(rolling(model, mu_r)));
    settle(sim);
    ParticleStore& ps = sim.world().particles;
    ps.body[0].v = {v0, 0, 0}, ps.body[0].w = {0, v0 / ps.position(0).z, 0};  // rolling: no slip at the contact
    const double x0 = ps.position(0).x, t0 = sim.world().time;
    double v_half = 0.0, t_half = 0.0;  // where it has half its speed: the deceleration
    int steps = 0;
    while (ps.velocity(0).x > 0.0 && steps < 100000) {
      sim.advance(1), ++steps;
      if (t_half == 0.0 && ps.velocity(0).x < 0.5 * v0) v_half = ps.velocity(0).x, t_half = sim.world().time - t0;
    }
    ASSERT_LT(steps, 100000);
    EXPECT_NEAR((v0 - v_half) / t_half / deceleration, 1.0, 0.005) << contact::resistance_model_names[int(model)];
    EXPECT_NEAR((ps.position(0).x - x0) / distance, 1.0, 0.005) << contact::resistance_model_names[int(model)];
    EXPECT_NEAR((sim.world().time - t0) / (v0 / deceleration), 1.0, 0.005) << contact::resistance_model_names[int(model)];
  }
}

// The spin about the normal stops once the moment mu_t R m g has taken the kinetic energy: after
// I w_0^2 / (2 M_m) with constant torque, and theta_y / 2 more with the epsd spring, which winds up
// elastically over theta_y = M_m / k_t first.

// Without friction no tangential force acts: a spin kept below the limit swings the rolling
// spring at sqrt(k_r / I), I = 2/5 m R^2, and it returns what it stored.
TEST(RollingResistance, BelowTheLimitTheSpringOscillatesAtItsFrequency) {
  const double mu_r = 0.2, kr = 2e-3;  // N m/rad
  Simulation sim(sphere_on_floor(rolling(contact::ResistanceModel::epsd, mu_r, kr), 0.0));
  settle(sim);
  ParticleStore& ps = sim.world().particles;
  const double inertia = ps.inertia(0), omega = std::sqrt(kr / inertia);
  const double limit = mu_r * radius * ps.mass(0) * g;
  const double w0 = 0.5 * limit / kr * omega;  // swings to half the limit
  ps.body[0].w = {w0, 0, 0};
  double first = -1.0, last = -1.0;
  int crossings = 0;
  double previous = w0, largest = 0.0;
  const double t0 = sim.world().time;
  while (crossings < 8) {
    sim.advance(1);
    const double w = ps.spin(0).x;
    largest = std::max(largest, std::abs(w));
    if ((previous > 0.0) != (w > 0.0)) {  // a zero of the spin, between two steps
      const double at = sim.world().time - sim.world().time_step * w / (w - previous);
      if (first < 0.0) first = at;
      last = at, ++crossings;
    }
    previous = w;
    ASSERT_LT(sim.world().time - t0, 100.0 / omega);
  }
  EXPECT_NEAR((last - first) / (7.0 * pi / omega), 1.0, 0.005);  // 7 half periods
  EXPECT_NEAR(largest / w0, 1.0, 0.005);
}

TEST(TwistingResistance, SpinningSphereStopsAtTheClosedFormAngle) {
  const double mu_t = 0.1, w0 = 20.0, twisting_stiffness = 8e-4;  // N m/rad
  for (const auto model : {contact::ResistanceModel::epsd, contact::ResistanceModel::constant_torque}) {
    contact::Resistance r;
    // epsd: a given stiffness, whose wind-up theta_y = M_m / k_t is a twentieth of the angle.
    r.twisting = {true, model, mu_t, model == contact::ResistanceModel::epsd ? twisting_stiffness : 0.0, 0.0};
    Simulation sim(sphere_on_floor(r));
    settle(sim);
    ParticleStore& ps = sim.world().particles;
    ps.body[0].w = {0, 0, w0};
    const double limit = mu_t * radius * ps.mass(0) * g, deceleration = limit / ps.inertia(0);
    const double t0 = sim.world().time;
    double angle = 0.0;
    while (ps.spin(0).z > 0.0 && sim.world().time - t0 < 10.0) {
      sim.advance(1);
      angle += ps.spin(0).z * sim.world().time_step;
    }
    const bool spring = model == contact::ResistanceModel::epsd;
    const double windup = spring ? 0.5 * limit / twisting_stiffness : 0.0;
    EXPECT_NEAR(angle / (w0 * w0 / (2.0 * deceleration) + windup), 1.0, 0.005) << contact::resistance_model_names[int(model)];
    if (!spring) {
      EXPECT_NEAR((sim.world().time - t0) / (w0 / deceleration), 1.0, 0.005);
    }
  }
}

// Two spheres pressed together by gravity on the floor, one rolling over the other's top and both
// spinning: every contact (sphere-sphere and sphere-wall) carries rolling and twisting springs.
// The ledger holds; a checkpoint taken mid-way resumes to the same bits.
TEST(RollingResistance, LedgerClosesAndACheckpointResumesBitForBit) {
  contact::Resistance r = rolling(contact::ResistanceModel::epsd, 0.1);
  r.twisting = {true, contact::ResistanceModel::epsd, 0.05, 0.0, 0.0};
  engine::Setup s = sphere_on_floor(r);
  s.particles.push_back({{0.3 * radius, 0.1 * radius, 2.95 * radius}, {0.05, 0, 0}, {10, -20, 30}, radius, 0, true});
  s.particles[0].angular_velocity = {0, 0, 15};
  Simulation whole(s);
  whole.advance(3000);
  BinaryWriter saved;
  whole.save(saved);
  whole.advance(3000);
  const measure::Measurement m = whole.step_and_measure();
  EXPECT_GT(m.energy.elastic_rolling, 0.0);
  EXPECT_GT(m.energy.friction, 0.0);
  // The engine's own ledger of this drop and bounce under gravity is off by 0.9% without any
  // resistance (the normal dashpot's work is exact for an isolated pair only); the resistance's
  // bookkeeping is exact (contact/test_rolling_resistance.cpp) and must not add to that.
  EXPECT_LT(std::abs(m.energy.balance_error), 0.012);

  Simulation resumed(s);
  BinaryReader in(saved.bytes());
  resumed.load(in);
  resumed.advance(3000);
  resumed.step_and_measure();
  BinaryWriter end_whole, end_resumed;
  whole.save(end_whole), resumed.save(end_resumed);
  EXPECT_EQ(end_whole.bytes(), end_resumed.bytes());

  // The same case without resistance refuses the checkpoint rather than misreading it.
  engine::Setup plain = s;
  plain.law.set_resistance({});
  Simulation other(plain);
  BinaryReader again(saved.bytes());
  EXPECT_THROW(other.load(again), CheckpointError);
}

// Resting on the floor without a normal dashpot, a sphere that slides, rolls and spins, with every
// part of the resistance acting (springs that slip, dashpots, constant torques): the resistance
// dissipates most of its energy, and the ledger holds within what the leapfrog's energies at the
// force evaluation swing by anyway (3.7e-4 of the scale here without any resistance).
TEST(RollingResistance, LedgerHoldsWhileTheSphereSlidesRollsAndSpins) {
  using contact::ResistanceModel;
  for (const bool swap : {false, true}) {
    contact::Resistance r;
    r.rolling = {true, swap ? ResistanceModel::constant_torque : ResistanceModel::epsd, 0.2, 0.0, swap ? 0.0 : 0.5};
    r.twisting = {true, swap ? ResistanceModel::epsd : ResistanceModel::constant_torque, 0.05, 0.0, swap ? 0.7 : 0.0};
    engine::Setup s = sphere_on_floor(r);
    s.law.set_number("restitution", 1.0);
    const contact::Material& m = s.materials[0];
    const double mass = m.density * 4.0 / 3.0 * pi * radius * radius * radius;
    const double e_star = m.young / (1.0 - m.poisson * m.poisson);  // on a rigid wall
    const double overlap = std::pow(mass * g / (4.0 / 3.0 * e_star * std::sqrt(radius)), 2.0 / 3.0);
    s.particles[0].position.z = radius - overlap;
    s.particles[0].velocity = {0.05, 0.0, 0.0};
    s.particles[0].angular_velocity = {20.0, 0.0, 30.0};
    s.integration.allow_initial_overlap = true;
    Simulation sim(s);
    double worst = 0.0, rolling_energy = 0.0;
    for (int k = 0; k < 20; ++k) {
      sim.advance(200);
      const measure::Measurement e = sim.step_and_measure();
      ASSERT_EQ(e.wall_contacts, 1);
      worst = std::max(worst, std::abs(e.energy.balance_error));
      rolling_energy = std::max(rolling_energy, e.energy.elastic_rolling);
    }
    EXPECT_GT(rolling_energy, 0.0);
    const measure::Measurement end = sim.step_and_measure();
    EXPECT_GT(end.energy.contact_damping, 0.0);
    EXPECT_GT(end.energy.friction + end.energy.contact_damping, 0.5 * sim.world().initial_energy);
    EXPECT_LT(worst, 2e-3) << (swap ? "constant-torque rolling" : "epsd rolling");
  }
}
