#pragma once
// What a number measures, and the interval it must lie in: shared by the unit parser
// (io/units.hpp), the case reader and the parameter schemas the contact laws declare
// (contact/law_schema.hpp), so that a law says once what its parameters are.
#include <limits>
#include <string_view>

namespace granite {

enum class Quantity {
  dimensionless,
  length,
  force,
  pressure,
  stiffness,  // N/m
  density,
  time,
  velocity,
  rate,  // 1/s
  angle,
  mass,
  energy,
  acceleration,  // m/s2
  rotational_stiffness  // N m/rad
};

struct Range {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  std::string_view text;  // "in (0, 1]", "> 0"; empty = any finite value

  constexpr bool contains(double x) const {
    const bool above = lo_open ? x > lo : x >= lo;
    const bool below = hi_open ? x < hi : x <= hi;
    return above && below;
  }
};

inline constexpr Range any_value{};
inline constexpr Range positive{0.0, std::numeric_limits<double>::infinity(), true, false, "> 0"};
inline constexpr Range non_negative{0.0, std::numeric_limits<double>::infinity(), false, false, ">= 0"};
inline constexpr Range unit_interval{0.0, 1.0, false, false, "in [0, 1]"};
inline constexpr Range unit_interval_closed_open{0.0, 1.0, false, true, "in [0, 1)"};

}  // namespace granite
