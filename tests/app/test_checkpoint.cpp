// Checkpoints and faults through the real `granite` binary: a run killed with SIGKILL at a random
// moment and resumed gives the same history.csv, final state and list statistics, bit for bit,
// as an uninterrupted run; SIGINT checkpoints and exits 130; damaged, truncated or foreign
// checkpoints are refused, and so are outputs that are not the ones the checkpoint continues;
// SIGTERM while a packing grows exits with a message; numerical faults exit 3 with a diagnosis.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "support/granite_process.hpp"

namespace fs = std::filesystem;
using granite_test::Exit;
using granite_test::ProcessOptions;
using granite_test::run_granite;
using granite_test::slurp;

namespace {

fs::path scratch(const std::string& name) { return granite_test::scratch("checkpoint", name); }

// The rock and the law of the runs below.
constexpr const char* rock_and_law = R"([[material]]
name = "rock"
young = "4.9e10Pa"
poisson = 0.2
density = "2650kg/m3"
friction_angle = "25deg"
[law]
name = "mindlin-deresiewicz"
restitution = 0.7
)";

// A sheared periodic box of 216 spheres of two sizes with sliding contacts: long enough (about
// 3 s in Release) to be killed in the middle.
std::string sheared_box(std::int64_t steps) {
  std::string t = "name = \"sheared-box\"\n" + std::string(rock_and_law) + R"([cell]
size = ["1.2mm", "1.2mm", "1.2mm"]
velocity_gradient = [[0, 40, 0], [0, 0, 0], [0, 0, -30]]
[integration]
time_step_fraction = 0.2
local_damping = 0.1
)";
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k)
        t += fmt::format("[[particle]]\nposition = [{:.9g}, {:.9g}, {:.9g}]\nvelocity = [{:.6g}, {:.6g}, {:.6g}]\nradius = {:.9g}\ntrack = {}\n",
                         (i + 0.5) * 2e-4, (j + 0.5) * 2e-4, (k + 0.5) * 2e-4, 0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng),
                         (i + j + k) % 2 ? 0.999e-4 : 0.95e-4, i == 0 && j == 0 ? "true" : "false");
  t += fmt::format("[[stage]]\nname = \"shear\"\nsteps = {}\n[output]\ninterval = 50\nvtk_interval = 20000\nprogress = false\n", steps);
  return t;
}

