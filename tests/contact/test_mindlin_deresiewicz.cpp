#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>

#include "granite/contact/mindlin_deresiewicz.hpp"
#include "support/contact_harness.hpp"

using namespace granite;
using namespace granite::contact;

namespace {
const PairProperties pair = test::equal_spheres(test::paper_rock(), test::paper_radius);
const Vec3 x_axis{1.0, 0.0, 0.0};
constexpr double overlap = 1.2e-7;
const double N = hertz::normal_force(pair.young, pair.radius, overlap);
const double muN = pair.friction * N;
const double k0 = 8.0 * pair.shear * std::sqrt(pair.radius * overlap);

// Closed forms in xi = T / (mu N), z = k0 s / (mu N) (Mindlin & Deresiewicz 1953; Johnson 7.3).
double virgin(double z) { return 1.0 - std::pow(1.0 - 2.0 * z / 3.0, 1.5); }
double virgin_displacement(double xi) { return 1.5 * (1.0 - std::pow(1.0 - xi, 2.0 / 3.0)); }
double unloading(double z, double z_star, double xi_star) {
  return xi_star - 2.0 * (1.0 - std::pow(1.0 - (z_star - z) / 3.0, 1.5));
}
double reloading(double z, double z_star, double xi_star) {
  return -xi_star + 2.0 * (1.0 - std::pow(1.0 - (z + z_star) / 3.0, 1.5));
}
// Energy dissipated in one full cycle between -T* and T*, t = T*/(mu N) (masing.hpp).
double cycle_energy(double t) { return masing::cycle_energy(t) * muN * muN / k0; }

test::Driver<MindlinDeresiewiczLaw> loaded(const MindlinDeresiewiczLaw& law) {
  auto d = test::drive(law, pair);
  d.overlap = overlap;
  d.step(overlap, {});
  return d;
}
double xi_of(const test::Driver<MindlinDeresiewiczLaw>& d) { return d.tangential_along(x_axis) / muN; }
Vec3 dz(double z) { return x_axis * (z * muN / k0); }
}  // namespace

TEST(MindlinDeresiewicz, HysteresisLoopFollowsTheClosedFormBranches) {
  const MindlinDeresiewiczLaw law({});
  auto d = loaded(law);
  const double xi_star = 0.6, z_star = virgin_displacement(xi_star);
  const int n = 4000;
  double worst = 0.0;
  for (int s = 1; s <= n; ++s) {
    d.step(overlap, dz(z_star / n));
    worst = std::max(worst, std::abs(xi_of(d) - virgin(z_star * s / n)));
  }
  for (int s = 1; s <= 2 * n; ++s) {  // unload from z* to -z*
    d.step(overlap, dz(-z_star / n));
    worst = std::max(worst, std::abs(xi_of(d) - unloading(z_star - z_star * s / n, z_star, xi_star)));
  }
  EXPECT_NEAR(xi_of(d), -xi_star, 1e-12);  // Masing: the unloading branch reaches -T* at -s*
  for (int s = 1; s <= 2 * n; ++s) {  // reload back to z*
    d.step(overlap, dz(z_star / n));
    worst = std::max(worst, std::abs(xi_of(d) - reloading(-z_star + z_star * s / n, z_star, xi_star)));
  }
  EXPECT_LT(worst, 1e-12);
  EXPECT_NEAR(xi_of(d), xi_star, 1e-12);  // the loop closes
  // Memory: past T* the contact is back on the virgin curve.
  d.step(overlap, dz(0.2));
  EXPECT_NEAR(xi_of(d), virgin(z_star + 0.2), 1e-12);
  EXPECT_FALSE(d.last.sliding);
}

