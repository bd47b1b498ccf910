// The parallel engine is deterministic: 1 and 2 threads, any rebuild interval, the inner list
// (on by default, off with a forced rebuild interval) and a spatial re-sort of the store give the
// same run bit for bit, on a sheared dense packing with sliding contacts; re-sorting changes the
// order of the store, not the physics; forces balance across blocks.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include "granite/engine/simulation.hpp"
#include "support/contact_harness.hpp"
#include "support/law_setup.hpp"

using namespace granite;
using namespace granite::engine;

namespace {
constexpr double radius = 1e-4;
constexpr int side = 16;  // 4,096 spheres: several blocks, so pairs cross between blocks

Setup sheared_packing(const std::string& law) {
  Setup s;
  s.materials = {test::paper_rock()};
  s.law = engine::LawSetup(law);
  test::set_if_any(s.law, "restitution", 0.5);
  // Under this fast shear the total-force bound lets the Mindlin laws' contacts slip enough that
  // the lists are rebuilt about every 50 steps, which turns the inner list off (every pair
  // active); the elastic bound keeps the inner list in play for their check.
  if (law == "mindlin-deresiewicz" || law == "mindlin") s.law.set_choice("friction_bound", "elastic");
  test::set_if_any(s.law, "normal_stiffness", 1.395e5);
  if (law == "linear") s.law.set_number("kt_over_kn", 0.7);
  s.integration.time_step_fraction = 0.2;
  s.integration.max_overlap = 0.2;
  const double cell = side * 2 * radius * 0.999;
  s.cell.periodic = true;
  s.cell.edges = Mat3::diagonal(cell, cell, cell);
  s.cell.velocity_gradient(0, 1) = 200.0;  // simple shear: contacts slide, some across the boundary
  s.cell.velocity_gradient(2, 2) = -50.0;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j)
      for (int k = 0; k < side; ++k)
        s.particles.push_back({{(i + 0.5) * 2 * radius * 0.999, (j + 0.5) * 2 * radius * 0.999, (k + 0.5) * 2 * radius * 0.999},
                               {0.02 * u(rng), 0.02 * u(rng), 0.02 * u(rng)},
                               {500 * u(rng), 500 * u(rng), 500 * u(rng)},
                               radius * (1 + 0.03 * u(rng)),
                               0,
                               false});
  return s;
}

struct Outcome {
  std::vector<Vec3> position, spin;  // by particle id
  EnergyLedger energy;
  double sliding_fraction = 0.0, p = 0.0;
  measure::Measurement measured;  // the measuring step, summed block by block on every thread
  std::size_t listed = 0, active = 0;
  std::int64_t rebuilds = 0, activations = 0;
};

Outcome run(const Setup& s, int threads, std::int64_t rebuild_every, std::int64_t sort_every, int steps) {
  omp_set_num_threads(threads);
  Simulation sim(s);
  sim.set_rebuild_every(rebuild_every);
  sim.set_spatial_sort_interval(sort_every);
  sim.advance(steps);
  const measure::Measurement m = sim.step_and_measure();
  omp_set_num_threads(2);
  const ParticleStore& ps = sim.world().particles;
  Outcome r;
  r.position.resize(ps.size());
  r.spin.resize(ps.size());
  for (std::size_t p = 0; p < ps.size(); ++p) r.position[ps.id(p)] = ps.body[p].x, r.spin[ps.id(p)] = ps.body[p].w;
  r.energy = sim.world().energy;
  r.sliding_fraction = m.sliding_fraction;
  r.measured = m;
  r.p = m.p;
  r.listed = sim.listed_pairs(), r.active = sim.active_pairs();
  r.rebuilds = sim.rebuilds(), r.activations = sim.activations();
  EXPECT_GT(sim.blocks(), 1u);
  EXPECT_GT(sim.export_slots(), 0u);
  return r;
}

void expect_identical(const Outcome& a, const Outcome& b, const std::string& what) {
  EXPECT_EQ(a.position, b.position) << what;
  EXPECT_EQ(a.spin, b.spin) << what;
  EXPECT_EQ(a.energy.friction, b.energy.friction) << what;
  EXPECT_EQ(a.energy.contact_damping, b.energy.contact_damping) << what;
  EXPECT_EQ(a.energy.boundary_work, b.energy.boundary_work) << what;
  EXPECT_EQ(a.p, b.p) << what;
  EXPECT_EQ(a.measured.fabric, b.measured.fabric) << what;
  EXPECT_EQ(a.measured.coordination, b.measured.coordination) << what;
  EXPECT_EQ(a.measured.mechanical_coordination, b.measured.mechanical_coordination) << what;
  EXPECT_EQ(a.measured.mean_normal_force, b.measured.mean_normal_force) << what;
  EXPECT_EQ(a.measured.unbalanced_force, b.measured.unbalanced_force) << what;
  EXPECT_EQ(a.measured.energy.elastic_normal, b.measured.energy.elastic_normal) << what;
  EXPECT_EQ(a.measured.energy.elastic_tangential, b.measured.energy.elastic_tangential) << what;
  EXPECT_EQ(a.measured.energy.balance_error, b.measured.energy.balance_error) << what;
}
}  // namespace

