// Engine-level physics: sphere-wall impacts (normal with restitution, oblique with friction in
// the gross-sliding regime), impacts across a periodic boundary, no law creating energy, and
// results independent of the neighbour-list rebuild interval.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "granite/engine/simulation.hpp"
#include "support/contact_harness.hpp"
#include "support/law_setup.hpp"

using namespace granite;
using namespace granite::engine;

namespace {
constexpr double radius = 1e-4;
const char* const all_laws[] = {"linear", "hertz-mindlin", "mindlin", "mindlin-deresiewicz"};

Setup base(const std::string& law) {
  Setup s;
  s.materials = {test::paper_rock()};
  s.law = engine::LawSetup(law);
  test::set_if_any(s.law, "normal_stiffness", 1.395e5);  // the paper's k_n, for the linear law
  if (law == "linear") s.law.set_number("kt_over_kn", 0.7);
  s.integration.time_step_fraction = 0.05;
  return s;
}

Setup sphere_on_wall(const std::string& law, const Vec3& velocity, double restitution) {
  Setup s = base(law);
  test::set_if_any(s.law, "restitution", restitution);
  s.walls.push_back({"floor", {0, 0, 0}, {0, 0, 1}, {}, 0, true});
  s.particles.push_back({{0, 0, radius * 1.001}, velocity, {}, radius, 0, true});
  return s;
}

// Steps until the sphere has left every contact and moves away.
void run_until_free(Simulation& sim, int max_steps = 200000) {
  const ParticleStore& ps = sim.world().particles;
  bool touched = false;
  for (int s = 0; s < max_steps; ++s) {
    sim.advance(1);
    const bool touching = sim.step_and_measure().contacts + sim.last_sums().wall_contacts > 0;
    touched |= touching;
    if (touched && !touching && ps.body[0].v.z >= 0.0) return;
  }
  FAIL() << "the impact did not end";
}

double kinetic(const World& w) {
  const ParticleStore& ps = w.particles;
  double e = 0.0;
  for (std::size_t p = 0; p < ps.size(); ++p)
    e += 0.5 * (ps.mass(p) * dot(ps.velocity(p), ps.velocity(p)) + ps.inertia(p) * dot(ps.spin(p), ps.spin(p)));
  return e;
}
}  // namespace

TEST(WallImpact, NormalReboundHasTheAskedRestitution) {
  for (double e : {0.5, 0.8}) {
    Simulation sim(sphere_on_wall("hertz-mindlin", {0, 0, -0.1}, e));
    run_until_free(sim);
    EXPECT_NEAR(sim.world().particles.body[0].v.z / 0.1, e, 0.005) << e;
  }
}

// An oblique impact that slides throughout (v_t / v_n > 7/2 mu (1 + e)): the tangential
// impulse is mu times the normal one, so dv_t = mu (1 + e) v_n and dw = 5/2 mu (1 + e) v_n / r
// (Maw, Barber & Fawcett 1976; Thornton et al. 2011's "sliding" regime), e = 1 here.
TEST(WallImpact, ObliqueSlidingImpactFollowsCoulomb) {
  const double vn = 0.1, vt = 0.6;
  for (const char* law : all_laws) {
    Simulation sim(sphere_on_wall(law, {vt, 0, -vn}, 1.0));
    const double mu = sim.world().materials[0].friction;
    ASSERT_GT(vt / vn, 3.5 * mu * 2.0);
    run_until_free(sim);
    const ParticleStore& ps = sim.world().particles;
    EXPECT_NEAR(ps.body[0].v.z / vn, 1.0, 1e-3) << law;
    EXPECT_NEAR((vt - ps.body[0].v.x) / (2.0 * mu * vn), 1.0, 0.005) << law;
    EXPECT_NEAR(ps.body[0].w.y * radius / (2.5 * 2.0 * mu * vn), 1.0, 0.005) << law;
  }
}

