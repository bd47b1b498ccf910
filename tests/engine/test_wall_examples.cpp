// The examples of walls with a periodic cell and of walls servoed to a stress, run through
// `granite run` as a user would: simple shear between rough walls at constant normal stress, and a
// triaxial test in a box of six walls against the same test in a periodic cell (docs/theory.md,
// "Walls"). Physics runs of some seconds each: not under the sanitizers, whose shorter tests
// (test_walls.cpp, test_case_walls.cpp) cover the same code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include <nlohmann/json.hpp>

#include "granite/engine/start_state.hpp"
#include "granite/io/checkpoint.hpp"
#include "support/example_run.hpp"

using namespace granite;

namespace {

constexpr double kgf_per_cm2 = 9.80665e4;  // Pa
constexpr double confining = 5.0 * kgf_per_cm2;

double mean(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t k = from; k < to; ++k) s += v[k];
  return s / static_cast<double>(to - from);
}

// The rows of one wall in one stage.
std::vector<std::size_t> rows_of(const test::CsvTable& t, const std::string& wall, const std::string& stage) {
  std::vector<std::size_t> out;
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (t.text(r, "wall") == wall && t.text(r, "stage") == stage) out.push_back(r);
  return out;
}

#ifdef __SANITIZE_ADDRESS__
#define SKIP_UNDER_SANITIZERS() GTEST_SKIP() << "physics run, too long under the sanitizers"
#else
#define SKIP_UNDER_SANITIZERS() (void)0
#endif

}  // namespace

TEST(WallExamples, SimpleShearBetweenRoughWallsReachesASteadyStressRatio) {
  SKIP_UNDER_SANITIZERS();
  const auto dir = test::run_example("simple-shear-rough-walls");
  const test::CsvTable walls = test::read_csv(dir / "walls.csv");
  const std::vector<std::size_t> top = rows_of(walls, "top", "shear");
  ASSERT_GT(top.size(), 90u);
  // The consolidation ended on its target; the shear held the normal stress.
  const std::vector<std::size_t> consolidated = rows_of(walls, "top", "consolidate");
  EXPECT_NEAR(walls.at(consolidated.back(), "stress") / confining, 1.0, 1e-3);
  std::vector<double> ratio, normal, shift;
  for (const std::size_t r : top) {
    // The particles push the top wall up (+z) and drag it back against its motion (-x).
    ratio.push_back(-walls.at(r, "force_x") / walls.at(r, "force_z"));
    normal.push_back(walls.at(r, "stress"));
    shift.push_back(walls.at(r, "x"));
  }
  const std::size_t n = ratio.size();
  EXPECT_NEAR(mean(normal, n / 2, n) / confining, 1.0, 0.02);
  // Steady: the shear stress ratio over the third and the last quarter of the shear agree, and
  // lie where frictional spheres (mu = tan 25 deg = 0.47) flow quasi-statically (about 0.35-0.4).
  const double third = mean(ratio, n / 2, 3 * n / 4), last = mean(ratio, 3 * n / 4, n);
  EXPECT_NEAR(last / third, 1.0, 0.05) << third << " " << last;
  EXPECT_GT(last, 0.3);
  EXPECT_LT(last, 0.45);
  // The shear strain reached: the top wall's travel over the layer's height.
  const double height = walls.at(top.back(), "z") - walls.at(rows_of(walls, "bottom", "shear").back(), "z");
  EXPECT_GT((shift.back() - shift.front()) / height, 0.7);

  // Mass across the periodic sides: every sphere of the layer, wrapped into the cell, lies between
  // the walls, and many have crossed the cell's x sides.
  const std::string payload = io::read_checkpoint_of_any_case(dir / "state.bin");
  BinaryReader in(payload);
  const engine::StartState state = engine::read_start_state(in);
  const auto summary = nlohmann::json::parse(std::ifstream(dir / "summary.json"));
  const double lx = summary["cell"]["edges"][0][0], ly = summary["cell"]["edges"][1][1];
  const double bottom = summary["final"]["walls"][0]["point"][2], top_z = summary["final"]["walls"][1]["point"][2];
  const std::size_t layer = 400, glued = 2 * 49;
  ASSERT_EQ(state.particles.size(), layer + glued);
  std::size_t crossed = 0, inside = 0;
  for (std::size_t k = 0; k < state.particles.size(); ++k) {
    if (state.particles.id(k) >= layer) continue;  // a glued sphere
    const Vec3 x = state.particles.position(k);
    crossed += x.x < 0.0 || x.x >= lx;
    const double wx = x.x - lx * std::floor(x.x / lx), wy = x.y - ly * std::floor(x.y / ly);
    inside += wx >= 0.0 && wx < lx && wy >= 0.0 && wy < ly && x.z > bottom && x.z < top_z;
  }
  EXPECT_EQ(inside, layer);
  EXPECT_GT(crossed, 20u);
}

