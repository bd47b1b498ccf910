// Every run ends: a strain target behind the loading, an unbalanced-force condition nothing can
// meet, a duration past any step count, a stage that never meets its condition, and an
// integration that creates energy are refused or stopped with a diagnosis, not run for ever.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "granite/app/commands.hpp"
#include "granite/engine/runner.hpp"
#include "granite/io/case_file.hpp"
#include "support/case_text.hpp"

namespace fs = std::filesystem;
using namespace granite;

namespace {

struct Result {
  int code = -1;
  std::string message;
  double seconds = 0.0;
};

// `granite run` in this process on a case text; the exit code, what it printed on stderr, and
// how long it took.
Result run_text(const std::string& name, const std::string& text) {
  const fs::path d = fs::temp_directory_path() / fmt::format("granite-limits-{}-{}", getpid(), name);
  fs::remove_all(d);
  fs::create_directories(d);
  std::ofstream(d / "case.toml") << text;
  const std::string c = (d / "case.toml").string(), out = (d / "out").string();
  const char* argv[] = {"granite", "run", c.c_str(), "--out", out.c_str()};
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const auto started = std::chrono::steady_clock::now();
  Result r;
  r.code = app::run_cli(5, argv);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  testing::internal::GetCapturedStdout();
  r.message = testing::internal::GetCapturedStderr();
  return r;
}

const std::string material = "\n" + granite_test::paper_rock_hertz_mindlin;

// 27 spheres on a simple cubic lattice in a periodic cell, just touching.
std::string lattice() {
  std::string t = material + "[cell]\nsize = [\"0.6mm\", \"0.6mm\", \"0.6mm\"]\n";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        t += fmt::format("[[particle]]\nposition = [\"{}mm\", \"{}mm\", \"{}mm\"]\nradius = \"0.1mm\"\n", 0.1 + 0.2 * i,
                         0.1 + 0.2 * j, 0.1 + 0.2 * k);
  return t;
}

// A first stage that compresses x by about 0.25% (1,000 steps of about 2.5e-8 s at 100 /s).
const std::string compress_first = R"(
[[stage]]
name = "compress"
steps = 1000
velocity_gradient = [[-100, 0, 0], [0, 0, 0], [0, 0, 0]]
)";

struct Quiet : engine::RunObserver {
  void measured(const engine::StageSetup&, const measure::Measurement&, const measure::ContactSums&, bool) override {}
  void progress(const engine::StageSetup&, double, std::int64_t) override {}
};

}  // namespace

TEST(RunLimits, ALaterStrainTargetBehindTheLoadingIsRefusedWhenItsStageStarts) {
  // Stage 1 compresses x by about 0.25% (1,000 steps of about 2.5e-8 s at 100 /s); stage 2 keeps
  // compressing towards 0.1%, which lies behind.
  const Result r = run_text("behind", "name = \"behind\"\n" + lattice() + compress_first + R"(
[[stage]]
name = "more"
strain = { component = "xx", value = 0.001 }
)");
  EXPECT_EQ(r.code, app::exit_bad_input);
  EXPECT_NE(r.message.find("stage 'more': strain.value = 0.001 (xx, compression positive) can never be reached"), std::string::npos)
      << r.message;
  EXPECT_NE(r.message.find("flip the sign"), std::string::npos) << r.message;
  EXPECT_LT(r.seconds, 10.0);
}

// `change` counts from the stage's start: after a first stage has compressed x by about 0.25%,
// a change of 0.1% ends the second stage 0.1% further, where `value = 0.001` would be behind it.
TEST(RunLimits, AStrainChangeCountsFromTheStagesStart) {
  const std::string name = "change";
  const fs::path d = fs::temp_directory_path() / fmt::format("granite-limits-{}-{}", getpid(), name);
  const Result r = run_text(name, "name = \"change\"\n" + lattice() + compress_first + R"(
[[stage]]
name = "more"
strain = { component = "xx", change = 0.001 }
)");
  ASSERT_EQ(r.code, 0) << r.message;
  std::ifstream summary(d / "out" / "summary.json");
  const std::string text((std::istreambuf_iterator<char>(summary)), std::istreambuf_iterator<char>());
  const auto stages = nlohmann::json::parse(text).at("stages");
  ASSERT_EQ(stages.size(), 2u);
  EXPECT_EQ(stages[1].at("ended_by"), "strain");
  // 0.1% at 100 /s and about 2.5e-8 s a step: about 400 steps, where a count from the run's start
  // would have ended at once.
  EXPECT_GT(stages[1].at("steps").get<double>(), 300.0);
  EXPECT_LT(stages[1].at("steps").get<double>(), 500.0);
  const Result behind = run_text("change-behind", "name = \"behind\"\n" + lattice() + compress_first + R"(
[[stage]]
name = "back"
strain = { component = "xx", change = -0.001 }
)");
  EXPECT_EQ(behind.code, app::exit_bad_input);
  EXPECT_NE(behind.message.find("stage 'back': strain.change = -0.001 (to "), std::string::npos) << behind.message;
}

