// The impact examples in examples/, run through `granite run` exactly as a user would, checked
// against Hertz's closed forms and Coulomb's sliding impulse (docs/theory.md, "Impacts").
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

#include "support/contact_harness.hpp"
#include "support/example_run.hpp"

using namespace granite;

namespace {

using test::read_csv;
using test::run_example;

const contact::Material rock = test::paper_rock();  // the examples' material
}  // namespace

TEST(Examples, TwoSphereImpactMatchesHertz) {
  const auto dir = run_example("two-sphere-impact");
  const test::CsvTable t = read_csv(dir / "particles.csv");
  const contact::PairProperties pair = test::equal_spheres(rock, 1e-4);
  const double v0 = 0.1;
  const double delta_max = std::pow(15.0 * pair.mass * v0 * v0 / (16.0 * pair.young * std::sqrt(pair.radius)), 0.4);
  const double force_max = 4.0 / 3.0 * pair.young * std::sqrt(pair.radius) * std::pow(delta_max, 1.5);
  const double contact_time = 2.0 * std::sqrt(std::numbers::pi) * std::tgamma(1.4) / std::tgamma(0.9) * delta_max / v0;
  // Rows alternate particle 0, 1 at each step; the gap between the two surfaces:
  double peak_overlap = 0.0, peak_force = 0.0, start = -1.0, end = -1.0, previous_gap = 1.0, previous_time = 0.0;
  for (std::size_t r = 0; r + 1 < t.rows.size(); r += 2) {
    const double time = t.at(r, "time"), gap = t.at(r + 1, "x") - t.at(r, "x") - 2e-4;
    peak_overlap = std::max(peak_overlap, -gap);
    peak_force = std::max(peak_force, std::abs(t.at(r, "fx")));
    if (start < 0 && gap < 0 && previous_gap >= 0) start = previous_time + (time - previous_time) * previous_gap / (previous_gap - gap);
    if (start >= 0 && end < 0 && gap >= 0 && previous_gap < 0)
      end = previous_time + (time - previous_time) * previous_gap / (previous_gap - gap);
    previous_gap = gap, previous_time = time;
  }
  ASSERT_GT(end, start);
  EXPECT_NEAR(peak_overlap / delta_max, 1.0, 0.005);
  EXPECT_NEAR(peak_force / force_max, 1.0, 0.005);
  EXPECT_NEAR((end - start) / contact_time, 1.0, 0.005);
  // Undamped: the energy balance closes to 1e-4 of the impact energy.
  const auto summary = nlohmann::json::parse(std::ifstream(dir / "summary.json"));
  EXPECT_LT(std::abs(summary["final"]["energy"]["balance_error"].get<double>()), 1e-4);
  EXPECT_NEAR(t.at(t.rows.size() - 1, "vx") / 0.05, 1.0, 1e-4);
}

TEST(Examples, SphereWallReboundHasTheAskedRestitution) {
  const test::CsvTable t = read_csv(run_example("sphere-wall-restitution") / "particles.csv");
  EXPECT_NEAR(t.at(t.rows.size() - 1, "vz") / 0.1, 0.5, 0.005);
}

TEST(Examples, ObliqueImpactSlidesAsCoulombSays) {
  const test::CsvTable t = read_csv(run_example("sphere-wall-oblique") / "particles.csv");
  const std::size_t last = t.rows.size() - 1;
  const double mu = rock.friction, vn = 0.1;
  EXPECT_NEAR(t.at(last, "vz") / vn, 1.0, 1e-3);
  EXPECT_NEAR((0.6 - t.at(last, "vx")) / (2.0 * mu * vn), 1.0, 0.005);
  EXPECT_NEAR(t.at(last, "wy") * 1e-4 / (2.5 * 2.0 * mu * vn), 1.0, 0.005);
}

// A ball rolling on a floor with epsd rolling resistance stops where (5/7) mu_r g says.
TEST(Examples, RollingBallStopsWhereTheRollingResistanceSays) {
  const auto dir = run_example("sphere-rolling-resistance");
  const test::CsvTable t = read_csv(dir / "particles.csv");
  const double v0 = 0.2, deceleration = 5.0 / 7.0 * 0.2 * 9.81;
  double stop_x = -1.0, stop_time = -1.0;
  for (std::size_t r = 1; r < t.rows.size() && stop_x < 0.0; ++r)
    if (t.at(r, "vx") <= 0.0) {
      const double f = t.at(r - 1, "vx") / (t.at(r - 1, "vx") - t.at(r, "vx"));
      stop_x = t.at(r - 1, "x") + f * (t.at(r, "x") - t.at(r - 1, "x"));
      stop_time = t.at(r - 1, "time") + f * (t.at(r, "time") - t.at(r - 1, "time"));
    }
  ASSERT_GT(stop_x, 0.0) << "the ball did not stop";
  EXPECT_NEAR(stop_x / (v0 * v0 / (2.0 * deceleration)), 1.0, 0.005);
  EXPECT_NEAR(stop_time / (v0 / deceleration), 1.0, 0.005);
}
