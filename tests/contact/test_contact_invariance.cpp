// Properties every contact law must have, checked on random paths for each law: objectivity
// under a rigid rotation, symmetry under swapping the two bodies, the Coulomb bound, nothing
// out of contact, and no energy created around a closed path.
#include <gtest/gtest.h>

#include <random>

#include "granite/contact/laws.hpp"
#include "support/contact_harness.hpp"

using namespace granite;
using namespace granite::contact;

namespace {
const Material rock = test::paper_rock();
const Material soft{"soft", 2e9, 0.3, 1500.0, 0.35};

template <class Law>
Law make_law();
template <>
LinearLaw make_law() { return LinearLaw({1.4e5, 1.0e5, 0.1}); }
template <>
HertzMindlinLaw make_law() { return HertzMindlinLaw({.restitution = 0.6}); }
template <>
MindlinLaw make_law() { return MindlinLaw({.restitution = 0.6}); }
template <>
MindlinDeresiewiczLaw make_law() { return MindlinDeresiewiczLaw({.restitution = 0.6}); }
template <>
MindlinMdrLaw make_law() { return MindlinMdrLaw({.restitution = 0.6}); }

// Rotation matrix rows from a random unit quaternion.
struct Rotation {
  Vec3 r0, r1, r2;
  Vec3 operator()(const Vec3& v) const { return {dot(r0, v), dot(r1, v), dot(r2, v)}; }
};
Rotation random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  double w = g(rng), x = g(rng), y = g(rng), z = g(rng);
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  return {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
}

// A wandering contact: the normal tilts, the overlap breathes, the tangential motion turns.
struct Path {
  std::vector<ContactKinematics> steps;
};
Path random_path(std::mt19937_64& rng, int n, double mean_overlap) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Path p;
  Vec3 normal{0, 0, 1};
  double overlap = mean_overlap;
  for (int s = 0; s < n; ++s) {
    normal = normal + Vec3{u(rng), u(rng), u(rng)} * 0.02;
    normal = normal / norm(normal);
    const double next = std::max(0.2 * mean_overlap, overlap + 0.05 * mean_overlap * u(rng));
    Vec3 v{u(rng), u(rng), u(rng)};
    v = (v - normal * dot(v, normal)) * (0.4 * mean_overlap) + normal * (next - overlap);
    p.steps.push_back({next, normal, v, 0.01 * u(rng), 1.0});
    overlap = next;
  }
  return p;
}

}  // namespace

template <class Law>
class EveryLaw : public ::testing::Test {};
// Every law of the list (contact/laws.hpp); a new law needs a make_law above.
template <class Tuple>
struct TypesOf;
template <class... Laws>
struct TypesOf<std::tuple<Laws...>> {
  using type = ::testing::Types<Laws...>;
};
using Laws = TypesOf<BuiltinLaws>::type;
TYPED_TEST_SUITE(EveryLaw, Laws);

TYPED_TEST(EveryLaw, OutputTurnsWithARigidRotationOfTheContact) {
  std::mt19937_64 rng(7);
  const TypeParam law = make_law<TypeParam>();
  const PairProperties pair = test::equal_spheres(rock, test::paper_radius);
  const Path path = random_path(rng, 300, 1e-7);
  const Rotation q = random_rotation(rng);
  typename TypeParam::History plain{}, turned{};
  for (const auto& k : path.steps) {
    ContactKinematics kq = k;
    kq.normal = q(k.normal);
    kq.velocity = q(k.velocity);
    const ContactResult a = law.evaluate(k, pair, plain);
    const ContactResult b = law.evaluate(kq, pair, turned);
    ASSERT_NEAR(b.normal_force, a.normal_force, 1e-12 * a.normal_force);
    const double scale = std::max(norm(a.tangential_force), 1e-30);
    // Round-off only: 300 steps, each rounding at 1e-16 through pow near full slip, where the
    // branch update amplifies it as 1 / (1 - |T|/(mu N))^(1/3).
    ASSERT_LT(norm(b.tangential_force - q(a.tangential_force)) / scale, 1e-9);
    ASSERT_EQ(a.sliding, b.sliding);
  }
  // And rotating the stored history with the contact mid-way changes nothing either.
  rotate_history<TypeParam>(plain, q);  // by the history schema: its tangent vectors turn
  for (const auto& k : random_path(rng, 50, 1e-7).steps) {
    ContactKinematics kq = k;
    kq.normal = q(k.normal);
    kq.velocity = q(k.velocity);
    const ContactResult a = law.evaluate(kq, pair, plain), b = law.evaluate(kq, pair, turned);
    ASSERT_LT(norm(a.tangential_force - b.tangential_force), 1e-9 * std::max(norm(b.tangential_force), 1e-30));
  }
}

