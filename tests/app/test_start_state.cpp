// Starting a case from a saved run's state ([packing] kind = "file"), through the real `granite`
// binary: a packing prepared once and continued by another case gives the same bits as the
// prepared run continued in one case; the saved contacts carry over only to the same law (or are
// started afresh when the case says so); a checkpoint is a state too; and the mistakes a user makes
// with it are errors that name the key.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "granite/engine/start_state.hpp"
#include "granite/io/checkpoint.hpp"
#include "support/case_text.hpp"
#include "support/granite_process.hpp"

namespace fs = std::filesystem;
using granite_test::run_granite;
using granite_test::slurp;

namespace {

fs::path scratch(const std::string& name) { return granite_test::scratch("start-state", name); }

const std::string material_and_law = "name = \"triaxial\"\n" + granite_test::paper_rock_hertz_mindlin;

// 200 random spheres grown to 5 kgf/cm2, then held there by the isotropic servo.
const std::string random_packing = R"([packing]
kind = "random"
count = 200
min_radius = "0.8e-4m"
max_radius = "1.2e-4m"
seed = 3
pressure = "5kgf/cm2"
packing_friction = 0.1
)";

const std::string integration = R"([integration]
local_damping = 0.05
)";

const std::string isotropic_stage = R"([[stage]]
name = "isotropic"
stress_reached = true
steps = 100000
[stage.control]
kind = "isotropic"
mean_stress = "5kgf/cm2"
max_strain_rate = 50
stress_tolerance = 1e-4
)";

// Sheared at constant p and Lode parameter for a number of steps (an end that does not depend on
// where strains are counted from).
std::string shear_stage(double lode) {
  return fmt::format(R"([[stage]]
name = "shear"
steps = 2500
[stage.control]
kind = "lode-shear"
mean_stress = "5kgf/cm2"
lode = {}
axial_strain_rate = 6.8
max_strain_rate = 68
relaxation_steps = 10
)",
                     lode);
}

const std::string output = "[output]\ninterval = 100\nvtk = false\nprogress = false\n";

std::string from_file(const std::string& from, const std::string& extra = "") {
  return fmt::format("[packing]\nkind = \"file\"\nfrom = \"{}\"\n{}", from, extra);
}

void write(const fs::path& file, const std::string& text) { std::ofstream(file) << text; }

using Rows = std::map<long long, std::map<std::string, std::string>>;  // by step, by column
Rows history(const fs::path& dir) {
  std::istringstream in(slurp(dir / "history.csv"));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::stringstream s(line); std::getline(s, line, ',');) names.push_back(line);
  Rows rows;
  while (std::getline(in, line)) {
    std::map<std::string, std::string> row;
    std::stringstream s(line);
    for (const std::string& name : names) std::getline(s, row[name], ',');
    rows[std::stoll(row["step"])] = row;
  }
  return rows;
}

granite::engine::StartState state_of(const fs::path& file) {
  const std::string payload = granite::io::read_checkpoint_of_any_case(file);
  granite::BinaryReader in(payload);
  return granite::engine::read_start_state(in);
}

// The particle records of two states, byte for byte (every position, velocity, spin, radius,
// material, id and force; masses too, as both cases use the same materials).
bool same_particles(const granite::engine::StartState& a, const granite::engine::StartState& b) {
  const auto& x = a.particles.body;
  const auto& y = b.particles.body;
  const auto& f = a.particles.load;
  const auto& g = b.particles.load;
  return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof x[0]) == 0 && f.size() == g.size() &&
         std::memcmp(f.data(), g.data(), f.size() * sizeof f[0]) == 0;
}

// The prepared packing, once: the isotropic stage alone, and the same case with the shear after it.
struct Prepared {
  fs::path dir;
};
const Prepared& prepared() {
  static const Prepared p = [] {
    const fs::path d = scratch("prepared");
    write(d / "prepare.toml", material_and_law + random_packing + integration + isotropic_stage + output);
    EXPECT_EQ(run_granite({"run", (d / "prepare.toml").string(), "--out", (d / "packed").string()}).code, 0);
    return Prepared{d};
  }();
  return p;
}

}  // namespace