// No law creates energy: oblique impacts from head-on to grazing, on a wall, between spheres,
// and across a periodic boundary, without damping: kinetic energy after <= before.
TEST(EnergyConservation, NoLawCreatesEnergyInAnyImpact) {
  for (const char* law : all_laws) {
    for (double angle_deg : {0.0, 30.0, 60.0, 80.0, 89.0}) {
      const double a = angle_deg * std::numbers::pi / 180.0;
      const Vec3 v{0.1 * std::sin(a), 0.02, -0.1 * std::cos(a)};
      // Sphere on a wall, with some spin.
      engine::Setup wall = sphere_on_wall(law, v, 1.0);
      wall.particles[0].angular_velocity = {300.0, -200.0, 100.0};
      Simulation sw(wall);
      const double before = kinetic(sw.world());
      run_until_free(sw);
      EXPECT_LE(kinetic(sw.world()), before * (1 + 1e-9)) << law << " wall " << angle_deg;

      // Two spheres, off-centre (grazing at large angles), also through a periodic boundary.
      for (bool periodic : {false, true}) {
        engine::Setup pair = base(law);
        const double offset = 1.9 * radius * std::sin(a);  // impact parameter
        const double cell = 20 * radius;
        pair.particles.push_back({{periodic ? cell - 1.02 * radius : -1.02 * radius, offset, 0}, {0.05, 0, 0}, {0, 0, 500.0}, radius, 0, true});
        pair.particles.push_back({{1.02 * radius, 0, 0}, {-0.05, 0, 0.01}, {}, radius, 0, false});
        if (periodic) {
          pair.cell.periodic = true;
          pair.cell.edges = Mat3::diagonal(cell, cell, cell);
        }
        Simulation sim(pair);
        const double start = kinetic(sim.world());
        bool touched = false;
        for (int s = 0; s < 400000; ++s) {
          const bool touching = sim.step_and_measure().contacts > 0;
          touched |= touching;
          if (touched && !touching) break;
        }
        EXPECT_TRUE(touched) << law << " " << angle_deg;
        EXPECT_LE(kinetic(sim.world()), start * (1 + 1e-9)) << law << (periodic ? " periodic " : " spheres ") << angle_deg;
      }
    }
  }
}

// History is keyed by pair and image, so rebuilding the lists every step, every 7 steps or only
// when the skin requires it gives the same run, bit for bit.
TEST(NeighbourLists, ResultDoesNotDependOnTheRebuildInterval) {
  engine::Setup s = base("mindlin-deresiewicz");
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double cell = 6 * 2 * radius;
  s.cell.periodic = true;
  s.cell.edges = Mat3::diagonal(cell, cell, cell);
  s.cell.velocity_gradient(0, 1) = 50.0;  // simple shear, to slide contacts across the boundary
  s.cell.velocity_gradient(2, 2) = -20.0;
  s.integration.max_overlap = 0.2;  // the random radii start with overlaps up to 15% of a radius
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k)
        s.particles.push_back({{(i + 0.5) * 2 * radius * 0.999, (j + 0.5) * 2 * radius * 0.999, (k + 0.5) * 2 * radius * 0.999},
                               {0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng)}, {}, radius * (1 + 0.05 * u(rng)), 0, false});
  std::vector<std::vector<Vec3>> finals;
  for (std::int64_t every : {0, 1, 7}) {
    Simulation sim(s);
    sim.set_rebuild_every(every);
    sim.advance(3000);
    const measure::Measurement m = sim.step_and_measure();
    EXPECT_GT(m.sliding_fraction, 0.0);
    const ParticleStore& ps = sim.world().particles;
    finals.emplace_back();
    for (const Body& b : ps.body) finals.back().push_back(b.x);
    for (const Body& b : ps.body) finals.back().push_back(b.w);
    if (every == 1) {
      EXPECT_GT(sim.rebuilds(), 3000);
    }
  }
  EXPECT_EQ(finals[0], finals[1]);
  EXPECT_EQ(finals[0], finals[2]);
}

