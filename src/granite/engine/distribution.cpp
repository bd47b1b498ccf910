// The engine's part in an MPI run (distribution.hpp says what each rank does): the cut of the
// blocks among the ranks, the peers' lists, and the exchanges of a step.
#include "granite/engine/distribution.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <string>
#include <utility>

#include "granite/core/binary.hpp"
#include "granite/engine/engine.hpp"
#include "granite/engine/neighbors.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::engine {

std::vector<std::size_t> cut_blocks(const std::vector<double>& cost, int ranks) {
  const std::size_t count = cost.size();
  const double total = std::accumulate(cost.begin(), cost.end(), 0.0);
  std::vector<std::size_t> first(static_cast<std::size_t>(ranks) + 1, count);
  first[0] = 0;
  double before = 0.0;
  std::size_t b = 0;
  for (int r = 1; r < ranks; ++r) {
    const double target = total * r / ranks;
    while (b < count && before + 0.5 * cost[b] < target) before += cost[b++];  // a block goes where its middle falls
    first[static_cast<std::size_t>(r)] = b;
  }
  return first;
}

double cut_imbalance(const std::vector<double>& cost, const std::vector<std::size_t>& first_block) {
  const std::size_t ranks = first_block.size() - 1;
  double total = 0.0, largest = 0.0;
  for (std::size_t r = 0; r < ranks; ++r) {
    const double mine = std::accumulate(cost.begin() + static_cast<std::ptrdiff_t>(first_block[r]),
                                        cost.begin() + static_cast<std::ptrdiff_t>(first_block[r + 1]), 0.0);
    total += mine, largest = std::max(largest, mine);
  }
  return total > 0.0 ? largest * static_cast<double>(ranks) / total : 1.0;
}

std::vector<std::size_t> test_cut(std::size_t blocks, int ranks) {
  const char* asked = std::getenv("GRANITE_TEST_CUT");
  if (!asked) return {};
  std::vector<std::size_t> first_block{0};
  for (const char* at = asked;; ++at) {  // at the first digit of an item, then at the comma after it
    char* end = nullptr;
    const unsigned long long b = std::strtoull(at, &end, 10);
    if (end == at || b <= first_block.back() || b >= blocks) return {};
    first_block.push_back(static_cast<std::size_t>(b));
    if (*end == '\0') break;
    if (*end != ',') return {};
    at = end;
  }
  first_block.push_back(blocks);
  return first_block.size() == static_cast<std::size_t>(ranks) + 1 ? first_block : std::vector<std::size_t>{};
}

std::int64_t rank_fault_step(int rank) {
  const char* asked = std::getenv("GRANITE_TEST_RANK_FAULT");
  int on_rank = -1;
  long long step = -1;
  if (!asked || std::sscanf(asked, "%d:%lld", &on_rank, &step) != 2 || on_rank != rank) return -1;
  return step;
}

namespace {

// A block's totals as bytes: a fixed size but on a full measuring step (its records).
constexpr std::size_t fixed_totals_bytes = 3 * sizeof(double) + 2 * sizeof(Mat3) + 1 + sizeof(OverlapFault);

void pack_totals(BinaryWriter& out, const BlockTotals& t, bool full) {
  out.put(t.friction), out.put(t.contact_damping), out.put(t.boundary_power);
  out.put(t.force_branch), out.put(t.stiffness);
  out.put<std::uint8_t>(t.fault.has_value());
  out.put(t.fault.value_or(OverlapFault{}));
  if (!full) return;
  const measure::ContactSums& m = t.measured;
  out.put(m.fabric), out.put(m.contacts), out.put(m.sliding), out.put(m.normal_force);
  out.put(m.elastic_normal), out.put(m.elastic_tangential), out.put(m.elastic_rolling);
  out.put(m.records), out.put(m.record_histories), out.put<std::uint64_t>(m.history_width);
}

void unpack_totals(BinaryReader& in, BlockTotals& t, bool full) {
  t.friction = in.get<double>(), t.contact_damping = in.get<double>(), t.boundary_power = in.get<double>();
  t.force_branch = in.get<Mat3>(), t.stiffness = in.get<Mat3>();
  t.fault.reset();
  const bool fault = in.get<std::uint8_t>() != 0;
  const OverlapFault f = in.get<OverlapFault>();
  if (fault) t.fault = f;
  if (!full) return;
  measure::ContactSums& m = t.measured;
  m.fabric = in.get<Mat3>(), m.contacts = in.get<std::int64_t>(), m.sliding = in.get<std::int64_t>();
  m.normal_force = in.get<double>();
  m.elastic_normal = in.get<double>(), m.elastic_tangential = in.get<double>(), m.elastic_rolling = in.get<double>();
  in.get(m.records), in.get(m.record_histories);
  m.history_width = in.get<std::uint64_t>();
}

}  // namespace

