// Each stage's first and last rows in history.csv are its start and its end, each written once;
// the start row is measured without changing the trajectory by a bit (the control sees it as an
// unmeasured step), and a run resumed from a checkpoint taken at a stage's start writes the same
// rows as one that was not stopped.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "granite/app/commands.hpp"
#include "granite/core/binary.hpp"
#include "granite/engine/runner.hpp"
#include "granite/engine/stress_control.hpp"
#include "granite/packing/fcc.hpp"
#include "support/contact_harness.hpp"
#include "support/case_text.hpp"
#include "support/fcc_setup.hpp"

namespace fs = std::filesystem;
using namespace granite;

namespace {

// 27 spheres on a simple cubic lattice in a periodic cell, just touching; the first one tracked.
std::string lattice() {
  std::string t = "\n" + granite_test::paper_rock_hertz_mindlin + R"([cell]
size = ["0.6mm", "0.6mm", "0.6mm"]
)";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        t += fmt::format("[[particle]]\nposition = [\"{}mm\", \"{}mm\", \"{}mm\"]\nradius = \"0.1mm\"\ntrack = {}\n",
                         0.1 + 0.2 * i, 0.1 + 0.2 * j, 0.1 + 0.2 * k, i + j + k == 0);
  return t;
}

// The (stage, step) of each row of a CSV whose first two columns are they (history.csv), or of
// each step column (particles.csv: the step first).
std::vector<std::pair<std::string, long>> history_rows(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::pair<std::string, long>> rows;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string stage, step;
    std::getline(fields, stage, ',');
    std::getline(fields, step, ',');
    rows.emplace_back(stage, std::stol(step));
  }
  return rows;
}
std::vector<long> particle_steps(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<long> steps;
  while (std::getline(in, line)) steps.push_back(std::stol(line.substr(0, line.find(','))));
  return steps;
}

std::string saved(const engine::Simulation& sim) {
  BinaryWriter w;
  sim.save(w);
  return w.bytes();
}

}  // namespace

// Stages of 21, 15, 4, 1 and 5 steps at an output interval of 10: a stage ending on an interval
// step (a, d), starting off one (b, c, e) and on one (d), and a stage of one step, whose start is
// its end (d).
TEST(StageRows, EachStagesFirstAndLastRowsAreItsStartAndEndOnce) {
  const fs::path d = fs::temp_directory_path() / fmt::format("granite-stage-rows-{}", getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  std::ofstream(d / "case.toml") << "name = \"rows\"\n"
                                 << lattice() << R"(
[[stage]]
name = "a"
steps = 21
velocity_gradient = [[-10, 0, 0], [0, 0, 0], [0, 0, 0]]
[[stage]]
name = "b"
steps = 15
[[stage]]
name = "c"
steps = 4
velocity_gradient = [[0, 0, 0], [0, -10, 0], [0, 0, 0]]
[[stage]]
name = "d"
steps = 1
[[stage]]
name = "e"
steps = 5
[output]
interval = 10
vtk = false
progress = false
)";
  const std::string c = (d / "case.toml").string(), out = (d / "out").string();
  const char* argv[] = {"granite", "run", c.c_str(), "--out", out.c_str()};
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = app::run_cli(5, argv);
  testing::internal::GetCapturedStdout();
  const std::string message = testing::internal::GetCapturedStderr();
  ASSERT_EQ(code, 0) << message;
  const std::vector<std::pair<std::string, long>> expected = {{"a", 0},  {"a", 10}, {"a", 20}, {"b", 21}, {"b", 30}, {"b", 35},
                                                              {"c", 36}, {"c", 39}, {"d", 40}, {"e", 41}, {"e", 45}};
  EXPECT_EQ(history_rows(d / "out" / "history.csv"), expected);
  std::vector<long> steps;
  for (const auto& [stage, step] : expected) steps.push_back(step);
  EXPECT_EQ(particle_steps(d / "out" / "particles.csv"), steps) << "particles.csv has the rows of history.csv's steps";
  fs::remove_all(d);
}

// A measured start row steps the simulation as an unmeasured step does, bit for bit, with or
// without a stress control attached. The control here would stop driving the cell at once if it
// saw the row's (small) unbalanced force: its stress tolerance is met by any state.
TEST(StageRows, AnObservedStepHasTheBitsOfAnUnmeasuredOne) {
  for (const bool controlled : {false, true}) {
    const engine::Setup s = test::paper_fcc_setup();
    engine::Simulation observed(s), plain(s);
    control::StressPath path;
    path.kind = control::StressPath::Kind::isotropic;
    path.mean_stress = 4.9e5;
    path.max_strain_rate = 50.0;
    path.stress_tolerance = 10.0;
    const double unbalanced = 1e300;  // the last measured unbalanced force, as the runner keeps it
    engine::StressPathControl a(path, {true, 1.0}, unbalanced), b(path, {true, 1.0}, unbalanced);
    if (controlled) observed.set_control(&a), plain.set_control(&b);
    observed.advance(5);
    plain.advance(5);
    const measure::Measurement m = observed.step_and_observe();
    plain.advance(1);
    EXPECT_EQ(m.step, 5);
    EXPECT_LT(m.unbalanced_force, 1.0) << "the control would take this as its end";
    observed.advance(20);
    plain.advance(20);
    EXPECT_TRUE(saved(observed) == saved(plain)) << "the states differ, " << (controlled ? "with" : "without") << " a control";
    EXPECT_FALSE(a.reached());
    observed.set_control(nullptr), plain.set_control(nullptr);
  }
}

