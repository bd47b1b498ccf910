// The engine's lists (engine.hpp): when to rebuild the neighbour list or update its inner list,
// the rebuild and the update, the blocks and their export slots, and the spatial re-sort.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>
#include <utility>

#include "granite/engine/engine.hpp"
#include "granite/engine/neighbors.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::engine {

namespace {

Vec3 branch(const Body& i, const Body& j, const Pair& p, const Mat3& H) {
  return j.x - i.x + boundary::image_shift(H, p.image_x, p.image_y, p.image_z);
}

}  // namespace

// ---- rebuild and activation criteria ------------------------------------------------------------

// How much two surfaces may have closed since a list was made, when no particle has moved (its
// fluctuating part) by more than `moved` since: twice that, plus what the cell's deformation since
// then does to the longest listed branch. The largest displacement and radius come from this
// step's integration (a re-sort since only permutes them).
double Engine::pair_closing(double moved, const Mat3& edges_then) const {
  double closing = 2.0 * moved;
  if (w_.cell) {
    const Mat3 strain = w_.cell->edges * inverse(edges_then) - Mat3::identity();
    closing += frobenius(strain) * (2.0 * largest_radius_ + w_.skin);
  }
  return closing;
}

// Rebuild when two surfaces may have closed by more than the skin since the last rebuild, or a
// wall travelled that far (the displacement since the rebuild is bounded by the sum of the largest
// displacements between activations).
bool Engine::needs_rebuild() const {
  const double moved = moved_before_activation_ + largest_displacement_;
  double wall_travel = 0.0;
  for (std::size_t k = 0; k < w_.walls.size(); ++k)
    wall_travel = std::max(wall_travel, norm(w_.walls[k].point - wall_points_at_rebuild_[k]));
  return std::max(pair_closing(moved, edges_at_rebuild_), moved + wall_travel) > w_.skin;
}

bool Engine::needs_activation() const { return pair_closing(largest_displacement_, edges_at_activation_) > inner_skin(); }

double Engine::inner_skin() const {
  return rebuild_every_ > 0 || inner_fraction_ >= 1.0 ? std::numeric_limits<double>::infinity() : inner_fraction_ * w_.skin;
}

// ---- lists, blocks, sorting ---------------------------------------------------------------------

void Engine::rebuild() {
  if (rebuilds_++ > 0 && w_.step > step_at_rebuild_)
    inner_fraction_ = std::max(smallest_inner_skin_fraction, steps_per_activation / double(w_.step - step_at_rebuild_));
  step_at_rebuild_ = w_.step;
  const ParticleStore& ps = w_.particles;
  list_order();
  if (distributed_ && whole_list_ && pairs_.size() == 0) make_blocks();  // a start: blocks for this N, cut by their particles
  // An MPI rank searches its own rows among the positions it holds current: every particle's where
  // they are all shared, else its own and the halo's it is sent (distribution.hpp).
  const bool halo = distributed_ && shared_ < Shared::bodies;
  const std::vector<std::uint32_t> current = halo ? refresh_halo() : std::vector<std::uint32_t>{};
  pairs_.replace(find_listed_pairs(halo ? &current : nullptr));
  whole_list_ = !distributed_;
  // Every rank holds every wall contact: each finds its own particles', and they are joined in rank order.
  const std::size_t me = static_cast<std::size_t>(parallel::ranks().rank());
  const std::uint32_t first = distributed_ ? static_cast<std::uint32_t>(rank_first_particle(me)) : 0;
  const std::uint32_t end =
      distributed_ ? static_cast<std::uint32_t>(rank_first_particle(me + 1)) : static_cast<std::uint32_t>(ps.size());
  std::vector<WallPair> fresh_walls;
  for (std::uint32_t p = first; p < end; ++p)
    for (std::uint32_t k = 0; k < w_.walls.size(); ++k)
      if (w_.walls[k].distance(ps.position(p)) < ps.radius(p) + w_.skin) fresh_walls.push_back({p, k, 0});
  if (distributed_ && !w_.walls.empty()) fresh_walls = parallel::ranks().gather_all(fresh_walls);
  wall_pairs_.replace(std::move(fresh_walls));
  if (w_.cell) edges_at_rebuild_ = w_.cell->edges;
  wall_points_at_rebuild_.clear();
  for (const auto& wall : w_.walls) wall_points_at_rebuild_.push_back(wall.point);
  moved_before_activation_ = 0.0;
  largest_displacement_ = 0.0;
  activate(true);
}

bool Engine::within(const Pair& p, const Mat3& H, double inner) const {
  const Body& bi = w_.particles.body[p.i];
  const Body& bj = w_.particles.body[p.j];
  return norm(branch(bi, bj, p, H)) - bi.radius - bj.radius < inner;
}