TEST(MindlinDeresiewicz, EnergyDissipatedPerCycleMatchesTheClosedForm) {
  for (double t : {0.1, 0.5, 0.9}) {
    const MindlinDeresiewiczLaw law({});
    auto d = loaded(law);
    const double z_star = virgin_displacement(t);
    const int n = 5000;  // trapezoid error ~ (1/n)^2 of the loop area, about 1e-7 relative
    d.ramp(overlap, dz(z_star), n);
    const double before = d.tangential_work_in;
    d.ramp(overlap, dz(-2.0 * z_star), 2 * n);
    d.ramp(overlap, dz(2.0 * z_star), 2 * n);
    EXPECT_NEAR((d.tangential_work_in - before) / cycle_energy(t), 1.0, 1e-4) << "T*/(mu N) = " << t;
  }
  // Small amplitudes: W -> (2/9) T*^3 / (mu N k0), Johnson's cubic law (eq 7.61 for this k0).
  const double t = 1e-2;
  EXPECT_NEAR(cycle_energy(t) / (2.0 / 9.0 * std::pow(t * muN, 3) / (muN * k0)), 1.0, 0.01);
}

TEST(MindlinDeresiewicz, InnerLoopIsForgottenOnceClosed) {
  const MindlinDeresiewiczLaw law({});
  auto straight = loaded(law), nested = loaded(law);
  for (auto* d : {&straight, &nested}) d->ramp(overlap, dz(1.0), 50);
  straight.ramp(overlap, dz(-0.9), 90);
  nested.ramp(overlap, dz(-0.4), 40);  // part of the way down
  nested.ramp(overlap, dz(0.25), 25);  // a small reload ...
  nested.ramp(overlap, dz(-0.25), 25); // ... back to where it turned: the small loop closes
  nested.ramp(overlap, dz(-0.5), 50);
  EXPECT_NEAR(xi_of(nested), xi_of(straight), 1e-12);
  EXPECT_LT(xi_of(straight), virgin(1.0));
}

TEST(MindlinDeresiewicz, ResultDoesNotDependOnTheStepSize) {
  const MindlinDeresiewiczLaw law({});
  auto coarse = loaded(law), fine = loaded(law);
  const double path[] = {0.9, -1.3, 0.7, -0.2, 1.1};
  for (double z : path) {
    coarse.step(overlap, dz(z));
    fine.ramp(overlap, dz(z), 1000);
    EXPECT_NEAR(xi_of(coarse), xi_of(fine), 1e-12);
  }
}

TEST(MindlinDeresiewicz, FullSlipAtCoulombErasesTheMemory) {
  const MindlinDeresiewiczLaw law({});
  auto d = loaded(law);
  d.ramp(overlap, dz(1.0), 10);
  d.ramp(overlap, dz(-0.5), 10);
  d.step(overlap, dz(2.0));  // past full slip: z = 3/2 on the virgin curve
  EXPECT_TRUE(d.last.sliding);
  EXPECT_NEAR(xi_of(d), 1.0, 1e-14);
  EXPECT_EQ(d.history.count, 0.0);
  d.step(overlap, dz(0.5));
  EXPECT_NEAR(d.last.friction_work / (muN * 0.5 * muN / k0), 1.0, 1e-12);  // all of it slip
  // Unloading after sliding starts a fresh branch from T* = mu N.
  d.step(overlap, dz(-0.3));
  EXPECT_NEAR(xi_of(d), unloading(1.2, 1.5, 1.0), 1e-12);
}

TEST(MindlinDeresiewicz, NormalForceChangeScalesOrKeepsTheForce) {
  const MindlinDeresiewiczLaw law({});
  auto d = loaded(law);
  d.ramp(overlap, dz(0.8), 10);
  const double T = d.tangential_along(x_axis);
  d.step(overlap * 1.5, {});  // N grows: the absolute force stays
  EXPECT_NEAR(d.tangential_along(x_axis) / T, 1.0, 1e-14);
  d.step(overlap, {});  // N falls back: the force follows N
  const double ratio = hertz::normal_force(pair.young, pair.radius, overlap) /
                       hertz::normal_force(pair.young, pair.radius, 1.5 * overlap);
  EXPECT_NEAR(d.tangential_along(x_axis) / T, ratio, 1e-14);
  EXPECT_LE(std::abs(d.tangential_along(x_axis)), muN * (1 + 1e-14));
}

