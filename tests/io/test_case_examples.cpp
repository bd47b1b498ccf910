// The stress-path examples in examples/, run through `granite run` exactly as a user would: the
// case file's [packing] and [stage.control] tables must reach the engine and hold the path
// (docs/case-file.md, "[packing]" and "control").
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "granite/app/commands.hpp"

namespace {

namespace fs = std::filesystem;

constexpr double mean_stress = 490332.5;  // 5 kgf/cm2, Pa
constexpr double lode = -0.5;

// The last row of history.csv, by column name (numeric columns; others read as 0).
struct LastRow {
  std::map<std::string, double> value;
  std::string stage;
  std::size_t rows = 0;
  // Over every shear row: the largest |p / target - 1| and |lode - target| (where q > 0.05 p).
  double worst_p = 0.0, worst_lode = 0.0;
};

LastRow last_row(const fs::path& file) {
  LastRow out;
  std::ifstream in(file);
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> names;
  std::stringstream h(header);
  for (std::string cell; std::getline(h, cell, ',');) names.push_back(cell);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    ++out.rows;
    std::stringstream r(line);
    std::size_t k = 0;
    for (std::string cell; std::getline(r, cell, ',') && k < names.size(); ++k) {
      if (names[k] == "stage") out.stage = cell;
      out.value[names[k]] = std::strtod(cell.c_str(), nullptr);
    }
    if (out.stage != "shear") continue;
    out.worst_p = std::max(out.worst_p, std::abs(out.value["p"] / mean_stress - 1.0));
    if (out.value["q"] > 0.05 * out.value["p"]) out.worst_lode = std::max(out.worst_lode, std::abs(out.value["lode"] - lode));
  }
  return out;
}

struct ExampleRun {
  int rc = -1;
  fs::path dir;
  double seconds = 0.0;
  std::string out, err;
};

ExampleRun run_example(const std::string& name) {
  ExampleRun r;
  r.dir = fs::temp_directory_path() / ("granite-case-example-" + name + "-" + std::to_string(getpid()));
  const std::string file = std::string(GRANITE_SOURCE_DIR) + "/examples/" + name + ".toml", out = r.dir.string();
  const char* argv[] = {"granite", "run", file.c_str(), "--out", out.c_str(), "--force"};
  const auto started = std::chrono::steady_clock::now();
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  r.rc = granite::app::run_cli(6, argv);
  r.err = testing::internal::GetCapturedStderr();
  r.out = testing::internal::GetCapturedStdout();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return r;
}

// Exit 0, a history, and at the end of the shear stage p and the Lode parameter on the path.
void expect_on_path(const std::string& name) {
  const ExampleRun r = run_example(name);
  ASSERT_EQ(r.rc, 0) << name << ": " << r.err;
  const fs::path history = r.dir / "history.csv";
  ASSERT_TRUE(fs::exists(history)) << history;
  const LastRow last = last_row(history);
  ASSERT_GT(last.rows, 2u);
  ASSERT_TRUE(last.value.contains("p") && last.value.contains("lode") && last.value.contains("strain_xx"));
  EXPECT_EQ(last.stage, "shear");
  EXPECT_NEAR(last.value.at("p") / mean_stress, 1.0, 0.005) << name << ": p = " << last.value.at("p");
  EXPECT_NEAR(last.value.at("lode"), lode, 0.02) << name;
  // And all along the shear (quasi-static: inertial number 1e-4).
  EXPECT_LT(last.worst_p, 0.005) << name;
  EXPECT_LT(last.worst_lode, 0.02) << name;
  EXPECT_GT(last.value.at("q"), 0.5 * last.value.at("p")) << name << ": the shear went somewhere";
  std::cout << "[ example  ] " << name << ": " << r.seconds << " s, " << last.rows << " rows, strain_xx "
            << last.value.at("strain_xx") << ", p " << last.value.at("p") << " Pa, lode " << last.value.at("lode")
            << ", q/p " << last.value.at("q") / last.value.at("p") << "\n";
  fs::remove_all(r.dir);
}

}  // namespace

TEST(CaseExample, FccLodeShearHoldsThePath) { expect_on_path("fcc-lode-shear"); }

TEST(CaseExample, TriaxialRandomHoldsThePath) { expect_on_path("triaxial-random"); }
