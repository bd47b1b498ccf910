#pragma once
// The particle store: one contiguous array per quantity (structure of arrays), so the hot loops
// stream only what they use. Vector quantities are arrays of 3-vectors (as LAMMPS' x[i][3]): the
// contact pass reads a neighbour's position, velocity and spin from three cache lines, not nine. Velocities are measured relative to the periodic
// cell's homogeneous flow (v' = v - L x); without a cell L = 0 and they are plain velocities.
// Positions are never wrapped into the periodic cell during a run (the neighbour search and the
// output do it on the fly), so a contact's periodic image is a constant of the contact and the
// run is bit-identical whatever the neighbour-list rebuild interval. The engine re-sorts the
// store along a space-filling curve every so often, so neighbours sit near each other in memory;
// `id` is each particle's index in the case (its name in every output).
#include <cstdint>
#include <vector>

#include "granite/core/vec3.hpp"

namespace granite::engine {

// Reorders one per-particle array: new index k holds the value at old index order[k].
template <class T>
void apply_order(std::vector<T>& values, const std::vector<std::uint32_t>& order) {
  std::vector<T> moved(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) moved[k] = values[order[k]];
  values.swap(moved);
}

struct ParticleStore {
  std::vector<Vec3> x;         // position, m
  std::vector<Vec3> v;         // velocity relative to the cell's homogeneous flow, m/s
  std::vector<Vec3> w;         // angular velocity, rad/s
  std::vector<Vec3> f;         // force, N
  std::vector<Vec3> t;         // torque, N m
  std::vector<double> radius;  // m
  std::vector<double> mass;    // kg (after mass scaling)
  std::vector<std::uint32_t> material;
  std::vector<std::uint32_t> id;  // index in the case, fixed for the run

  std::size_t size() const { return x.size(); }
  void reserve(std::size_t n) {
    x.reserve(n), v.reserve(n), w.reserve(n), f.reserve(n), t.reserve(n);
    radius.reserve(n), mass.reserve(n), material.reserve(n), id.reserve(n);
  }

  void add(const Vec3& position, const Vec3& velocity, const Vec3& spin, double r, double m, std::uint32_t mat) {
    x.push_back(position), v.push_back(velocity), w.push_back(spin), f.emplace_back(), t.emplace_back();
    radius.push_back(r);
    mass.push_back(m);
    material.push_back(mat);
    id.push_back(static_cast<std::uint32_t>(id.size()));
  }

  // Reorders the store: new index k holds the particle at old index order[k].
  void permute(const std::vector<std::uint32_t>& order) {
    apply_order(x, order), apply_order(v, order), apply_order(w, order), apply_order(f, order), apply_order(t, order);
    apply_order(radius, order), apply_order(mass, order), apply_order(material, order), apply_order(id, order);
  }

  // Checkpoints: every per-particle array in a fixed order.
  template <class Writer>
  void save(Writer& out) const {
    out.put(x), out.put(v), out.put(w), out.put(f), out.put(t), out.put(radius), out.put(mass), out.put(material), out.put(id);
  }
  template <class Reader>
  void load(Reader& in) {
    in.get(x), in.get(v), in.get(w), in.get(f), in.get(t), in.get(radius), in.get(mass), in.get(material), in.get(id);
  }
  bool consistent() const {
    const std::size_t n = x.size();
    return v.size() == n && w.size() == n && f.size() == n && t.size() == n && radius.size() == n && mass.size() == n &&
           material.size() == n && id.size() == n;
  }

  // kg m2: a solid sphere's 2/5 m r^2, from the mass after scaling (computed, not stored: it
  // follows the radius when a packing grows the spheres).
  double inertia(std::size_t i) const { return 0.4 * mass[i] * radius[i] * radius[i]; }
  Vec3 position(std::size_t i) const { return x[i]; }
  Vec3 velocity(std::size_t i) const { return v[i]; }
  Vec3 spin(std::size_t i) const { return w[i]; }
  Vec3 force(std::size_t i) const { return f[i]; }
  Vec3 torque(std::size_t i) const { return t[i]; }
  void set_position(std::size_t i, const Vec3& p) { x[i] = p; }
  void set_velocity(std::size_t i, const Vec3& u) { v[i] = u; }
  void set_spin(std::size_t i, const Vec3& u) { w[i] = u; }
};

}  // namespace granite::engine
