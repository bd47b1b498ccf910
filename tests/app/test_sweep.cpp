// `granite run --set` and `granite sweep` through the real binary, on a tiny case (32 spheres,
// 300 steps: a few hundredths of a second a run): the overrides reach the run, its summary.json and
// its checkpoint's fingerprint; a sweep runs every combination, each member as `granite run` would,
// tabulates their summaries, fails at once on a bad value, keeps what is not its own, reports
// failed members, and stops cleanly on SIGTERM.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "support/granite_process.hpp"
#include "support/case_text.hpp"

namespace fs = std::filesystem;
using granite_test::Exit;
using granite_test::run_granite;
using granite_test::slurp;

namespace {

fs::path scratch(const std::string& name) { return granite_test::scratch("sweep", name); }

// 32 spheres in an FCC array, compressed in x fast enough that the contacts slide: friction shows.
std::string tiny_case(std::int64_t steps = 300) {
  return "name = \"tiny\"\n" + granite_test::paper_rock_hertz_mindlin + fmt::format(R"(kt_over_kn = 0.8
[packing]
kind = "fcc"
cubes = [2, 2, 2]
radius = "1e-2cm"
overlap = "9.3e-8m"
[cell]
velocity_gradient = [[{}, 0, 0], [0, 0, 0], [0, 0, 0]]
[integration]
local_damping = 0.05
[[stage]]
name = "compress"
steps = {}
[output]
interval = 50
vtk = false
progress = false
)",
                     steps > 1000 ? -0.1 : -400.0, steps);
}

fs::path write_case(const fs::path& dir, std::int64_t steps = 300) {
  const fs::path file = dir / "tiny.toml";
  std::ofstream(file) << tiny_case(steps);
  return file;
}

