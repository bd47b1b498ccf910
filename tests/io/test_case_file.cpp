// The case-file reader against its documentation: every section read into the Setup, units and
// defaults, every error with its file, line and key (and the corpus of malformed cases under
// tests/data/malformed), the docs' example and reference tables, and what the reader refuses to
// touch. Past 500 lines because it follows the case schema (io/case_schema.cpp) section by
// section, and the reader's cross-key checks with it.
#include "granite/io/case_file.hpp"
#include "granite/contact/laws.hpp"
#include "granite/core/memory.hpp"
#include "granite/io/case_reference.hpp"
#include "granite/io/units.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using granite::Mat3;
using granite::Vec3;
using granite::io::CaseError;
using granite::io::read_case_file;
using granite::io::read_case_text;
using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

constexpr double deg = std::numbers::pi / 180.0;

// The CaseError message for text, or "" when it reads.
std::string error_of(const std::string& text, const std::string& source = "t.toml") {
  try {
    read_case_text(text, source);
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* complete_case = R"(name = "two-sphere-impact"

[[material]]
name = "rock"
young = "5kgf/cm2"
poisson = 0.2
density = "2.65g/cm3"
friction_angle = "25deg"

[[material]]
name = "glass"
young = 6.3e10
poisson = "25%"
density = 2500
friction = 0.3

[law]
name = "hertz-mindlin"
restitution = 0.5
kt_over_kn = 0.7
tangential_update = "total-displacement"

[[particle]]
position = [0, 0, "1mm"]
velocity = [0, 0, -1]
angular_velocity = ["2/s", 0, 0]
radius = "0.1mm"
track = true

[[particle]]
position = ["0.5mm", 0, "1mm"]
radius = "1e-4m"
material = "glass"

[[wall]]
name = "floor"
point = [0, 0, 0]
normal = [0, 0, 2]
velocity = [0, 0, "1mm/s"]
material = "glass"
rigid = false

[cell]
size = ["2mm", "2mm", "4mm"]
periodic_axes = "xy"
velocity_gradient = [["-0.1/s", 0, 0], [0, 0, 0], [0, 0, 0]]

[integration]
time_step = "1e-8s"
time_step_fraction = 0.3
local_damping = 0.1
mass_scaling = 10
gravity = [0, 0, -9.81]
skin = "0.02mm"
affine = true
allow_initial_overlap = false

[[stage]]
name = "impact"
duration = "10us"
steps = 1000
unbalanced_force = 1e-4
strain = { component = "xx", value = 0.01 }
gravity = [0, 0, 0]
wall_velocity = { floor = [0, 0, "0.1m/s"] }

[[stage]]
steps = 50
velocity_gradient = [[1, 0, 0], [0, 0, 0], [0, 0, 0]]

[output]
interval = 10
vtk_interval = 0
vtk = false
progress = false
)";

TEST(CaseFile, CompleteCaseReadsIntoSetup) {
  const granite::engine::Setup s = read_case_text(complete_case, "cases/impact.toml");
  EXPECT_EQ(s.name, "two-sphere-impact");

  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.materials[0].name, "rock");
  EXPECT_DOUBLE_EQ(s.materials[0].young, 490332.5);
  EXPECT_EQ(s.materials[0].young, granite::io::parse_quantity("5kgf/cm2", granite::io::Quantity::pressure));
  EXPECT_EQ(s.materials[0].poisson, 0.2);
  EXPECT_DOUBLE_EQ(s.materials[0].density, 2650.0);
  EXPECT_DOUBLE_EQ(s.materials[0].friction, std::tan(25.0 * deg));
  EXPECT_EQ(s.materials[1].name, "glass");
  EXPECT_EQ(s.materials[1].young, 6.3e10);
  EXPECT_DOUBLE_EQ(s.materials[1].poisson, 0.25);
  EXPECT_EQ(s.materials[1].density, 2500.0);
  EXPECT_EQ(s.materials[1].friction, 0.3);

  ASSERT_EQ(s.law.name(), "hertz-mindlin");
  const auto& law = *s.law.parameters<granite::contact::HertzMindlinLaw>();
  EXPECT_EQ(law.restitution, 0.5);
  EXPECT_EQ(law.kt_over_kn, 0.7);
  EXPECT_EQ(law.update, granite::contact::TangentialUpdate::total_displacement);

  ASSERT_EQ(s.particles.size(), 2u);
  EXPECT_EQ(s.particles[0].position, (Vec3{0, 0, 1e-3}));
  EXPECT_EQ(s.particles[0].velocity, (Vec3{0, 0, -1}));
  EXPECT_EQ(s.particles[0].angular_velocity, (Vec3{2, 0, 0}));
  EXPECT_EQ(s.particles[0].radius, 1e-4);
  EXPECT_EQ(s.particles[0].material, 0u);
  EXPECT_TRUE(s.particles[0].tracked);
  EXPECT_EQ(s.particles[1].position, (Vec3{5e-4, 0, 1e-3}));
  EXPECT_EQ(s.particles[1].velocity, Vec3{});
  EXPECT_EQ(s.particles[1].radius, 1e-4);
  EXPECT_EQ(s.particles[1].material, 1u);
  EXPECT_FALSE(s.particles[1].tracked);

  ASSERT_EQ(s.walls.size(), 1u);
  EXPECT_EQ(s.walls[0].name, "floor");
  EXPECT_EQ(s.walls[0].point, Vec3{});
  EXPECT_EQ(s.walls[0].normal, (Vec3{0, 0, 1}));  // normalised
  EXPECT_EQ(s.walls[0].velocity, (Vec3{0, 0, 1e-3}));
  EXPECT_EQ(s.walls[0].material, 1u);
  EXPECT_FALSE(s.walls[0].rigid);

  EXPECT_TRUE(s.cell.periodic);
  EXPECT_EQ(s.cell.axes, (std::array<bool, 3>{true, true, false}));
  EXPECT_EQ(s.cell.edges, Mat3::diagonal(2e-3, 2e-3, 4e-3));
  Mat3 l;
  l(0, 0) = -0.1;
  EXPECT_EQ(s.cell.velocity_gradient, l);

  EXPECT_EQ(s.integration.time_step, 1e-8);
  EXPECT_EQ(s.integration.time_step_fraction, 0.3);
  EXPECT_EQ(s.integration.local_damping, 0.1);
  EXPECT_EQ(s.integration.mass_scaling, 10.0);
  EXPECT_EQ(s.integration.gravity, (Vec3{0, 0, -9.81}));
  EXPECT_EQ(s.integration.skin, 2e-5);
  EXPECT_TRUE(s.integration.affine);
  EXPECT_FALSE(s.integration.allow_initial_overlap);

  ASSERT_EQ(s.stages.size(), 2u);
  const auto& impact = s.stages[0];
  EXPECT_EQ(impact.name, "impact");
  EXPECT_EQ(impact.end.duration, 1e-5);
  EXPECT_EQ(impact.end.steps, 1000);
  EXPECT_EQ(impact.end.unbalanced_force, 1e-4);
  ASSERT_TRUE(impact.end.strain.has_value());
  EXPECT_EQ(impact.end.strain->component, 0);
  EXPECT_EQ(impact.end.strain->value, 0.01);
  EXPECT_EQ(impact.gravity, Vec3{});
  EXPECT_FALSE(impact.velocity_gradient.has_value());
  ASSERT_EQ(impact.wall_velocities.size(), 1u);
  EXPECT_EQ(impact.wall_velocities[0].first, 0u);
  EXPECT_EQ(impact.wall_velocities[0].second, (Vec3{0, 0, 0.1}));
  const auto& second = s.stages[1];
  EXPECT_EQ(second.name, "stage-2");
  EXPECT_EQ(second.end.steps, 50);
  EXPECT_FALSE(second.end.duration.has_value());
  EXPECT_FALSE(second.gravity.has_value());
  Mat3 l2;
  l2(0, 0) = 1.0;
  EXPECT_EQ(second.velocity_gradient, l2);

  EXPECT_EQ(s.output.interval, 10);
  EXPECT_EQ(s.output.vtk_interval, 0);
  EXPECT_FALSE(s.output.vtk);
  EXPECT_FALSE(s.output.progress);
}

