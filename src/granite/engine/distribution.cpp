// The engine's part in an MPI run (distribution.hpp says what each rank does): the cut of the
// blocks among the ranks, the peers' lists and the exchanges of a step. The halo of a rebuild,
// a measuring step's sums and the shares of the whole state have files of their own (halo.cpp,
// measuring.cpp, state_shares.cpp).
#include "granite/engine/distribution.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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

// A block's totals as bytes, and on a full measuring step its measurements too: a fixed size.
constexpr std::size_t fixed_totals_bytes = 3 * sizeof(double) + 2 * sizeof(Mat3) + 1 + sizeof(OverlapFault);
constexpr std::size_t measured_totals_bytes = sizeof(Mat3) + 2 * sizeof(std::int64_t) + 4 * sizeof(double);

void pack_totals(BinaryWriter& out, const BlockTotals& t, bool full) {
  out.put(t.friction), out.put(t.contact_damping), out.put(t.boundary_power);
  out.put(t.force_branch), out.put(t.stiffness);
  out.put<std::uint8_t>(t.fault.has_value());
  out.put(t.fault.value_or(OverlapFault{}));
  if (!full) return;
  const measure::ContactSums& m = t.measured;
  out.put(m.fabric), out.put(m.contacts), out.put(m.sliding), out.put(m.normal_force);
  out.put(m.elastic_normal), out.put(m.elastic_tangential), out.put(m.elastic_rolling);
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
}

}  // namespace

// ---- the cut and the peers --------------------------------------------------------------------

std::size_t Engine::rank_first_particle(std::size_t r) const {
  const std::size_t b = share_.first_block[r];
  return b < blocks_.size() ? blocks_[b].first : w_.particles.size();
}

// This rank's pairs in its list: its blocks' (none for a rank without a block).
std::size_t Engine::own_first_pair() const {
  return first_own_block_ < end_own_block_ ? blocks_[first_own_block_].first_pair : 0;
}
std::size_t Engine::own_end_pair() const { return first_own_block_ < end_own_block_ ? blocks_[end_own_block_ - 1].end_pair : 0; }

// The rank that moves particle p: the last whose first particle is not past p (a rank without a
// block starts where the next one does).
std::size_t Engine::owner_of_particle(std::uint32_t p) const {
  std::size_t low = 0, high = share_.first_block.size() - 1;  // the owner is in [low, high)
  while (high - low > 1) {
    const std::size_t middle = (low + high) / 2;
    if (rank_first_particle(middle) <= p)
      low = middle;
    else
      high = middle;
  }
  return low;
}

// Whether the blocks are cut among the ranks (from the first make_blocks on).
bool Engine::has_cut() const {
  return share_.first_block.size() == static_cast<std::size_t>(parallel::ranks().size()) + 1 && !blocks_.empty() &&
         share_.first_block.back() == blocks_.size();
}

// The Verlet list (find_pairs). In an MPI run, the rows of this rank's blocks among the `current`
// particles (all when null), which are the pairs it evaluates (each row's list is sorted: the
// rows' lists one after the other, in rank order, are the list one process finds).
std::vector<Pair> Engine::find_listed_pairs(const std::vector<std::uint32_t>* current) const {
  const ParticleStore& ps = w_.particles;
  const boundary::PeriodicCell* cell = w_.cell ? &*w_.cell : nullptr;
  if (!distributed_) return find_pairs(ps, cell, w_.skin);
  const std::size_t me = static_cast<std::size_t>(parallel::ranks().rank());
  return find_pairs(ps, cell, w_.skin, rank_first_particle(me), rank_first_particle(me + 1), current);
}