// Without a terminal (here stderr is captured to a file, as in a batch job's log) progress comes
// as whole lines, one each time a stage passes another tenth of its way.
TEST(RunLimits, ProgressWithoutATerminalIsALinePerTenth) {
  const Result r = run_text("progress", "name = \"progress\"\n" + lattice() + R"(
[[stage]]
name = "compress"
steps = 2000
velocity_gradient = [[-10, 0, 0], [0, 0, 0], [0, 0, 0]]
[output]
interval = 10
)");
  ASSERT_EQ(r.code, 0) << r.message;
  EXPECT_EQ(r.message.find('\r'), std::string::npos);
  int lines = 0;
  for (std::size_t at = 0; (at = r.message.find("granite: [compress] ", at)) != std::string::npos; ++at) ++lines;
  EXPECT_GE(lines, 9) << r.message;  // 10%, 20%, ... 90% (the closing measurement reports no progress)
  EXPECT_LE(lines, 11) << r.message;
  EXPECT_NE(r.message.find("granite: [compress] 50%, step "), std::string::npos) << r.message;
}

TEST(RunLimits, UnbalancedForceThatNothingCanReachIsRefused) {
  // Two spheres at rest, apart, no gravity, nothing moving: no contact will ever form.
  const Result r = run_text("unbalanced", "name = \"apart\"\n" + material + R"(
[[particle]]
position = [0, 0, 0]
radius = "0.1mm"
[[particle]]
position = ["1mm", 0, 0]
radius = "0.1mm"
[[stage]]
unbalanced_force = 1e-3
)");
  EXPECT_EQ(r.code, app::exit_bad_input);
  EXPECT_NE(r.message.find("unbalanced_force can never be reached"), std::string::npos) << r.message;
}

TEST(RunLimits, ADurationBeyondAnyStepCountIsRefused) {
  const Result r = run_text("duration", "name = \"long\"\n" + lattice() + "[[stage]]\nduration = \"1e12s\"\n");
  EXPECT_EQ(r.code, app::exit_bad_input);
  EXPECT_NE(r.message.find("time steps"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("more than the"), std::string::npos) << r.message;
}

TEST(RunLimits, AStageThatNeverMeetsItsConditionStopsAtItsCap) {
  // Two spheres flying apart in open space never touch: without steps or duration the stage
  // would run for ever; its cap (10^7 steps by default, 300 here) ends it with a fault.
  engine::Setup s = io::read_case_text("name = \"flying\"\n" + material + R"(
[[particle]]
position = [0, 0, 0]
velocity = [-1, 0, 0]
radius = "0.1mm"
[[particle]]
position = ["1mm", 0, 0]
velocity = [1, 0, 0]
radius = "0.1mm"
[[stage]]
unbalanced_force = 1e-3
)",
                                       "flying.toml");
  ASSERT_EQ(s.stages[0].end.step_cap, engine::default_stage_step_cap);
  s.stages[0].end.step_cap = 300;
  engine::Simulation sim(s);
  Quiet quiet;
  try {
    engine::run_stages(sim, s.stages, s.output, quiet);
    ADD_FAILURE() << "the stage ended without its condition";
  } catch (const engine::NumericalFault& e) {
    EXPECT_NE(std::string(e.what()).find("was not met within 300 steps"), std::string::npos) << e.what();
  }
  EXPECT_EQ(sim.world().step, 300);
}

TEST(RunLimits, AnUnstableIntegrationStopsWithADiagnosis) {
  // The random triaxial example at 10 x its critical time step, allowed: the leapfrog creates
  // energy, and the run stops on the energy balance naming both time steps.
  std::ifstream example(fs::path(GRANITE_SOURCE_DIR) / "examples/triaxial-random.toml");
  std::string text((std::istreambuf_iterator<char>(example)), std::istreambuf_iterator<char>());
  text.replace(text.find("local_damping = 0.05"), 20, "local_damping = 0.05\ntime_step = \"9.958e-07s\"\nallow_unstable_time_step = true");
  const Result r = run_text("unstable", text);
  EXPECT_EQ(r.code, app::exit_numerical_fault) << r.message;
  EXPECT_NE(r.message.find("energy created from nothing"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("critical estimate"), std::string::npos) << r.message;
}

TEST(RunLimits, AStudyBeyondTheMachinesMemoryIsRefusedBeforeItStarts) {
  const fs::path out = fs::temp_directory_path() / fmt::format("granite-limits-{}-study", getpid());
  const char* argv[] = {"granite", "study", "paper", "--packing", "random", "--particles", "99999999999", "--out", out.c_str()};
  testing::internal::CaptureStderr();
  const int code = app::run_cli(9, argv);
  const std::string message = testing::internal::GetCapturedStderr();
  EXPECT_EQ(code, app::exit_bad_input);
  EXPECT_NE(message.find("more than this machine's memory holds"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(out));
}