constexpr const char* minimal_case = R"([[material]]
name = "rock"
young = 4.9e10
poisson = 0.2
density = 2650

[law]
name = "mindlin"

[[particle]]
position = [0, 0, 0]
radius = 1e-4

[[stage]]
steps = 10
)";

TEST(CaseFile, DefaultsFillWhatIsLeftOut) {
  const granite::engine::Setup s = read_case_text(minimal_case, "some/dir/my-case.toml");
  EXPECT_EQ(s.name, "my-case");  // the file's stem
  EXPECT_EQ(s.materials[0].friction, 0.0);
  EXPECT_EQ(s.law.name(), "mindlin");
  EXPECT_EQ(s.law.get("restitution").number, 1.0);
  EXPECT_FALSE(s.cell.periodic);
  EXPECT_EQ(s.integration.time_step, 0.0);
  EXPECT_EQ(s.integration.time_step_fraction, 0.2);
  EXPECT_EQ(s.integration.skin, 0.0);
  EXPECT_EQ(s.integration.gravity, Vec3{});
  EXPECT_EQ(s.stages[0].name, "stage-1");
  EXPECT_EQ(s.output.interval, 100);
  EXPECT_TRUE(s.output.vtk);
}

TEST(CaseFile, LinearLawAndGeneralCell) {
  const std::string text = R"(name = "shear"
[[material]]
name = "rock"
young = "49GPa"
poisson = 0.2
density = 2650
friction_angle = 30

[law]
name = "linear"
normal_stiffness = "142.2kgf/cm"
kt_over_kn = 0.5
damping_ratio = 0.05

[cell]
edges = [["2mm", 0, 0], ["1mm", "2mm", 0], [0, 0, "3mm"]]
velocity_gradient = [[0, -2, 0], [0, 0, 0], [0, 0, 0]]

[[particle]]
position = ["1mm", "1mm", "1mm"]
radius = "0.1mm"

[[stage]]
strain = { component = "xy", value = "1%" }
)";
  const granite::engine::Setup s = read_case_text(text, "t.toml");
  EXPECT_DOUBLE_EQ(s.materials[0].friction, std::tan(30.0 * deg));  // a bare angle is in degrees
  const auto& law = *s.law.parameters<granite::contact::LinearLaw>();
  EXPECT_DOUBLE_EQ(law.normal_stiffness, 142.2 * 980.665);
  EXPECT_EQ(law.kt_over_kn, 0.5);
  EXPECT_EQ(law.resolved_tangential_stiffness(), 0.5 * law.normal_stiffness);
  EXPECT_EQ(law.damping_ratio, 0.05);
  EXPECT_TRUE(s.cell.periodic);
  // The edge vectors are the columns of H.
  EXPECT_EQ(s.cell.edges.column(0), (Vec3{2e-3, 0, 0}));
  EXPECT_EQ(s.cell.edges.column(1), (Vec3{1e-3, 2e-3, 0}));
  EXPECT_EQ(s.cell.edges.column(2), (Vec3{0, 0, 3e-3}));
  ASSERT_TRUE(s.stages[0].end.strain.has_value());
  EXPECT_EQ(s.stages[0].end.strain->component, 3);
  EXPECT_DOUBLE_EQ(s.stages[0].end.strain->value, 0.01);

  std::string with_kt = text;
  with_kt.replace(with_kt.find("kt_over_kn = 0.5"), 16, "tangential_stiffness = \"1e5N/m\"");
  EXPECT_EQ(read_case_text(with_kt, "t.toml").law.get("tangential_stiffness").number, 1e5);
}