// ---- the cut and the peers --------------------------------------------------------------------

std::size_t Engine::rank_first_particle(std::size_t r) const {
  const std::size_t b = share_.first_block[r];
  return b < blocks_.size() ? blocks_[b].first : w_.particles.size();
}

std::size_t Engine::rank_first_pair(std::size_t r) const {
  const std::size_t b = share_.first_block[r];
  return b < blocks_.size() ? blocks_[b].first_pair : pairs_.size();
}

// Whether the blocks are cut among the ranks (from the first make_blocks on).
bool Engine::has_cut() const {
  return share_.first_block.size() == static_cast<std::size_t>(parallel::ranks().size()) + 1 && !blocks_.empty() &&
         share_.first_block.back() == blocks_.size();
}

// The Verlet list (find_pairs). In an MPI run with a cut, each rank searches the rows of its own
// blocks, and every rank gets the rows' lists one after the other in rank order: the list one
// process finds, for a gather of 12 bytes a pair.
std::vector<Pair> Engine::find_listed_pairs() const {
  const ParticleStore& ps = w_.particles;
  const boundary::PeriodicCell* cell = w_.cell ? &*w_.cell : nullptr;
  if (!distributed_ || !has_cut()) return find_pairs(ps, cell, w_.skin);
  const std::size_t me = static_cast<std::size_t>(parallel::ranks().rank());
  return parallel::ranks().gather_all(find_pairs(ps, cell, w_.skin, rank_first_particle(me), rank_first_particle(me + 1)));
}

// Each pair's active flag (within the inner skin `inner`). In an MPI run with a cut, each rank
// measures the gaps of its own pairs, a contiguous range of the list (a fresh list, in key order:
// the pairs of its own particles), and the flags are gathered, a byte a pair. A gap is a function
// of the particles' records, which every rank holds current here: the flags one process finds.
std::vector<std::uint8_t> Engine::active_flags(bool fresh_list, const Mat3& H, double inner) const {
  const std::vector<Pair>& keys = pairs_.keys();
  const bool cut = distributed_ && has_cut();
  const std::size_t me = cut ? static_cast<std::size_t>(parallel::ranks().rank()) : 0,
                    ranks = cut ? share_.first_block.size() - 1 : 1;
  std::vector<std::size_t> first{0, keys.size()};
  if (cut) {
    first.resize(ranks + 1);
    for (std::size_t r = 0; r <= ranks; ++r)
      first[r] = fresh_list ? static_cast<std::size_t>(std::lower_bound(keys.begin(), keys.end(), rank_first_particle(r),
                                                                        [](const Pair& p, std::size_t i) { return p.i < i; }) -
                                                       keys.begin())
                            : rank_first_pair(r);
  }
  std::vector<std::uint8_t> active(keys.size());
  const std::ptrdiff_t c0 = static_cast<std::ptrdiff_t>(first[me]), c1 = static_cast<std::ptrdiff_t>(first[me + 1]);
#pragma omp parallel for schedule(static) if (c1 - c0 > 65536)
  for (std::ptrdiff_t c = c0; c < c1; ++c)
    active[static_cast<std::size_t>(c)] = within(keys[static_cast<std::size_t>(c)], H, inner);
  if (cut) {
    std::vector<std::size_t> counts(ranks);
    for (std::size_t r = 0; r < ranks; ++r) counts[r] = first[r + 1] - first[r];
    parallel::ranks().gather_all(active.data(), counts);
  }
  return active;
}

