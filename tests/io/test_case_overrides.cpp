// Overrides of a case's keys (io/case_overrides.hpp), as `granite run --set` and `granite sweep`
// give them to the reader: the value read is the override's, every check applies to it and its
// errors name the override; paths through missing entries or non-tables are errors; a sweep's
// value lists split at top-level commas only.
#include "granite/io/case_overrides.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "granite/contact/laws.hpp"
#include "granite/io/case_file.hpp"

namespace {

using granite::io::CaseError;
using granite::io::CaseOverrides;
using granite::io::parse_overrides;
using granite::io::read_case_text;
using granite::io::split_values;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::StartsWith;

constexpr double deg = std::numbers::pi / 180.0;

constexpr const char* fcc_case = R"(name = "fcc"

[[material]]
name = "rock"
young = "5e5kgf/cm2"
poisson = 0.2
density = "2650kg/m3"
friction_angle = 25

[law]
name = "hertz-mindlin"
kt_over_kn = 0.8

[packing]
kind = "fcc"
cubes = [2, 2, 2]
radius = "1e-2cm"

[cell]
velocity_gradient = [[-1, 0, 0], [0, 0, 0], [0, 0, 0]]

[[stage]]
name = "compress"
steps = 300
)";

granite::engine::Setup read_with(const std::vector<std::string>& sets, bool generate = false) {
  return read_case_text(fcc_case, "t.toml", parse_overrides(sets), generate);
}