TEST(CaseFile, ParticlesMayTouchButNotOverlap) {
  std::string text = minimal_case;
  text += "[[particle]]\nposition = [2e-4, 0, 0]\nradius = 1e-4\n";
  EXPECT_NO_THROW(read_case_text(text, "t.toml"));  // exactly touching
  std::string overlapping = minimal_case;
  overlapping += "[[particle]]\nposition = [1.9e-4, 0, 0]\nradius = 1e-4\n";
  const std::string message = error_of(overlapping);
  EXPECT_THAT(message, StartsWith("t.toml:17: particle[0] and particle[1] overlap"));
  overlapping += "[integration]\nallow_initial_overlap = true\n";
  const granite::engine::Setup s = read_case_text(overlapping, "t.toml");
  EXPECT_TRUE(s.integration.allow_initial_overlap);
  EXPECT_EQ(s.particles.size(), 2u);
}

TEST(CaseFile, OverlapCheckFindsTheFirstPairThroughTheBins) {
  // 1,000 spheres on a lattice of a periodic cell ten bins wide, and one more just inside the far
  // x face: it overlaps particle[0] through the periodic boundary (the first pair the all-pairs
  // loop finds) as well as particle[900] beside it. Bins that did not wrap would name 900.
  const std::string minimal(minimal_case);
  std::string text = minimal.substr(0, minimal.find("[[particle]]")) +
                     "[cell]\nsize = [\"2mm\", \"2mm\", \"2mm\"]\n";
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 10; ++k)
        text += fmt::format("[[particle]]\nposition = [{}, {}, {}]\nradius = 0.99e-4\n", (i + 0.5) * 2e-4, (j + 0.5) * 2e-4,
                            (k + 0.5) * 2e-4);
  text += "[[particle]]\nposition = [1.999e-3, 1e-4, 1e-4]\nradius = 0.99e-4\n[[stage]]\nsteps = 1\n";
  EXPECT_THAT(error_of(text), HasSubstr("particle[0] and particle[1000] overlap"));
}

TEST(CaseFile, OverlapUsesTheMinimumImageOfASkewedCell) {
  // b = (1, 2, 0) mm: the particle at p0 - b + a + (0.15 mm, 0, 0) is 0.15 mm from p0 through the cell's
  // skewed boundary, although their plain distance is large.
  const std::string head = R"([[material]]
name = "rock"
young = 4.9e10
poisson = 0.2
density = 2650
[law]
name = "mindlin"
[cell]
edges = [["2mm", 0, 0], ["1mm", "2mm", 0], [0, 0, "2mm"]]
[[stage]]
steps = 10
[[particle]]
position = ["0.1mm", "0.1mm", "1mm"]
radius = "0.1mm"
[[particle]]
)";
  EXPECT_THAT(error_of(head + "position = [\"1.25mm\", \"-1.9mm\", \"1mm\"]\nradius = \"0.1mm\"\n"),
              StartsWith("t.toml:16: particle[0] and particle[1] overlap"));
  EXPECT_EQ(error_of(head + "position = [\"1.35mm\", \"-1.9mm\", \"1mm\"]\nradius = \"0.1mm\"\n"), "");
  // Not periodic: the same particles are far apart.
  std::string open = head + "position = [\"1.25mm\", \"-1.9mm\", \"1mm\"]\nradius = \"0.1mm\"\n";
  open.replace(open.find("[cell]"), 6, "[cell]\nperiodic = false");
  EXPECT_EQ(error_of(open), "");
}

TEST(CaseFile, MissingFileSaysSo) {
  const fs::path missing = fs::temp_directory_path() / "granite-no-such-dir" / "absent.toml";
  try {
    read_case_file(missing);
    FAIL() << "no CaseError";
  } catch (const CaseError& e) {
    EXPECT_EQ(std::string(e.what()), missing.string() + ": cannot read the case file");
  }
  try {
    read_case_file(fs::temp_directory_path());  // a directory is not a case file
    FAIL() << "no CaseError";
  } catch (const CaseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot read the case file"));
  }
}

