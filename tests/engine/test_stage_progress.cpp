// A stage's progress comes from its end conditions' convergence, not from its step cap: a strain
// target linearly from the stage's start, a servo's stress error and the unbalanced force on a log
// scale towards their tolerances, the most advanced of alternative conditions, the less advanced
// of conditions that must hold together; and a stress-target stage reports fractions that rise
// to about 1, never falling.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "granite/engine/runner.hpp"
#include "granite/packing/fcc.hpp"
#include "support/fcc_setup.hpp"

using namespace granite;
using engine::Approach;
using engine::StageProgress;

TEST(StageProgress, AStrainTargetCountsTheStrainCoveredFromTheStagesStart) {
  EXPECT_DOUBLE_EQ(engine::linear_progress({0.001, 0.0015, 0.003}), 0.25);
  EXPECT_DOUBLE_EQ(engine::linear_progress({0.0, -0.003, -0.004}), 0.75);  // extension
  EXPECT_EQ(engine::linear_progress({0.001, 0.0005, 0.003}), 0.0);         // behind the start
  EXPECT_EQ(engine::linear_progress({0.001, 0.004, 0.003}), 1.0);          // past the target
}

TEST(StageProgress, AnErrorFallingTowardsItsToleranceCountsDecades) {
  EXPECT_NEAR(engine::log_progress({1e-1, 1e-3, 1e-5}), 0.5, 1e-12);
  EXPECT_NEAR(engine::log_progress({1.0, 1e-1, 1e-4}), 0.25, 1e-12);
  EXPECT_EQ(engine::log_progress({1e-1, 1e-6, 1e-5}), 1.0);  // within the tolerance
  EXPECT_EQ(engine::log_progress({1e-1, 1e-5, 1e-5}), 1.0);
  EXPECT_EQ(engine::log_progress({1e-1, 2e-1, 1e-5}), 0.0);  // worse than at the start
  EXPECT_EQ(engine::log_progress({1e-6, 1e-3, 1e-5}), 0.0);  // started within, now out: no scale
  EXPECT_EQ(engine::log_progress({1e-1, std::nan(""), 1e-5}), 0.0);
}

TEST(StageProgress, TheMostAdvancedOfAlternativeConditionsAndTheLessOfJointOnes) {
  StageProgress p;
  p.steps = 0.2;
  EXPECT_DOUBLE_EQ(engine::stage_progress(p), 0.2);
  p.strain = Approach{0.0, 0.5e-3, 1e-3};
  EXPECT_DOUBLE_EQ(engine::stage_progress(p), 0.5);  // the strain, ahead of the steps
  p.strain.reset();
  p.stress_error = Approach{1.0, 1e-3, 1e-4};  // 0.75
  EXPECT_NEAR(engine::stage_progress(p), 0.75, 1e-12);
  p.unbalanced = Approach{1e-1, 1e-2, 1e-4};  // 1/3
  p.unbalanced_with_stress = true;            // stress_reached with unbalanced_force: both must hold
  EXPECT_NEAR(engine::stage_progress(p), 1.0 / 3.0, 1e-12);
  p.steps = 0.5;  // the stage's own steps end it by then either way
  EXPECT_DOUBLE_EQ(engine::stage_progress(p), 0.5);
  StageProgress alone;  // unbalanced_force as the stage's own end condition
  alone.unbalanced = Approach{1e-1, 1e-3, 1e-5};
  EXPECT_NEAR(engine::stage_progress(alone), 0.5, 1e-12);
  StageProgress capped;  // the default cap says nothing
  EXPECT_EQ(engine::stage_progress(capped), 0.0);
}

namespace {
struct Fractions : engine::RunObserver {
  std::vector<double> fractions;
  std::vector<std::int64_t> steps;
  void measured(const engine::StageSetup&, const measure::Measurement&, const measure::ContactSums&, bool) override {}
  void progress(const engine::StageSetup&, double f, std::int64_t step) override {
    fractions.push_back(f), steps.push_back(step);
  }
};
}  // namespace

// An FCC array brought to p by the isotropic servo, ending on stress_reached with 200,000 steps as
// its cap: the fractions rise to about 1, never fall, and are not steps / cap (a few 1e-3).
TEST(StageProgress, AStressTargetStageReportsItsConvergence) {
  engine::Setup s = test::paper_fcc_setup();
  s.output.interval = 20;
  engine::StageSetup iso;
  iso.name = "isotropic";
  control::StressPath path;
  path.kind = control::StressPath::Kind::isotropic;
  path.mean_stress = 4.903325e5;
  path.max_strain_rate = 50.0;
  path.stress_tolerance = 1e-4;
  iso.control = path;
  iso.end.stress_reached = true;
  iso.end.steps = 200000;
  engine::Simulation sim(s);
  Fractions r;
  const engine::RunReport report = engine::run_stages(sim, {iso}, s.output, r);
  ASSERT_EQ(report.stages[0].ended_by, "stress_reached");
  ASSERT_GE(r.fractions.size(), 5u);
  for (std::size_t k = 1; k < r.fractions.size(); ++k) EXPECT_GE(r.fractions[k], r.fractions[k - 1]) << "at step " << r.steps[k];
  EXPECT_LT(r.fractions.front(), 0.1);
  EXPECT_GT(r.fractions.back(), 0.8);
  EXPECT_LE(r.fractions.back(), 1.0);
  const double cap = static_cast<double>(*iso.end.steps);
  EXPECT_GT(r.fractions[r.fractions.size() / 2], 100.0 * static_cast<double>(r.steps[r.fractions.size() / 2]) / cap);
}