// Whether the cut changed (the first cut does not: no rank held pairs under another).
bool Engine::cut_among_ranks() {
  parallel::Ranks& group = parallel::ranks();
  if (!distributed_) {
    share_.first_block = {0, blocks_.size()};
    first_own_block_ = 0, end_own_block_ = blocks_.size();
    return false;
  }
  std::vector<double> cost(blocks_.size());
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    cost[b] = static_cast<double>(blocks_[b].end_active - blocks_[b].first_pair) + static_cast<double>(blocks_[b].end - blocks_[b].first);
  const bool first_cut = !has_cut();
  if (!first_cut && !whole_list_) share_ranges(cost, &Engine::rank_first_block);  // a rank knows its own blocks' pairs
  if (!first_cut) share_.imbalance = cut_imbalance(cost, share_.first_block);
  // A new cut gives particles to other ranks: only where every rank holds their records and
  // displacements current (a re-sort, a start, a load). Their pairs follow (make_blocks). A cut
  // made on an empty list (a start's, by the particles alone) is made again by cost at the first
  // list, whatever the imbalance: a pair belongs to the block of its lower id, so blocks can differ
  // in pairs where they do not in particles (bench/README.md, "The cut at a start").
  const bool empty_list = whole_list_ && pairs_.size() == 0;  // the whole list: the same on every rank
  bool moved = false;
  if (first_cut ||
      (shared_ >= Shared::state && (share_.imbalance > rebalance_threshold || (cut_on_empty_list_ && !empty_list)))) {
    std::vector<std::size_t> first_block = cut_blocks(cost, group.size());
    const bool at_resort = w_.step > 0 && resort_due();  // not the constructor's sort
    if (std::vector<std::size_t> asked = test_cut(blocks_.size(), group.size()); !at_resort && !asked.empty())
      first_block = std::move(asked);
    moved = !first_cut && first_block != share_.first_block;
    if (first_cut || moved) ++share_.cuts;
    share_.first_block = std::move(first_block);
    share_.imbalance = cut_imbalance(cost, share_.first_block);
    cut_on_empty_list_ = empty_list;
  }
  share_.largest_imbalance = std::max(share_.largest_imbalance, share_.imbalance);
  const std::size_t me = static_cast<std::size_t>(group.rank());
  first_own_block_ = share_.first_block[me], end_own_block_ = share_.first_block[me + 1];
  return moved;
}

// Each pair of this rank's list to the rank that moves its first particle under the cut, with its
// history; the list is then the pairs this rank was sent, in rank order (the caller sorts it).
void Engine::move_pairs_to_owners() {
  parallel::Ranks& group = parallel::ranks();
  const std::size_t ranks = static_cast<std::size_t>(group.size()), me = static_cast<std::size_t>(group.rank());
  std::vector<std::size_t> first(ranks + 1, 0);  // this rank's pairs grouped by their owner, in list order
  for (const Pair& p : pairs_.keys()) ++first[owner_of_particle(p.i) + 1];
  for (std::size_t r = 0; r < ranks; ++r) first[r + 1] += first[r];
  std::vector<std::uint32_t> from(pairs_.size());
  std::vector<std::size_t> fill(first.begin(), first.end() - 1);
  for (std::size_t c = 0; c < pairs_.size(); ++c) from[fill[owner_of_particle(pairs_[c].i)]++] = static_cast<std::uint32_t>(c);
  pairs_.permute(from);
  // To each rank: its pairs' keys, then their histories (pack_histories).
  const std::size_t row = sizeof(Pair) + pairs_.history_row_bytes();
  std::vector<std::string> out(ranks);
  for (std::size_t r = 0; r < ranks; ++r) {
    if (r == me || first[r + 1] == first[r]) continue;
    out[r].assign(reinterpret_cast<const char*>(pairs_.keys().data() + first[r]), (first[r + 1] - first[r]) * sizeof(Pair));
    out[r] += pairs_.pack_histories(first[r], first[r + 1]);
  }
  std::vector<std::string> in = group.exchange_lists(out);
  std::vector<std::string>().swap(out);
  in[me].assign(reinterpret_cast<const char*>(pairs_.keys().data() + first[me]), (first[me + 1] - first[me]) * sizeof(Pair));
  in[me] += pairs_.pack_histories(first[me], first[me + 1]);
  std::vector<Pair> keys;
  std::string histories;
  std::vector<std::uint64_t> sizes(ranks);
  for (std::size_t r = 0; r < ranks; ++r) {
    sizes[r] = in[r].size() / row;
    const std::size_t key_bytes = sizes[r] * sizeof(Pair);
    keys.resize(keys.size() + sizes[r]);
    std::memcpy(keys.data() + keys.size() - sizes[r], in[r].data(), key_bytes);
    histories.append(in[r], key_bytes);
    std::string().swap(in[r]);
  }
  pairs_.assign(std::move(keys), histories, sizes);
}