TEST(CaseFile, MessagesAreOneLine) {
  std::string text = minimal_case;
  text.replace(text.find("\"mindlin\""), 9, "\"mind\\nlin\"");
  const std::string message = error_of(text);
  EXPECT_THAT(message, StartsWith("t.toml:8: key 'law.name': unknown law \"mind\\nlin\""));
  EXPECT_EQ(message.find('\n'), std::string::npos);
}

TEST(CaseFile, LongValuesAreQuotedClipped) {
  std::string text = minimal_case;
  text.replace(text.find("\"mindlin\""), 9, "\"" + std::string(10'000'000, 'm') + "\"");
  const std::string message = error_of(text);
  EXPECT_THAT(message, StartsWith("t.toml:8: key 'law.name': unknown law \"mmm"));
  EXPECT_THAT(message, HasSubstr("(10000000 bytes in all)"));
  EXPECT_LT(message.size(), 1000u);
}

TEST(CaseFile, SuggestsOnlyCloseKeys) {
  std::string text = minimal_case;
  text += "[output]\nvtk_intervall = 3\n";
  EXPECT_THAT(error_of(text), HasSubstr("unknown key 'output.vtk_intervall'; did you mean 'vtk_interval'?"));
  text = minimal_case;
  text += "[output]\nsomething_else = 3\n";
  EXPECT_THAT(error_of(text), HasSubstr("unknown key 'output.something_else'; known keys: interval, vtk_interval"));
}

TEST(CaseFile, UnknownKeysComeBeforeValueErrors) {
  // The radius is wrong too, but the unknown key further down is reported first.
  std::string text = minimal_case;
  text.replace(text.find("radius = 1e-4"), 13, "radius = -1");
  text += "[output]\nvtkk = true\n";
  EXPECT_THAT(error_of(text), StartsWith("t.toml:17: unknown key 'output.vtkk'"));
}

// docs/case-file.md, whose examples the tests below read ("" when it cannot be read).
std::string case_file_doc() {
  std::ifstream in(fs::path(GRANITE_SOURCE_DIR) / "docs/case-file.md");
  std::stringstream doc;
  doc << in.rdbuf();
  return doc.str();
}

TEST(CaseFile, DocumentedExampleReads) {
  const std::string text = case_file_doc();
  ASSERT_FALSE(text.empty()) << "docs/case-file.md";
  const std::size_t marker = text.find("<!-- example");
  ASSERT_NE(marker, std::string::npos);
  const std::size_t open = text.find("```toml\n", marker);
  ASSERT_NE(open, std::string::npos);
  const std::size_t begin = open + 8;
  const std::size_t end = text.find("```", begin);
  ASSERT_NE(end, std::string::npos);
  const granite::engine::Setup s = read_case_text(text.substr(begin, end - begin), "docs/case-file.md");
  EXPECT_EQ(s.name, "two-sphere-impact");
  EXPECT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.particles.size(), 2u);
  EXPECT_EQ(s.stages.size(), 2u);
  EXPECT_TRUE(s.cell.periodic);
}

// The reference tables of docs/case-file.md are the ones the schemas make (`granite keys`): a key,
// a default or a range changed in a schema (a section's or a law's) and not in the docs fails here.
TEST(CaseFile, ReferenceTablesOfTheDocsAreTheSchemas) {
  const std::string text = case_file_doc();
  ASSERT_FALSE(text.empty()) << "docs/case-file.md";
  const std::vector<granite::io::ReferenceTable> tables = granite::io::case_reference_tables(granite::engine::builtin_laws());
  for (const granite::io::ReferenceTable& t : tables) {
    SCOPED_TRACE(t.id);
    const std::string begin = t.begin_marker() + "\n", end = t.end_marker();
    const std::size_t from = text.find(begin), to = text.find(end);
    ASSERT_NE(from, std::string::npos) << "docs/case-file.md has no " << begin;
    ASSERT_NE(to, std::string::npos) << "docs/case-file.md has no " << end;
    EXPECT_EQ(text.substr(from + begin.size(), to - from - begin.size()), t.markdown)
        << "regenerate the table with `granite keys`";
  }
  // And no table of the docs is left over from a section that is gone.
  std::size_t markers = 0;
  for (std::size_t at = text.find("<!-- keys:"); at != std::string::npos; at = text.find("<!-- keys:", at + 1)) ++markers;
  EXPECT_EQ(markers, 2 * tables.size());
}

// Every file under dir, with its modification time and size.
std::map<fs::path, std::pair<fs::file_time_type, std::uintmax_t>> snapshot(const fs::path& dir) {
  std::map<fs::path, std::pair<fs::file_time_type, std::uintmax_t>> out;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    out[entry.path()] = {entry.last_write_time(), entry.is_regular_file() ? entry.file_size() : 0};
  return out;
}