TEST(StartState, ACaseFromAPreparedPackingContinuesItBitForBit) {
  const fs::path d = prepared().dir;
  ASSERT_TRUE(fs::is_regular_file(d / "packed" / "state.bin"));
  write(d / "continued.toml", material_and_law + random_packing + integration + isotropic_stage + shear_stage(-0.5) + output);
  ASSERT_EQ(run_granite({"run", (d / "continued.toml").string(), "--out", (d / "continued").string()}).code, 0);
  // The member: the saved state, relative to the case file's folder, and the shear only.
  write(d / "member.toml", material_and_law + from_file("packed") + integration + shear_stage(-0.5) + output);
  const auto run = run_granite({"run", (d / "member.toml").string(), "--out", (d / "member").string()});
  ASSERT_EQ(run.code, 0) << run.stderr_text;

  EXPECT_TRUE(same_particles(state_of(d / "continued" / "state.bin"), state_of(d / "member" / "state.bin")));
  const auto a = state_of(d / "continued" / "state.bin"), b = state_of(d / "member" / "state.bin");
  EXPECT_EQ(std::memcmp(&a.world.cell->edges, &b.world.cell->edges, sizeof(granite::Mat3)), 0);
  EXPECT_EQ(a.world.step, b.world.step);
  EXPECT_EQ(a.lists, b.lists);  // the same neighbour lists and contact histories
  // summary.json gives the final cell as a case writes it, and where the run started from.
  const auto summary = nlohmann::json::parse(slurp(d / "member" / "summary.json"));
  EXPECT_EQ(summary["started_from"], (d / "packed" / "state.bin").string());
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < 3; ++i) EXPECT_EQ(summary["cell"]["edges"][k][i].get<double>(), b.world.cell->edges(i, k));

  // Every output row of the member is the continued run's row at that step, but for what counts
  // from the start of a run: the strains and the energy ledger.
  const Rows whole = history(d / "continued"), member = history(d / "member");
  ASSERT_GT(member.size(), 20u);
  for (const auto& [step, row] : member) {
    ASSERT_TRUE(whole.count(step)) << step;
    for (const char* column : {"time", "stress_xx", "stress_yy", "stress_zz", "stress_xy", "p", "q", "lode", "coordination",
                               "sliding_fraction", "kinetic_energy", "elastic_energy"})
      EXPECT_EQ(row.at(column), whole.at(step).at(column)) << "step " << step << ", " << column;
  }
  // The member's strains count from its own start: with compression positive, 1 - e = H / H_start
  // for the member and H / H_0 for the whole run, so (1 - e_whole) / (1 - e_member) = H_start / H_0
  // at every row, the isotropic stage's shortening of the edge.
  for (const char* column : {"strain_xx", "strain_zz"}) {
    const auto ratio = [&](long long step) {
      return (1.0 - std::stod(whole.at(step).at(column))) / (1.0 - std::stod(member.at(step).at(column)));
    };
    const double first = ratio(member.begin()->first), last = ratio(member.rbegin()->first);
    EXPECT_NEAR(last, first, 1e-7) << column;  // the shear adds off-diagonal terms of 1e-9
    EXPECT_LT(first, 1.0 - 5e-6) << column;    // the isotropic stage shortened the edges by 1e-5
  }
}

TEST(StartState, AnotherLawStartsTheContactsAfreshOnlyWhenTheCaseSaysSo) {
  const fs::path d = prepared().dir;
  std::string linear = material_and_law;
  linear.replace(linear.find("hertz-mindlin"), 13, "linear");
  linear += "normal_stiffness = \"2e4N/m\"\nkt_over_kn = 0.5\n";
  write(d / "linear.toml", linear + from_file("packed") + integration + shear_stage(-0.5) + output);
  const auto refused = run_granite({"run", (d / "linear.toml").string(), "--out", (d / "linear").string()});
  EXPECT_EQ(refused.code, 2);
  EXPECT_NE(refused.stderr_text.find("linear.toml:14: key 'packing.contacts': the saved contacts follow the 'hertz-mindlin' law"),
            std::string::npos)
      << refused.stderr_text;
  EXPECT_FALSE(fs::exists(d / "linear"));

  write(d / "linear.toml", linear + from_file("packed", "contacts = false\n") + integration + shear_stage(-0.5) + output);
  const auto afresh = run_granite({"run", (d / "linear.toml").string(), "--out", (d / "linear").string()});
  ASSERT_EQ(afresh.code, 0) << afresh.stderr_text;
  const auto summary = nlohmann::json::parse(slurp(d / "linear" / "summary.json"));
  EXPECT_GT(summary["final"]["coordination"].get<double>(), 3.0);  // the packing's contacts, found afresh
}

