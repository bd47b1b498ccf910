// A cyclic stage through the real `granite` binary: cycles.csv and summary.json's loops; a run
// killed in the middle of a cycle resumes to the same bits (the turning points, the loop traced
// so far and the held stresses are in the checkpoint); a free packing's loop is quasi-static.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <random>

#include <nlohmann/json.hpp>

#include "support/case_text.hpp"
#include "support/granite_process.hpp"

namespace fs = std::filesystem;
using granite_test::Exit;
using granite_test::run_granite;
using granite_test::slurp;

namespace {

fs::path scratch(const std::string& name) { return granite_test::scratch("cyclic-run", name); }

std::string with_law(std::string text, const std::string& law) {
  return text.replace(text.find("hertz-mindlin"), std::string("hertz-mindlin").size(), law);
}
// The affine FCC array of the paper's spheres, 3 cycles of 1e-4 axial strain at constant lateral
// stress: about 90,000 steps, long enough to be killed in a cycle.
const std::string cyclic_case =
    "name = \"cyclic\"\n" + with_law(granite_test::paper_rock_hertz_mindlin, "mindlin-deresiewicz") + R"([packing]
kind = "fcc"
cubes = [1, 1, 1]
radius = "1e-2cm"
overlap = "9.3e-8m"
[integration]
affine = true
[[stage]]
name = "isotropic"
control = { kind = "isotropic", mean_stress = "5kgf/cm2", relaxation_steps = 2, stress_tolerance = 1e-7 }
stress_reached = true
steps = 20000
[[stage]]
name = "cycles"
[stage.control]
kind = "cyclic"
amplitude = "0.01%"
cycles = 3
period = "0.005s"
relaxation_steps = 2
[output]
interval = 1000
vtk = false
progress = false
)";

const fs::path& reference() {
  static const fs::path dir = [] {
    const fs::path d = scratch("reference");
    std::ofstream(d / "case.toml") << cyclic_case;
    EXPECT_EQ(run_granite({"run", (d / "case.toml").string(), "--out", (d / "out").string(), "--checkpoint-every", "0"}).code, 0);
    return d;
  }();
  return dir;
}

}  // namespace