TEST(CaseFile, ReadingWritesNothing) {
  const fs::path dir = fs::temp_directory_path() /
                       ("granite-case-file-test-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  fs::create_directories(dir);
  {
    std::ofstream(dir / "good.toml") << minimal_case;
    std::string bad = minimal_case;
    bad += "[output]\ninterval = 0\n";
    std::ofstream(dir / "bad.toml") << bad;
    std::ofstream(dir / "broken.toml") << "[law\n";
  }
  const auto before = snapshot(dir);
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);  // so that anything written relative to the working directory shows up too
  std::string bad_message, broken_message;
  try {
    read_case_file("bad.toml");
  } catch (const CaseError& e) {
    bad_message = e.what();
  }
  try {
    read_case_file("broken.toml");
  } catch (const CaseError& e) {
    broken_message = e.what();
  }
  const granite::engine::Setup good = read_case_file("good.toml");
  fs::current_path(cwd);
  EXPECT_THAT(bad_message, StartsWith("bad.toml:17: key 'output.interval'"));
  EXPECT_THAT(broken_message, StartsWith("broken.toml:1: syntax error: "));
  EXPECT_EQ(good.name, "good");
  EXPECT_EQ(snapshot(dir), before);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Particle generators and stress-path control.

constexpr const char* materials_and_law = R"([[material]]
name = "rock"
young = "5e5kgf/cm2"
poisson = 0.2
density = 2650
friction_angle = 25

[[material]]
name = "glass"
young = "63GPa"
poisson = 0.25
density = "2.5g/cm3"
friction = 0.3

[law]
name = "mindlin-deresiewicz"
)";

TEST(CaseFile, WallNormalOfHugeComponentsIsStillUnit) {
  // Its length overflowed to inf: the normal became 0 and the error blamed a particle.
  const granite::engine::Setup s = read_case_text(std::string(materials_and_law) + R"(
[[wall]]
name = "floor"
point = [0, 0, 0]
normal = [0, 1e200, 1e200]
[[particle]]
position = [0, "1mm", "1mm"]
radius = "0.1mm"
[[stage]]
steps = 10
)",
                                                  "t.toml");
  EXPECT_NEAR(s.walls[0].normal.y, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(s.walls[0].normal.z, std::sqrt(0.5), 1e-15);
}

TEST(CaseFile, GeneratorBeyondTheMachinesMemoryFailsAtItsKey) {
  // 97.6 million spheres: inside the generators' count limit, beyond this machine's memory unless
  // it has about 100 GB; the allocation would fail halfway (std::bad_alloc, an abort before).
  if (granite::physical_memory_bytes() >= 97'556'000ull * granite::peak_bytes_per_sphere)
    GTEST_SKIP() << "this machine has the memory for the lattice";
  const std::string message = error_of(std::string(materials_and_law) + R"(
[packing]
kind = "fcc"
cubes = [290, 290, 290]
radius = "1e-2cm"
[[stage]]
steps = 10
)");
  EXPECT_THAT(message, HasSubstr("key 'packing.cubes': the lattice of 97556000 spheres needs about"));
  EXPECT_THAT(message, HasSubstr("more than this machine's"));
}

TEST(CaseFile, FccPackingFillsParticlesAndCell) {
  const std::string text = std::string(materials_and_law) + R"(
[packing]
kind = "fcc"
cubes = [2, 1, 3]
radius = "1e-2cm"
overlap = "9.3e-8m"
material = "glass"

[cell]
velocity_gradient = [[0, 0, 0], [0, 0, 0], [0, 0, "-1/s"]]

[[stage]]
steps = 10
)";
  const granite::engine::Setup s = read_case_text(text, "t.toml");
  ASSERT_EQ(s.particles.size(), 4u * 2 * 1 * 3);
  const double edge = std::numbers::sqrt2 * (2e-4 - 9.3e-8);
  for (const auto& p : s.particles) {
    EXPECT_DOUBLE_EQ(p.radius, 1e-4);
    EXPECT_EQ(p.material, 1u);
    EXPECT_FALSE(p.tracked);
  }
  EXPECT_DOUBLE_EQ(s.particles[0].position.x, 0.25 * edge);
  EXPECT_TRUE(s.cell.periodic);
  EXPECT_DOUBLE_EQ(s.cell.edges(0, 0), 2 * edge);
  EXPECT_DOUBLE_EQ(s.cell.edges(1, 1), 1 * edge);
  EXPECT_DOUBLE_EQ(s.cell.edges(2, 2), 3 * edge);
  EXPECT_EQ(s.cell.edges(0, 1), 0.0);
  EXPECT_EQ(s.cell.velocity_gradient(2, 2), -1.0);  // [cell] may add a velocity gradient

  // Defaults: no overlap, the first material; no [cell] needed.
  std::string plain = std::string(materials_and_law) + "[packing]\nkind = \"fcc\"\ncubes = [1, 1, 1]\nradius = 1e-4\n"
                                                       "[[stage]]\nsteps = 10\n";
  const granite::engine::Setup d = read_case_text(plain, "t.toml");
  ASSERT_EQ(d.particles.size(), 4u);
  EXPECT_EQ(d.particles[0].material, 0u);
  EXPECT_TRUE(d.cell.periodic);
  EXPECT_DOUBLE_EQ(d.cell.edges(0, 0), std::numbers::sqrt2 * 2e-4);
  EXPECT_EQ(d.cell.velocity_gradient, Mat3{});
}