TEST(StartState, ACheckpointIsAStateToStartFrom) {
  const fs::path d = scratch("checkpoint");
  write(d / "prepare.toml", material_and_law + random_packing + integration + isotropic_stage + output);
  ASSERT_EQ(
      run_granite({"run", (d / "prepare.toml").string(), "--out", (d / "packed").string(), "--checkpoint-every", "200"}).code, 0);
  ASSERT_TRUE(fs::is_regular_file(d / "packed" / "checkpoint.bin"));
  const auto checkpoint = state_of(d / "packed" / "checkpoint.bin");
  write(d / "member.toml", material_and_law + from_file("packed/checkpoint.bin") + integration + shear_stage(0.5) + output);
  const auto run = run_granite({"run", (d / "member.toml").string(), "--out", (d / "member").string()});
  ASSERT_EQ(run.code, 0) << run.stderr_text;
  // It goes on from the checkpoint's step, not from the prepared run's end.
  const long long first_row = history(d / "member").begin()->first;
  EXPECT_GE(first_row, checkpoint.world.step);
  EXPECT_LE(first_row, checkpoint.world.step + 100);
  EXPECT_LT(checkpoint.world.step, state_of(d / "packed" / "state.bin").world.step);
}

TEST(StartState, MistakesAreErrorsAtTheirKey) {
  const fs::path d = prepared().dir;
  const auto error_of = [&](const std::string& text, std::vector<std::string> extra = {}) {
    write(d / "bad.toml", text);
    std::vector<std::string> args{"run", (d / "bad.toml").string(), "--out", (d / "bad").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto e = run_granite(args);
    EXPECT_EQ(e.code, 2);
    return e.stderr_text;
  };
  EXPECT_NE(error_of(material_and_law + from_file("nowhere") + shear_stage(0) + output)
                .find("bad.toml:12: key 'packing.from': " + (d / "nowhere").string() + ": no such file"),
            std::string::npos);
  write(d / "not-a-state.bin", "plain text");
  EXPECT_NE(error_of(material_and_law + from_file("not-a-state.bin") + shear_stage(0) + output)
                .find("key 'packing.from': " + (d / "not-a-state.bin").string() + ": not a Granite checkpoint"),
            std::string::npos);
  EXPECT_NE(error_of(material_and_law + from_file("packed") + "[cell]\nsize = [1, 1, 1]\n" + shear_stage(0) + output)
                .find("cannot be used together: the packing sets the periodic cell"),
            std::string::npos);
  EXPECT_NE(error_of(material_and_law + from_file("packed", "material = \"rock\"\n") + shear_stage(0) + output)
                .find("key 'packing.material' applies to the fcc, random and gas packings only; this packing is 'file'"),
            std::string::npos);
  // The run would write its own state.bin over the one it starts from.
  write(d / "packed-again.toml", material_and_law + from_file("packed") + shear_stage(0) + output);
  const std::string saved = slurp(d / "packed" / "state.bin");
  const auto same = run_granite({"run", (d / "packed-again.toml").string(), "--out", (d / "packed").string(), "--force"});
  EXPECT_EQ(same.code, 2);
  EXPECT_NE(same.stderr_text.find("the output directory is the one the case starts from"), std::string::npos) << same.stderr_text;
  EXPECT_EQ(slurp(d / "packed" / "state.bin"), saved);
}

// A sweep from a prepared packing: each member is the prepared run continued with that member's
// settings, bit for bit.
TEST(StartState, SweepMembersFromAPreparedPackingAreThePreparedRunContinued) {
  const fs::path d = prepared().dir;
  write(d / "sweep-member.toml", material_and_law + from_file("packed") + integration + shear_stage(0) + output);
  const auto sweep = run_granite({"sweep", (d / "sweep-member.toml").string(), "--set", "stage[0].control.lode=-0.5,0.5", "--out",
                                  (d / "sweep").string(), "--jobs", "2"});
  ASSERT_EQ(sweep.code, 0) << sweep.stderr_text;
  write(d / "whole.toml", material_and_law + random_packing + integration + isotropic_stage + shear_stage(0) + output);
  std::istringstream table(slurp(d / "sweep" / "sweep.csv"));
  std::string line;
  std::getline(table, line);  // member,stage[0].control.lode,status,...
  int members = 0;
  while (std::getline(table, line)) {
    const std::string member = line.substr(0, line.find(','));
    const std::string rest = line.substr(member.size() + 1);
    const std::string lode = rest.substr(0, rest.find(','));
    const fs::path continued = d / ("whole-" + lode);
    ASSERT_EQ(
        run_granite({"run", (d / "whole.toml").string(), "--set", "stage[1].control.lode=" + lode, "--out", continued.string()})
            .code,
        0);
    const auto a = state_of(continued / "state.bin"), b = state_of(d / "sweep" / member / "state.bin");
    EXPECT_TRUE(same_particles(a, b)) << member;
    EXPECT_EQ(a.lists, b.lists) << member;
    ++members;
  }
  EXPECT_EQ(members, 2);
  // The two Lode parameters lead to different states: the comparison can tell them apart.
  EXPECT_FALSE(same_particles(state_of(d / "whole--0.5" / "state.bin"), state_of(d / "whole-0.5" / "state.bin")));
}