nlohmann::json final_state(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json"))["final"]; }
// The neighbour-list statistics too: a resumed run rebuilds its lists at the same steps.
nlohmann::json counts(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json"))["counts"]; }

// The reference run, once.
const fs::path& reference() {
  static const fs::path dir = [] {
    const fs::path d = scratch("reference");
    std::ofstream(d / "case.toml") << sheared_box(150000);
    EXPECT_EQ(run_granite({"run", (d / "case.toml").string(), "--out", (d / "out").string(), "--checkpoint-every", "0"}).code, 0);
    return d;
  }();
  return dir;
}

}  // namespace

TEST(Checkpoint, KilledRunResumesBitIdentically) {
  const fs::path& ref = reference();
  std::mt19937_64 rng(std::random_device{}());
  for (int trial = 0; trial < 2; ++trial) {
    const fs::path d = scratch(fmt::format("kill{}", trial));
    fs::copy_file(ref / "case.toml", d / "case.toml");
    const std::string c = (d / "case.toml").string(), out = (d / "out").string();
    // Killed at a random moment after the first checkpoint (they come every 250 steps).
    const double after = std::uniform_real_distribution<double>(0.0, 0.65)(rng);
    const Exit killed = run_granite({"run", c, "--out", out, "--checkpoint-every", "250"},
                                    {.kill_signal = SIGKILL, .kill_after = after, .wait_for = d / "out" / "checkpoint.bin"});
    ASSERT_EQ(killed.signal, SIGKILL) << "the run finished before it was killed: make the case longer";
    ASSERT_TRUE(fs::exists(d / "out" / "checkpoint.bin"));
    ASSERT_EQ(run_granite({"run", c, "--resume", out, "--checkpoint-every", "250"}).code, 0);
    EXPECT_EQ(slurp(d / "out" / "history.csv"), slurp(ref / "out" / "history.csv")) << "killed " << after << " s after the first checkpoint";
    EXPECT_EQ(slurp(d / "out" / "particles.csv"), slurp(ref / "out" / "particles.csv"));
    EXPECT_EQ(final_state(d / "out"), final_state(ref / "out"));
    EXPECT_EQ(counts(d / "out"), counts(ref / "out"));
  }
  EXPECT_GT(counts(ref / "out")["neighbour_rebuilds"].get<int>(), 3) << "make the shear longer: the lists must be rebuilt";
}

TEST(Checkpoint, InterruptWritesACheckpointAndExits130) {
  const fs::path& ref = reference();
  const fs::path d = scratch("sigint");
  fs::copy_file(ref / "case.toml", d / "case.toml");
  const std::string c = (d / "case.toml").string(), out = (d / "out").string();
  const Exit e = run_granite({"run", c, "--out", out, "--checkpoint-every", "0"}, {.kill_signal = SIGINT, .kill_after = 0.3});
  ASSERT_EQ(e.code, 130);
  ASSERT_EQ(run_granite({"run", c, "--resume", out}).code, 0);
  EXPECT_EQ(slurp(d / "out" / "history.csv"), slurp(ref / "out" / "history.csv"));
  EXPECT_EQ(final_state(d / "out"), final_state(ref / "out"));
  EXPECT_EQ(counts(d / "out"), counts(ref / "out"));
}

TEST(Checkpoint, DamagedTruncatedOrForeignCheckpointsAreRefused) {
  const fs::path& ref = reference();
  const fs::path d = scratch("damaged");
  fs::copy_file(ref / "case.toml", d / "case.toml");
  const std::string c = (d / "case.toml").string(), out = (d / "out").string();
  ASSERT_EQ(run_granite({"run", c, "--out", out, "--checkpoint-every", "0"}, {.kill_signal = SIGINT, .kill_after = 0.3}).code, 130);
  const std::string good = slurp(d / "out" / "checkpoint.bin");
  auto attempt = [&](const std::string& bytes, const std::string& case_file) {
    std::ofstream(d / "out" / "checkpoint.bin", std::ios::binary) << bytes;
    return run_granite({"run", case_file, "--resume", out}).code;
  };
  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x20;
  EXPECT_EQ(attempt(flipped, c), 2);                              // checksum
  EXPECT_EQ(attempt(good.substr(0, good.size() - 100), c), 2);   // truncated
  EXPECT_EQ(attempt("not a checkpoint at all", c), 2);
  std::ofstream(d / "other.toml") << sheared_box(150001);          // another case
  EXPECT_EQ(attempt(good, (d / "other.toml").string()), 2);
  EXPECT_EQ(attempt(good, c), 0);                                 // the good one still resumes
}

TEST(NumericalFaults, RunawayOverlapStopsWithADiagnosis) {
  const fs::path d = scratch("overlap");
  std::string t = sheared_box(2000);
  t.replace(t.find("time_step_fraction = 0.2"), 24, "time_step = \"2e-6s\"\nallow_unstable_time_step = true");  // 17 x the critical estimate
  std::ofstream(d / "case.toml") << t;
  const Exit e = run_granite({"run", (d / "case.toml").string(), "--out", (d / "out").string()});
  EXPECT_EQ(e.code, 3);
  EXPECT_NE(e.stderr_text.find("time step"), std::string::npos) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("critical estimate"), std::string::npos) << e.stderr_text;
  // Faulted before the first checkpoint (every 100,000 steps): the message says there is none.
  EXPECT_NE(e.stderr_text.find("No checkpoint was written before the fault"), std::string::npos) << e.stderr_text;
  EXPECT_TRUE(fs::exists(d / "out" / "fault.bin"));
  // The rows written before the fault are whole.
  const std::string history = slurp(d / "out" / "history.csv");
  EXPECT_EQ(history.back(), '\n');
}

TEST(NumericalFaults, UnstableTimeStepIsRefusedBeforeTheRun) {
  const fs::path d = scratch("unstable-refused");
  std::string t = sheared_box(2000);
  t.replace(t.find("time_step_fraction = 0.2"), 24, "time_step = \"2e-6s\"");
  std::ofstream(d / "case.toml") << t;
  const Exit e = run_granite({"run", (d / "case.toml").string(), "--out", (d / "out").string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("key 'integration.time_step'"), std::string::npos) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("allow_unstable_time_step"), std::string::npos) << e.stderr_text;
  EXPECT_FALSE(fs::exists(d / "out"));
}

// ---------------------------------------------------------------------------------------------
// Resume checks the files it continues: a short, edited, missing or replaced output is refused
// (exit 2, naming it) and left as it was; it is never padded.

namespace {
// An interrupted run of the reference case in `d`/out, ready to resume.
std::string interrupted_run(const fs::path& d) {
  fs::copy_file(reference() / "case.toml", d / "case.toml");
  const std::string out = (d / "out").string();
  // Interrupted 0.3 s after the first snapshot is complete (its collection lists it), so that the
  // checkpoint lists it however slowly the run starts (a sanitizer build under load).
  EXPECT_EQ(run_granite({"run", (d / "case.toml").string(), "--out", out, "--checkpoint-every", "0"},
                        {.kill_signal = SIGINT, .kill_after = 0.3, .wait_for = d / "out" / "vtk" / "snapshots.pvd"})
                .code,
            130);
  return out;
}
Exit resume(const fs::path& d) { return run_granite({"run", (d / "case.toml").string(), "--resume", (d / "out").string()}); }
}  // namespace

