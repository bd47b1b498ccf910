// The paper's study end to end on the FCC array: what it must find and write.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <nlohmann/json.hpp>

#include "granite/app/commands.hpp"
#include "granite/study/study_outputs.hpp"

using namespace granite;

namespace {
const study::StudyResult& fcc_study() {
  static const study::StudyResult result = study::run_paper_study({}, [](const std::string&) {});
  return result;
}
const study::RunResult& run(const std::string& name) {
  for (const auto& r : fcc_study().runs)
    if (r.name == name) return r;
  throw std::runtime_error("no run " + name);
}
}  // namespace

TEST(PaperStudy, RunsEveryLawOnTheIsotropicState) {
  const auto& s = fcc_study();
  const std::vector<std::string> expected = {"mindlin-deresiewicz", "mindlin", "hertz-mindlin", "linear-kt0.5", "linear-kt0.7",
                                             "linear-kt0.889", "linear-kt1.0", "linear-paper-kt0.7", "hertz-kt0.7"};
  ASSERT_EQ(s.runs.size(), expected.size());
  ASSERT_EQ(s.free_runs.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    const auto& r = s.runs[k];
    EXPECT_EQ(r.name, expected[k]);
    EXPECT_TRUE(r.affine);
    // Isotropic state: every contact carries p l^2 / (2 sqrt2), l the centre distance (0.1%).
    const double linear_kn = r.law.name() == "linear" ? r.law.get("normal_stiffness").number : 0.0;
    const double l =
        2 * s.paper.radius - (linear_kn > 0.0 ? r.mean_normal_force_isotropic / linear_kn : 1.5 * s.calibration.overlap);
    EXPECT_NEAR(r.mean_normal_force_isotropic / (s.paper.mean_stress * l * l / (2 * std::numbers::sqrt2)), 1.0, 1e-3) << r.name;
    // The servo held the stress path (affine runs: quasi-static by construction).
    EXPECT_LT(r.shear_stage.mean_stress_drift, 0.005) << r.name;
    EXPECT_LT(r.shear_stage.lode_drift, 0.01) << r.name;
    EXPECT_GT(r.peak_stress_ratio, 1.5) << r.name;
    EXPECT_LT(r.strain_at_peak, 0.0015) << r.name;  // the FCC peak comes before 0.15%
  }
  // The calibration for the DEM-consistent count (24 contacts per cell): p_n = 6.930e-3 N.
  EXPECT_NEAR(s.calibration.normal_force, 6.930e-3, 1e-6);
}

// The paper's findings: k_t/k_n = 0.7 is the list's best constant-stiffness match to Mindlin,
// and a real 1-D search lands near it; section 4's hertz-kt0.7 also comes close.
TEST(PaperStudy, ReproducesThePapersFindings) {
  const auto& s = fcc_study();
  for (const char* name : {"linear-kt0.5", "linear-kt0.889", "linear-kt1.0", "linear-paper-kt0.7"})
    EXPECT_LT(run("linear-kt0.7").rms_vs_mindlin_deresiewicz, run(name).rms_vs_mindlin_deresiewicz) << name;
  EXPECT_GT(s.kt_over_kn_fit, 0.6);
  EXPECT_LT(s.kt_over_kn_fit, 0.9);
  EXPECT_LE(s.rms_at_fit, run("linear-kt0.7").rms_vs_mindlin_deresiewicz);
  EXPECT_GE(s.fit_trials.size(), 10u);
  EXPECT_LT(run("hertz-kt0.7").rms_vs_mindlin_deresiewicz, 0.5 * run("hertz-mindlin").rms_vs_mindlin_deresiewicz);
  EXPECT_EQ(run("mindlin-deresiewicz").rms_vs_mindlin_deresiewicz, 0.0);
}

// Free runs follow the affine path until contacts slide, and part from it after.
TEST(PaperStudy, FreeRunsPartFromTheAffinePathAfterSliding) {
  const auto& s = fcc_study();
  for (std::size_t k = 0; k < s.free_runs.size(); ++k) {
    EXPECT_GT(s.first_sliding_strain[k], 0.0) << s.free_runs[k].name;
    EXPECT_GT(s.parting_strain[k], s.first_sliding_strain[k]) << s.free_runs[k].name;
    EXPECT_LT(s.parting_strain[k], 0.002) << s.free_runs[k].name;
  }
}

TEST(PaperStudy, CommandWritesEveryOutput) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("granite-study-test-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  const std::string out = dir.string();
  const char* argv[] = {"granite", "study", "paper", "--out", out.c_str()};
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int rc = app::run_cli(5, argv);
  testing::internal::GetCapturedStdout();
  testing::internal::GetCapturedStderr();
  ASSERT_EQ(rc, 0);
  for (const char* f : {"comparison.png", "comparison.csv", "summary.json", "report.md", "runs/mindlin-deresiewicz.csv",
                        "runs/linear-paper-kt0.7.csv", "runs/hertz-kt0.7.csv", "runs/linear-kt0.889-free.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  const auto summary = nlohmann::json::parse(std::ifstream(dir / "summary.json"));
  for (const char* key : {"mean_normal_force_isotropic", "tangent_modulus_xx", "secant_young_modulus", "peak_stress_ratio",
                          "strain_at_peak", "rms_vs_mindlin_deresiewicz"})
    EXPECT_TRUE(summary["runs"]["linear-kt0.7"].contains(key)) << key;
  EXPECT_TRUE(summary["kt_over_kn_fit"].is_number());
  std::ifstream history(dir / "runs/mindlin.csv");
  std::string header;
  std::getline(history, header);
  EXPECT_EQ(header.rfind("stage,step,time,strain_xx", 0), 0u);
  // A second run into the same directory is refused without --force, and nothing is lost.
  testing::internal::CaptureStderr();
  EXPECT_EQ(app::run_cli(5, argv), app::exit_bad_input);
  EXPECT_NE(testing::internal::GetCapturedStderr().find("--force"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "comparison.png"));
  std::filesystem::remove_all(dir);
}