TEST(CyclicRun, WritesEachLoopToCyclesCsvAndTheSummary) {
  const fs::path out = reference() / "out";
  const nlohmann::json summary = nlohmann::json::parse(slurp(out / "summary.json"));
  const nlohmann::json& stage = summary["stages"][1];
  EXPECT_EQ(stage["ended_by"], "cycles");
  ASSERT_EQ(stage["cycles"].size(), 3u);
  EXPECT_GT(stage["inertial_number"].get<double>(), 0.0);
  for (const auto& c : stage["cycles"]) {
    EXPECT_NEAR(c["strain_amplitude"].get<double>(), 1e-4, 1e-12);
    EXPECT_GT(c["damping_ratio"].get<double>(), 0.005);  // Masing loops at 1e-4 (0.015 in the study)
    EXPECT_LT(c["damping_ratio"].get<double>(), 0.05);
  }
  std::ifstream csv(out / "cycles.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("stage,cycle,strain_amplitude,modulus_Pa,damping_ratio,loop_energy_J_m3", 0), 0u) << header;
  int rows = 0;
  while (std::getline(csv, line)) {
    EXPECT_EQ(line.rfind("cycles,", 0), 0u) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 3);
  // 200 history rows a cycle at least, whatever [output] interval says.
  const std::string history = slurp(out / "history.csv");
  EXPECT_GT(std::count(history.begin(), history.end(), '\n'), 3 * 200);
}

TEST(CyclicRun, KilledMidCycleResumesBitIdentically) {
  const fs::path& ref = reference();
  std::mt19937_64 rng(std::random_device{}());
  const fs::path d = scratch("killed");
  fs::copy_file(ref / "case.toml", d / "case.toml", fs::copy_options::overwrite_existing);
  const std::string c = (d / "case.toml").string(), out = (d / "out").string();
  const double after = std::uniform_real_distribution<double>(0.0, 0.2)(rng);
  const Exit killed = run_granite({"run", c, "--out", out, "--checkpoint-every", "2000"},
                                  {.kill_signal = SIGKILL, .kill_after = after, .wait_for = d / "out" / "checkpoint.bin"});
  ASSERT_EQ(killed.signal, SIGKILL) << "the run finished before it was killed: make the case longer";
  ASSERT_EQ(run_granite({"run", c, "--resume", out, "--checkpoint-every", "2000"}).code, 0);
  EXPECT_EQ(slurp(d / "out" / "history.csv"), slurp(ref / "out" / "history.csv"))
      << "killed " << after << " s after the first checkpoint";
  EXPECT_EQ(slurp(d / "out" / "cycles.csv"), slurp(ref / "out" / "cycles.csv"));
  const auto stages = [](const fs::path& o) { return nlohmann::json::parse(slurp(o / "summary.json"))["stages"]; };
  EXPECT_EQ(stages(d / "out"), stages(ref / "out"));
}

// Quasi-static: a free random packing's loop at 1e-3, driven at inertial number 1e-4, is the
// loop at half that rate within 2% in E_eq and h. Not under the sanitizers: the runs are the
// length the physics needs (ten times longer there), and the tests above cover the same code.
TEST(CyclicRun, FreePackingLoopDoesNotDependOnTheRate) {
#ifdef __SANITIZE_ADDRESS__
  GTEST_SKIP() << "physics run, too long under the sanitizers";
#endif
  const fs::path d = scratch("rate");
  const std::string rock = with_law(granite_test::paper_rock_hertz_mindlin, "mindlin-deresiewicz");
  std::ofstream(d / "prep.toml") << "name = \"prep\"\n"
                                 << rock << R"([packing]
kind = "random"
count = 200
min_radius = "0.8e-2cm"
max_radius = "1.2e-2cm"
pressure = "5kgf/cm2"
packing_friction = 0.1
seed = 1
[integration]
local_damping = 0.05
[[stage]]
name = "isotropic"
control = { kind = "isotropic", mean_stress = "5kgf/cm2", relaxation_steps = 10, max_strain_rate = 68 }
stress_reached = true
unbalanced_force = 1e-4
steps = 400000
[output]
vtk = false
progress = false
)";
  std::ofstream(d / "cycles.toml") << "name = \"cycles\"\n"
                                   << rock << R"([packing]
kind = "file"
from = "prep"
[[stage]]
name = "cycles"
[stage.control]
kind = "cyclic"
amplitude = 1e-3
cycles = 2
strain_rate = 6.8   # inertial number 1e-4 for d = 2e-4 m, rho = 2650, p = 5 kgf/cm2
relaxation_steps = 10
max_strain_rate = 68
[output]
vtk = false
progress = false
)";
  ASSERT_EQ(run_granite({"run", (d / "prep.toml").string(), "--out", (d / "prep").string()}).code, 0);
  const auto loop = [&](const std::string& rate, const std::string& out) {
    EXPECT_EQ(run_granite({"run", (d / "cycles.toml").string(), "--set", "stage[0].control.strain_rate=" + rate, "--out",
                           (d / out).string()})
                  .code,
              0);
    return nlohmann::json::parse(slurp(d / out / "summary.json"))["stages"][0]["cycles"].back();
  };
  const nlohmann::json fast = loop("6.8", "fast"), slow = loop("3.4", "slow");
  EXPECT_NEAR(slow["modulus"].get<double>() / fast["modulus"].get<double>(), 1.0, 0.02);
  EXPECT_NEAR(slow["damping_ratio"].get<double>() / fast["damping_ratio"].get<double>(), 1.0, 0.02);
  EXPECT_GT(fast["damping_ratio"].get<double>(), 0.05);  // the contacts slide at 1e-3
}
