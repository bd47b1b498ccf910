#pragma once
// The particle store: two arrays of records, one record per particle. `Body` holds what the
// contact pass reads of a particle, `Load` what it writes. The pass reaches a neighbour j at a
// scattered index: its position, velocity, spin, radius and mass then come from the two cache
// lines of one 96-byte record instead of five arrays' lines (faster at large N: bench/README.md,
// "The engine's constants"), and its force and torque from one or two. The hot loops still compute on
// structure-of-arrays data: the engine gathers a batch of pairs into lanes (engine.hpp).
// Velocities are measured relative to the periodic cell's homogeneous flow (v' = v - L x); without
// a cell L = 0 and they are plain velocities. Positions are never wrapped into the periodic cell
// during a run (the neighbour search and the output do it on the fly), so a contact's periodic
// image is a constant of the contact and the run is bit-identical whatever the neighbour-list
// rebuild interval. The engine re-sorts the store along a space-filling curve every so often, so
// neighbours sit near each other in memory; `id` is each particle's index in the case (its name in
// every output).
#include <cstdint>
#include <vector>

#include "granite/core/permute.hpp"
#include "granite/core/vec3.hpp"

namespace granite::engine {

// Reorders one per-particle array in place: new index k holds the value at old index order[k]
// (no second copy of the store's largest array at a re-sort).
template <class T>
void apply_order(std::vector<T>& values, std::vector<std::uint32_t> order) {
  permute_by_cycles(order, [&values](std::size_t c) { return values[c]; }, [&values](std::size_t c, const T& v) { values[c] = v; });
}

// The mass that stands for a fixed particle's infinite one, kg. Finite, so that the reduced mass
// of a contact, m_i m_j / (m_i + m_j), comes out as the other particle's mass (to the last bit
// for any real particle) and no product of masses overflows; the integrator never moves a
// particle of this mass by forces, and the energies leave it out.
inline constexpr double fixed_particle_mass = 1e150;

// 32-byte aligned, so that a record always spans exactly two cache lines.
struct alignas(32) Body {
  Vec3 x;                        // position, m
  double radius = 0.0;           // m
  Vec3 v;                        // velocity relative to the cell's homogeneous flow, m/s
  double mass = 0.0;             // kg (after mass scaling)
  Vec3 w;                        // angular velocity, rad/s
  std::uint32_t material = 0;
  std::uint32_t id = 0;          // index in the case, fixed for the run
};
static_assert(sizeof(Body) == 96);

struct Load {
  Vec3 f;  // force, N
  Vec3 t;  // torque, N m
};

struct ParticleStore {
  std::vector<Body> body;
  std::vector<Load> load;

  std::size_t size() const { return body.size(); }
  void reserve(std::size_t n) { body.reserve(n), load.reserve(n); }

  void add(const Vec3& position, const Vec3& velocity, const Vec3& spin, double r, double m, std::uint32_t mat) {
    index_.push_back(static_cast<std::uint32_t>(body.size()));
    body.push_back({position, r, velocity, m, spin, mat, static_cast<std::uint32_t>(body.size())});
    load.emplace_back();
  }

  // Reorders the store: new index k holds the particle at old index order[k].
  void permute(const std::vector<std::uint32_t>& order) {
    apply_order(body, order), apply_order(load, order);
    index_ids();
  }
  // Where the particle with this id (its index in the case) is now.
  std::uint32_t index_of(std::uint32_t id) const { return index_[id]; }

  // Checkpoints: the records as they are (no padding inside them).
  template <class Writer>
  void save(Writer& out) const {
    out.put(body), out.put(load);
  }
  template <class Reader>
  void restore(Reader& in) {
    in.get(body), in.get(load);
    index_ids();
  }
  bool consistent() const { return load.size() == body.size(); }
  // The ids are 0 .. n-1, each once (a checkpoint's store is checked for it).
  bool ids_valid() const {
    for (std::size_t k = 0; k < body.size(); ++k)
      if (body[k].id >= body.size() || index_[body[k].id] != k) return false;
    return true;
  }

  // kg m2: a solid sphere's 2/5 m r^2, from the mass after scaling (computed, not stored: it
  // follows the radius when a packing grows the spheres).
  double inertia(std::size_t i) const { return 0.4 * body[i].mass * body[i].radius * body[i].radius; }
  double radius(std::size_t i) const { return body[i].radius; }
  // A fixed particle has infinite mass: forces do not move it, it carries no kinetic energy.
  bool fixed(std::size_t i) const { return body[i].mass == fixed_particle_mass; }
  double mass(std::size_t i) const { return body[i].mass; }
  std::uint32_t id(std::size_t i) const { return body[i].id; }
  std::uint32_t material(std::size_t i) const { return body[i].material; }
  const Vec3& position(std::size_t i) const { return body[i].x; }
  const Vec3& velocity(std::size_t i) const { return body[i].v; }
  const Vec3& spin(std::size_t i) const { return body[i].w; }
  const Vec3& force(std::size_t i) const { return load[i].f; }
  const Vec3& torque(std::size_t i) const { return load[i].t; }
  void set_position(std::size_t i, const Vec3& p) { body[i].x = p; }
  void set_velocity(std::size_t i, const Vec3& u) { body[i].v = u; }
  void set_spin(std::size_t i, const Vec3& u) { body[i].w = u; }

 private:
  void index_ids() {
    index_.assign(body.size(), 0);
    for (std::size_t k = 0; k < body.size(); ++k)
      if (body[k].id < body.size()) index_[body[k].id] = static_cast<std::uint32_t>(k);
  }
  std::vector<std::uint32_t> index_;  // by id: the particle's index in the store
};

}  // namespace granite::engine