// The CaseError message of reading the case with the overrides, or "" when it reads.
std::string error_with(const std::vector<std::string>& sets) {
  try {
    read_with(sets);
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(CaseOverrides, AnOverrideReplacesTheValueRead) {
  EXPECT_DOUBLE_EQ(read_with({}).materials[0].friction, std::tan(25.0 * deg));
  EXPECT_DOUBLE_EQ(read_with({"material[0].friction_angle=35"}).materials[0].friction, std::tan(35.0 * deg));
  EXPECT_DOUBLE_EQ(read_with({R"(material[0].friction_angle="0.5rad")"}).materials[0].friction, std::tan(0.5));
  // Not TOML: the string as given, read with its unit.
  EXPECT_EQ(read_with({"material[0].young=70GPa"}).materials[0].young, 70e9);
  EXPECT_EQ(read_with({"material[0].young = 70GPa "}).materials[0].young, 70e9);  // spaces around key and value
  const auto setup = read_with({"law.kt_over_kn=0.7", "stage[0].steps=1000", "packing.cubes=[1, 1, 2]"}, true);
  EXPECT_EQ(setup.law.parameters<granite::contact::HertzMindlinLaw>()->kt_over_kn, 0.7);
  EXPECT_EQ(setup.stages[0].end.steps, 1000);
  EXPECT_EQ(setup.particles.size(), 8u);  // 1 x 1 x 2 cubes of 4
}

TEST(CaseOverrides, AnOverrideAddsKeysAndTables) {
  EXPECT_EQ(read_with({}).output.interval, 100);
  EXPECT_EQ(read_with({"output.interval=7"}).output.interval, 7);  // no [output] in the case
  const auto setup = read_with({R"(stage[0].strain={ component = "xx", change = 0.002 })"});
  ASSERT_TRUE(setup.stages[0].end.strain.has_value());
  EXPECT_EQ(setup.stages[0].end.strain->component, 0);
  EXPECT_EQ(setup.stages[0].end.strain->value, 0.002);
  EXPECT_TRUE(setup.stages[0].end.strain->change);
  // A bare word is a string: the law by name; the file's keys are then checked against it.
  EXPECT_THAT(error_with({"law.name=linear"}), StartsWith("t.toml:10: key 'law.normal_stiffness': missing"));
  EXPECT_EQ(read_with({"law.name=linear", "law.normal_stiffness=1e5"}).law.name(), "linear");
}

TEST(CaseOverrides, ABadValueNamesTheOverride) {
  EXPECT_THAT(
      error_with({"material[0].friction_angle=95"}),
      StartsWith("--set material[0].friction_angle=95: key 'material[0].friction_angle': expected an angle in [0, 90) deg"));
  EXPECT_THAT(error_with({"packing.cubes=[2, 2]"}), StartsWith("--set packing.cubes=[2, 2]: key 'packing.cubes'"));
  EXPECT_THAT(error_with({"material[0].young=70GPA"}), StartsWith("--set material[0].young=70GPA: key 'material[0].young'"));
  EXPECT_EQ(
      error_with({"law.damping_ratio=0.1"}),
      "--set law.damping_ratio=0.1: key 'law.damping_ratio' applies to the linear law only; this case uses 'hertz-mindlin'");
  EXPECT_THAT(error_with({"packing.count=30"}),
              StartsWith("--set packing.count=30: key 'packing.count' applies to the random and gas packings only"));
  // A table added by an override: its missing keys are the override's.
  EXPECT_THAT(error_with({"stage[0].control.mean_stress=1e5"}),
              StartsWith("--set stage[0].control.mean_stress=1e5: key 'stage[0].control.kind': missing"));
  // An error the override makes of the file's own keys names their line.
  EXPECT_THAT(error_with({"packing.kind=random"}), StartsWith("t.toml:16: key 'packing.cubes' applies to the fcc packing only"));
}

TEST(CaseOverrides, AnUnknownKeyGetsTheDidYouMean) {
  EXPECT_EQ(error_with({"material[0].youngs=5"}),
            "--set material[0].youngs=5: unknown key 'material[0].youngs'; did you mean 'young'?");
  EXPECT_EQ(error_with({"law.kt_over_km=0.7"}),
            "--set law.kt_over_km=0.7: unknown key 'law.kt_over_km'; did you mean 'kt_over_kn'?");
  EXPECT_EQ(
      error_with({R"(stage[0].strain={ component = "xx", chnge = 0.002 })"}),
      R"(--set stage[0].strain={ component = "xx", chnge = 0.002 }: unknown key 'stage[0].strain.chnge'; did you mean 'change'?)");
  EXPECT_THAT(error_with({"ouput.interval=7"}),
              StartsWith("--set ouput.interval=7: unknown key 'ouput'; did you mean 'output'?"));
}

TEST(CaseOverrides, PathsThroughMissingEntriesOrValuesAreErrors) {
  EXPECT_EQ(error_with({"material[3].friction_angle=30"}),
            "--set material[3].friction_angle=30: key 'material[3]': no such entry: 'material' has 1 entry (material[0])");
  EXPECT_EQ(error_with({"stage[1].steps=5"}),
            "--set stage[1].steps=5: key 'stage[1]': no such entry: 'stage' has 1 entry (stage[0])");
  EXPECT_EQ(error_with({"wall[0].name=floor"}),
            "--set wall[0].name=floor: key 'wall': is not in the case, so it has no entry [0]");
  EXPECT_EQ(error_with({"packing.cubes[3]=1"}),
            "--set packing.cubes[3]=1: key 'packing.cubes[3]': no such entry: 'packing.cubes' has 3 entries (packing.cubes[0] to "
            "packing.cubes[2])");
  EXPECT_EQ(error_with({"law.name.x=1"}),
            "--set law.name.x=1: key 'law.name': is a string (\"hertz-mindlin\"), not a table, so it has no key 'x'");
  EXPECT_EQ(error_with({"material.young=1GPa"}),
            "--set material.young=1GPa: key 'material': is an array (1 entry): give an index, as in material[0].young");
  EXPECT_EQ(error_with({"law[0].name=linear"}),
            "--set law[0].name=linear: key 'law': is a table, not an array, so it has no entry [0]");
  EXPECT_EQ(read_with({"packing.cubes[2]=3"}, true).particles.size(), 48u);  // an array's element
}

TEST(CaseOverrides, MalformedOrRepeatedOverridesAreRefused) {
  const auto parse_error = [](const std::vector<std::string>& sets) {
    try {
      parse_overrides(sets);
    } catch (const CaseError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(parse_error({"material[0].friction_angle"}), HasSubstr("expected KEY=VALUE"));
  EXPECT_THAT(parse_error({"material[x].young=1"}), HasSubstr("is not a key path"));
  EXPECT_THAT(parse_error({"a..b=1"}), HasSubstr("is not a key path"));
  EXPECT_THAT(parse_error({"=1"}), HasSubstr("is not a key path"));
  EXPECT_EQ(parse_error({"law.kt_over_kn=0.7", "law.kt_over_kn=0.8"}),
            "--set law.kt_over_kn=0.8: key 'law.kt_over_kn' is set twice (also by --set law.kt_over_kn=0.7)");
  EXPECT_THAT(parse_error({R"(stage[0].strain={ component = "xx", value = 0.1 })", "stage[0].strain.value=0.2"}),
              HasSubstr("sets a key inside 'stage[0].strain'"));
  EXPECT_EQ(parse_error({"law.kt_over_kn=0.7", "material[0].young=1GPa"}), "");
}

TEST(CaseOverrides, ValueListsSplitAtTopLevelCommasOnly) {
  EXPECT_THAT(split_values("35,40, 45"), ElementsAre("35", "40", "45"));
  EXPECT_THAT(split_values("35"), ElementsAre("35"));
  EXPECT_THAT(split_values(R"({ component = "xx", change = 0.002 },{ component = "yy", change = 0.001 })"),
              ElementsAre(R"({ component = "xx", change = 0.002 })", R"({ component = "yy", change = 0.001 })"));
  EXPECT_THAT(split_values("[2, 2, 2], [3, 3, 3]"), ElementsAre("[2, 2, 2]", "[3, 3, 3]"));
  EXPECT_THAT(split_values(R"("a,b", 'c,d', "e\",f")"), ElementsAre(R"("a,b")", "'c,d'", R"("e\",f")"));
  EXPECT_THAT(split_values(R"({ xx = { stress = "1kPa" }, yy = [1, 2] },5)"),
              ElementsAre(R"({ xx = { stress = "1kPa" }, yy = [1, 2] })", "5"));
  EXPECT_THROW(split_values("35,,40"), CaseError);
  EXPECT_THROW(split_values(""), CaseError);
  EXPECT_THROW(split_values("[1, 2"), CaseError);
  EXPECT_THROW(split_values("1, 2]"), CaseError);
  EXPECT_THROW(split_values("\"unclosed, 2"), CaseError);
}

TEST(CaseOverrides, TheFingerprintTextIsEmptyWithoutOverridesAndIgnoresTheirOrder) {
  EXPECT_EQ(granite::io::fingerprint_text({}), "");
  const CaseOverrides ab = parse_overrides({"law.kt_over_kn=0.7", "material[0].young=1GPa"});
  const CaseOverrides ba = parse_overrides({"material[0].young=1GPa", "law.kt_over_kn=0.7"});
  EXPECT_EQ(granite::io::fingerprint_text(ab), granite::io::fingerprint_text(ba));
  EXPECT_NE(granite::io::fingerprint_text(ab), granite::io::fingerprint_text(parse_overrides({"law.kt_over_kn=0.7"})));
  EXPECT_NE(granite::io::fingerprint_text(ab),
            granite::io::fingerprint_text(parse_overrides({"law.kt_over_kn=0.70", "material[0].young=1GPa"})));
}
