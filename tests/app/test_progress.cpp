// Progress lines and wall times. A random [packing] is a visible, counted part of a run: without a
// terminal it reports its progress in whole lines on stderr as a stage does, summary.json splits
// the wall time into the packing's and the stages', and the final line gives both. The lines
// come at each tenth, and the time left follows from the rate of the fraction.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "granite/app/commands.hpp"
#include "granite/app/progress_line.hpp"

namespace fs = std::filesystem;

namespace {
struct Output {
  int code = -1;
  std::string out, err;
  nlohmann::json summary;
};

// `granite run` in this process, stderr captured to a file (not a terminal, as in a batch job).
Output run_case(const std::string& name, const std::string& text) {
  const fs::path d = fs::temp_directory_path() / fmt::format("granite-packing-progress-{}-{}", getpid(), name);
  fs::remove_all(d);
  fs::create_directories(d);
  std::ofstream(d / "case.toml") << text;
  const std::string c = (d / "case.toml").string(), out = (d / "out").string();
  const char* argv[] = {"granite", "run", c.c_str(), "--out", out.c_str()};
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  Output o;
  o.code = granite::app::run_cli(5, argv);
  o.out = testing::internal::GetCapturedStdout();
  o.err = testing::internal::GetCapturedStderr();
  std::ifstream in(d / "out" / "summary.json");
  if (in) o.summary = nlohmann::json::parse(std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()));
  fs::remove_all(d);
  return o;
}

// 60 spheres grown to a solid fraction of 0.45: about 3,000 steps, a tenth of a second.
std::string packing_case(bool progress) {
  return fmt::format(R"(name = "small-packing"
[[material]]
name = "sand"
young = "70GPa"
poisson = 0.25
density = "2650kg/m3"
[law]
name = "hertz-mindlin"
[packing]
kind = "random"
count = 60
min_radius = "0.1mm"
max_radius = "0.15mm"
solid_fraction = 0.45
[[stage]]
name = "hold"
steps = 200
[output]
interval = 10
vtk = false
progress = {}
)",
                     progress);
}
}  // namespace

TEST(PackingProgress, TheWallTimeIsSplitIntoPackingAndStages) {
  const Output o = run_case("split", packing_case(true));
  ASSERT_EQ(o.code, 0) << o.err;
  const double total = o.summary.at("wall_time"), packing = o.summary.at("wall_time_packing"),
               stages = o.summary.at("wall_time_stages");
  EXPECT_GT(packing, 0.0);
  EXPECT_GT(stages, 0.0);
  EXPECT_GE(total, packing + stages);
  EXPECT_NE(o.out.find(fmt::format("(packing {:.3g} s, stages {:.3g} s", packing, stages)), std::string::npos) << o.out;
}

TEST(PackingProgress, WithoutATerminalThePackingReportsLinesOnStderr) {
  const Output o = run_case("lines", packing_case(true));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.err.find('\r'), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("granite: [packing] "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("granite: [packing] 100%, step "), std::string::npos) << o.err;
  EXPECT_LT(o.err.find("granite: [packing] "), o.err.find("granite: [hold] ")) << o.err;
  const Output quiet = run_case("quiet", packing_case(false));
  ASSERT_EQ(quiet.code, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find("[packing]"), std::string::npos) << "[output] progress = false: " << quiet.err;
}

TEST(ProgressLine, WithoutATerminalALineAtEachTenth) {
  testing::internal::CaptureStderr();
  {
    granite::app::ProgressLine line(false);
    // 10 steps of 200 at a time, as a stage reports: 60 / 200 is 0.3, a hair below 0.2 + 0.1.
    for (int k = 0; k <= 20; ++k) line.report("stage", double(10 * k) / 200.0, 10 * k, 100);
  }
  const std::string err = testing::internal::GetCapturedStderr();
  int lines = 0;
  for (std::size_t at = 0; (at = err.find("granite: [stage] ", at)) != std::string::npos; ++at) ++lines;
  EXPECT_EQ(lines, 10) << err;  // 10%, 20%, ... 100%
  for (int tenth = 1; tenth <= 10; ++tenth)
    EXPECT_NE(err.find(fmt::format("granite: [stage] {}%, step {}, ", 10 * tenth, 20 * tenth)), std::string::npos) << err;
}

TEST(ProgressLine, TheTimeLeftIsTheRestAtTheFractionsRate) {
  EXPECT_DOUBLE_EQ(*granite::app::seconds_left(10.0, 0.0, 0.25), 30.0);
  EXPECT_DOUBLE_EQ(*granite::app::seconds_left(10.0, 0.5, 0.75), 10.0);  // from where this process took the task up
  EXPECT_FALSE(granite::app::seconds_left(10.0, 0.3, 0.3));              // not moving: unknown, not 0
  EXPECT_FALSE(granite::app::seconds_left(0.0, 0.0, 0.1));
}