void Engine::cut_among_ranks() {
  parallel::Ranks& group = parallel::ranks();
  if (!distributed_) {
    share_.first_block = {0, blocks_.size()};
    first_own_block_ = 0, end_own_block_ = blocks_.size();
    return;
  }
  std::vector<double> cost(blocks_.size());
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    cost[b] = static_cast<double>(blocks_[b].end_active - blocks_[b].first_pair) + static_cast<double>(blocks_[b].end - blocks_[b].first);
  const bool first_cut = !has_cut();
  if (!first_cut) share_.imbalance = cut_imbalance(cost, share_.first_block);
  // A new cut moves contacts to other ranks: only where every rank holds every history.
  if (first_cut || (shared_ == Shared::all && share_.imbalance > rebalance_threshold)) {
    std::vector<std::size_t> first_block = cut_blocks(cost, group.size());
    const bool at_resort = w_.step > 0 && resort_due();  // not the constructor's sort
    if (std::vector<std::size_t> asked = test_cut(blocks_.size(), group.size()); !at_resort && !asked.empty())
      first_block = std::move(asked);
    if (first_cut || first_block != share_.first_block) ++share_.cuts;
    share_.first_block = std::move(first_block);
    share_.imbalance = cut_imbalance(cost, share_.first_block);
  }
  share_.largest_imbalance = std::max(share_.largest_imbalance, share_.imbalance);
  const std::size_t me = static_cast<std::size_t>(group.rank());
  first_own_block_ = share_.first_block[me], end_own_block_ = share_.first_block[me + 1];
}

// Every rank lists the same pairs and slots; each keeps what it exchanges, in ascending order on
// both sides of every peer.
void Engine::make_peer_lists() {
  share_.peers.clear();
  glued_indices_.clear();
  if (!distributed_) return;
  for (const World::GluedLayer& layer : w_.glued)
    for (std::uint32_t id = layer.first; id < layer.first + layer.count; ++id) glued_indices_.push_back(w_.particles.index_of(id));
  std::sort(glued_indices_.begin(), glued_indices_.end());
  const parallel::Ranks& group = parallel::ranks();
  const std::size_t ranks = static_cast<std::size_t>(group.size()), me = static_cast<std::size_t>(group.rank());
  std::vector<std::size_t> owner_of_block(blocks_.size());
  for (std::size_t r = 0; r < ranks; ++r)
    for (std::size_t b = share_.first_block[r]; b < share_.first_block[r + 1]; ++b) owner_of_block[b] = r;
  std::vector<std::uint32_t> firsts(blocks_.size());
  std::vector<std::size_t> first_exports(blocks_.size());
  for (std::size_t b = 0; b < blocks_.size(); ++b) firsts[b] = blocks_[b].first, first_exports[b] = blocks_[b].first_export;
  const auto owner_of = [&](std::uint32_t p) {
    return owner_of_block[static_cast<std::size_t>(std::upper_bound(firsts.begin(), firsts.end(), p) - firsts.begin()) - 1];
  };
  std::vector<Peer> by_rank(ranks);
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    const std::size_t r = owner_of_block[b];
    for (std::size_t k = blocks_[b].first_pair; k < blocks_[b].end_active; ++k) {
      const std::uint32_t j = pairs_[k].j;
      const std::size_t o = owner_of(j);
      if (o == r) continue;
      if (r == me) by_rank[o].receive_bodies.push_back(j);
      else if (o == me) by_rank[r].send_bodies.push_back(j);
    }
  }
  for (const WallPair& p : wall_pairs_.keys()) {  // every rank evaluates every wall contact
    const std::size_t o = owner_of(p.particle);
    if (o != me) {
      by_rank[o].receive_bodies.push_back(p.particle);
      continue;
    }
    for (std::size_t r = 0; r < ranks; ++r)
      if (r != me) by_rank[r].send_bodies.push_back(p.particle);
  }
  for (std::size_t k = 0; k < import_slot_.size(); ++k) {
    const std::uint32_t slot = import_slot_[k];
    const std::size_t from = owner_of_block[static_cast<std::size_t>(std::upper_bound(first_exports.begin(), first_exports.end(), slot) -
                                                                     first_exports.begin()) - 1];
    const std::size_t to = owner_of(import_target_[k]);
    if (from == to) continue;
    if (from == me) by_rank[to].send_slots.push_back(slot);
    else if (to == me) by_rank[from].receive_slots.push_back(slot);
  }
  const auto ascending = [](std::vector<std::uint32_t>& v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  };
  for (std::size_t r = 0; r < ranks; ++r) {
    Peer& p = by_rank[r];
    ascending(p.send_bodies), ascending(p.receive_bodies), ascending(p.send_slots), ascending(p.receive_slots);
    if (p.send_bodies.empty() && p.receive_bodies.empty() && p.send_slots.empty() && p.receive_slots.empty()) continue;
    p.rank = static_cast<int>(r);
    share_.peers.push_back(std::move(p));
  }
}