nlohmann::json summary(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

// sweep.csv as rows of column -> field (its fields hold no commas here).
std::vector<std::map<std::string, std::string>> table(const fs::path& csv) {
  std::istringstream in(slurp(csv));
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream split(line);
    for (std::string f; std::getline(split, f, ',');) fields.push_back(f);
    if (!line.empty() && line.back() == ',') fields.emplace_back();
    if (header.empty()) {
      header = fields;
      continue;
    }
    EXPECT_EQ(fields.size(), header.size()) << line;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < std::min(fields.size(), header.size()); ++i) row[header[i]] = fields[i];
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST(Overrides, RunWithSetReadsTheOverriddenValueAndRecordsIt) {
  const fs::path d = scratch("run");
  const std::string c = write_case(d).string();
  ASSERT_EQ(run_granite({"run", c, "--out", (d / "plain").string()}).code, 0);
  ASSERT_EQ(run_granite({"run", c, "--set", "material[0].friction_angle=10", "--out", (d / "low").string()}).code, 0);
  ASSERT_EQ(run_granite({"run", c, "--set", "material[0].friction_angle=\"35 deg\"", "--out", (d / "high").string()}).code, 0);
  EXPECT_EQ(summary(d / "plain")["overrides"], nlohmann::json::object());
  EXPECT_EQ(summary(d / "low")["overrides"], nlohmann::json({{"material[0].friction_angle", "10"}}));
  EXPECT_EQ(summary(d / "high")["overrides"], nlohmann::json({{"material[0].friction_angle", "\"35 deg\""}}));
  // The contacts slide: the deviator grows with the friction angle.
  const double q_low = summary(d / "low")["final"]["q"], q_plain = summary(d / "plain")["final"]["q"],
               q_high = summary(d / "high")["final"]["q"];
  EXPECT_LT(q_low, q_plain);
  EXPECT_LT(q_plain, q_high);
  EXPECT_GT(summary(d / "low")["final"]["sliding_fraction"].get<double>(), 0.0);
}

TEST(Overrides, ABadOverrideExits2NamingIt) {
  const fs::path d = scratch("bad");
  const std::string c = write_case(d).string();
  Exit e = run_granite({"run", c, "--set", "material[0].friction_angle=95", "--out", (d / "out").string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(
      e.stderr_text.find("granite: --set material[0].friction_angle=95: key 'material[0].friction_angle': expected an angle"),
      std::string::npos)
      << e.stderr_text;
  e = run_granite({"run", c, "--set", "material[0].youngs=5GPa", "--out", (d / "out").string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("unknown key 'material[0].youngs'; did you mean 'young'?"), std::string::npos) << e.stderr_text;
  e = run_granite({"run", c, "--set", "material[3].young=5GPa", "--out", (d / "out").string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("--set material[3].young=5GPa: key 'material[3]': no such entry"), std::string::npos)
      << e.stderr_text;
  EXPECT_FALSE(fs::exists(d / "out"));
}

TEST(Overrides, ResumeNeedsTheSameOverrides) {
  const fs::path d = scratch("resume");
  const std::string c = write_case(d).string(), out = (d / "out").string();
  ASSERT_EQ(run_granite({"run", c, "--set", "material[0].friction_angle=30", "--set", "law.kt_over_kn=0.7", "--out", out,
                         "--checkpoint-every", "100"})
                .code,
            0);
  ASSERT_TRUE(fs::exists(d / "out" / "checkpoint.bin"));
  const std::string history = slurp(d / "out" / "history.csv");
  for (const std::vector<std::string>& sets : std::vector<std::vector<std::string>>{
           {}, {"--set", "material[0].friction_angle=31", "--set", "law.kt_over_kn=0.7"}, {"--set", "law.kt_over_kn=0.7"}}) {
    std::vector<std::string> args{"run", c, "--resume", out};
    args.insert(args.end(), sets.begin(), sets.end());
    const Exit e = run_granite(args);
    EXPECT_EQ(e.code, 2) << fmt::format("{}", fmt::join(sets, " "));
    EXPECT_NE(e.stderr_text.find("belongs to another case (the case file, or its --set overrides"), std::string::npos)
        << e.stderr_text;
  }
  // The same overrides, in another order, continue it.
  EXPECT_EQ(
      run_granite({"run", c, "--resume", out, "--set", "law.kt_over_kn=0.7", "--set", "material[0].friction_angle=30"}).code, 0);
  EXPECT_EQ(slurp(d / "out" / "history.csv"), history);
}

TEST(Sweep, TwoByTwoWritesEachMemberAndATableOfTheirSummaries) {
  const fs::path d = scratch("2x2");
  const std::string c = write_case(d).string();
  const Exit e = run_granite({"sweep", c, "--set", "material[0].friction_angle=10,35", "--set", "law.kt_over_kn=0.7, 0.9",
                              "--jobs", "2", "--out", (d / "sweep").string()});
  ASSERT_EQ(e.code, 0) << e.stderr_text;
  const std::vector<std::string> names{"01_friction_angle=10_kt_over_kn=0.7", "02_friction_angle=10_kt_over_kn=0.9",
                                       "03_friction_angle=35_kt_over_kn=0.7", "04_friction_angle=35_kt_over_kn=0.9"};
  const auto rows = table(d / "sweep" / "sweep.csv");
  ASSERT_EQ(rows.size(), 4u);
  const std::vector<std::pair<std::string, std::string>> values{{"10", "0.7"}, {"10", "0.9"}, {"35", "0.7"}, {"35", "0.9"}};
  for (std::size_t m = 0; m < 4; ++m) {
    const auto& row = rows[m];
    const fs::path member = d / "sweep" / names[m];
    EXPECT_EQ(row.at("member"), names[m]);
    EXPECT_TRUE(fs::is_regular_file(member / "history.csv")) << member;
    EXPECT_TRUE(fs::is_regular_file(d / "sweep" / (names[m] + ".log")));
    EXPECT_EQ(row.at("material[0].friction_angle"), values[m].first);
    EXPECT_EQ(row.at("law.kt_over_kn"), values[m].second);
    EXPECT_EQ(row.at("status"), "ok");
    EXPECT_EQ(row.at("exit_code"), "0");
    const nlohmann::json s = summary(member);
    EXPECT_EQ(s["overrides"],
              nlohmann::json({{"material[0].friction_angle", values[m].first}, {"law.kt_over_kn", values[m].second}}));
    EXPECT_EQ(std::stoll(row.at("steps")), s["steps"].get<std::int64_t>());
    EXPECT_EQ(std::stod(row.at("simulated_time_s")), s["simulated_time"].get<double>());
    EXPECT_EQ(std::stod(row.at("p_Pa")), s["final"]["p"].get<double>());
    EXPECT_EQ(std::stod(row.at("q_Pa")), s["final"]["q"].get<double>());
    EXPECT_EQ(std::stod(row.at("q_over_p")), s["final"]["q"].get<double>() / s["final"]["p"].get<double>());
    EXPECT_EQ(std::stod(row.at("sigma_1_Pa")), s["final"]["principal_stress"][0].get<double>());
    EXPECT_EQ(std::stod(row.at("strain_xx")), s["final"]["strain"][0][0].get<double>());
    EXPECT_EQ(std::stod(row.at("volumetric_strain")), s["final"]["volumetric_strain"].get<double>());
    EXPECT_EQ(std::stod(row.at("solid_fraction")), s["final"]["solid_fraction"].get<double>());
    EXPECT_EQ(std::stod(row.at("coordination")), s["final"]["coordination"].get<double>());
    EXPECT_EQ(std::stod(row.at("sliding_fraction")), s["final"]["sliding_fraction"].get<double>());
    EXPECT_EQ(std::stod(row.at("energy_error")), s["final"]["energy"]["balance_error"].get<double>());
    EXPECT_GT(std::stod(row.at("wall_time_s")), 0.0);
  }
  EXPECT_NE(rows[0].at("q_Pa"), rows[2].at("q_Pa"));  // the friction angle reached the members
  EXPECT_NE(rows[0].at("q_Pa"), rows[1].at("q_Pa"));  // and kt_over_kn
  // A member run alone gives the same history, bit for bit.
  ASSERT_EQ(run_granite({"run", c, "--set", "material[0].friction_angle=35", "--set", "law.kt_over_kn=0.7", "--out",
                         (d / "alone").string(), "--threads", "2"})
                .code,
            0);
  EXPECT_EQ(slurp(d / "alone" / "history.csv"), slurp(d / "sweep" / names[2] / "history.csv"));
}

TEST(Sweep, ABadValueFailsTheSweepBeforeAnyMemberStarts) {
  const fs::path d = scratch("bad-value");
  const std::string c = write_case(d).string();
  const Exit e = run_granite({"sweep", c, "--set", "material[0].friction_angle=20,95", "--out", (d / "sweep").string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("sweep member 02_friction_angle=95: --set material[0].friction_angle=95: key "
                               "'material[0].friction_angle': expected an angle"),
            std::string::npos)
      << e.stderr_text;
  EXPECT_FALSE(fs::exists(d / "sweep"));  // nothing ran, nothing was written
}

TEST(Sweep, WritesOnlyWhereItMayAndForceReplacesOnlyItsOwn) {
  const fs::path d = scratch("safety");
  const std::string c = write_case(d).string(), out = (d / "sweep").string();
  fs::create_directories(d / "sweep");
  std::ofstream(d / "sweep" / "notes.txt") << "a user's file\n";
  Exit e = run_granite({"sweep", c, "--set", "material[0].friction_angle=20,30", "--out", out});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("exists and is not empty"), std::string::npos) << e.stderr_text;
  e = run_granite({"sweep", c, "--set", "material[0].friction_angle=20,30", "--out", out, "--force"});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("is not a Granite output directory"), std::string::npos) << e.stderr_text;
  EXPECT_EQ(slurp(d / "sweep" / "notes.txt"), "a user's file\n");
  EXPECT_FALSE(fs::exists(d / "sweep" / "sweep.csv"));

  // An earlier sweep's directory: --force replaces its table, members' run files and logs, and keeps the rest.
  const std::string own = (d / "own").string();
  ASSERT_EQ(run_granite({"sweep", c, "--set", "material[0].friction_angle=20,30", "--out", own}).code, 0);
  std::ofstream(d / "own" / "notes.txt") << "mine\n";
  std::ofstream(d / "own" / "01_friction_angle=20" / "plot.py") << "mine\n";
  e = run_granite({"sweep", c, "--set", "law.kt_over_kn=0.6,0.7", "--out", own});
  EXPECT_EQ(e.code, 2);  // not without --force
  e = run_granite({"sweep", c, "--set", "law.kt_over_kn=0.6,0.7", "--out", own, "--force"});
  ASSERT_EQ(e.code, 0) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("kept 2 entries"), std::string::npos) << e.stderr_text;
  EXPECT_EQ(slurp(d / "own" / "notes.txt"), "mine\n");
  EXPECT_EQ(slurp(d / "own" / "01_friction_angle=20" / "plot.py"), "mine\n");
  EXPECT_FALSE(fs::exists(d / "own" / "01_friction_angle=20" / "history.csv"));
  EXPECT_FALSE(fs::exists(d / "own" / "01_friction_angle=20.log"));
  EXPECT_FALSE(fs::exists(d / "own" / "02_friction_angle=30"));  // emptied, so removed
  EXPECT_TRUE(fs::exists(d / "own" / "01_kt_over_kn=0.6" / "history.csv"));
  EXPECT_EQ(table(d / "own" / "sweep.csv").size(), 2u);
}

TEST(Sweep, FailedMembersFailTheSweepOnceAllHaveRun) {
  const fs::path d = scratch("fault");
  const std::string c = write_case(d).string();
  // An overlap limit below the array's overlap: the second member stops with a numerical fault.
  const Exit e = run_granite({"sweep", c, "--set", "integration.max_overlap=1e-6,0.05", "--out", (d / "sweep").string()});
  EXPECT_EQ(e.code, 3);
  EXPECT_NE(e.stderr_text.find("1 of 2 sweep members failed: 01_max_overlap=1e-6 (fault)"), std::string::npos) << e.stderr_text;
  const auto rows = table(d / "sweep" / "sweep.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("status"), "fault");
  EXPECT_EQ(rows[0].at("exit_code"), "3");
  EXPECT_EQ(rows[0].at("p_Pa"), "");
  EXPECT_EQ(rows[1].at("status"), "ok");
  EXPECT_NE(rows[1].at("p_Pa"), "");
}

TEST(Sweep, SigtermStopsTheMembersAndTheSweep) {
  const fs::path d = scratch("sigterm");
  const std::string c = write_case(d, 2'000'000).string();
  const fs::path first = d / "sweep" / "01_friction_angle=20";
  const Exit e =
      run_granite({"sweep", c, "--set", "material[0].friction_angle=20,30,40", "--jobs", "2", "--out", (d / "sweep").string()},
                  {.kill_signal = SIGTERM, .kill_after = 0.5, .wait_for = first / "history.csv"});
  EXPECT_EQ(e.code, 130) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("sweep interrupted"), std::string::npos) << e.stderr_text;
  const auto rows = table(d / "sweep" / "sweep.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].at("status"), "interrupted");
  EXPECT_EQ(rows[1].at("status"), "interrupted");
  EXPECT_EQ(rows[2].at("status"), "not_run");
  EXPECT_TRUE(fs::exists(first / "checkpoint.bin"));  // the member wrote its checkpoint
  EXPECT_NE(slurp(d / "sweep" / "01_friction_angle=20.log").find("continue with: granite run"), std::string::npos);
}