TEST(WallExamples, SixWallTriaxialAgreesWithThePeriodicCell) {
  SKIP_UNDER_SANITIZERS();
  const auto box = test::run_example("triaxial-six-walls");
  const auto cell = test::run_example("triaxial-periodic");
  const test::CsvTable walls = test::read_csv(box / "walls.csv"), box_history = test::read_csv(box / "history.csv");
  const test::CsvTable cell_history = test::read_csv(cell / "history.csv");
  // The box's mean stress and axial strain at each output of its compression: the six walls'
  // stresses, the strain from the walls' gap (history.csv's strain_zz).
  std::map<std::string, std::vector<std::size_t>> by_wall;
  for (const char* name : {"x-", "x+", "y-", "y+", "bottom", "top"}) by_wall[name] = rows_of(walls, name, "compress");
  std::vector<double> box_strain, box_p, lateral;
  std::map<double, double> strain_at_step;
  for (std::size_t r = 0; r < box_history.rows.size(); ++r)
    if (box_history.text(r, "stage") == "compress") strain_at_step[box_history.at(r, "step")] = box_history.at(r, "strain_zz");
  for (std::size_t k = 0; k < by_wall["top"].size(); ++k) {
    double sum = 0.0;
    for (const auto& [name, rows] : by_wall) {
      sum += walls.at(rows[k], "stress");
      if (name[0] == 'x' || name[0] == 'y') {
        EXPECT_NEAR(walls.at(rows[k], "stress") / confining, 1.0, 0.06) << name;  // a rearrangement dips it by up to 5%
        lateral.push_back(walls.at(rows[k], "stress") / confining);
      }
    }
    const double step = walls.at(by_wall["top"][k], "step");
    const double gap = walls.at(by_wall["top"][k], "z") - walls.at(by_wall["bottom"][k], "z");
    EXPECT_NEAR(1.0 - gap / 2.52e-3, strain_at_step.at(step), 1e-9);
    box_strain.push_back(strain_at_step.at(step));
    box_p.push_back(sum / 6.0);
  }
  // The lateral walls hold the confining stress, on average within 1%.
  EXPECT_NEAR(mean(lateral, 0, lateral.size()), 1.0, 0.01);
  std::vector<double> cell_strain, cell_p;
  for (std::size_t r = 0; r < cell_history.rows.size(); ++r)
    if (cell_history.text(r, "stage") == "compress")
      cell_strain.push_back(cell_history.at(r, "strain_zz")), cell_p.push_back(cell_history.at(r, "p"));
  // The mean stress at the same axial strain (from each stage's start), averaged over a window
  // of 0.2% strain to smooth the small samples' rearrangements: within 3% over the test, within 5%
  // at each strain (samples scatter by a few percent: docs/theory.md, "Walls with a periodic
  // cell, and stress-controlled walls").
  const auto window_mean = [](const std::vector<double>& strain, const std::vector<double>& p, double from, double to) {
    double s = 0.0;
    int count = 0;
    for (std::size_t k = 0; k < strain.size(); ++k)
      if (strain[k] - strain.front() >= from && strain[k] - strain.front() < to) s += p[k], ++count;
    return s / count;
  };
  double ratio_sum = 0.0;
  for (int k = 1; k <= 9; ++k) {
    const double at = 0.001 * k;
    const double walled = window_mean(box_strain, box_p, at - 0.001, at + 0.001);
    const double periodic = window_mean(cell_strain, cell_p, at - 0.001, at + 0.001);
    EXPECT_NEAR(walled / periodic, 1.0, 0.05) << "at strain " << at;
    ratio_sum += walled / periodic;
  }
  EXPECT_NEAR(ratio_sum / 9.0, 1.0, 0.03);
}