// ---- a step's exchanges -----------------------------------------------------------------------

void Engine::send_ghosts() {
  ParticleStore& ps = w_.particles;
  std::vector<parallel::Message> messages;
  for (Peer& p : share_.peers) {
    p.motion_buffer.resize(p.send_bodies.size() + p.receive_bodies.size());
    for (std::size_t k = 0; k < p.send_bodies.size(); ++k) {
      const Body& b = ps.body[p.send_bodies[k]];
      p.motion_buffer[k] = {b.x, b.v, b.w};
    }
    messages.push_back({p.rank, p.motion_buffer.data(), p.send_bodies.size() * sizeof(Motion), p.motion_buffer.data() + p.send_bodies.size(),
                        p.receive_bodies.size() * sizeof(Motion)});
  }
  parallel::ranks().exchange(messages);
  for (Peer& p : share_.peers)
    for (std::size_t k = 0; k < p.receive_bodies.size(); ++k) {
      Body& b = ps.body[p.receive_bodies[k]];
      const Motion& m = p.motion_buffer[p.send_bodies.size() + k];
      b.x = m.x, b.v = m.v, b.w = m.w;
    }
}

void Engine::send_exports() {
  std::vector<parallel::Message> messages;
  for (Peer& p : share_.peers) {
    p.export_buffer.resize(p.send_slots.size() + p.receive_slots.size());
    for (std::size_t k = 0; k < p.send_slots.size(); ++k) p.export_buffer[k] = exports_[p.send_slots[k]];
    messages.push_back({p.rank, p.export_buffer.data(), p.send_slots.size() * sizeof(Export), p.export_buffer.data() + p.send_slots.size(),
                        p.receive_slots.size() * sizeof(Export)});
  }
  parallel::ranks().exchange(messages);
  for (Peer& p : share_.peers)
    for (std::size_t k = 0; k < p.receive_slots.size(); ++k) exports_[p.receive_slots[k]] = p.export_buffer[p.send_slots.size() + k];
}

