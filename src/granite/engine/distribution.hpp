#pragma once
// How the engine's blocks are shared among the ranks of an MPI run (parallel/ranks.hpp).
//
// The blocks (engine.hpp) are the unit: rank r evaluates the pairs of, and moves the particles of,
// the blocks [first_block[r], first_block[r + 1]), a contiguous run of blocks along the
// space-filling curve, so a subdomain of the periodic cell's fractional coordinates (the curve is
// drawn over them). The runs are cut by the blocks' cost, their active pairs plus their particles
// (a start's first cut, before any pair is found, by the particles, made again by cost at the
// first list), and cut again at a re-sort when the costliest rank carries more than
// rebalance_threshold times the mean. Whatever the cut, every block is evaluated as a lone process
// evaluates it, from the same records in the same order, and every sum over blocks is taken over
// all of them in block order on every rank: the bits do not depend on the number of ranks
// (docs/architecture.md, "Many processes").
//
// Each rank holds every particle's record, and the pairs of its own blocks with their histories
// (every rank's pairs only after a load or a share of the whole state, until its next step). At each step it
// refreshes only the records its pairs read (the ghosts: the second particles of its active pairs
// that other ranks move, and every particle listed against a wall, whose contacts every rank holds
// and evaluates: their motion), and sends the forces its pairs put on other ranks' particles
// (their export slots). At a list rebuild or inner-list update each rank tells the others which
// ghosts it needs, which second particles its listed pairs have, and which of their particles
// its slots target. A rebuild's search reads the positions near the rank, which the others send
// it (its halo, refresh_halo in halo.cpp); an inner-list update those of its listed pairs' second
// particles (refresh_listed). A measuring step's sums over the particles are each block's, added
// in block order (measuring.cpp), and it brings every rank the tracked particles' records only
// (at a snapshot, those listed against a wall too). The particles' records are shared (each
// rank's part to every rank) where a step reads all of them: a re-sort (with the displacements),
// a checkpoint, a measuring step whose reader takes every record (the Python module's
// contacts, a script's on_output), and a reader of the whole run between steps (the end of a
// random packing's growth, of a Python script's call).
// At a re-sort, and at a new cut, a rank sends each of its pairs, with its history, to the rank
// that now moves its first particle; at a checkpoint every rank's pairs go to rank 0, which
// writes it.
// A snapshot's contact records stay on the rank that evaluated them (io/snapshots.hpp).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "granite/engine/pair_blocks.hpp"
#include "granite/engine/particles.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::engine {

// A re-sort rebalances when the costliest rank's blocks cost more than this times the mean.
inline constexpr double rebalance_threshold = 1.1;
// The cut GRANITE_TEST_CUT="B1,B2,...", the first block of ranks 1 to P - 1, asks in place of
// the cut by cost at every cut but a re-sort's (for the test that the rebalance at a re-sort keeps
// the bits); empty when it is not set or does not fit `blocks` and `ranks`.
std::vector<std::size_t> test_cut(std::size_t blocks, int ranks);

// What a ghost's record changes by in a step: position, velocity, spin (the radius, mass, material
// and id change only between steps, on every rank alike, or at a re-sort, which shares them).
struct Motion {
  Vec3 x, v, w;
};

// What one rank exchanges with another at every step, in the order both sides list it.
struct Peer {
  int rank = 0;
  std::vector<std::uint32_t> send_bodies, receive_bodies;  // particles (store indices), ascending
  std::vector<std::uint32_t> send_listed, receive_listed;  // of all the listed pairs, not only the active
  std::vector<std::uint32_t> send_slots, receive_slots;    // export slots, ascending
  // A round's values, those sent then those received, kept from round to round (no allocation in a step).
  std::vector<Motion> motion_buffer;
  std::vector<Export> export_buffer;
  std::vector<Vec3> position_buffer;
  std::vector<std::uint16_t> count_buffer;
};

// One round of messages with every peer: to each, get(i) for each index i of its `sent` list;
// from each, one value for each index of its `received` list, handed to put(i, value). Both
// sides list the same indices in the same order, so a value needs no index beside it.
template <class T, class Get, class Put>
void peer_round(std::vector<Peer>& peers, std::vector<T> Peer::*buffer, std::vector<std::uint32_t> Peer::*sent,
                std::vector<std::uint32_t> Peer::*received, Get get, Put put) {
  std::vector<parallel::Message> messages;
  messages.reserve(peers.size());
  for (Peer& p : peers) {
    const std::vector<std::uint32_t>& out = p.*sent;
    const std::vector<std::uint32_t>& in = p.*received;
    std::vector<T>& values = p.*buffer;
    values.resize(out.size() + in.size());
    for (std::size_t k = 0; k < out.size(); ++k) values[k] = get(out[k]);
    messages.push_back({p.rank, values.data(), out.size() * sizeof(T), values.data() + out.size(), in.size() * sizeof(T)});
  }
  parallel::ranks().exchange(messages);
  for (Peer& p : peers) {
    const std::vector<std::uint32_t>& out = p.*sent;
    const std::vector<std::uint32_t>& in = p.*received;
    const std::vector<T>& values = p.*buffer;
    for (std::size_t k = 0; k < in.size(); ++k) put(in[k], values[out.size() + k]);
  }
}

struct RankShare {
  std::vector<std::size_t> first_block;  // size ranks + 1
  std::vector<Peer> peers;               // this rank's, those it exchanges anything with
  double imbalance = 1.0;                // the costliest rank's cost over the mean, at the last cut
  double largest_imbalance = 1.0;        // the largest seen at a cut or a re-sort
  std::int64_t cuts = 0;                 // the first, and every later cut that moved blocks to another rank
  std::int64_t whole_shares = 0;         // of the whole state, or its records (distribution.hpp)
  parallel::Traffic whole_share_traffic;  // this rank's part of the traffic, in them
  std::int64_t halo_refreshes = 0;        // of the positions a rebuild or an inner-list update reads
  parallel::Traffic halo_traffic;         // this rank's part of the traffic, in them
};

// The runs of consecutive blocks, one per rank, that share `cost` (per block) most evenly: rank
// r starts at the first block where the cost before it reaches r / ranks of the total.
std::vector<std::size_t> cut_blocks(const std::vector<double>& cost, int ranks);
// The step GRANITE_TEST_RANK_FAULT=RANK:STEP names for this rank, or -1.
std::int64_t rank_fault_step(int rank);
// The costliest rank's cost over the mean under a cut.
double cut_imbalance(const std::vector<double>& cost, const std::vector<std::size_t>& first_block);

}  // namespace granite::engine