TEST(CaseFile, RandomPackingRunsAfterEveryKeyIsChecked) {
  const std::string head = std::string(materials_and_law) + R"(
[packing]
kind = "random"
count = 20
min_radius = "0.08mm"
max_radius = "1.2e-4m"
seed = 7
solid_fraction = 0.45
packing_friction = 0.1
unbalanced_force = 0.01
material = "glass"
)";
  const std::string text = head + "[[stage]]\nsteps = 10\n";
  const granite::engine::Setup s = read_case_text(text, "t.toml");
  ASSERT_EQ(s.particles.size(), 20u);
  for (const auto& p : s.particles) {
    EXPECT_GE(p.radius, 0.8e-4);
    EXPECT_LE(p.radius, 1.2e-4);
    EXPECT_EQ(p.material, 1u);
  }
  EXPECT_TRUE(s.cell.periodic);
  EXPECT_GT(s.cell.edges(0, 0), 0.0);
  // The same seed, the same packing.
  const granite::engine::Setup again = read_case_text(text, "t.toml");
  ASSERT_EQ(again.particles.size(), s.particles.size());
  for (std::size_t i = 0; i < s.particles.size(); ++i) EXPECT_EQ(again.particles[i].position, s.particles[i].position);

  // Listed radii with number fractions: exact counts.
  std::string listed = text;
  const std::string uniform = "min_radius = \"0.08mm\"\nmax_radius = \"1.2e-4m\"";
  listed.replace(listed.find(uniform), uniform.size(), "radii = [\"0.1mm\", \"0.15mm\"]\nfractions = [0.75, 0.25]");
  const granite::engine::Setup l = read_case_text(listed, "t.toml");
  ASSERT_EQ(l.particles.size(), 20u);
  EXPECT_EQ(std::count_if(l.particles.begin(), l.particles.end(), [](const auto& p) { return p.radius == 1e-4; }), 15);
  EXPECT_EQ(std::count_if(l.particles.begin(), l.particles.end(), [](const auto& p) { return p.radius == 1.5e-4; }), 5);

  // A bad key anywhere is reported without waiting for the packing, however large.
  std::string big = head;
  big.replace(big.find("count = 20"), 10, "count = 1000000");
  const auto started = std::chrono::steady_clock::now();
  EXPECT_THAT(error_of(big + "[[stage]]\nsteps = 10\n[output]\ninterval = 0\n"),
              HasSubstr("key 'output.interval': expected an integer > 0"));
  EXPECT_THAT(error_of(big + "[[stage]]\nstress_reached = true\nsteps = 10\n"),
              HasSubstr("key 'stage[0].stress_reached': needs a stress-path control"));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), 1.0);
}

TEST(CaseFile, StageControlsReadIntoStressPaths) {
  using granite::control::ComponentTarget;
  using Kind = granite::control::StressPath::Kind;
  const std::string text = std::string(materials_and_law) + R"(
[packing]
kind = "fcc"
cubes = [1, 1, 1]
radius = "0.1mm"
overlap = "1e-7m"

[[stage]]
name = "isotropic"
control = { kind = "isotropic", mean_stress = "5kgf/cm2" }
stress_reached = true

[[stage]]
name = "shear"
strain = { component = "xx", value = "0.2%" }
[stage.control]
kind = "lode-shear"
mean_stress = "0.5MPa"
lode = -0.5
axial_strain_rate = "6.8/s"
max_strain_rate = "68 1/s"
relaxation_steps = 20
stress_tolerance = "0.1%"

[[stage]]
name = "mixed"
steps = 100
stress_reached = true
unbalanced_force = 1e-3
[stage.control]
kind = "mixed"
xx = { stress = "5kgf/cm2" }
yy = { strain_rate = "-0.5/s" }
xy = { stress = 0 }
)";
  const granite::engine::Setup s = read_case_text(text, "t.toml");
  ASSERT_EQ(s.stages.size(), 3u);

  const auto& iso = s.stages[0];
  ASSERT_TRUE(iso.control.has_value());
  EXPECT_EQ(iso.control->kind, Kind::isotropic);
  EXPECT_DOUBLE_EQ(iso.control->mean_stress, 490332.5);
  EXPECT_EQ(iso.control->max_strain_rate, 0.0);  // defaults
  EXPECT_EQ(iso.control->relaxation_steps, 100.0);
  EXPECT_EQ(iso.control->stress_tolerance, 1e-4);
  EXPECT_TRUE(iso.end.stress_reached);  // the only end condition
  EXPECT_FALSE(iso.end.steps.has_value());
  EXPECT_FALSE(iso.velocity_gradient.has_value());

  const auto& shear = s.stages[1];
  ASSERT_TRUE(shear.control.has_value());
  EXPECT_EQ(shear.control->kind, Kind::lode_shear);
  EXPECT_DOUBLE_EQ(shear.control->mean_stress, 5e5);
  EXPECT_EQ(shear.control->lode, -0.5);
  EXPECT_DOUBLE_EQ(shear.control->axial_strain_rate, 6.8);
  EXPECT_DOUBLE_EQ(shear.control->max_strain_rate, 68.0);
  EXPECT_EQ(shear.control->relaxation_steps, 20.0);
  EXPECT_DOUBLE_EQ(shear.control->stress_tolerance, 1e-3);
  EXPECT_FALSE(shear.end.stress_reached);
  ASSERT_TRUE(shear.end.strain.has_value());
  EXPECT_DOUBLE_EQ(shear.end.strain->value, 0.002);

  const auto& mixed = s.stages[2];
  ASSERT_TRUE(mixed.control.has_value());
  EXPECT_EQ(mixed.control->kind, Kind::mixed);
  EXPECT_EQ(mixed.control->mean_stress, 0.0);  // optional for mixed
  const auto& c = mixed.control->components;
  EXPECT_EQ(c[0].kind, ComponentTarget::stress);
  EXPECT_DOUBLE_EQ(c[0].value, 490332.5);
  EXPECT_EQ(c[1].kind, ComponentTarget::strain_rate);
  EXPECT_EQ(c[1].value, -0.5);
  EXPECT_EQ(c[2].kind, ComponentTarget::strain_rate);  // a normal one not given: strain rate 0
  EXPECT_EQ(c[2].value, 0.0);
  for (int k : {4, 5}) {
    EXPECT_EQ(c[k].kind, ComponentTarget::stress) << k;  // a shear one not given: zero stress
    EXPECT_EQ(c[k].value, 0.0) << k;
  }
  EXPECT_EQ(c[3].kind, ComponentTarget::stress);
  EXPECT_EQ(c[3].value, 0.0);
  EXPECT_TRUE(mixed.end.stress_reached);
  EXPECT_EQ(mixed.end.unbalanced_force, 1e-3);
}