void Engine::share_block_totals(bool full) {
  BinaryWriter out;
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b) pack_totals(out, totals_[b], full);
  std::string all;
  if (full) {
    all = parallel::ranks().gather_all(out.bytes());
  } else {  // each rank's part known in size: one gather, not two
    const std::size_t ranks = share_.first_block.size() - 1;
    std::vector<std::size_t> counts(ranks);
    for (std::size_t r = 0; r < ranks; ++r) counts[r] = (share_.first_block[r + 1] - share_.first_block[r]) * fixed_totals_bytes;
    all.assign(blocks_.size() * fixed_totals_bytes, '\0');
    std::copy(out.bytes().begin(), out.bytes().end(), all.begin() + static_cast<std::ptrdiff_t>(first_own_block_ * fixed_totals_bytes));
    parallel::ranks().gather_all(all.data(), counts);
  }
  BinaryReader in(all);
  BlockTotals theirs;
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    if (b >= first_own_block_ && b < end_own_block_) {
      unpack_totals(in, theirs, full);  // this rank's own, as it sent them
      continue;
    }
    unpack_totals(in, totals_[b], full);
  }
}

// Each rank's part of a per-block or per-particle array to every rank, in place.
template <class T>
void Engine::share_ranges(std::vector<T>& values, std::size_t (Engine::*first_of)(std::size_t) const) {
  const std::size_t ranks = share_.first_block.size() - 1;
  std::vector<std::size_t> counts(ranks);
  for (std::size_t r = 0; r < ranks; ++r) counts[r] = ((this->*first_of)(r + 1) - (this->*first_of)(r)) * sizeof(T);
  parallel::ranks().gather_all(values.data(), counts);
}

std::size_t Engine::rank_first_block(std::size_t r) const { return share_.first_block[r]; }

// A wall's load is its plane's reaction and its glued spheres' loads (wall_load): every rank's
// servo and measurement read them, so each rank's glued spheres' loads go to every rank.
void Engine::share_glued_loads() {
  ParticleStore& ps = w_.particles;
  const std::size_t me = static_cast<std::size_t>(parallel::ranks().rank());
  const auto mine = [&](std::uint32_t p) { return p >= rank_first_particle(me) && p < rank_first_particle(me + 1); };
  std::vector<Load> my_loads;
  for (const std::uint32_t p : glued_indices_)
    if (mine(p)) my_loads.push_back(ps.load[p]);
  // The ranks' particles are consecutive ranges in rank order and glued_indices_ ascends: the
  // gathered loads are in glued_indices_' order.
  const std::vector<Load> all = parallel::ranks().gather_all(my_loads);
  for (std::size_t k = 0; k < glued_indices_.size(); ++k)
    if (!mine(glued_indices_[k])) ps.load[glued_indices_[k]] = all[k];
}

void Engine::share_motion_totals() { share_ranges(motion_totals_, &Engine::rank_first_block); }

void Engine::share(Shared level) {
  if (!distributed_ || shared_ >= level) return;
  const parallel::Traffic before = parallel::ranks().traffic();
  ParticleStore& ps = w_.particles;
  if (shared_ < Shared::bodies) share_ranges(ps.body, &Engine::rank_first_particle);
  if (level >= Shared::particles && shared_ < Shared::particles) share_ranges(ps.load, &Engine::rank_first_particle);
  if (level == Shared::all) {
    share_ranges(displacement_, &Engine::rank_first_particle);
    share_ranges(pairs_.keys(), &Engine::rank_first_pair);
    const std::size_t me = static_cast<std::size_t>(parallel::ranks().rank()), ranks = share_.first_block.size() - 1;
    const std::string all = parallel::ranks().gather_all(pairs_.pack_histories(rank_first_pair(me), rank_first_pair(me + 1)));
    std::size_t at = 0;
    const std::size_t row = pairs_.history_row_bytes();
    for (std::size_t r = 0; r < ranks; ++r) {
      const std::size_t first = rank_first_pair(r), end = rank_first_pair(r + 1), bytes = (end - first) * row;
      if (r != me) pairs_.unpack_histories(std::string_view(all).substr(at, bytes), first, end);
      at += bytes;
    }
  }
  shared_ = level;
  ++share_.whole_shares;
  share_.whole_share_traffic += parallel::ranks().traffic() - before;
}

}  // namespace granite::engine
