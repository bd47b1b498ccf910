#pragma once
// A plain 3-vector: positions, velocities, spins, forces and torques (the particle store's records
// hold them as Vec3, engine/particles.hpp), and the value type passed to and from contact laws.
#include <cmath>

namespace granite {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;

  constexpr Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  constexpr Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
  constexpr Vec3& operator*=(double s) { x *= s; y *= s; z *= s; return *this; }
  friend constexpr Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
  friend constexpr Vec3 operator-(Vec3 a, const Vec3& b) { return a -= b; }
  friend constexpr Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
  friend constexpr Vec3 operator*(Vec3 a, double s) { return a *= s; }
  friend constexpr Vec3 operator*(double s, Vec3 a) { return a *= s; }
  friend constexpr Vec3 operator/(const Vec3& a, double s) { return {a.x / s, a.y / s, a.z / s}; }
  friend constexpr bool operator==(const Vec3&, const Vec3&) = default;
};

constexpr double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
// a or b, component by component: GCC's vectoriser if-converts this where a choice between whole
// structs can defeat it (the contact pass).
constexpr Vec3 select(bool c, const Vec3& a, const Vec3& b) { return {c ? a.x : b.x, c ? a.y : b.y, c ? a.z : b.z}; }

// Rodrigues' rotation of v about the unit axis k by angle theta (rad). Contacts turn by tiny
// angles each step; below 1e-3 rad the series sin = t - t^3/6, 1 - cos = t^2/2 - t^4/24 rotate v
// to double precision (the next terms, t^5/120 and t^6/720 < 1e-17, move it by less than half an
// ulp of |v|) and are much cheaper than sincos.
inline constexpr double small_rotation_limit = 1e-6;  // theta^2 below which the series is exact
inline bool is_small_rotation(double theta) { return theta * theta < small_rotation_limit; }

inline Vec3 rotate_about_axis(const Vec3& v, const Vec3& k, double s, double one_minus_c) {
  return v * (1.0 - one_minus_c) + cross(k, v) * s + k * (dot(k, v) * one_minus_c);
}
// The series alone, for |theta| below 1e-3 rad: no branch and no call, so it vectorises
// (multiplications by 1/6 and 1/24, not divisions: the vectorised contact pass is bound by its
// divisions and square roots).
inline Vec3 rotate_about_small(const Vec3& v, const Vec3& k, double theta) {
  const double t2 = theta * theta;
  return rotate_about_axis(v, k, theta * (1.0 - t2 * (1.0 / 6.0)), t2 * (0.5 - t2 * (1.0 / 24.0)));
}
inline Vec3 rotate_about(const Vec3& v, const Vec3& k, double theta) {
  return is_small_rotation(theta) ? rotate_about_small(v, k, theta) : rotate_about_axis(v, k, std::sin(theta), 1.0 - std::cos(theta));
}

}  // namespace granite