TEST(MindlinDeresiewicz, ForceTurningInThePlaneStaysBoundedAndDissipates) {
  const MindlinDeresiewiczLaw law({});
  auto d = loaded(law);
  // A circular tangential path: the force turns with it and never exceeds mu N; a closed path
  // can only dissipate.
  const double radius = 0.4 * muN / k0;
  d.step(overlap, x_axis * radius);
  const int n = 720;
  Vec3 previous = x_axis * radius;
  for (int s = 1; s <= 2 * n; ++s) {
    const double angle = 2.0 * 3.141592653589793 * s / n;
    const Vec3 point{radius * std::cos(angle), radius * std::sin(angle), 0.0};
    d.step(overlap, point - previous);
    previous = point;
    EXPECT_LE(norm(d.last.tangential_force), muN * (1 + 1e-14));
  }
  d.step(overlap, x_axis * -radius);
  const double stored = law.elastic_energy(overlap, pair, d.history).tangential;
  EXPECT_GT(d.tangential_work_in - stored, 0.0);
  EXPECT_GT(norm(d.last.tangential_force), 0.0);
}

namespace {
bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool same_result(const ContactResult& a, const ContactResult& b) {
  return same_bits(a.normal_force, b.normal_force) && same_bits(a.normal_elastic, b.normal_elastic) &&
         same_bits(a.tangential_force.x, b.tangential_force.x) && same_bits(a.tangential_force.y, b.tangential_force.y) &&
         same_bits(a.tangential_force.z, b.tangential_force.z) && a.sliding == b.sliding &&
         same_bits(a.friction_work, b.friction_work) && same_bits(a.damping_work, b.damping_work) &&
         same_bits(a.normal_stiffness, b.normal_stiffness) && same_bits(a.tangential_stiffness, b.tangential_stiffness);
}
}  // namespace

// The engine's vectorised pass runs the branch-free common step (evaluate_turned, after its own
// turn of the spring and the axis) and redoes the lanes it flags with `evaluate`. Over a batch of
// contacts in every state the memory reaches (histories driven along random paths of shrinking
// reversals, up to a full memory), each lane the common step does not flag gets the same bits,
// result and history, as `evaluate`; and the batch holds every kind of lane, closed loops among
// them.
TEST(MindlinDeresiewicz, CommonStepGivesTheScalarLawsBitsOnEveryLaneItKeeps) {
  const MindlinDeresiewiczLaw law({.restitution = 0.7});
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  enum Kind { open, virgin_on, branch_on, reversal, full_push, closes, virgin_slip, sliding, flagged, kinds };
  int seen[kinds] = {};
  for (int lane = 0; lane < 4000; ++lane) {
    PairProperties p = pair;
    if (lane % 97 == 0) p.friction = 0.0;  // no friction: flagged
    auto d = test::drive(law, p);
    d.overlap = overlap;
    // A path of alternating moves of shrinking amplitude: each reversal pushes a turning point.
    const int moves = static_cast<int>(rng() % 13);
    double amplitude = (0.2 + 1.2 * u(rng)) * muN / k0, sign = u(rng) < 0.5 ? 1.0 : -1.0;
    for (int m = 0; m < moves; ++m) {
      const double angle = 0.3 * (u(rng) - 0.5);  // slightly out of line: the axis turns
      d.step(overlap * (1.0 + 0.02 * (u(rng) - 0.5)), Vec3{std::cos(angle), std::sin(angle), 0.0} * (sign * amplitude));
      amplitude *= 0.55 + 0.4 * u(rng), sign = -sign;
    }
    // The step under test: any size along or against the loading, across it, none; N up or down,
    // or the contact opening; a twist.
    ContactKinematics k;
    k.normal = Vec3{0.02 * (u(rng) - 0.5), 0.02 * (u(rng) - 0.5), 1.0};
    k.normal = k.normal / norm(k.normal);
    k.overlap = u(rng) < 0.05 ? -1e-9 : d.overlap * (1.0 + 0.04 * (u(rng) - 0.5));
    k.dt = 1.0;
    k.twist = u(rng) < 0.3 ? 0.0 : 1e-4 * (u(rng) - 0.5);
    const double size = u(rng) < 0.05 ? 0.0 : std::pow(10.0, -4.0 * u(rng)) * 2.0 * muN / k0;
    const double angle = u(rng) < 0.5 ? 0.0 : 6.283185307179586 * u(rng);
    k.velocity = Vec3{std::cos(angle), std::sin(angle), 0.0} * size + k.normal * (k.overlap - d.overlap);

    const MindlinDeresiewiczLaw::History before = d.history;
    MindlinDeresiewiczLaw::History scalar = before, common = before;
    const ContactResult exact = law.evaluate(k, p, scalar);
    const std::array<double, 2> lengths{dot(common.spring, common.spring), dot(common.axis, common.axis)};
    common.spring = rotate_about_small(common.spring, k.normal, k.twist);
    common.axis = rotate_about_small(common.axis, k.normal, k.twist);
    double redo = 0.0;
    const ContactResult fast = law.evaluate_turned(k, p, common, lengths, redo);
    ASSERT_TRUE(redo == 0.0 || redo == 1.0);
    if (redo != 0.0) {
      ++seen[flagged];
      continue;
    }
    ASSERT_TRUE(same_result(fast, exact)) << "lane " << lane;
    ASSERT_EQ(std::memcmp(&common, &scalar, sizeof common), 0) << "lane " << lane;
    if (k.overlap <= 0.0)
      ++seen[open];
    else if (exact.sliding)
      ++seen[before.count == 0.0 && before.axis != Vec3{} && scalar.count == 0.0 ? virgin_slip : sliding];
    else if (before.count == TurningPoints::depth && scalar.count == TurningPoints::depth - 1)
      ++seen[full_push];
    else if (scalar.count == before.count + 1.0)
      ++seen[reversal];
    else if (scalar.count == before.count)
      ++seen[before.count == 0.0 ? virgin_on : branch_on];
    else if (scalar.count < before.count)
      ++seen[closes];
  }
  for (int kind = 0; kind < kinds; ++kind) EXPECT_GT(seen[kind], 5) << "lane kind " << kind;
}