TEST(Parallel, OneAndTwoThreadsGiveTheSameBits) {
  // The vectorised pass, the vectorised pass with lanes redone by the law's scalar walk, the scalar pass.
  for (const char* law : {"hertz-mindlin", "mindlin-deresiewicz", "mindlin"}) {
    const engine::Setup s = sheared_packing(law);
    const Outcome one = run(s, 1, 0, 50, 200);
    EXPECT_GT(one.sliding_fraction, 0.01) << law;
    EXPECT_GT(one.energy.friction, 0.0) << law;
    // The inner list skipped pairs and was updated between rebuilds.
    EXPECT_LT(one.active, one.listed) << law;
    EXPECT_GT(one.activations, one.rebuilds) << law;
    expect_identical(one, run(s, 2, 0, 50, 200), std::string(law) + ": 2 threads");
    const Outcome every7 = run(s, 2, 7, 50, 200), every1 = run(s, 1, 1, 50, 200);
    EXPECT_EQ(every7.active, every7.listed) << law << ": a forced rebuild interval evaluates every listed pair";
    expect_identical(one, every7, std::string(law) + ": 2 threads, rebuild every 7 steps, no inner list");
    expect_identical(one, every1, std::string(law) + ": rebuild every step, no inner list");
  }
}

TEST(Parallel, SortingTheStoreChangesOrderNotPhysics) {
  const engine::Setup s = sheared_packing("hertz-mindlin");
  const Outcome sorted = run(s, 2, 0, 20, 100), unsorted = run(s, 2, 0, 0, 100);
  // Only the order of summation differs: round-off, far below any physical difference.
  double largest = 0.0;
  for (std::size_t p = 0; p < sorted.position.size(); ++p) largest = std::max(largest, norm(sorted.position[p] - unsorted.position[p]));
  EXPECT_LT(largest, 1e-9 * radius);
  EXPECT_NEAR(sorted.p / unsorted.p, 1.0, 1e-9);
  EXPECT_NEAR(sorted.energy.friction / unsorted.energy.friction, 1.0, 1e-6);
}

// Every pair force acts on both particles, also when they lie in different blocks (the second
// one gets it through an export slot and its block's imports): the forces sum to zero, to
// round-off.
TEST(Parallel, ForcesAcrossBlocksBalance) {
  const engine::Setup s = sheared_packing("hertz-mindlin");
  Simulation sim(s);
  ASSERT_GT(sim.blocks(), 1u);
  ASSERT_GT(sim.export_slots(), 0u);
  for (int step = 0; step < 20; ++step) {
    sim.advance(1);
    const ParticleStore& ps = sim.world().particles;
    Vec3 total;
    double magnitudes = 0.0;
    for (std::size_t p = 0; p < ps.size(); ++p) total += ps.force(p), magnitudes += norm(ps.force(p));
    ASSERT_GT(magnitudes, 0.0);
    EXPECT_LT(norm(total), 1e-12 * magnitudes) << "step " << step;
  }
}

// A measuring step's contact records are every touching contact once, in list order (by store
// index i, then j), on any thread count: the blocks write them into the step's list at places as
// long as their active pairs, some of which do not touch, and the gaps are closed after. Checked
// against every pair of the packing, nearest image, at the measured time.
TEST(Parallel, ContactRecordsAreEveryTouchingContactOnceInListOrder) {
  const engine::Setup s = sheared_packing("hertz-mindlin");
  for (const int threads : {1, 2}) {
    omp_set_num_threads(threads);
    Simulation sim(s);
    sim.advance(150);
    const ParticleStore& ps = sim.world().particles;
    const std::vector<Body> before = ps.body;  // at the time the step measures
    const Mat3 H = sim.world().cell->edges, to_fractions = inverse(H);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> touching;
    for (std::uint32_t i = 0; i < before.size(); ++i)
      for (std::uint32_t j = 0; j < before.size(); ++j) {
        if (before[i].id >= before[j].id) continue;  // a pair's i has the lower id
        Vec3 d = before[j].x - before[i].x;
        const Vec3 f = to_fractions * d;
        d -= H * Vec3{std::round(f.x), std::round(f.y), std::round(f.z)};
        if (norm(d) < before[i].radius + before[j].radius) touching.emplace_back(i, j);
      }
    std::sort(touching.begin(), touching.end());
    sim.step_and_measure(measure::Records::this_rank);  // one process: every record
    const measure::ContactSums& sums = sim.last_sums();
    ASSERT_GT(sim.blocks(), 1u);
    ASSERT_LT(sums.records.size(), sim.active_pairs()) << "some evaluated pairs do not touch: the blocks leave gaps";
    std::vector<std::pair<std::uint32_t, std::uint32_t>> recorded;
    for (const measure::ContactRecord& r : sums.records) {
      recorded.emplace_back(r.i, r.j);
      EXPECT_LT(norm(r.branch), before[r.i].radius + before[r.j].radius) << "a record of a contact that does not touch";
    }
    EXPECT_TRUE(std::is_sorted(recorded.begin(), recorded.end())) << threads << " threads";
    EXPECT_EQ(recorded, touching) << threads << " threads";
    EXPECT_EQ(static_cast<std::int64_t>(sums.records.size()), sums.contacts);
    EXPECT_EQ(sums.record_histories.size(), sums.records.size() * sums.history_width);
    EXPECT_GT(sums.history_width, 0u);
  }
  omp_set_num_threads(2);
}
