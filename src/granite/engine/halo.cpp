// The halo of an MPI rank's list rebuild and the positions of an inner-list update
// (distribution.hpp): what a rank's search and its gaps read of the particles other ranks move,
// brought current without sharing every particle's record.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "granite/engine/engine.hpp"
#include "granite/engine/neighbors.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::engine {

namespace {

// Where the search bins a position: the periodic cell's fractional coordinates (periodic along
// its periodic axes), or the position itself without a cell; and how far apart along each axis
// two particles within `range` of each other can be there (the range over the cell's width
// across that axis, a little more for the rounding).
struct SearchFrame {
  std::optional<boundary::CellGeometry> geometry;
  std::array<bool, 3> periodic{false, false, false};
  std::array<double, 3> reach{};

  SearchFrame(const boundary::PeriodicCell* cell, double range) {
    if (cell) geometry = cell->geometry(), periodic = cell->periodic;
    for (int k = 0; k < 3; ++k) reach[k] = (cell ? range / cell->width(k) : range) * (1.0 + 1e-9) + 1e-300;
  }
  std::array<double, 3> coordinate(const Vec3& x) const {
    const Vec3 s = geometry ? geometry->fractional(x) : x;
    return {s.x, s.y, s.z};
  }
};

// The span of a block's particles along each axis; along a periodic axis each coordinate is taken
// within half a cell of the first particle's, so `low` and `high` are of no particular cell: a
// test takes every image.
struct Box {
  std::array<double, 3> low, high;
};

// Whether span b comes within `reach` of span a along an axis (any images of them on a periodic
// axis); a point is a span of no length.
bool near_spans(double low_a, double high_a, double low_b, double high_b, double reach, bool periodic) {
  if (!periodic) return low_b <= high_a + reach && high_b >= low_a - reach;
  const double length = high_a - low_a + 2.0 * reach, other = high_b - low_b;
  if (length + other >= 1.0) return true;
  const double t = high_b - (low_a - reach);
  return t - std::floor(t) <= length + other;
}

// Bins at least the reach wide along every axis, the same on every rank (from the cell, and along
// an axis that does not repeat from the blocks' boxes): two particles within the range lie in the
// same or neighbouring bins along each axis (a periodic axis of fewer than 3 bins is one bin).
class HaloGrid {
 public:
  HaloGrid(const SearchFrame& frame, const std::vector<Box>& boxes, std::size_t particles) : periodic_(frame.periodic) {
    for (int k = 0; k < 3; ++k) {
      if (periodic_[k]) {
        const double fit = std::floor(1.0 / frame.reach[k]);
        bins_[k] = fit >= 3.0 ? static_cast<int>(std::min(fit, 1024.0)) : 1;
        continue;
      }
      double low = std::numeric_limits<double>::infinity(), high = -low;
      for (const Box& b : boxes) low = std::min(low, b.low[k]), high = std::max(high, b.high[k]);
      low_[k] = low, span_[k] = std::max(high - low, frame.reach[k]) * (1.0 + 1e-12);
      bins_[k] = static_cast<int>(std::clamp(std::floor(span_[k] / frame.reach[k]), 1.0, 1024.0));
    }
    // Never many more bins than particles: wider bins are as sound.
    while (count() > 4 * particles + 64) {
      int k = static_cast<int>(std::max_element(bins_.begin(), bins_.end()) - bins_.begin());
      bins_[k] = bins_[k] / 2 >= 3 || !periodic_[k] ? std::max(1, bins_[k] / 2) : 1;
    }
  }
  std::size_t count() const { return static_cast<std::size_t>(bins_[0]) * bins_[1] * bins_[2]; }
  std::array<int, 3> bin(const std::array<double, 3>& s) const {
    std::array<int, 3> b;
    for (int k = 0; k < 3; ++k) {
      const double t = periodic_[k] ? s[k] - std::floor(s[k]) : (s[k] - low_[k]) / span_[k];
      b[k] = std::clamp(static_cast<int>(t * bins_[k]), 0, bins_[k] - 1);
    }
    return b;
  }
  std::uint32_t index(const std::array<int, 3>& b) const {
    return static_cast<std::uint32_t>((static_cast<std::size_t>(b[2]) * bins_[1] + b[1]) * bins_[0] + b[0]);
  }
  // Whether bin b or one of its neighbours is marked.
  bool near_marked(const std::array<int, 3>& b, const std::vector<std::uint8_t>& marked) const {
    std::array<int, 3> lo, hi;
    for (int k = 0; k < 3; ++k) lo[k] = bins_[k] == 1 ? 0 : -1, hi[k] = bins_[k] == 1 ? 0 : 1;
    for (int dz = lo[2]; dz <= hi[2]; ++dz)
      for (int dy = lo[1]; dy <= hi[1]; ++dy)
        for (int dx = lo[0]; dx <= hi[0]; ++dx) {
          std::array<int, 3> n{b[0] + dx, b[1] + dy, b[2] + dz};
          bool outside = false;
          for (int k = 0; k < 3; ++k) {
            if (periodic_[k]) n[k] = (n[k] + bins_[k]) % bins_[k];
            outside |= n[k] < 0 || n[k] >= bins_[k];
          }
          if (!outside && marked[index(n)]) return true;
        }
    return false;
  }

 private:
  std::array<bool, 3> periodic_;
  std::array<int, 3> bins_{1, 1, 1};
  std::array<double, 3> low_{}, span_{1.0, 1.0, 1.0};
};

struct Located {
  Vec3 x;
  std::uint64_t index;
};

}  // namespace