TEST(Resume, ShortOrEditedOutputsAreRefusedNotPadded) {
  const fs::path d = scratch("resume-short");
  interrupted_run(d);
  const fs::path history = d / "out" / "history.csv", particles = d / "out" / "particles.csv";
  const std::string whole = slurp(history);
  ASSERT_GT(whole.size(), 2000u);

  std::ofstream(history, std::ios::binary) << whole.substr(0, whole.size() / 2);  // cut
  Exit e = resume(d);
  EXPECT_EQ(e.code, 2) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("history.csv"), std::string::npos) << e.stderr_text;
  EXPECT_EQ(fs::file_size(history), whole.size() / 2) << "the short file was grown";
  EXPECT_EQ(slurp(history).find('\0'), std::string::npos);

  std::string edited = whole;
  edited[edited.size() / 3] = edited[edited.size() / 3] == '1' ? '2' : '1';  // same size, one digit changed
  std::ofstream(history, std::ios::binary) << edited;
  e = resume(d);
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("edited or replaced"), std::string::npos) << e.stderr_text;
  EXPECT_EQ(slurp(history), edited);

  std::ofstream(history, std::ios::binary) << whole;  // restored: the rest of the checks on particles.csv
  const std::string tracked = slurp(particles);
  fs::remove(particles);
  e = resume(d);
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("particles.csv"), std::string::npos) << e.stderr_text;
  EXPECT_FALSE(fs::exists(particles));
  fs::create_directory(particles);
  e = resume(d);
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("not a regular file"), std::string::npos) << e.stderr_text;
  fs::remove(particles);

  std::ofstream(particles, std::ios::binary) << tracked;
  EXPECT_EQ(resume(d).code, 0);  // intact again: it resumes
  EXPECT_EQ(slurp(history), slurp(reference() / "out" / "history.csv"));
}

TEST(Resume, MissingSnapshotsAreRefused) {
  const fs::path d = scratch("resume-vtk");
  interrupted_run(d);
  fs::remove_all(d / "out" / "vtk");
  const Exit e = resume(d);
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("snapshot_000000000.vtm: missing"), std::string::npos) << e.stderr_text;
}

TEST(Resume, ASnapshotMissingOneOfItsDatasetsIsRefused) {
  const fs::path d = scratch("resume-vtk-cell");
  interrupted_run(d);
  ASSERT_TRUE(fs::remove(d / "out" / "vtk" / "snapshot_000000000_cell.vtu"));  // the first snapshot, listed at any checkpoint
  const Exit e = resume(d);
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("snapshot_000000000_cell.vtu: missing"), std::string::npos) << e.stderr_text;
}

TEST(Resume, ACheckpointThatIsNoFileIsRefused) {
  const fs::path d = scratch("resume-odd-checkpoint");
  interrupted_run(d);
  const fs::path checkpoint = d / "out" / "checkpoint.bin";
  fs::remove(checkpoint);
  fs::create_directory(checkpoint);
  Exit e = resume(d);
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("not a regular file"), std::string::npos) << e.stderr_text;
  fs::remove(checkpoint);
  fs::create_symlink("/dev/zero", checkpoint);  // read without bound, before
  e = resume(d);
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("not a regular file"), std::string::npos) << e.stderr_text;
}

TEST(Interrupt, SigtermWhileGrowingAPackingExitsWithAMessage) {
  const fs::path d = scratch("packing-sigterm");
  std::ofstream(d / "case.toml") << R"(name = "big-packing"
[[material]]
name = "sand"
young = "70GPa"
poisson = 0.25
density = "2650kg/m3"
[law]
name = "hertz-mindlin"
[packing]
kind = "random"
count = 20000
min_radius = "0.1mm"
max_radius = "0.2mm"
pressure = "100kPa"
[[stage]]
steps = 10
)";
  const Exit e = run_granite({"run", (d / "case.toml").string(), "--out", (d / "out").string()},
                             {.kill_signal = SIGTERM, .kill_after = 1.0});
  EXPECT_EQ(e.code, 130) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("interrupted while growing the random packing"), std::string::npos) << e.stderr_text;
}

#include "granite/app/commands.hpp"