// Marks the pairs whose surfaces are now closer than the inner skin active; an inactive pair is not
// touching, so its history is cleared as the law would clear it. Then the blocks (made afresh for a
// fresh list, which is in key order). An MPI rank measures the gaps of its own pairs, from records
// every rank holds current here.
void Engine::activate(bool fresh_list) {
  ++activations_;
  if (!fresh_list) keep_own_pairs();
  const ParticleStore& ps = w_.particles;
  const Mat3 H = w_.cell ? w_.cell->edges : Mat3{};
  const double inner = inner_skin();
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(pairs_.size());
#pragma omp parallel for schedule(static) if (n > 65536)
  for (std::ptrdiff_t c = 0; c < n; ++c) {
    Pair& p = pairs_[static_cast<std::size_t>(c)];
    p.active = within(p, H, inner);
    if (!p.active) pairs_.clear_history(static_cast<std::size_t>(c)), p.touching = 0;
  }
  if (fresh_list) {
    make_blocks();
  } else {
    put_active_first();
    make_exports();
  }
  moved_before_activation_ += largest_displacement_;
  largest_displacement_ = 0.0;
  displacement_.assign(ps.size(), Vec3{});
  if (w_.cell) edges_at_activation_ = w_.cell->edges;
}

// Blocks of consecutive particles, as many as N allows up to 64 (about 2,000 particles each):
// enough to share among the threads, few enough that most pairs stay inside one block. From 4 on,
// a multiple of 4, so that 2 or 4 threads get equal shares. From 2^21 particles on, one per
// 32,768 (the same 64 at 2^21): an MPI run's ranks each need a block (distribution.hpp).
// The list must be in key order; each block's active pairs are then put first.
void Engine::make_blocks() {
  const std::size_t n = w_.particles.size();
  const std::size_t about = n / 2048, most = std::max<std::size_t>(64, n / 32768);
  const std::size_t count =
      about < 4 ? std::max<std::size_t>(about, 1) : std::min<std::size_t>((about + 2) / 4 * 4, most / 4 * 4);
  blocks_.assign(count, Block{});
  totals_.assign(count, BlockTotals{});
  motion_totals_.assign(count, MotionTotals{});
  for (std::size_t b = 0; b < count; ++b) {
    blocks_[b].first = static_cast<std::uint32_t>(b * n / count);
    blocks_[b].end = static_cast<std::uint32_t>((b + 1) * n / count);
  }
  block_ranges();
  put_active_first();
  if (cut_among_ranks() && !whole_list_) {  // a new cut gives some of this rank's pairs to others
    list_order();
    move_pairs_to_owners();
    pairs_.sort_by_key();
    block_ranges();
    put_active_first();
  }
  keep_own_pairs();
  make_exports();
}

// Each block's pairs, from a list in key order (grouped by i: one range a block).
void Engine::block_ranges() {
  std::size_t c = 0;
  for (Block& block : blocks_) {
    block.first_pair = c;
    while (c < pairs_.size() && pairs_[c].i < block.end) ++c;
    block.end_pair = block.end_active = c;
  }
}

