#pragma once
// The blocks a step's pair pass works in (engine.hpp: the particles in curve order, cut into
// blocks evaluated in parallel and shared among the ranks) and what the pass hands a block and
// takes back from it: its export slots, its totals, its window of contact records, the step's
// context. Apart from the law's pass (contact_pass.hpp) so that the engine's parts which cut,
// share and sum the blocks (distribution, lists, measuring) need not see the per-law template.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "granite/core/vec3.hpp"
#include "granite/engine/contact_table.hpp"
#include "granite/engine/world.hpp"
#include "granite/measure/contact_sums.hpp"

namespace granite::engine {

// The first overlap beyond the world's limit found in a step.
struct OverlapFault {
  std::uint32_t i, j;  // j = UINT32_MAX: a wall, index `wall`
  std::size_t wall;
  double ratio;
};

// A block of consecutive particles and the listed pairs whose first particle it holds.
struct Block {
  std::uint32_t first = 0, end = 0;          // particles [first, end)
  std::size_t first_pair = 0, end_pair = 0;  // pairs whose i it holds
  std::size_t end_active = 0;                // [first_pair, end_active): the active ones
  std::size_t first_export = 0;              // its first export slot
  std::size_t first_import = 0, end_import = 0;
  bool holds(std::uint32_t p) const { return p >= first && p < end; }
};

// The force and torque of a pair on its j when j lies in another block.
struct Export {
  Vec3 force, torque;
};

// Where a block writes its contact records on a measuring step that keeps them: into the step's
// list, at a place as long as its active pairs, which the engine closes up after the pass
// (engine.cpp), so that a snapshot's records are held once.
struct RecordWindow {
  measure::ContactRecord* records = nullptr;
  double* histories = nullptr;  // the law's history width of doubles a record
  std::size_t count = 0;        // written
};

// What a block sums, then added over the blocks in order. Summed in a local and stored once, on a
// cache line of its own: threads never write to the same line while they run.
struct alignas(64) BlockTotals {
  double friction = 0.0, contact_damping = 0.0, boundary_power = 0.0;
  Mat3 force_branch, stiffness;
  std::optional<OverlapFault> fault;
  measure::ContactSums measured;  // on a full measuring step: fabric, counts, energies
  RecordWindow records;           // on one that keeps the contact records
};

// One step's pair pass, as the engine hands it to the law's pass.
struct PairPassContext {
  World& world;
  ContactTable<Pair>& pairs;
  std::vector<Export>& exports;
  bool periodic;
  Mat3 H, L;  // the cell's edges and velocity gradient (zero without a cell)
  Mat3 L_last;  // the cell's velocity gradient of the last step: the pairs' relative motion in it
  double dt;
  bool stress;                 // a measuring step: sum the stress and stiffness
  measure::ContactSums* full;  // a full measuring step: its sums (the per-particle counts)
};

}  // namespace granite::engine
