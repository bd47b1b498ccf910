// What the reader makes of a stage's control and end, beyond the checks of the malformed corpus: a
// mixed control's unlisted shear components hold zero stress, the servo then drives a shear stress
// back to zero, and a stress given as a bare number of a few pascals is read but warned about.
#include <gtest/gtest.h>

#include <string>

#include "granite/control/stress_path.hpp"
#include "granite/io/case_file.hpp"

using namespace granite;

namespace {

std::string case_with(const std::string& control) {
  return R"([[material]]
name = "rock"
young = "4.9e10Pa"
poisson = 0.2
density = "2650kg/m3"
friction = 0.466

[law]
name = "hertz-mindlin"

[[particle]]
position = [0, 0, 0]
radius = 1e-4

[cell]
periodic = true
size = ["1mm", "1mm", "1mm"]

[[stage]]
name = "triaxial"
steps = 10
)" + control;
}

}  // namespace

TEST(CaseControls, AMixedControlHoldsTheShearStressesAtZeroUnlessTold) {
  const engine::Setup s = io::read_case_text(case_with(R"([stage.control]
kind = "mixed"
xx = { strain_rate = "1/s" }
yy = { stress = "100kPa" }
zz = { stress = "200kPa" }
yz = { strain_rate = 0 }
)"),
                                             "triaxial.toml");
  const control::StressPath& path = *s.stages.at(0).control;
  using C = control::ComponentTarget;
  EXPECT_EQ(path.components[0].kind, C::strain_rate);
  EXPECT_EQ(path.components[1].kind, C::stress);
  EXPECT_EQ(path.components[2].value, 2e5);
  EXPECT_EQ(path.components[3].kind, C::stress);  // xy, not given
  EXPECT_EQ(path.components[3].value, 0.0);
  EXPECT_EQ(path.components[4].kind, C::strain_rate);  // yz, given
  EXPECT_EQ(path.components[5].kind, C::stress);       // xz, not given

  // A shear stress the packing builds up is servoed back: the shear rate opposes it.
  const control::CellServo servo(path);
  Mat3 stress;
  stress(0, 0) = 3e5, stress(1, 1) = 1e5, stress(2, 2) = 2e5;
  stress(0, 1) = stress(1, 0) = 1e4;
  Mat3 modulus;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) modulus(i, j) = 1e8;
  const Mat3 L = servo.velocity_gradient(stress, modulus, 1e-6);
  EXPECT_GT(L(0, 1), 0.0);  // compression positive: a positive shear stress is relaxed by stretching the xy shear
  EXPECT_EQ(L(0, 1), L(1, 0));
  EXPECT_EQ(L(1, 2), 0.0);  // yz follows its strain rate of 0
  EXPECT_EQ(L(0, 2), 0.0);  // xz: no shear stress to relax
}

TEST(CaseControls, AStressGivenAsABareNumberOfAFewPascalsIsWarnedAbout) {
  const engine::Setup bare = io::read_case_text(case_with(R"([stage.control]
kind = "isotropic"
mean_stress = 100
)"),
                                                "bare.toml");
  ASSERT_EQ(bare.warnings.size(), 1u);
  EXPECT_EQ(bare.warnings[0], "bare.toml:24: key 'stage[0].control.mean_stress': a bare number is in pascals: 100 Pa; write "
                              "\"100kPa\" or \"100MPa\" if that was meant");
  EXPECT_EQ(bare.stages.at(0).control->mean_stress, 100.0);  // read as given
  for (const std::string stated : {"mean_stress = \"100Pa\"", "mean_stress = \"100kPa\"", "mean_stress = 2e5"})
    EXPECT_TRUE(io::read_case_text(case_with("[stage.control]\nkind = \"isotropic\"\n" + stated + "\n"), "stated.toml").warnings.empty())
        << stated;
}
