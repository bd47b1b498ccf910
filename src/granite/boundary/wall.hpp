#pragma once
// A rigid planar wall, fixed or moving with a prescribed velocity. A sphere touches it when its
// centre is closer than its radius to the plane; the contact uses the same laws as
// sphere-sphere contacts with the wall's reduced quantities (contact/pair.hpp).
#include <cstdint>
#include <string>

#include "granite/core/vec3.hpp"

namespace granite::boundary {

struct Wall {
  std::string name;
  Vec3 point;     // m
  Vec3 normal;    // unit, into the domain
  Vec3 velocity;  // m/s
  std::uint32_t material = 0;
  bool rigid = true;
  Vec3 force;     // N, the force the particles exert on the plane at the last step

  double distance(const Vec3& x) const { return dot(x - point, normal); }
  // The part of a velocity in the wall's plane (a servo sets the rest).
  Vec3 in_plane(const Vec3& v) const { return v - normal * dot(v, normal); }
};

}  // namespace granite::boundary