TEST(CaseFile, ControlWorksOnAnExplicitPeriodicCell) {
  std::string text = minimal_case;
  text += "[cell]\nsize = [\"1mm\", \"1mm\", \"1mm\"]\n";
  text.replace(text.find("steps = 10"), 10,
               "steps = 10\ncontrol = { kind = \"isotropic\", mean_stress = 1e5, max_strain_rate = 1 }");
  const granite::engine::Setup s = read_case_text(text, "t.toml");
  ASSERT_TRUE(s.stages[0].control.has_value());
  EXPECT_EQ(s.stages[0].control->max_strain_rate, 1.0);
  // Without the cell: an error naming the control.
  text.replace(text.find("[cell]\n"), 7, "[cell]\nperiodic = false\n");
  EXPECT_THAT(error_of(text), HasSubstr("key 'stage[0].control': a stress-path control needs a periodic cell"));
}

TEST(CaseFile, DocumentedGeneratorAndControlExamplesRead) {
  // Every ```toml block after an "<!-- example" marker in docs/case-file.md is a valid case.
  const std::string text = case_file_doc();
  ASSERT_FALSE(text.empty()) << "docs/case-file.md";
  std::size_t count = 0, fcc = 0, controls = 0;
  for (std::size_t marker = text.find("<!-- example"); marker != std::string::npos;
       marker = text.find("<!-- example", marker + 1)) {
    const std::size_t open = text.find("```toml\n", marker);
    ASSERT_NE(open, std::string::npos);
    const std::size_t end = text.find("```", open + 8);
    ASSERT_NE(end, std::string::npos);
    SCOPED_TRACE(text.substr(marker, text.find('\n', marker) - marker));
    const std::string block = text.substr(open + 8, end - open - 8);
    const granite::engine::Setup s = read_case_text(block, "docs/case-file.md");
    ++count;
    if (block.find("kind = \"fcc\"") != std::string::npos) ++fcc;
    for (const auto& stage : s.stages) controls += stage.control.has_value() ? 1 : 0;
  }
  EXPECT_GE(count, 3u);
  EXPECT_GE(fcc, 1u);
  EXPECT_GE(controls, 3u);
}

// ---------------------------------------------------------------------------------------------
// The corpus: tests/data/malformed/NN-name.toml, each saying in its first two lines what the
// message must contain and which line it must name.

struct Expectation {
  std::string expect;
  int line = 0;
};

Expectation expectation_of(const fs::path& file) {
  std::ifstream in(file);
  std::string first, second;
  std::getline(in, first);
  std::getline(in, second);
  const std::string expect_tag = "# expect: ", line_tag = "# line: ";
  Expectation e;
  if (first.starts_with(expect_tag)) e.expect = first.substr(expect_tag.size());
  if (second.starts_with(line_tag)) e.line = std::stoi(second.substr(line_tag.size()));
  return e;
}

std::vector<fs::path> corpus() {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(fs::path(GRANITE_SOURCE_DIR) / "tests/data/malformed"))
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(CaseFileCorpus, HasAtLeastFiftyNamedFiles) {
  const std::vector<fs::path> files = corpus();
  EXPECT_GE(files.size(), 140u);
  for (const fs::path& f : files) {
    EXPECT_THAT(f.filename().string(), ::testing::MatchesRegex("[0-9][0-9][0-9]?-[a-z0-9-]+\\.toml"));
    const Expectation e = expectation_of(f);
    EXPECT_FALSE(e.expect.empty()) << f << " has no '# expect:' first line";
    EXPECT_GE(e.line, 1) << f << " has no '# line:' second line";
  }
}