// Export slots in the evaluation order (the active pairs of this rank's blocks: every block in one
// process), and each block's imports. An MPI rank also holds the slots other ranks' pairs write for
// its particles, those of lower ranks before its own and those of higher ranks after, so that the
// order of its slots is one process's (make_peer_lists).
void Engine::make_exports() {
  const std::size_t count = blocks_.size();
  std::vector<std::uint32_t> firsts(count);
  for (std::size_t b = 0; b < count; ++b) firsts[b] = blocks_[b].first;
  auto block_of = [&firsts](std::uint32_t p) {
    return static_cast<std::size_t>(std::upper_bound(firsts.begin(), firsts.end(), p) - firsts.begin()) - 1;
  };
  std::vector<std::uint32_t> slot_targets;  // this rank's slots' targets, in slot order
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b) {
    Block& block = blocks_[b];
    block.first_export = slot_targets.size();
    for (std::size_t k = block.first_pair; k < block.end_active; ++k)
      if (!block.holds(pairs_[k].j)) slot_targets.push_back(pairs_[k].j);
  }
  const std::size_t own_slots = slot_targets.size();
  std::vector<std::uint32_t> received_targets;  // the lower ranks' slots, then the higher ranks'
  const std::size_t lower = distributed_ ? make_peer_lists(slot_targets, received_targets) : 0;
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b) blocks_[b].first_export += lower;
  exports_.assign(own_slots + received_targets.size(), Export{});
  // Every slot whose target this rank moves, as (slot, target).
  const std::size_t me = static_cast<std::size_t>(parallel::ranks().rank());
  const std::size_t own_first = rank_first_particle(me), own_end = rank_first_particle(me + 1);
  const auto each_import = [&](auto&& add) {
    for (std::size_t k = 0; k < lower; ++k) add(k, received_targets[k]);
    for (std::size_t s = 0; s < own_slots; ++s)
      if (slot_targets[s] >= own_first && slot_targets[s] < own_end) add(lower + s, slot_targets[s]);
    for (std::size_t k = lower; k < received_targets.size(); ++k) add(own_slots + k, received_targets[k]);
  };
  std::vector<std::size_t> imports(count + 1, 0);
  each_import([&](std::size_t, std::uint32_t target) { ++imports[block_of(target) + 1]; });
  for (std::size_t b = 0; b < count; ++b) imports[b + 1] += imports[b];
  import_slot_.resize(imports[count]);
  import_target_.resize(imports[count]);
  std::vector<std::size_t> fill(imports.begin(), imports.end() - 1);
  each_import([&](std::size_t slot, std::uint32_t target) {
    const std::size_t at = fill[block_of(target)]++;
    import_slot_[at] = static_cast<std::uint32_t>(slot);
    import_target_[at] = target;
  });
  // Within a block, by target (a particle adds its imports in slot order). Two arrays sorted
  // through a scratch vector of pairs, not one array of (target, slot): the latter raised the peak
  // memory (bench/README.md, "The engine's constants").
  std::vector<std::pair<std::uint32_t, std::uint32_t>> by_target;
  for (std::size_t b = 0; b < count; ++b) {
    by_target.clear();
    for (std::size_t k = imports[b]; k < imports[b + 1]; ++k) by_target.emplace_back(import_target_[k], import_slot_[k]);
    std::sort(by_target.begin(), by_target.end());
    for (std::size_t k = imports[b]; k < imports[b + 1]; ++k)
      std::tie(import_target_[k], import_slot_[k]) = by_target[k - imports[b]];
  }
  for (std::size_t b = 0; b < count; ++b) blocks_[b].first_import = imports[b], blocks_[b].end_import = imports[b + 1];
  count_totals(own_slots);
}

// Back to list (key) order.
void Engine::list_order() {
  if (inactive_pairs_ > 0) arrange(false);
}

// Each block's pairs, taken in list order, in a stable partition by the flags: the active ones
// first (or all in list order). A block is [first_pair, end_active) and [end_active, end_pair),
// each in list order (the second empty after make_blocks), so list order is their merge. One
// permutation.
void Engine::arrange(bool active_first) {
  std::vector<std::uint32_t> from(pairs_.size()), active, inactive, in_order;
  const std::vector<Pair>& keys = pairs_.keys();
  const auto by_key = [&keys](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; };
  bool moved = false;
  inactive_pairs_ = 0;
  for (Block& block : blocks_) {
    active.resize(block.end_active - block.first_pair), inactive.resize(block.end_pair - block.end_active);
    std::iota(active.begin(), active.end(), static_cast<std::uint32_t>(block.first_pair));
    std::iota(inactive.begin(), inactive.end(), static_cast<std::uint32_t>(block.end_active));
    in_order.resize(block.end_pair - block.first_pair);
    std::merge(active.begin(), active.end(), inactive.begin(), inactive.end(), in_order.begin(), by_key);
    std::size_t at = block.first_pair;
    for (const std::uint32_t c : in_order)
      if (!active_first || keys[c].active) moved |= at != c, from[at++] = c;
    block.end_active = at;
    if (active_first)
      for (const std::uint32_t c : in_order)
        if (!keys[c].active) moved |= at != c, from[at++] = c;
    inactive_pairs_ += block.end_pair - block.end_active;
  }
  if (moved) pairs_.permute(from);
}

// Re-sorts the store along the space-filling curve. The lists follow the particles: keys are
// renumbered (their roles, set by the ids, do not change) and re-sorted in place with their
// histories, so no rebuild is needed and the re-sort costs little memory.
void Engine::sort_particles() {
  ParticleStore& ps = w_.particles;
  const std::vector<std::uint32_t> order = spatial_order(ps, w_.cell ? &*w_.cell : nullptr, w_.skin);
  std::vector<std::uint32_t> index_of(order.size());
  bool moved = false;
  for (std::size_t k = 0; k < order.size(); ++k) index_of[order[k]] = static_cast<std::uint32_t>(k), moved |= order[k] != k;
  if (!moved) return;
  ps.permute(order);
  apply_order(w_.initial_positions, order);
  if (!displacement_.empty()) apply_order(displacement_, order);
  for (Pair& p : pairs_.keys()) p.i = index_of[p.i], p.j = index_of[p.j];
  if (!whole_list_) move_pairs_to_owners();  // an MPI rank's pairs, to the ranks that move their first particles now
  pairs_.sort_by_key();                      // list order; make_blocks puts the active pairs first again
  for (WallPair& p : wall_pairs_.keys()) p.particle = index_of[p.particle];
  wall_pairs_.sort_by_key();
  make_blocks();
}

}  // namespace granite::engine
