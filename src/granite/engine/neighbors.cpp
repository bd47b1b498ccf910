#include "granite/engine/neighbors.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include <fmt/format.h>

#include "granite/engine/fault.hpp"

namespace granite::engine {

namespace {

struct Grid {
  std::array<int, 3> bins{1, 1, 1};
  std::array<int, 3> reach{1, 1, 1};  // bin offsets to visit on each side
  std::array<bool, 3> periodic{false, false, false};
};

// The bin along axis k of a coordinate scaled to [0, 1).
int bin_along(const Grid& g, double coordinate, int k) { return std::clamp(static_cast<int>(coordinate * g.bins[k]), 0, g.bins[k] - 1); }

// The particles binned: every one, or the `members` alone (store indices, ascending).
struct Members {
  std::size_t n;
  const std::vector<std::uint32_t>* listed;
  std::size_t size() const { return listed ? listed->size() : n; }
  std::uint32_t operator[](std::size_t k) const { return listed ? (*listed)[k] : static_cast<std::uint32_t>(k); }
};

// Assigns every member to a bin; returns CSR arrays (start per bin, members by bin).
void bin_particles(const std::vector<std::array<double, 3>>& coordinate, const Members& members, const Grid& g,
                   std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& order, std::vector<std::uint32_t>& bin_of) {
  const std::size_t total = static_cast<std::size_t>(g.bins[0]) * g.bins[1] * g.bins[2];
  start.assign(total + 1, 0);
  bin_of.resize(coordinate.size());
  for (std::size_t m = 0; m < members.size(); ++m) {
    const std::uint32_t p = members[m];
    std::array<int, 3> b;
    for (int k = 0; k < 3; ++k) b[k] = bin_along(g, coordinate[p][k], k);
    bin_of[p] = static_cast<std::uint32_t>((static_cast<std::size_t>(b[2]) * g.bins[1] + b[1]) * g.bins[0] + b[0]);
    ++start[bin_of[p] + 1];
  }
  for (std::size_t b = 0; b < total; ++b) start[b + 1] += start[b];
  order.resize(members.size());
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t m = 0; m < members.size(); ++m) order[fill[bin_of[members[m]]]++] = members[m];
}

[[noreturn]] void throw_image_overflow(const ParticleStore& ps, std::size_t i, std::size_t j, const std::array<int, 3>& image) {
  throw NumericalFault(fmt::format(
      "particles {} and {} are neighbours across ({}, {}, {}) periodic images, beyond the {} the contact list holds: "
      "positions are not wrapped during a run, and these two have drifted that many cells apart (a long dilute flow "
      "in a small cell); run it in stages from a re-wrapped state, or in a larger cell",
      ps.id(i), ps.id(j), image[0], image[1], image[2], Pair::image_limit));
}

bool lexicographically_positive(const std::array<int, 3>& s) {
  for (int k = 0; k < 3; ++k)
    if (s[k] != 0) return s[k] > 0;
  return false;
}

// Each particle's coordinates scaled to [0, 1) along the grid axes, and the grid of bins at
// least `cutoff` wide (fractional coordinates of the periodic cell, or the bounding box).
struct Binned {
  Grid g;
  Mat3 H;
  std::vector<std::array<double, 3>> coordinate;
  std::vector<std::array<int, 3>> whole;  // integer part of the fractional coordinates
};

Binned scale_to_grid(const ParticleStore& ps, const Members& members, const boundary::PeriodicCell* cell, double cutoff) {
  const std::size_t n = ps.size(), count = members.size();
  Binned b;
  b.coordinate.resize(n);
  b.whole.assign(n, {0, 0, 0});
  Grid& g = b.g;
  if (cell) {
    b.H = cell->edges;
    const boundary::CellGeometry geometry = cell->geometry();
    for (std::size_t m = 0; m < count; ++m)
      geometry.split(ps.position(members[m]), b.whole[members[m]], b.coordinate[members[m]]);
    for (int k = 0; k < 3; ++k) {
      const double width = cell->width(k);
      if (!cell->periodic[k]) {  // binned over the particles' span of fractional coordinates
        double low = 1e300, high = -1e300;
        for (std::size_t m = 0; m < count; ++m)
          low = std::min(low, b.coordinate[members[m]][k]), high = std::max(high, b.coordinate[members[m]][k]);
        const double span = std::max(high - low, cutoff / width);
        g.bins[k] = std::clamp(static_cast<int>(span * width / cutoff), 1, 1 << 10);
        for (std::size_t m = 0; m < count; ++m)
          b.coordinate[members[m]][k] = (b.coordinate[members[m]][k] - low) / (span * (1.0 + 1e-12));
        continue;
      }
      g.periodic[k] = true;
      g.bins[k] = std::clamp(static_cast<int>(width / cutoff), 1, 1 << 20);
      g.reach[k] = g.bins[k] >= 2 ? 1 : static_cast<int>(std::ceil(cutoff / width));
      if (g.reach[k] > 100) throw std::runtime_error("neighbour search: periodic cell thinner than 1/100 of a particle");
    }
  } else {
    std::array<double, 3> low{1e300, 1e300, 1e300}, high{-1e300, -1e300, -1e300};
    for (std::size_t m = 0; m < count; ++m) {
      const Vec3& x = ps.position(members[m]);
      const double c[3] = {x.x, x.y, x.z};
      for (int k = 0; k < 3; ++k) low[k] = std::min(low[k], c[k]), high[k] = std::max(high[k], c[k]);
    }
    for (int k = 0; k < 3; ++k) {
      const double extent = std::max(high[k] - low[k], cutoff);
      g.bins[k] = std::clamp(static_cast<int>(extent / cutoff), 1, 1 << 10);
      for (std::size_t m = 0; m < count; ++m) {
        const Vec3& x = ps.position(members[m]);
        const double c = k == 0 ? x.x : k == 1 ? x.y : x.z;
        b.coordinate[members[m]][k] = (c - low[k]) / (extent * (1.0 + 1e-12));
      }
    }
  }
  return b;
}

// Spreads the low 21 bits of v three apart (Morton interleaving).
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

double contact_range(const ParticleStore& ps, double skin) {
  double largest = 0.0;
  for (const Body& b : ps.body) largest = std::max(largest, b.radius);
  return 2.0 * largest + skin;
}

std::vector<std::uint32_t> spatial_order(const ParticleStore& ps, const boundary::PeriodicCell* cell, double skin) {
  const std::size_t n = ps.size();
  std::vector<std::uint32_t> order(n);
  for (std::size_t p = 0; p < n; ++p) order[p] = static_cast<std::uint32_t>(p);
  if (n == 0) return order;
  const Binned b = scale_to_grid(ps, Members{n, nullptr}, cell, contact_range(ps, skin));
  std::vector<std::uint64_t> code(n);
  for (std::size_t p = 0; p < n; ++p) {
    std::uint64_t c = 0;
    for (int k = 0; k < 3; ++k) {
      const auto bin = static_cast<std::uint64_t>(bin_along(b.g, b.coordinate[p][k], k));
      c |= spread_bits(bin) << k;
    }
    code[p] = c;
  }
  std::stable_sort(order.begin(), order.end(), [&code](std::uint32_t a, std::uint32_t c) { return code[a] < code[c]; });
  return order;
}

std::vector<Pair> find_pairs(const ParticleStore& ps, const boundary::PeriodicCell* cell, double skin, std::size_t first_row,
                             std::size_t end_row, const std::vector<std::uint32_t>* candidates) {
  const std::size_t n = ps.size();
  end_row = std::min(end_row, n);
  if (first_row >= end_row) return {};
  const Members members{n, candidates};
  Binned binned = scale_to_grid(ps, members, cell, contact_range(ps, skin));
  const Grid& g = binned.g;
  const Mat3& H = binned.H;
  const auto& whole = binned.whole;

  std::vector<std::uint32_t> start, order, bin_of;
  bin_particles(binned.coordinate, members, g, start, order, bin_of);
  std::vector<std::array<double, 3>>().swap(binned.coordinate);  // binned: not needed at the list's allocation

  // Each row's pairs, as (j, image of j seen from i); `emit` receives them in no particular order.
  auto search_row = [&](std::size_t i, auto&& emit) {
    const std::uint32_t b = bin_of[i];
    const std::array<int, 3> bi{static_cast<int>(b % g.bins[0]), static_cast<int>((b / g.bins[0]) % g.bins[1]),
                                static_cast<int>(b / (static_cast<std::size_t>(g.bins[0]) * g.bins[1]))};
    const Vec3 xi = ps.position(i);
    for (int oz = -g.reach[2]; oz <= g.reach[2]; ++oz)
      for (int oy = -g.reach[1]; oy <= g.reach[1]; ++oy)
        for (int ox = -g.reach[0]; ox <= g.reach[0]; ++ox) {
          const std::array<int, 3> o{ox, oy, oz};
          std::array<int, 3> nb, shift{0, 0, 0};
          bool outside = false;
          for (int k = 0; k < 3; ++k) {
            const int raw = bi[k] + o[k];
            if (g.periodic[k]) {
              nb[k] = ((raw % g.bins[k]) + g.bins[k]) % g.bins[k];
              shift[k] = (raw - nb[k]) / g.bins[k];
            } else {
              outside |= raw < 0 || raw >= g.bins[k];
              nb[k] = raw;
            }
          }
          if (outside) continue;
          // With two bins on an axis, offsets -1 and +1 reach the same bin with different
          // shifts; with one, every offset is a distinct image. Either way no pair repeats.
          const std::size_t bin = (static_cast<std::size_t>(nb[2]) * g.bins[1] + nb[1]) * g.bins[0] + nb[0];
          for (std::uint32_t q = start[bin]; q < start[bin + 1]; ++q) {
            const std::uint32_t j = order[q];
            if (ps.id(j) < ps.id(i)) continue;
            // The bins hold the wrapped copies x - H whole; the image between the real positions:
            std::array<int, 3> image;
            for (int k = 0; k < 3; ++k) image[k] = shift[k] - whole[j][k] + whole[i][k];
            if (j == i && !lexicographically_positive(image)) continue;
            const Vec3 d = ps.position(j) + (cell ? H * Vec3{double(image[0]), double(image[1]), double(image[2])} : Vec3{}) - xi;
            const double reach = ps.radius(i) + ps.radius(j) + skin;
            if (dot(d, d) >= reach * reach) continue;
            emit(j, image);
          }
        }
  };

  // Two passes over fixed ranges of rows: count (and check that every image fits a key), then
  // write each range's pairs in place and sort them. The list is written once (no per-thread
  // copies to join) and does not depend on the number of threads.
  struct Overflow {
    std::size_t i;
    std::uint32_t j;
    std::array<int, 3> image;
  };
  const std::size_t rows = end_row - first_row, ranges = std::clamp<std::size_t>(rows / 4096, 1, 256);
  const auto row_of = [first_row, rows, ranges](std::size_t r) { return first_row + r * rows / ranges; };
  std::vector<std::size_t> offset(ranges + 1, 0);
  std::vector<std::optional<Overflow>> overflow(ranges);
#pragma omp parallel for schedule(dynamic, 1) if (ranges > 1)
  for (std::size_t r = 0; r < ranges; ++r) {
    std::size_t count = 0;
    for (std::size_t i = row_of(r); i < row_of(r + 1); ++i)
      search_row(i, [&](std::uint32_t j, const std::array<int, 3>& image) {
        ++count;
        for (const int k : image)
          if (std::abs(k) > Pair::image_limit && !overflow[r]) overflow[r] = Overflow{i, j, image};
      });
    offset[r + 1] = count;
  }
  for (const auto& o : overflow)
    if (o) throw_image_overflow(ps, o->i, o->j, o->image);
  for (std::size_t r = 0; r < ranges; ++r) offset[r + 1] += offset[r];
  std::vector<Pair> pairs(offset[ranges]);
#pragma omp parallel for schedule(dynamic, 1) if (ranges > 1)
  for (std::size_t r = 0; r < ranges; ++r) {
    std::size_t at = offset[r];
    for (std::size_t i = row_of(r); i < row_of(r + 1); ++i)
      search_row(i, [&](std::uint32_t j, const std::array<int, 3>& image) {
        Pair& p = pairs[at++];
        p.i = static_cast<std::uint32_t>(i), p.j = j;
        p.set_image(image);
      });
    std::sort(pairs.begin() + static_cast<std::ptrdiff_t>(offset[r]), pairs.begin() + static_cast<std::ptrdiff_t>(offset[r + 1]));
  }
  return pairs;
}

}  // namespace granite::engine