TYPED_TEST(EveryLaw, SwappingTheBodiesGivesTheOppositeForce) {
  std::mt19937_64 rng(11);
  const TypeParam law = make_law<TypeParam>();
  const Body i = Body::sphere(1e-4, 1.1e-8, rock), j = Body::sphere(2.5e-4, 4e-8, soft);
  const PairProperties ij = reduce(i, j), ji = reduce(j, i);
  typename TypeParam::History h_ij{}, h_ji{};
  for (const auto& k : random_path(rng, 300, 3e-7).steps) {
    ContactKinematics swapped = k;
    swapped.normal = -k.normal;
    swapped.velocity = -k.velocity;
    swapped.twist = -k.twist;  // the same spin vector, measured about the opposite normal
    const ContactResult a = law.evaluate(k, ij, h_ij), b = law.evaluate(swapped, ji, h_ji);
    ASSERT_NEAR(a.normal_force, b.normal_force, 1e-12 * a.normal_force);
    ASSERT_LT(norm(a.force_on_i(k.normal) + b.force_on_i(swapped.normal)), 1e-12 * a.normal_force);
  }
}

TYPED_TEST(EveryLaw, TangentialForceNeverExceedsCoulomb) {
  std::mt19937_64 rng(13);
  const TypeParam law = make_law<TypeParam>();
  const PairProperties pair = test::equal_spheres(rock, test::paper_radius);
  typename TypeParam::History h{};
  int sliding = 0;
  double friction = 0.0, work = 0.0;
  for (const auto& k : random_path(rng, 2000, 1e-7).steps) {
    const ContactResult r = law.evaluate(k, pair, h);
    ASSERT_LE(norm(r.tangential_force), pair.friction * r.normal_force * (1 + 1e-12));  // the total normal force bounds it
    ASSERT_LT(std::abs(dot(r.tangential_force, k.normal)), 1e-12 * (norm(r.tangential_force) + 1e-30));
    // What the ledger calls dissipated never falls below zero (a step may give back what an
    // earlier one booked ahead: the Mindlin laws store more than |S|^2 / (2 k_t0) on unloading).
    friction += r.friction_work;
    work += std::abs(dot(r.tangential_force, k.tangential_displacement()));
    ASSERT_GE(friction, -1e-12 * work);
    sliding += r.sliding;
  }
  EXPECT_GT(sliding, 0);  // the path is rough enough to slide: the bound was really exercised
}

TYPED_TEST(EveryLaw, SeparatedContactCarriesNothingAndForgets) {
  const TypeParam law = make_law<TypeParam>();
  const PairProperties pair = test::equal_spheres(rock, test::paper_radius);
  auto d = test::drive(law, pair);
  d.ramp(1e-7, {2e-9, 0, 0}, 20);
  EXPECT_GT(norm(d.last.tangential_force), 0.0);
  d.step(-1e-10, {1e-9, 0, 0});
  EXPECT_EQ(d.last.normal_force, 0.0);
  EXPECT_EQ(norm(d.last.tangential_force), 0.0);
  d.step(1e-7, {});  // touching again starts from a clean history
  EXPECT_EQ(norm(d.last.tangential_force), 0.0);
}

// Around a closed path in (overlap, tangential displacement) without dashpots the contact may
// dissipate by sliding but never return more work than it was given.
TYPED_TEST(EveryLaw, ClosedPathCreatesNoEnergy) {
  std::mt19937_64 rng(17);
  const PairProperties pair = test::equal_spheres(rock, test::paper_radius);
  TypeParam law = make_law<TypeParam>();
  if constexpr (std::is_same_v<TypeParam, LinearLaw>) law = LinearLaw({1.4e5, 1.0e5, 0.0});
  else law = TypeParam({});
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    auto d = test::drive(law, pair);
    d.ramp(1e-7, {}, 200);
    const double start_work = d.work_in;
    const auto start_energy = law.elastic_energy(1e-7, pair, d.history);
    // Four random corners in (overlap, s_x, s_y), then back: the displacement path closes.
    Vec3 total{};
    for (int corner = 0; corner < 4; ++corner) {
      const double next = 1e-7 * (1.0 + 0.8 * u(rng));
      const Vec3 ds{2e-9 * u(rng), 2e-9 * u(rng), 0.0};
      d.ramp(next, ds, 400);
      total += ds;
    }
    d.ramp(1e-7, -total, 400);
    const auto end_energy = law.elastic_energy(1e-7, pair, d.history);
    const double stored = end_energy.normal + end_energy.tangential - start_energy.normal - start_energy.tangential;
    // Tolerance: the trapezoid rule's error on the Hertz normal work, (1/400)^2 of it.
    EXPECT_GE(d.work_in - start_work - stored, -1e-5 * start_work) << "trial " << trial;
  }
}