namespace {
// Runs `granite run` in this process on a variant of an example; returns (exit code, stderr).
std::pair<int, std::string> run_variant(const std::string& example, const std::vector<std::pair<std::string, std::string>>& edits) {
  std::string text = slurp(fs::path(GRANITE_SOURCE_DIR) / "examples" / (example + ".toml"));
  for (const auto& [from, to] : edits) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  const fs::path d = scratch("variant-" + example);
  std::ofstream(d / "case.toml") << text;
  const std::string c = (d / "case.toml").string(), out = (d / "out").string();
  const char* argv[] = {"granite", "run", c.c_str(), "--out", out.c_str()};
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int rc = granite::app::run_cli(5, argv);
  testing::internal::GetCapturedStdout();
  return {rc, testing::internal::GetCapturedStderr()};
}
}  // namespace

TEST(NumericalFaults, ControllerThatCannotReachItsTargetStops) {
  const auto [rc, message] = run_variant("fcc-lode-shear", {{"steps = 200000", "steps = 50"}});
  EXPECT_EQ(rc, granite::app::exit_numerical_fault);
  EXPECT_NE(message.find("did not reach its stress target"), std::string::npos) << message;
  EXPECT_NE(message.find("max_strain_rate"), std::string::npos) << message;
}

TEST(NumericalFaults, ParticleThroughAWallStops) {
  // 200 m/s with a 1e-6 s step: 2 radii a step, straight through the floor.
  const auto [rc, message] = run_variant("sphere-wall-restitution", {{"velocity = [0, 0, -0.1]", "velocity = [0, 0, -200]"},
                                                                      {"time_step_fraction = 0.05", "time_step = \"1e-6s\"\nallow_unstable_time_step = true"}});
  EXPECT_EQ(rc, granite::app::exit_numerical_fault);
  EXPECT_NE(message.find("wall 'floor'"), std::string::npos) << message;
  EXPECT_NE(message.find("time step"), std::string::npos) << message;
}

namespace {
// A layer of 60 spheres between two rough walls, periodic along x and y: consolidated by the top
// wall's servo, then sheared by it at constant normal stress.
const std::string rough_shear_layer = "name = \"shear-layer\"\n" + std::string(rock_and_law) + R"([cell]
size = ["0.8mm", "0.8mm", "1.6mm"]
periodic_axes = "xy"
[packing]
kind = "gas"
count = 60
min_radius = "0.08mm"
max_radius = "0.1mm"
seed = 2
[[wall]]
name = "bottom"
point = [0, 0, "-0.2mm"]
normal = [0, 0, 1]
glued_radius = "0.1mm"
[[wall]]
name = "top"
point = [0, 0, "1.8mm"]
normal = [0, 0, -1]
glued_radius = "0.1mm"
[integration]
local_damping = 0.1
mass_scaling = 1e6
[[stage]]
name = "consolidate"
stress_reached = true
unbalanced_force = 1e-3
steps = 300000
[stage.wall_servo]
stress = { top = "100kPa" }
[[stage]]
name = "shear"
steps = 150000
wall_velocity = { top = ["3.5e-4m/s", 0, 0] }
[stage.wall_servo]
stress = { top = "100kPa" }
relaxation_steps = 30
[output]
interval = 500
vtk = false
progress = false
)";
}  // namespace

TEST(Checkpoint, AShearBetweenServoedRoughWallsResumesBitIdentically) {
  // The servo has no state of its own: the walls' positions and velocities, the glued spheres and
  // walls.csv's extent carry the run.
  const fs::path ref = scratch("rough-reference"), d = scratch("rough-kill");
  std::ofstream(ref / "case.toml") << rough_shear_layer;
  std::ofstream(d / "case.toml") << rough_shear_layer;
  ASSERT_EQ(run_granite({"run", (ref / "case.toml").string(), "--out", (ref / "out").string(), "--checkpoint-every", "0"}).code, 0);
  const auto summary = nlohmann::json::parse(slurp(ref / "out" / "summary.json"));
  ASSERT_GT(summary["stages"][1]["steps"].get<int>(), 100000);
  const std::int64_t first_stage = summary["stages"][0]["steps"];
  ASSERT_LT(first_stage, 120000) << "the checkpoint at step 120000 must come during the shear";
  const std::string c = (d / "case.toml").string(), out = (d / "out").string();
  const Exit killed = run_granite({"run", c, "--out", out, "--checkpoint-every", "120000"},
                                  {.kill_signal = SIGKILL, .kill_after = 0.0, .wait_for = d / "out" / "checkpoint.bin"});
  ASSERT_EQ(killed.signal, SIGKILL) << "the run finished before it was killed: make the shear longer";
  ASSERT_EQ(run_granite({"run", c, "--resume", out}).code, 0);
  EXPECT_EQ(slurp(d / "out" / "walls.csv"), slurp(ref / "out" / "walls.csv"));
  EXPECT_EQ(slurp(d / "out" / "history.csv"), slurp(ref / "out" / "history.csv"));
  EXPECT_EQ(final_state(d / "out"), final_state(ref / "out"));
  EXPECT_EQ(counts(d / "out"), counts(ref / "out"));
}