// The branch-free common step must be the exact walk wherever it says it finished, in any state
// of the memory, reachable by a 1-D path or not (the 3-D update can carry xi past a turning
// point): random turning points, counts, directions, positions and moves, bit for bit. Among the
// moves it finishes are loops that close, to an older branch or to the virgin curve.
TEST(MindlinDeresiewicz, CommonStepIsTheWalkWhereverItFinishes) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int finished = 0, closed_to_branch = 0, closed_to_virgin = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    TurningPoints memory;
    const int count = static_cast<int>(rng() % (TurningPoints::depth + 1));
    for (int k = 0; k < count; ++k) memory.xi[k] = u(rng);
    memory.count = count;
    memory.direction = count == 0 ? 0.0 : u(rng) < 0.0 ? -1.0 : 1.0;
    const double start = u(rng);
    const double move = rng() % 20 == 0 ? 0.0 : (u(rng) < 0.0 ? -2.0 : 2.0) * std::pow(10.0, -3.0 * std::abs(u(rng)));
    TurningPoints common = memory, walked = memory;
    double common_xi = start, walked_xi = start, done = 0.0;
    const double common_slip = common.advance_common(common_xi, move, done);
    ASSERT_TRUE(done == 0.0 || done == 1.0);
    if (done == 0.0) continue;
    ++finished;
    const double walked_slip = walked.walk(walked_xi, move);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(common_xi), std::bit_cast<std::uint64_t>(walked_xi)) << "trial " << trial;
    ASSERT_EQ(std::bit_cast<std::uint64_t>(common_slip), std::bit_cast<std::uint64_t>(walked_slip)) << "trial " << trial;
    ASSERT_EQ(std::memcmp(&common, &walked, sizeof common), 0) << "trial " << trial;
    if (walked.count < memory.count && walked.count > 0.0) ++closed_to_branch;
    if (walked.count == 0.0 && memory.count > 0.0 && walked_slip == 0.0) ++closed_to_virgin;
  }
  EXPECT_GT(finished, 100000);
  EXPECT_GT(closed_to_branch, 10000);
  EXPECT_GT(closed_to_virgin, 1000);
}