// The positions this rank's search needs that other ranks move, brought current (docs/
// architecture.md, "Many processes"). Each block's box is made from its particles now and
// shared. A rank tells each other the bins of its particles within the contact range of one of
// that rank's boxes; that rank sends back the positions of its particles within the range of one
// of its own boxes that lie in those bins or their neighbours. A pair within the range has each
// particle within it of the other's block's box, and the two in neighbouring bins: every particle
// the search can pair with this rank's is sent. Returns the particles whose positions this rank
// holds current, ascending: its own and those it was sent.
std::vector<std::uint32_t> Engine::refresh_halo() {
  parallel::Ranks& group = parallel::ranks();
  const parallel::Traffic before = group.traffic();
  ParticleStore& ps = w_.particles;
  const std::size_t ranks = static_cast<std::size_t>(group.size()), me = static_cast<std::size_t>(group.rank());
  const SearchFrame frame(w_.cell ? &*w_.cell : nullptr, contact_range(ps, w_.skin));
  std::vector<Box> boxes(blocks_.size());
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b) {
    Box& box = boxes[b];
    const std::array<double, 3> first = frame.coordinate(ps.position(blocks_[b].first));
    box.low = box.high = first;
    for (std::uint32_t p = blocks_[b].first; p < blocks_[b].end; ++p) {
      std::array<double, 3> s = frame.coordinate(ps.position(p));
      for (int k = 0; k < 3; ++k) {
        if (frame.periodic[k]) s[k] -= std::round(s[k] - first[k]);
        box.low[k] = std::min(box.low[k], s[k]), box.high[k] = std::max(box.high[k], s[k]);
      }
    }
  }
  share_ranges(boxes, &Engine::rank_first_block);
  const HaloGrid grid(frame, boxes, ps.size());
  const auto near_point = [&](const std::array<double, 3>& s, const Box& box) {
    for (int k = 0; k < 3; ++k)
      if (!near_spans(box.low[k], box.high[k], s[k], s[k], frame.reach[k], frame.periodic[k])) return false;
    return true;
  };
  const auto near_box = [&](const Box& a, const Box& c) {
    for (int k = 0; k < 3; ++k)
      if (!near_spans(a.low[k], a.high[k], c.low[k], c.high[k], frame.reach[k], frame.periodic[k])) return false;
    return true;
  };
  // This rank's particles within the range of one of each rank's boxes, with their bins.
  struct Exposed {
    std::uint32_t particle;
    std::array<int, 3> bin;
  };
  std::vector<std::vector<Exposed>> exposed(ranks);
  std::vector<std::vector<std::uint32_t>> bins(ranks);
  std::vector<std::vector<std::size_t>> near(ranks);  // of one own block: each rank's blocks near its box
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b) {
    for (std::size_t r = 0; r < ranks; ++r) {
      near[r].clear();
      if (r == me) continue;
      for (std::size_t c = share_.first_block[r]; c < share_.first_block[r + 1]; ++c)
        if (near_box(boxes[b], boxes[c])) near[r].push_back(c);
    }
    for (std::uint32_t p = blocks_[b].first; p < blocks_[b].end; ++p) {
      const std::array<double, 3> s = frame.coordinate(ps.position(p));
      const std::array<int, 3> bin = grid.bin(s);
      for (std::size_t r = 0; r < ranks; ++r)
        if (std::any_of(near[r].begin(), near[r].end(), [&](std::size_t c) { return near_point(s, boxes[c]); }))
          exposed[r].push_back({p, bin}), bins[r].push_back(grid.index(bin));
    }
  }
  for (std::vector<std::uint32_t>& list : bins) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  const std::vector<std::vector<std::uint32_t>> their_bins = group.exchange_lists(bins);
  std::vector<std::uint8_t> marked(grid.count(), 0);
  std::vector<std::vector<Located>> sent(ranks);
  for (std::size_t r = 0; r < ranks; ++r) {
    if (their_bins[r].empty()) continue;
    for (const std::uint32_t bin : their_bins[r]) marked[bin] = 1;
    for (const Exposed& e : exposed[r])
      if (grid.near_marked(e.bin, marked)) sent[r].push_back({ps.position(e.particle), e.particle});
    for (const std::uint32_t bin : their_bins[r]) marked[bin] = 0;
  }
  const std::vector<std::vector<Located>> received = group.exchange_lists(sent);
  std::vector<std::uint32_t> current;
  for (std::size_t r = 0; r < ranks; ++r) {
    if (r == me)
      for (std::size_t p = rank_first_particle(me); p < rank_first_particle(me + 1); ++p)
        current.push_back(static_cast<std::uint32_t>(p));
    for (const Located& l : received[r]) ps.body[l.index].x = l.x, current.push_back(static_cast<std::uint32_t>(l.index));
  }
  ++share_.halo_refreshes;
  share_.halo_traffic += group.traffic() - before;
  return current;  // the ranks' particles are consecutive ranges in rank order, each sent ascending
}

// The positions of the second particles of this rank's listed pairs that other ranks move, brought
// current before an inner-list update measures the pairs' gaps (the peers agreed on them with the
// ghosts, make_peer_lists).
void Engine::refresh_listed() {
  ParticleStore& ps = w_.particles;
  const parallel::Traffic before = parallel::ranks().traffic();
  peer_round(
      share_.peers, &Peer::position_buffer, &Peer::send_listed, &Peer::receive_listed,
      [&ps](std::uint32_t i) { return ps.position(i); }, [&ps](std::uint32_t i, const Vec3& x) { ps.body[i].x = x; });
  ++share_.halo_refreshes;
  share_.halo_traffic += parallel::ranks().traffic() - before;
}

}  // namespace granite::engine