namespace {
struct Row {
  std::string stage;
  std::int64_t step;
  double p, unbalanced, kinetic;
  bool operator==(const Row&) const = default;
};
// Keeps the rows, and the simulation and run state of the checkpoint taken at step `at`.
struct Keeper : engine::RunObserver {
  std::int64_t at = -1;
  std::vector<Row> rows;
  std::string bytes;
  engine::RunState state;
  void measured(const engine::StageSetup& stage, const measure::Measurement& m, const measure::ContactSums&, bool) override {
    rows.push_back({stage.name, m.step, m.p, m.unbalanced_force, m.energy.kinetic()});
  }
  void progress(const engine::StageSetup&, double, std::int64_t) override {}
  void checkpoint(const engine::Simulation& sim, const engine::RunState& s) override {
    if (sim.world().step != at || !bytes.empty()) return;
    bytes = saved(sim);
    state = s;
  }
};
// 30 steps of settling, then 40 of an isotropic servo to 4.9e5 Pa.
std::vector<engine::StageSetup> settle_then_isotropic() {
  engine::StageSetup settle, iso;
  settle.name = "settle";
  settle.end.steps = 30;
  iso.name = "isotropic";
  control::StressPath path;
  path.kind = control::StressPath::Kind::isotropic;
  path.mean_stress = 4.9e5;
  path.max_strain_rate = 50.0;
  iso.control = path;
  iso.end.steps = 40;
  return {settle, iso};
}
}  // namespace

// A checkpoint at the second stage's first step, before its start row: the resumed run writes
// that start row and every later row as the run that went on.
TEST(StageRows, AResumeAtAStagesStartWritesTheSameRows) {
  engine::Setup s = test::paper_fcc_setup();
  s.output.interval = 7;
  s.output.checkpoint_interval = 30;
  const std::vector<engine::StageSetup> stages = settle_then_isotropic();
  engine::Simulation sim(s);
  Keeper whole;
  whole.at = 30;
  engine::run_stages(sim, stages, s.output, whole);
  ASSERT_FALSE(whole.bytes.empty());
  ASSERT_EQ(whole.state.stage, 1u);
  ASSERT_TRUE(whole.state.stage_started);
  ASSERT_EQ(whole.state.first_step, 30);

  engine::Simulation again(s);
  BinaryReader in(whole.bytes);
  again.load(in);
  Keeper resumed;
  engine::run_stages(again, stages, s.output, resumed, whole.state);
  std::vector<Row> after;
  for (const Row& r : whole.rows)
    if (r.step >= 30) after.push_back(r);
  ASSERT_FALSE(resumed.rows.empty());
  EXPECT_EQ(resumed.rows.front().step, 30) << "the second stage's start row";
  EXPECT_EQ(resumed.rows, after);
  EXPECT_TRUE(saved(again) == saved(sim)) << "the final states differ";
}

// A run that pauses (engine::RunPause: at steps inside a stage, before a stage) and goes on with
// the same state writes the rows of a run in one go and ends in its state; an observer that ends
// a stage ends it there ("observer"), and the contact records it asks for come with the stage's
// closing measurement.
struct Pauser : Keeper {
  std::int64_t end_after = -1;  // end the stage at the first output past this step
  std::size_t records = 0;
  bool end_stage() override { return end_after >= 0 && !rows.empty() && rows.back().step > end_after; }
  bool keep_contacts(bool closing) const override { return closing; }
  void measured(const engine::StageSetup& stage, const measure::Measurement& m, const measure::ContactSums& sums, bool snapshot) override {
    Keeper::measured(stage, m, sums, snapshot);
    if (sums.keep_records) records = sums.records.size();
  }
};

TEST(StageRows, ARunThatPausesWritesTheRowsOfOneThatDoesNot) {
  engine::Setup s = test::paper_fcc_setup();
  s.output.interval = 7;
  const std::vector<engine::StageSetup> stages = settle_then_isotropic();
  engine::Simulation sim(s);
  Keeper whole;
  engine::run_stages(sim, stages, s.output, whole);

  engine::Simulation paused(s);
  Pauser pieces;
  engine::RunState state;
  for (const engine::RunPause& pause : {engine::RunPause{SIZE_MAX, 11}, engine::RunPause{1}, engine::RunPause{SIZE_MAX, 31},
                                        engine::RunPause{SIZE_MAX, 52}, engine::RunPause{}}) {
    engine::run_stages(paused, stages, s.output, pieces, state, pause);
    if (pause.at_step != INT64_MAX) {
      EXPECT_EQ(paused.world().step, pause.at_step);
    }
    if (pause.before_stage == 1) {
      EXPECT_EQ(state.stage, 1u);
      EXPECT_FALSE(state.stage_started);
    }
  }
  EXPECT_EQ(pieces.rows, whole.rows);
  EXPECT_TRUE(saved(paused) == saved(sim)) << "the final states differ";
  EXPECT_EQ(state.finished.size(), 2u);
  EXPECT_GT(pieces.records, 0u) << "the closing measurement kept its contacts";

  engine::Simulation ended(s);
  Pauser early;
  early.end_after = 10;
  engine::RunState early_state;
  engine::run_stages(ended, stages, s.output, early, early_state, engine::RunPause{});
  ASSERT_EQ(early_state.finished.size(), 2u);
  EXPECT_EQ(early_state.finished[0].ended_by, "observer");
  EXPECT_EQ(early_state.finished[0].steps, 16);  // steps 0-14, the output at 14 the first past 10, then the closing step
  EXPECT_EQ(early_state.finished[1].ended_by, "observer");
}
