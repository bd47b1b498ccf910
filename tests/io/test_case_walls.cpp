// The case file's walls with a periodic cell, rough walls, wall servos and the gas packing: what
// it reads, and every combination it refuses, with its file, line and key (docs/case-file.md,
// "[cell]", "[[wall]]", "wall_servo").
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "granite/io/case_file.hpp"
#include "support/case_text.hpp"

using granite::io::CaseError;
using granite::io::read_case_text;
using ::testing::HasSubstr;

namespace {

const std::string layer = granite_test::paper_rock_hertz_mindlin + R"(
[cell]
size = ["1mm", "1mm", "2mm"]
periodic_axes = "xy"
[packing]
kind = "gas"
count = 20
min_radius = "0.08mm"
max_radius = "0.1mm"
[[wall]]
name = "bottom"
point = [0, 0, 0]
normal = [0, 0, 1]
[[wall]]
name = "top"
point = [0, 0, "2mm"]
normal = [0, 0, -1]
)";
const std::string shear = R"(
[[stage]]
steps = 10
wall_velocity = { top = ["1mm/s", 0, 0] }
[stage.wall_servo]
stress = { top = "100kPa" }
)";

std::string error_of(const std::string& text) {
  try {
    read_case_text(text, "t.toml");
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

// The text with `from` replaced by `to` (once; it must be there).
std::string with(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST(CaseWalls, ALayerBetweenWallsIsReadWithItsServoAndGas) {
  const granite::engine::Setup s = read_case_text(layer + shear, "t.toml");
  EXPECT_EQ(s.cell.axes, (std::array<bool, 3>{true, true, false}));
  ASSERT_EQ(s.particles.size(), 20u);
  ASSERT_TRUE(s.stages[0].wall_servo);
  ASSERT_EQ(s.stages[0].wall_servo->walls.size(), 1u);
  EXPECT_EQ(s.stages[0].wall_servo->walls[0].wall, 1u);
  EXPECT_DOUBLE_EQ(s.stages[0].wall_servo->walls[0].stress, 1e5);
  EXPECT_DOUBLE_EQ(s.stages[0].wall_servo->relaxation_steps, 100.0);
  for (const auto& p : s.particles) EXPECT_GE(p.position.z, p.radius);
}

TEST(CaseWalls, AWallAcrossAPeriodicAxisIsRefused) {
  EXPECT_THAT(error_of(with(layer, "normal = [0, 0, -1]", "normal = [1, 0, 0]") + shear),
              HasSubstr("t.toml:25: key 'wall[1].normal': the cell is periodic along x, so a wall normal to it would be "
                        "walled and periodic in the same direction"));
  EXPECT_THAT(error_of(with(layer, "normal = [0, 0, -1]", "normal = [0, 1, -1]") + shear),
              HasSubstr("t.toml:25: key 'wall[1].normal': the cell is periodic along xy: a wall must be normal to a "
                        "non-periodic axis (z)"));
  // Periodic along x, y and z: no wall at all.
  EXPECT_THAT(error_of(with(layer, "periodic_axes = \"xy\"", "periodic_axes = \"xyz\"") + shear),
              HasSubstr("t.toml:18: key 'wall[0]': the cell is periodic along x, y and z, so a wall would be walled and "
                        "periodic in the same direction"));
}

TEST(CaseWalls, AWallInsideTheParticlesAtTheStartIsRefused) {
  EXPECT_THAT(error_of(with(layer, "point = [0, 0, \"2mm\"]", "point = [0, 0, \"1mm\"]") + shear),
              HasSubstr("t.toml:24: key 'wall[1].point': wall 'top' cuts into the gas"));
  // A rough wall's glued layer counts: its plane must lie a glued diameter behind the box's face.
  EXPECT_THAT(error_of(with(layer, "normal = [0, 0, -1]\n", "normal = [0, 0, -1]\nglued_radius = \"0.1mm\"\n") + shear),
              HasSubstr("key 'wall[1].point': wall 'top' cuts into the gas"));
  EXPECT_EQ(error_of(with(layer, "point = [0, 0, \"2mm\"]\nnormal = [0, 0, -1]\n",
                          "point = [0, 0, \"2.2mm\"]\nnormal = [0, 0, -1]\nglued_radius = \"0.1mm\"\n") +
                     shear),
            "");
  // Explicit particles: the same check, at the particle's position.
  const std::string explicit_case = granite_test::paper_rock_hertz_mindlin + R"(
[[particle]]
position = [0, 0, "0.15mm"]
radius = "0.1mm"
[[wall]]
name = "floor"
point = [0, 0, 0]
normal = [0, 0, 1]
glued_radius = "0.1mm"
[cell]
size = ["1mm", "1mm", "1mm"]
periodic_axes = "xy"
[[stage]]
steps = 1
)";
  EXPECT_THAT(error_of(explicit_case), HasSubstr("t.toml:11: particle[0] overlaps or lies behind wall 'floor': its centre is "
                                                 "0.00015 m from the plane, less than its radius 0.0001 m plus the glued "
                                                 "layer's 0.0002 m"));
}

TEST(CaseWalls, BadCellsAndRoughWallsAreRefused) {
  EXPECT_THAT(error_of(with(layer, "periodic_axes = \"xy\"", "periodic_axes = \"xx\"") + shear),
              HasSubstr("t.toml:12: key 'cell.periodic_axes': expected some of the letters x, y, z, each once"));
  EXPECT_THAT(error_of(with(layer, "size = [\"1mm\", \"1mm\", \"2mm\"]", "edges = [[1, 0, 0], [0, 1, 0], [0, 0, 2]]") + shear),
              HasSubstr("t.toml:11: key 'cell.edges': a cell periodic along some axes only is an orthogonal box"));
  EXPECT_THAT(error_of(with(layer, "periodic_axes = \"xy\"",
                            "periodic_axes = \"xy\"\nvelocity_gradient = [[0, 0, 1], [0, 0, 0], "
                            "[0, 0, 0]]") +
                       shear),
              HasSubstr("t.toml:13: key 'cell.velocity_gradient': L[0][2] = 1.0 moves the cell along z, which is not periodic"));
  // A rough wall needs its plane periodic: here the cell repeats along x only.
  const std::string rough = with(with(layer, "periodic_axes = \"xy\"", "periodic_axes = \"x\""), "normal = [0, 0, -1]\n",
                                 "normal = [0, 0, -1]\nglued_radius = \"0.1mm\"\n");
  EXPECT_THAT(error_of(rough + shear), HasSubstr("t.toml:26: key 'wall[1].glued_radius': a rough wall fills its plane"));
  // A gas needs its box.
  EXPECT_THAT(error_of(with(layer, "[cell]\nsize = [\"1mm\", \"1mm\", \"2mm\"]\nperiodic_axes = \"xy\"\n", "") + shear),
              HasSubstr("key 'packing': a gas fills the box that [cell] gives"));
}

TEST(CaseWalls, BadServosAreRefused) {
  EXPECT_THAT(error_of(layer + with(shear, "stress = { top = \"100kPa\" }", "stress = { roof = \"100kPa\" }")),
              HasSubstr("t.toml:31: key 'stage[0].wall_servo.stress.roof': unknown wall \"roof\""));
  EXPECT_THAT(
      error_of(layer + with(shear, "wall_velocity = { top = [\"1mm/s\", 0, 0] }", "wall_velocity = { top = [0, 0, \"1mm/s\"] }")),
      HasSubstr("key 'stage[0].wall_velocity': wall 'top' is servoed in this stage, so its velocity along its "
                "normal is the servo's"));
  EXPECT_THAT(error_of(layer + shear + "[stage.control]\nkind = \"isotropic\"\nmean_stress = \"1kPa\"\n"),
              HasSubstr("a stress-path control servoes the cell, which is periodic along xy only"));
  EXPECT_THAT(error_of(layer + with(shear, "stress = { top = \"100kPa\" }", "stress = { top = \"-100kPa\" }")),
              HasSubstr("key 'stage[0].wall_servo.stress.top': expected a pressure > 0"));
  // Without a top wall, the bottom one bounds nothing: no length, no servo.
  const std::string open = with(layer, "[[wall]]\nname = \"top\"\npoint = [0, 0, \"2mm\"]\nnormal = [0, 0, -1]\n", "");
  EXPECT_THAT(error_of(open + "[[stage]]\nsteps = 1\n[stage.wall_servo]\nstress = { bottom = \"1kPa\" }\n"),
              HasSubstr("key 'stage[0].wall_servo.stress.bottom': wall 'bottom' cannot be servoed"));
  // A strain across a walled axis is the walls' gap; along an open one there is none.
  EXPECT_EQ(error_of(layer + "[[stage]]\nstrain = { component = \"zz\", change = 0.01 }\n"
                             "wall_velocity = { top = [0, 0, \"-1mm/s\"] }\n"),
            "");
  EXPECT_THAT(error_of(open + "[[stage]]\nstrain = { component = \"zz\", change = 0.01 }\n"),
              HasSubstr("key 'stage[0].strain': zz needs a cell periodic along that axis or, for a normal strain, two walls"));
}