// A fixed particle has infinite mass: struck, it does not move, and a sphere rebounds from a
// fixed sphere 10^4 times its radius as from an elastic plane of the same material.
TEST(FixedParticle, StruckItStaysAndActsAsAnInfiniteMass) {
  for (const char* law : {"hertz-mindlin", "mindlin-deresiewicz"}) {
    engine::Setup plane = sphere_on_wall(law, {0.02, 0, -0.1}, 0.7);
    plane.walls[0].rigid = false;
    engine::Setup big = base(law);
    big.law.set_number("restitution", 0.7);
    const double r2 = 1e4 * radius;
    big.particles.push_back({{0, 0, radius * 1.001}, {0.02, 0, -0.1}, {}, radius, 0, true});
    big.particles.push_back({{0, 0, -r2}, {}, {}, r2, 0, false, true});
    Simulation a(plane), b(big);
    run_until_free(a);
    run_until_free(b);
    const ParticleStore& pa = a.world().particles;
    const ParticleStore& pb = b.world().particles;
    EXPECT_NEAR(pb.body[0].v.z / pa.body[0].v.z, 1.0, 1e-3) << law;
    EXPECT_NEAR(pb.body[0].v.x / pa.body[0].v.x, 1.0, 1e-3) << law;
    EXPECT_NEAR(pb.body[0].w.y / pa.body[0].w.y, 1.0, 1e-3) << law;
    const std::size_t fixed = pb.body[0].radius == r2 ? 0 : 1;
    EXPECT_EQ(pb.body[fixed].x, (Vec3{0, 0, -r2})) << law;
    EXPECT_EQ(pb.body[fixed].v, Vec3{}) << law;
    EXPECT_LT(std::abs(b.step_and_measure().energy.balance_error), 1e-4) << law;
  }
}

// A fixed particle driven at constant speed V into a resting sphere throws it at 2V (an elastic
// impact on an infinite mass); the work it does is booked as boundary work, so the ledger closes.
TEST(FixedParticle, DrivenItDoesTheWorkOfABoundary) {
  engine::Setup s = base("hertz-mindlin");
  const double V = 0.05;
  s.particles.push_back({{0, 0, 0}, {}, {}, radius, 0, true});
  s.particles.push_back({{0, 0, -2.002 * radius}, {0, 0, V}, {}, radius, 0, false, true});
  Simulation sim(s);
  const ParticleStore& ps = sim.world().particles;
  const std::size_t free = ps.fixed(0) ? 1 : 0;
  for (int k = 0; k < 200000 && !(ps.velocity(free).z > 1.5 * V && sim.step_and_measure().contacts == 0); ++k) sim.advance(1);
  EXPECT_NEAR(ps.velocity(free).z / (2.0 * V), 1.0, 1e-4);
  const measure::Measurement m = sim.step_and_measure();
  EXPECT_NEAR(m.energy.boundary_work / m.energy.kinetic(), 1.0, 1e-4);
  EXPECT_LT(std::abs(m.energy.balance_error), 1e-4);
}

// The tangential dashpot damps the tangential oscillation of a sticking impact: the contact point
// rebounds slower, the dashpot's work is booked as damping, and the ledger still closes.
TEST(TangentialDashpot, DampsAStickingImpactAndIsBooked) {
  for (const char* law : {"hertz-mindlin", "linear"}) {
    auto rebound = [&](bool dashpot) {
      engine::Setup s = sphere_on_wall(law, {0.01, 0, -0.1}, 0.5);
      test::set_if_any(s.law, "damping_ratio", 0.2);
      s.law.set_flag("tangential_damping", dashpot);
      Simulation sim(s);
      run_until_free(sim);
      const ParticleStore& ps = sim.world().particles;
      const measure::Measurement m = sim.step_and_measure();
      EXPECT_LT(std::abs(m.energy.balance_error), 1e-3) << law << (dashpot ? " with" : " without") << " the dashpot";
      return std::pair{ps.body[0].v.x - radius * ps.body[0].w.y, m.energy.contact_damping};
    };
    const auto [slip_plain, damping_plain] = rebound(false);
    const auto [slip_damped, damping_damped] = rebound(true);
    EXPECT_LT(std::abs(slip_damped), 0.9 * std::abs(slip_plain)) << law;
    EXPECT_GT(damping_damped, damping_plain) << law;
  }
}
