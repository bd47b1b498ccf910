#pragma once
// Case-file text the tests share: the paper's rock (E = 5e5 kgf/cm2, nu = 0.2, 2650 kg/m3, a
// friction angle of 25 degrees) under the hertz-mindlin law with its defaults.
#include <string>

namespace granite_test {

inline const std::string paper_rock_hertz_mindlin = R"([[material]]
name = "rock"
young = "5e5kgf/cm2"
poisson = 0.2
density = "2650kg/m3"
friction_angle = 25
[law]
name = "hertz-mindlin"
)";

}  // namespace granite_test
