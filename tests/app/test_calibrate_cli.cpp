#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "granite/app/commands.hpp"

namespace {

constexpr double kgf = 9.80665;            // N, exact
constexpr double kgf_per_cm = kgf / 1e-2;  // N/m

struct CliResult {
  int code;
  std::string out, err;
};

CliResult calibrate(std::vector<std::string> args) {
  args.insert(args.begin(), {"granite", "calibrate"});
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = granite::app::run_cli(static_cast<int>(argv.size()), argv.data());
  std::string out = testing::internal::GetCapturedStdout();
  std::string err = testing::internal::GetCapturedStderr();
  return {code, out, err};
}

const std::vector<std::string> paper_kgf_cm{"--young", "5e5kgf/cm2", "--poisson", "0.2", "--radius", "1e-2cm",
                                            "--pressure", "5kgf/cm2"};

std::vector<std::string> with(std::vector<std::string> base, const std::vector<std::string>& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

nlohmann::json json_of(const std::vector<std::string>& args) {
  const CliResult r = calibrate(with(args, {"--json"}));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  return nlohmann::json::parse(r.out);
}

TEST(CalibrateCli, JsonReproducesThePaper) {
  const nlohmann::json j = json_of(with(paper_kgf_cm, {"--contacts-per-cell", "12"}));
  EXPECT_EQ(j.at("units"), "SI");
  EXPECT_EQ(j.at("contacts_per_cell"), 12);
  // The paper: p_n = 1.413e-3 kgf, k_n = 1.422e2 kgf/cm, to the 4 digits it prints.
  EXPECT_NEAR(j.at("normal_force").get<double>(), 1.413e-3 * kgf, 0.5e-6 * kgf);
  EXPECT_NEAR(j.at("normal_stiffness").get<double>(), 142.2 * kgf_per_cm, 0.05 * kgf_per_cm);
  // Inputs echoed in SI, converted with the exact kgf.
  EXPECT_EQ(j.at("young").get<double>(), 4.903325e10);
  EXPECT_EQ(j.at("pressure").get<double>(), 490332.5);
  EXPECT_DOUBLE_EQ(j.at("radius").get<double>(), 1e-4);
  EXPECT_EQ(j.at("poisson").get<double>(), 0.2);
  // The outputs hang together: eq (8), Hertz's 1.5 factor, Mindlin's ratio.
  const double pn = j.at("normal_force"), kn = j.at("normal_stiffness");
  EXPECT_NEAR(j.at("overlap").get<double>(), pn / kn, 1e-14 * pn / kn);
  EXPECT_NEAR(j.at("hertz_overlap").get<double>(), 1.5 * pn / kn, 1e-12 * pn / kn);
  EXPECT_NEAR(j.at("tangential_stiffness").get<double>() / kn, 2.0 * 0.8 / 1.8, 1e-15);
  EXPECT_DOUBLE_EQ(j.at("kt_over_kn").get<double>(), 2.0 * 0.8 / 1.8);
  EXPECT_GT(j.at("contact_radius").get<double>(), 0.0);
  EXPECT_FALSE(j.contains("friction_coefficient"));
}

TEST(CalibrateCli, UnitsDoNotChangeTheAnswer) {
  const nlohmann::json kgf_cm = json_of(paper_kgf_cm);
  const nlohmann::json si = json_of({"--young", "4.903325e10", "--poisson", "20%", "--radius", "0.1mm", "--pressure",
                                     "490.3325kPa"});
  for (const char* key : {"normal_force", "normal_stiffness", "tangential_stiffness", "overlap"})
    EXPECT_NEAR(si.at(key).get<double>() / kgf_cm.at(key).get<double>(), 1.0, 1e-13) << key;
}

TEST(CalibrateCli, DefaultsToTheTrueFccCount) {
  const nlohmann::json fcc = json_of(paper_kgf_cm);
  const nlohmann::json printed = json_of(with(paper_kgf_cm, {"--contacts-per-cell", "12"}));
  EXPECT_EQ(fcc.at("contacts_per_cell"), 24);
  const double ratio = fcc.at("normal_force").get<double>() / printed.at("normal_force").get<double>();
  EXPECT_GT(ratio, 0.5);
  EXPECT_LT(ratio, 0.5005);  // half, but for the overlap correction of order delta/d ~ 5e-4
  const CliResult help = calibrate({"--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_THAT(help.out, testing::HasSubstr("24 (default)"));
  EXPECT_THAT(help.out, testing::HasSubstr("DEM run"));
}

TEST(CalibrateCli, GeneralPacking) {
  const nlohmann::json j = json_of(with(paper_kgf_cm, {"--coordination", "6", "--solid-fraction", "0.6"}));
  EXPECT_EQ(j.at("packing"), "general");
  EXPECT_EQ(j.at("coordination").get<double>(), 6.0);
  EXPECT_EQ(j.at("solid_fraction").get<double>(), 0.6);
  EXPECT_FALSE(j.contains("contacts_per_cell"));
  // Love-Weber: Z phi p_n l = p pi d^3.
  const double p = j.at("pressure"), d = 2e-4;
  EXPECT_NEAR(6 * 0.6 * j.at("normal_force").get<double>() * j.at("branch_length").get<double>(),
              p * std::numbers::pi * d * d * d, 1e-13 * p * std::numbers::pi * d * d * d);
}

TEST(CalibrateCli, FrictionAngle) {
  const double mu = std::tan(25.0 * std::numbers::pi / 180.0);
  for (const char* angle : {"25", "25deg", "25 deg", "0.4363323129985824rad"}) {
    const nlohmann::json j = json_of(with(paper_kgf_cm, {"--friction-angle", angle}));
    EXPECT_NEAR(j.at("friction_coefficient").get<double>(), mu, 1e-14) << angle;
    EXPECT_NEAR(j.at("coulomb_limit").get<double>(), mu * j.at("normal_force").get<double>(), 1e-18) << angle;
  }
}

TEST(CalibrateCli, TableShowsKgfCmOnlyForKgfCmInput) {
  const CliResult kgf_cm = calibrate(with(paper_kgf_cm, {"--contacts-per-cell", "12"}));
  EXPECT_EQ(kgf_cm.code, 0);
  EXPECT_THAT(kgf_cm.out, testing::HasSubstr("12 contacts per cell (eq (7) as printed)"));
  EXPECT_THAT(kgf_cm.out, testing::ContainsRegex("normal contact force p_n +0.0138549 +N +0.00141281 +kgf"));
  EXPECT_THAT(kgf_cm.out, testing::ContainsRegex("normal stiffness k_n \\(eq 4\\) +139434 +N/m +142.183 +kgf/cm"));
  const CliResult si = calibrate({"--young", "49GPa", "--poisson", "0.2", "--radius", "0.1mm", "--pressure", "490kPa"});
  EXPECT_EQ(si.code, 0);
  EXPECT_THAT(si.out, testing::HasSubstr("normal stiffness k_n"));
  EXPECT_THAT(si.out, testing::Not(testing::HasSubstr("kgf")));
}

// Each bad input exits 2 with one line on stderr that names the flag, and nothing on stdout.
void expect_rejected(const std::vector<std::string>& args, const std::vector<std::string>& mentions) {
  std::string shown;
  for (const std::string& a : args) shown += a + " ";
  const CliResult r = calibrate(args);
  EXPECT_EQ(r.code, granite::app::exit_bad_input) << shown;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << shown << "\n" << r.err;
  EXPECT_EQ(r.out, "") << shown;
  for (const std::string& m : mentions) EXPECT_THAT(r.err, testing::HasSubstr(m)) << shown;
}

TEST(CalibrateCli, MissingFlags) {
  expect_rejected({}, {"missing --young", "Pa"});
  expect_rejected({"--young", "49GPa", "--radius", "0.1mm", "--pressure", "490kPa"}, {"missing --poisson", "(-1, 0.5)"});
  expect_rejected({"--young", "49GPa", "--poisson", "0.2", "--pressure", "490kPa"}, {"missing --radius", "cm"});
  expect_rejected({"--young", "49GPa", "--poisson", "0.2", "--radius", "0.1mm"}, {"missing --pressure", "kgf/cm2"});
  expect_rejected({"--young"}, {"--young"});
}

TEST(CalibrateCli, OutOfRange) {
  const auto args = [](const char* e, const char* nu, const char* r, const char* p) {
    return std::vector<std::string>{"--young", e, "--poisson", nu, "--radius", r, "--pressure", p};
  };
  expect_rejected(args("0", "0.2", "0.1mm", "490kPa"), {"--young", "> 0"});
  expect_rejected(args("-49GPa", "0.2", "0.1mm", "490kPa"), {"--young", "> 0"});
  for (const char* nu : {"0.5", "-1", "0.7", "-2"}) expect_rejected(args("49GPa", nu, "0.1mm", "490kPa"), {"--poisson", "(-1, 0.5)"});
  expect_rejected(args("49GPa", "0.2", "0", "490kPa"), {"--radius", "> 0"});
  expect_rejected(args("49GPa", "0.2", "-1cm", "490kPa"), {"--radius", "> 0"});
  expect_rejected(args("49GPa", "0.2", "0.1mm", "0"), {"--pressure", "> 0"});
  expect_rejected(args("49GPa", "0.2", "0.1mm", "-5kgf/cm2"), {"--pressure", "> 0"});
  expect_rejected(with(paper_kgf_cm, {"--coordination", "6", "--solid-fraction", "1.2"}), {"--solid-fraction", "(0, 1)"});
  expect_rejected(with(paper_kgf_cm, {"--coordination", "0", "--solid-fraction", "0.6"}), {"--coordination", "> 0"});
  expect_rejected(with(paper_kgf_cm, {"--friction-angle", "90"}), {"--friction-angle", "[0, 90)"});
  expect_rejected(with(paper_kgf_cm, {"--friction-angle", "2rad"}), {"--friction-angle", "[0, 90)"});
}

// Every output is finite for every corner of the accepted input ranges, and inputs beyond them are
// refused naming the flag: an underflowing modulus gave k_n = inf and k_t/k_n = NaN with exit 0,
// overflowing ones "no equilibrium".
TEST(CalibrateCli, FiniteOverTheAcceptedRangesAndRefusedBeyond) {
  for (const char* e : {"1e-30", "1e30"})
    for (const char* r : {"1e-30", "1e30"})
      for (const char* p : {"1e-30", "1e30"}) {
        const CliResult c = calibrate({"--young", e, "--poisson", "0.2", "--radius", r, "--pressure", p, "--json"});
        SCOPED_TRACE(fmt::format("E {} r {} p {}", e, r, p));
        if (std::string(p) == "1e30" && std::string(e) == "1e-30") {  // p/E = 1e60: no packing carries it
          EXPECT_EQ(c.code, 2);
          EXPECT_THAT(c.err, testing::HasSubstr("--pressure / --young = 1e+60"));
          continue;
        }
        ASSERT_EQ(c.code, 0) << c.err;
        const nlohmann::json j = nlohmann::json::parse(c.out);
        for (const char* key : {"normal_force", "overlap", "hertz_overlap", "contact_radius", "normal_stiffness",
                                "tangential_stiffness", "kt_over_kn"}) {
          ASSERT_TRUE(j[key].is_number()) << key << " = " << j[key];
          EXPECT_TRUE(std::isfinite(j[key].get<double>()) && j[key].get<double>() > 0.0) << key << " = " << j[key];
        }
        EXPECT_NEAR(j["kt_over_kn"].get<double>(), 2.0 * (1.0 - 0.2) / (2.0 - 0.2), 1e-12);  // eq (5)/(4), any scale
      }
  const auto args = [](const char* e, const char* r, const char* p) {
    return std::vector<std::string>{"--young", e, "--poisson", "0.2", "--radius", r, "--pressure", p};
  };
  expect_rejected(args("1e-320", "0.1mm", "490kPa"), {"--young", "[1e-30, 1e+30] Pa", "1e-320"});
  expect_rejected(args("1e300", "0.1mm", "490kPa"), {"--young", "[1e-30, 1e+30] Pa"});
  expect_rejected(args("49GPa", "1e300", "490kPa"), {"--radius", "[1e-30, 1e+30] m"});
  expect_rejected(args("49GPa", "0.1mm", "1e300"), {"--pressure", "[1e-30, 1e+30] Pa"});
}

TEST(CalibrateCli, BadUnits) {
  expect_rejected({"--young", "5furlong", "--poisson", "0.2", "--radius", "0.1mm", "--pressure", "490kPa"},
                  {"--young", "unknown unit 'furlong'", "GPa"});
  expect_rejected({"--young", "49GPa", "--poisson", "0.2", "--radius", "0.1mm", "--pressure", "5kgf"},
                  {"--pressure", "unit 'kgf' is a force, expected a pressure", "kgf/cm2"});
  expect_rejected({"--young", "49GPa", "--poisson", "0.2", "--radius", "5kPa", "--pressure", "490kPa"},
                  {"--radius", "is a pressure, expected a length"});
  expect_rejected({"--young", "49GPa", "--poisson", "0.2deg", "--radius", "0.1mm", "--pressure", "490kPa"},
                  {"--poisson", "is an angle"});
  expect_rejected({"--young", "49GPa)", "--poisson", "0.2", "--radius", "0.1mm", "--pressure", "490kPa"}, {"--young"});
  expect_rejected({"--young", "GPa", "--poisson", "0.2", "--radius", "0.1mm", "--pressure", "490kPa"}, {"--young", "no number"});
  expect_rejected(with(paper_kgf_cm, {"--friction-angle", "25m"}), {"--friction-angle", "expected an angle"});
}

TEST(CalibrateCli, PackingFlags) {
  for (const char* n : {"13", "6", "twelve", "12.0", ""})
    expect_rejected(with(paper_kgf_cm, {"--contacts-per-cell", n}), {"--contacts-per-cell", "12", "24"});
  expect_rejected(with(paper_kgf_cm, {"--coordination", "6"}), {"--coordination", "--solid-fraction"});
  expect_rejected(with(paper_kgf_cm, {"--solid-fraction", "0.6"}), {"--solid-fraction", "--coordination"});
  expect_rejected(with(paper_kgf_cm, {"--coordination", "6", "--solid-fraction", "0.6", "--contacts-per-cell", "24"}),
                  {"--contacts-per-cell", "excludes"});
}

}  // namespace

TEST(Cli, ThreadCountIsCheckedAndDoesNotChangeResults) {
  const CliResult bad = calibrate(with(paper_kgf_cm, {"--threads", "0"}));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--threads"), std::string::npos) << bad.err;
  const CliResult one = calibrate(with(paper_kgf_cm, {"--threads", "1"})), two = calibrate(with(paper_kgf_cm, {"--threads", "2"}));
  EXPECT_EQ(one.code, 0) << one.err;
  EXPECT_EQ(one.out, two.out);
}