TEST(CaseFileCorpus, EveryFileFailsWhereAndHowItSays) {
  for (const fs::path& f : corpus()) {
    SCOPED_TRACE(f.filename().string());
    const Expectation e = expectation_of(f);
    try {
      read_case_file(f);
      ADD_FAILURE() << f << " was read without an error";
    } catch (const CaseError& error) {
      const std::string message = error.what();
      EXPECT_THAT(message, StartsWith(f.string() + ":" + std::to_string(e.line) + ": "));
      EXPECT_THAT(message, HasSubstr(e.expect));
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  }
}

TEST(CaseFileCorpus, EveryFileIsAValidCaseOnceFixed) {
  // The corpus is made of small edits to one valid case; that case itself must read, so each file fails
  // for its own reason only.
  const std::string base = R"(name = "corpus"

[[material]]
name = "rock"
young = "4.9e10Pa"
poisson = 0.2
density = "2650kg/m3"
friction = 0.466

[law]
name = "hertz-mindlin"
restitution = 0.5

[[particle]]
position = [0, 0, "1mm"]
radius = "1e-4m"

[[particle]]
position = [0, 0, "2mm"]
radius = "1e-4m"

[[wall]]
name = "floor"
point = [0, 0, 0]
normal = [0, 0, 1]

[[stage]]
name = "impact"
duration = "1e-5s"
)";
  EXPECT_EQ(error_of(base), "");
  // The packing and control files edit these instead.
  const std::string head = base.substr(0, base.find("\n[[particle]]"));
  const std::string fcc = head + R"(
[packing]
kind = "fcc"
cubes = [1, 1, 1]
radius = "1e-4m"
overlap = "1e-7m"
)";
  EXPECT_EQ(error_of(fcc + "\n[[stage]]\nname = \"compress\"\nsteps = 100\n"), "");
  EXPECT_EQ(error_of(head + R"(
[packing]
kind = "random"
count = 20
min_radius = "0.8e-4m"
max_radius = "1.2e-4m"
seed = 3
solid_fraction = 0.5

[[stage]]
name = "compress"
steps = 100
)"),
            "");
  EXPECT_EQ(error_of(fcc + R"(
[[stage]]
name = "isotropic"
stress_reached = true
steps = 1000
control = { kind = "isotropic", mean_stress = "5kgf/cm2" }

[[stage]]
name = "shear"
strain = { component = "xx", value = 0.001 }

[stage.control]
kind = "lode-shear"
mean_stress = "5kgf/cm2"
lode = -0.5
axial_strain_rate = "6.8/s"
max_strain_rate = 68
)"),
            "");
  EXPECT_EQ(error_of(fcc + R"(
[[stage]]
name = "mixed"
steps = 100

[stage.control]
kind = "mixed"
xx = { stress = "5kgf/cm2" }
yy = { stress = "5kgf/cm2" }
zz = { strain_rate = "1/s" }
)"),
            "");
}

}  // namespace

// [law.rolling] and [law.twisting]: read with units, refused with their key and line when wrong.
TEST(CaseFile, RollingAndTwistingResistanceTables) {
  const std::string law = std::string(minimal_case).substr(0, std::string(minimal_case).find("[[particle]]"));
  const std::string rest = std::string(minimal_case).substr(std::string(minimal_case).find("[[particle]]"));
  const granite::engine::Setup s = read_case_text(law + R"([law.rolling]
friction = 0.1
stiffness = "2 kgf*cm/rad"
damping = 0.3
[law.twisting]
model = "constant-torque"
friction = 0.05
)" + rest,
                                                  "t.toml");
  const auto& r = s.law.resistance();
  EXPECT_TRUE(r.rolling.on() && r.twisting.on());
  EXPECT_EQ(r.rolling.model, granite::contact::ResistanceModel::epsd);
  EXPECT_NEAR(r.rolling.stiffness, 2 * 9.80665 * 0.01, 1e-15);
  EXPECT_EQ(r.rolling.damping, 0.3);
  EXPECT_EQ(r.twisting.model, granite::contact::ResistanceModel::constant_torque);
  EXPECT_EQ(r.twisting.friction, 0.05);
  EXPECT_FALSE(read_case_text(minimal_case, "t.toml").law.resistance().on());

  EXPECT_THAT(error_of(law + "[law.rolling]\nmodel = \"epsd\"\n" + rest), HasSubstr("t.toml:10: key 'law.rolling.friction': missing"));
  EXPECT_THAT(error_of(law + "[law.rolling]\nmodel = \"constant-torque\"\nfriction = 0.1\nstiffness = 1\n" + rest),
              HasSubstr("t.toml:13: key 'law.rolling.stiffness': applies to model \"epsd\" only"));
  EXPECT_THAT(error_of(law + "[law.twisting]\nfriction = 0.1\nfrction = 0.2\n" + rest),
              HasSubstr("t.toml:12: unknown key 'law.twisting.frction'"));
  EXPECT_THAT(error_of(law + "[law.rolling]\nfriction = 0.1\nstiffness = \"3 N\"\n" + rest), HasSubstr("key 'law.rolling.stiffness'"));
  EXPECT_THAT(error_of(law + "[law.rolling]\nmodel = \"cdt\"\nfriction = 0.1\n" + rest),
              HasSubstr("key 'law.rolling.model': unknown model \"cdt\""));
  EXPECT_THAT(error_of(law + "rolling = 0.1\n" + rest), HasSubstr("key 'law.rolling': expected a table"));
}