// A list of every rank's pairs down to this rank's own (its blocks'), the others' ranges emptied
// (an empty list is every rank's, and stays so).
void Engine::keep_own_pairs() {
  if (!distributed_ || !whole_list_ || !has_cut() || pairs_.size() == 0) return;
  if (shared_ == Shared::all) shared_ = Shared::state;  // the records stay shared, the lists do not
  const std::size_t first = own_first_pair(), end = own_end_pair();
  pairs_.keep(first, end);
  inactive_pairs_ = 0;
  for (std::size_t b = 0; b < blocks_.size(); ++b) {
    Block& block = blocks_[b];
    if (b >= first_own_block_ && b < end_own_block_) {
      block.first_pair -= first, block.end_active -= first, block.end_pair -= first;
      inactive_pairs_ += block.end_pair - block.end_active;
    } else {
      block.first_pair = block.end_active = block.end_pair = 0;
    }
  }
  whole_list_ = false;
}

// The peers' lists, from this rank's own pairs and slots (`slot_targets`, each own slot's target)
// and what the other ranks ask of it. Each rank sends every rank it needs anything from the second
// particles of its active pairs that rank moves (the ghosts it asks for), those of all its listed
// pairs (whose positions an inner-list update reads, refresh_listed) and the targets of its slots
// there, in slot order. The slots a rank receives from rank r keep r's order and go before its own
// where r is lower, after them where r is higher: the rank's slots are then in one process's order
// (block by block, each block's pairs in evaluation order), and so is every particle's sum of its
// imports. Returns how many slots come before its own; `received_targets` gets the received
// slots' targets, in that order. Every list is ascending, the same on both sides of a peer.
std::size_t Engine::make_peer_lists(const std::vector<std::uint32_t>& slot_targets,
                                    std::vector<std::uint32_t>& received_targets) {
  share_.peers.clear();
  glued_indices_.clear();
  for (const World::GluedLayer& layer : w_.glued)
    for (std::uint32_t id = layer.first; id < layer.first + layer.count; ++id) glued_indices_.push_back(w_.particles.index_of(id));
  std::sort(glued_indices_.begin(), glued_indices_.end());
  parallel::Ranks& group = parallel::ranks();
  const std::size_t ranks = static_cast<std::size_t>(group.size()), me = static_cast<std::size_t>(group.rank());
  const auto ascending = [](std::vector<std::uint32_t>& v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  };
  std::vector<Peer> by_rank(ranks);
  std::vector<std::vector<std::uint32_t>> targets(ranks);
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b)
    for (std::size_t k = blocks_[b].first_pair; k < blocks_[b].end_pair; ++k)
      if (const std::uint32_t j = pairs_[k].j; owner_of_particle(j) != me) {
        Peer& owner = by_rank[owner_of_particle(j)];
        owner.receive_listed.push_back(j);
        if (k < blocks_[b].end_active) owner.receive_bodies.push_back(j);
      }
  for (std::size_t s = 0; s < slot_targets.size(); ++s)
    if (const std::size_t o = owner_of_particle(slot_targets[s]); o != me)
      by_rank[o].send_slots.push_back(static_cast<std::uint32_t>(s)), targets[o].push_back(slot_targets[s]);
  // To each rank: [the count of the ghosts asked, the ghosts, the count of the listed asked, the
  // listed, the slots' targets].
  std::vector<std::vector<std::uint32_t>> out(ranks);
  for (std::size_t r = 0; r < ranks; ++r) {
    std::vector<std::uint32_t>&asked = by_rank[r].receive_bodies, &listed = by_rank[r].receive_listed;
    ascending(asked), ascending(listed);
    if (listed.empty() && targets[r].empty()) continue;
    for (const std::vector<std::uint32_t>* part : {&asked, &listed}) {
      out[r].push_back(static_cast<std::uint32_t>(part->size()));
      out[r].insert(out[r].end(), part->begin(), part->end());
    }
    out[r].insert(out[r].end(), targets[r].begin(), targets[r].end());
  }
  const std::vector<std::vector<std::uint32_t>> in = group.exchange_lists(out);
  received_targets.clear();
  std::size_t lower = 0;
  for (std::size_t r = 0; r < ranks; ++r) {
    if (r == me) lower = received_targets.size();
    if (in[r].empty()) continue;
    const auto begin = in[r].begin();
    const std::size_t ghosts = in[r][0], listed = in[r][1 + ghosts], targets_at = 2 + ghosts + listed;
    by_rank[r].send_bodies.assign(begin + 1, begin + 1 + static_cast<std::ptrdiff_t>(ghosts));
    by_rank[r].send_listed.assign(begin + 2 + static_cast<std::ptrdiff_t>(ghosts),
                                  begin + static_cast<std::ptrdiff_t>(targets_at));
    const std::size_t first = received_targets.size() + (r < me ? 0 : slot_targets.size());
    for (std::size_t k = targets_at; k < in[r].size(); ++k)
      by_rank[r].receive_slots.push_back(static_cast<std::uint32_t>(first + k - targets_at)),
          received_targets.push_back(in[r][k]);
  }
  for (Peer& p : by_rank)
    for (std::uint32_t& s : p.send_slots) s += static_cast<std::uint32_t>(lower);
  for (const WallPair& p : wall_pairs_.keys()) {  // every rank holds and evaluates every wall contact
    const std::size_t o = owner_of_particle(p.particle);
    if (o != me) {
      by_rank[o].receive_bodies.push_back(p.particle);
      continue;
    }
    for (std::size_t r = 0; r < ranks; ++r)
      if (r != me) by_rank[r].send_bodies.push_back(p.particle);
  }
  for (std::size_t r = 0; r < ranks; ++r) {
    Peer& p = by_rank[r];
    ascending(p.send_bodies), ascending(p.receive_bodies);
    if (p.send_bodies.empty() && p.receive_bodies.empty() && p.send_listed.empty() && p.receive_listed.empty() &&
        p.send_slots.empty() && p.receive_slots.empty())
      continue;
    p.rank = static_cast<int>(r);
    share_.peers.push_back(std::move(p));
  }
  return lower;
}

