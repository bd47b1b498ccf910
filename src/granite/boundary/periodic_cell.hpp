#pragma once
// The periodic deformable cell: edge vectors are the columns of H, deformed by a velocity
// gradient L as dH/dt = L H. Particles carry velocities relative to the homogeneous flow L x,
// so the relative velocity of a pair across the boundary gains the affine part -L (branch).
// The cell's geometry at one instant (CellGeometry) is the one place for the periodic-image
// arithmetic: the shift of an image, fractional coordinates, wrapping, the minimum image.
// A cell may be periodic along some of its axes only (a layer between walls): it is then an
// orthogonal box whose non-periodic edges lie along their axes, no image is taken along them, and
// L does not stretch them (the walls bound those directions; the case reader checks all three).
#include <array>
#include <cmath>

#include "granite/core/mat3.hpp"

namespace granite::boundary {

// The shift H n of periodic image n = (n1, n2, n3), m. H zero (no cell) shifts by exact zeros,
// which lets the contact pass use one expression with and without a cell.
[[gnu::always_inline]] inline Vec3 image_shift(const Mat3& edges, int n1, int n2, int n3) {
  return edges * Vec3{double(n1), double(n2), double(n3)};
}

using Axes = std::array<bool, 3>;
inline constexpr Axes all_axes{true, true, true};

// The cell's geometry for the edges it has now (the inverse computed once).
class CellGeometry {
 public:
  explicit CellGeometry(const Mat3& edges, Axes periodic = all_axes) : h_(edges), inverse_(inverse(edges)), periodic_(periodic) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (i != j && h_(i, j) != 0.0) orthogonal_ = false;
  }
  Vec3 fractional(const Vec3& x) const { return inverse_ * x; }
  const Axes& periodic() const { return periodic_; }
  // The fractional coordinates split into the whole number of cells and the part in [0, 1); along
  // a non-periodic axis the whole number is 0 and the rest is the fractional coordinate itself.
  void split(const Vec3& x, std::array<int, 3>& whole, std::array<double, 3>& inside) const {
    const Vec3 s = fractional(x);
    const double f[3] = {s.x, s.y, s.z};
    for (int k = 0; k < 3; ++k) {
      const double w = periodic_[k] ? std::floor(f[k]) : 0.0;
      whole[k] = static_cast<int>(w);
      inside[k] = f[k] - w;
    }
  }
  // The image of x inside the cell (along the periodic axes).
  Vec3 wrap(const Vec3& x) const {
    const Vec3 s = fractional(x);
    return h_ * Vec3{s.x - cells(s.x, 0, false), s.y - cells(s.y, 1, false), s.z - cells(s.z, 2, false)};
  }
  // The shortest among the periodic images of a separation d (a skewed cell also tries the
  // neighbouring images of the rounded one).
  Vec3 minimum_image(const Vec3& d) const {
    Vec3 s = fractional(d);
    s = {s.x - cells(s.x, 0, true), s.y - cells(s.y, 1, true), s.z - cells(s.z, 2, true)};
    Vec3 best = h_ * s;
    if (orthogonal_) return best;
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int c = -1; c <= 1; ++c) {
          const Vec3 candidate = h_ * (s + Vec3{double(a), double(b), double(c)});
          if (dot(candidate, candidate) < dot(best, best)) best = candidate;
        }
    return best;
  }

 private:
  // The whole cells in fractional coordinate s along axis k: the nearest or the lower; none along
  // a non-periodic axis.
  double cells(double s, int k, bool nearest) const {
    if (!periodic_[k]) return 0.0;
    return nearest ? std::round(s) : std::floor(s);
  }
  Mat3 h_, inverse_;
  Axes periodic_;
  bool orthogonal_ = true;
};

struct PeriodicCell {
  Mat3 edges = Mat3::identity();  // H, m
  Mat3 reference = Mat3::identity();  // H at the start of the run, for strains
  Mat3 velocity_gradient;         // L, 1/s, of the next step
  // The L of the last step: the motion that brought the particles to where they are. A contact's
  // tangential displacement over a step is the particles' relative motion in the step that just
  // ended (the fluctuating velocities of the leapfrog are that step's too); L, which a servo resets
  // after every step, is the next step's.
  Mat3 last_velocity_gradient;
  Axes periodic = all_axes;  // the axes along which the cell repeats

  bool fully_periodic() const { return periodic[0] && periodic[1] && periodic[2]; }

  double volume() const { return std::abs(determinant(edges)); }
  // Width of the cell across its face k (the distance between the two faces), m.
  double width(int k) const {
    const Vec3 a = edges.column((k + 1) % 3), b = edges.column((k + 2) % 3);
    return volume() / norm(cross(a, b));
  }
  // Deformation gradient from the reference cell, F = H H0^-1.
  Mat3 deformation() const { return edges * inverse(reference); }
  // First-order update, consistent with x += L x dt for the particles (fractional coordinates
  // of a particle with no fluctuating motion stay exactly fixed).
  void advance(double dt) {
    edges += velocity_gradient * edges * dt;
    last_velocity_gradient = velocity_gradient;
  }
  CellGeometry geometry() const { return CellGeometry(edges, periodic); }
  // The velocity of the homogeneous flow at x, L x, m/s.
  Vec3 affine_velocity(const Vec3& x) const { return velocity_gradient * x; }
};

}  // namespace granite::boundary
