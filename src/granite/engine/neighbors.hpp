#pragma once
// Neighbour search: a cell (bin) list over the periodic cell's fractional coordinates, or over
// the particles' bounding box without a cell (and along a cell's non-periodic axes), giving the
// Verlet list of pairs whose surfaces are closer than the skin. O(N) time and memory for a bounded size ratio.
#include <array>
#include <cstdint>
#include <vector>

#include "granite/boundary/periodic_cell.hpp"
#include "granite/engine/particles.hpp"

namespace granite::engine {

// A listed pair in 12 bytes (the list is read at every step: 16 bytes cost 4 per pair more to
// stream and to hold).
struct Pair {
  // Each component of an image lies in [-image_limit, image_limit] (10 bits; LAMMPS' default
  // image flags have the same range).
  static constexpr int image_limit = 511;

  std::uint32_t i = 0, j = 0;  // store indices; id[i] < id[j], or i == j for a contact with its
                               // own image: the roles follow the particles' ids, so a spatial
                               // re-sort of the store never swaps them
  // j is seen from i at x_j + H image: with unwrapped positions this is constant, the contact's key.
  std::int32_t image_x : 10 = 0, image_y : 10 = 0, image_z : 10 = 0;
  std::uint32_t touching : 1 = 0;  // in contact at the last force evaluation (not part of the key)
  std::uint32_t active : 1 = 0;    // evaluated at every step (engine.hpp, "inner list")

  std::array<int, 3> image() const { return {image_x, image_y, image_z}; }
  void set_image(const std::array<int, 3>& k) { image_x = k[0], image_y = k[1], image_z = k[2]; }

  friend bool operator<(const Pair& a, const Pair& b) {
    if (a.i != b.i) return a.i < b.i;
    if (a.j != b.j) return a.j < b.j;
    return a.image() < b.image();
  }
  friend bool same_contact(const Pair& a, const Pair& b) { return a.i == b.i && a.j == b.j && a.image() == b.image(); }
};
static_assert(sizeof(Pair) == 12);

// Every pair closer than `skin` surface to surface, sorted by (i, j, image), of the rows i in
// [first_row, end_row) (default: all). Positions may lie anywhere (they are not wrapped); with a
// cell, each is binned by its fractional part. Rows are searched in parallel (OpenMP); the list
// does not depend on the number of threads, and the lists of consecutive row ranges, put one
// after the other, are the list of their union. `candidates` (store indices, ascending, the rows
// among them): the only particles searched, whose positions the caller holds current (an MPI
// rank's own and its halo, distribution.hpp); every particle when null. Throws NumericalFault for
// a pair more than Pair::image_limit periodic images apart.
std::vector<Pair> find_pairs(const ParticleStore& particles, const boundary::PeriodicCell* cell, double skin,
                             std::size_t first_row = 0, std::size_t end_row = SIZE_MAX,
                             const std::vector<std::uint32_t>* candidates = nullptr);

// How far apart two particles' centres can be in a listed pair: twice the largest radius plus the
// skin (the search's bins are at least this wide, as are an MPI rank's halo's, distribution.hpp).
double contact_range(const ParticleStore& particles, double skin);

// A spatially coherent order of the particles: new position k holds particle order[k]. Bins of
// about one contact range, visited along a Morton (Z-order) curve; ties keep the present order.
std::vector<std::uint32_t> spatial_order(const ParticleStore& particles, const boundary::PeriodicCell* cell, double skin);

}  // namespace granite::engine