// The lists' sizes over the ranks, for the run's statistics and the activation decision, which
// every rank takes alike.
void Engine::count_totals(std::size_t own_slots) {
  const std::vector<std::uint64_t> mine{pairs_.size(), inactive_pairs_, own_slots};
  const std::vector<std::uint64_t> all = distributed_ ? parallel::ranks().gather_all(mine) : mine;
  listed_total_ = inactive_total_ = export_total_ = 0;
  for (std::size_t k = 0; k < all.size(); k += 3)
    listed_total_ += all[k], inactive_total_ += all[k + 1], export_total_ += all[k + 2];
}

// ---- a step's exchanges -----------------------------------------------------------------------

void Engine::send_ghosts() {
  ParticleStore& ps = w_.particles;
  peer_round(
      share_.peers, &Peer::motion_buffer, &Peer::send_bodies, &Peer::receive_bodies,
      [&ps](std::uint32_t i) {
        const Body& b = ps.body[i];
        return Motion{b.x, b.v, b.w};
      },
      [&ps](std::uint32_t i, const Motion& m) {
        Body& b = ps.body[i];
        b.x = m.x, b.v = m.v, b.w = m.w;
      });
}

void Engine::send_exports() {
  peer_round(
      share_.peers, &Peer::export_buffer, &Peer::send_slots, &Peer::receive_slots,
      [this](std::uint32_t s) { return exports_[s]; }, [this](std::uint32_t s, const Export& e) { exports_[s] = e; });
}

void Engine::share_block_totals(bool full) {
  const std::size_t block_bytes = fixed_totals_bytes + (full ? measured_totals_bytes : 0);
  BinaryWriter out;
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b) pack_totals(out, totals_[b], full);
  const std::size_t ranks = share_.first_block.size() - 1;
  std::vector<std::size_t> counts(ranks);
  for (std::size_t r = 0; r < ranks; ++r) counts[r] = (share_.first_block[r + 1] - share_.first_block[r]) * block_bytes;
  std::string all(blocks_.size() * block_bytes, '\0');
  std::copy(out.bytes().begin(), out.bytes().end(), all.begin() + static_cast<std::ptrdiff_t>(first_own_block_ * block_bytes));
  parallel::ranks().gather_all(all.data(), counts);
  BinaryReader in(all);
  BlockTotals theirs;  // this rank's own blocks, read past as they were sent
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    unpack_totals(in, b >= first_own_block_ && b < end_own_block_ ? theirs : totals_[b], full);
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

}  // namespace granite::engine
