#pragma once
// What bounds the domain along x, y and z: the periodic cell, or two planar walls normal to the
// axis (one facing +e_k, the low wall, one facing -e_k, the high wall), or nothing. The case
// reader checks a case's combination with it, the world takes the domain's extents, volume and
// strains from it, and a wall servo its areas and the sample's length.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "granite/core/vec3.hpp"

namespace granite::engine {

struct AxisBounds {
  bool periodic = false;
  std::optional<std::size_t> low, high;  // the walls bounding a non-periodic axis, when exactly one faces each way
  bool walled() const { return !periodic && low && high; }
  bool bounded() const { return periodic || walled(); }
};
using DomainBounds = std::array<AxisBounds, 3>;

// The axis k a unit normal lies along (+-e_k exactly), or -1.
inline int normal_axis(const Vec3& n) {
  const double c[3] = {n.x, n.y, n.z};
  for (int k = 0; k < 3; ++k)
    if (std::abs(c[k]) == 1.0 && c[(k + 1) % 3] == 0.0 && c[(k + 2) % 3] == 0.0) return k;
  return -1;
}

inline double axis_component(const Vec3& v, int k) { return k == 0 ? v.x : k == 1 ? v.y : v.z; }

// The axes as a case names them: "xy" for x and y.
inline std::string axis_letters(const std::array<bool, 3>& axes) {
  std::string out;
  for (int k = 0; k < 3; ++k)
    if (axes[k]) out += "xyz"[k];
  return out;
}

// `periodic`: the cell's periodic axes (all false without a cell); `normals`: the walls' unit normals.
inline DomainBounds domain_bounds(const std::array<bool, 3>& periodic, const std::vector<Vec3>& normals) {
  DomainBounds b;
  std::array<int, 3> lows{}, highs{};
  for (int k = 0; k < 3; ++k) b[k].periodic = periodic[k];
  for (std::size_t w = 0; w < normals.size(); ++w) {
    const int k = normal_axis(normals[w]);
    if (k < 0 || periodic[k]) continue;
    if (axis_component(normals[w], k) > 0.0) {
      ++lows[k], b[k].low = w;
    } else {
      ++highs[k], b[k].high = w;
    }
  }
  for (int k = 0; k < 3; ++k) {
    if (lows[k] != 1) b[k].low.reset();
    if (highs[k] != 1) b[k].high.reset();
  }
  return b;
}

}  // namespace granite::engine
