#pragma once
// The time-stepping engine, the same for every contact law: it holds the Verlet lists (their
// contact tables, contact_table.hpp), the blocks and their export slots, and advances the world by
// leapfrog steps:
//   neighbours -> contact kinematics -> law (updates history) -> forces and torques
//   -> Cundall damping, gravity -> velocities, positions -> cell and walls -> rebuild check.
// The law's part of a step, the contact kinematics, the law and the scatter of the forces, is its
// ContactPass<Law> (contact_pass.hpp), statically dispatched inside, called once per block.
// Leapfrog (Cundall & Strack 1979; as in PFC and Yade): v(t + dt/2) = v(t - dt/2) + F(t)/m dt,
// x(t + dt) = x(t) + (v(t + dt/2) + L x(t)) dt, so the displacement a law sees in a step is
// exactly v(t - dt/2) dt, the motion since the previous force evaluation.
//
// Parallel and deterministic (OpenMP). The particles, sorted along a space-filling curve, are cut
// into a fixed number of blocks that depends on N only, never on the thread count. A block's pairs
// (those whose first particle it holds) are evaluated in list order, in batches: gather, a
// vectorised pass for the kinematics and the law, then the forces are added to the block's own
// particles; a force on a particle of another block goes to that pair's export slot instead. Once
// every block is done, each block adds its imports in slot order. So every particle sums the same
// terms in the same order whatever the number of threads, and energies, stress sums and a measuring
// step's measurements are summed per block, then over the blocks in order: 1 and 2 threads give the
// same bits. The ranks of an MPI run share the blocks the same way (distribution.hpp): each
// evaluates and moves a run of them, and every rank sums over all blocks in order.
//
// Inner list. Of the listed pairs (surfaces closer than the skin at the last rebuild), only the
// active ones are evaluated at each step: those closer than the inner skin (a tenth of the skin,
// more when the lists are rebuilt often) at the last activation. The others cannot touch before
// two surfaces have closed by that much, which the activation criterion watches as the rebuild
// criterion watches the skin; they hold no history and add no force, so skipping them changes no
// bit. In each block the active pairs come first, in list order. In the dense random packing of
// benchmark B2 a quarter of the listed pairs are inactive.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "granite/core/binary.hpp"
#include "granite/engine/contact_pass.hpp"
#include "granite/engine/contact_table.hpp"
#include "granite/engine/distribution.hpp"
#include "granite/engine/world.hpp"
#include "granite/measure/contact_sums.hpp"

namespace granite::engine {

// Below this many particles the store is not re-sorted: it fits in the caches anyway.
inline constexpr std::size_t spatial_sort_threshold = 4096;
inline constexpr std::int64_t default_spatial_sort_interval = 1000;  // steps
// The inner skin, as a fraction of the skin: 0.1 when the lists last well, more when they do not.
// An activation costs about one step, and the surfaces close at about the same rate from one
// rebuild to the next, so 50 / (steps between the last two rebuilds) keeps the activations near
// one per 50 steps; from 1 on (lists rebuilt within 50 steps) every listed pair is active. The
// measurements behind these constants: bench/README.md, "The engine's constants".
inline constexpr double smallest_inner_skin_fraction = 0.1;
inline constexpr double steps_per_activation = 50.0;

class Engine {
 public:
  // Sorts the particles (from spatial_sort_threshold on) and builds the lists.
  Engine(std::unique_ptr<ContactPassInterface> pass, World& world);

  std::string_view law_name() const { return pass_->law_name(); }
  std::int64_t rebuilds() const { return rebuilds_; }
  std::int64_t activations() const { return activations_; }
  // Over the whole run (an MPI run's ranks each hold their own pairs and slots).
  std::size_t listed_pairs() const { return listed_total_; }
  std::size_t active_pairs() const { return listed_total_ - inactive_total_; }
  std::size_t blocks() const { return blocks_.size(); }
  std::size_t export_slots() const { return export_total_; }
  // A forced rebuild interval is for runs that change the radii between steps (a packing that
  // grows its spheres): the activation criterion does not see that, so every listed pair is then
  // active.
  void set_rebuild_every(std::int64_t steps);
  // Re-sort the store along the space-filling curve at every multiple of `steps` (0: never). The
  // sort steps depend on the step count only, so the run does not depend on the rebuild interval.
  void set_spatial_sort_interval(std::int64_t steps) { sort_interval_ = steps; }

  // One time step; on a measuring step `sums` collects the contact measurements at time t.
  void step(measure::ContactSums* sums);

  // Checkpoints: the whole lists in key order (with each pair's active and touching flags), the
  // histories of the touching contacts, and the state of the rebuild and activation criteria, so
  // a resumed run rebuilds and activates its lists at the same steps as an uninterrupted one and
  // ends with the same lists (forces never depend on when lists are built, their statistics do).
  void save(BinaryWriter& out) const;
  // The same on rank 0 alone in an MPI run: every rank calls it at the same step, shares the
  // particles' state and sends rank 0 its pairs, which rank 0 saves as one process's list, one
  // rank's part at a time; the other ranks write nothing.
  void save_on_root(BinaryWriter& out);
  void load(BinaryReader& in);
  // Lists made afresh for particles the world was given since (a saved state without its
  // contacts), as at construction.
  void restart_lists();

  // In an MPI run (distribution.hpp): makes every rank's copy of the particles and their loads
  // current, before a measurement reads them; `synchronize` the contact lists and their histories
  // too, before a checkpoint. Every rank calls them at the same step. Nothing in one process.
  void share_particles() { share(Shared::particles); }
  // The particles' records, loads and the rebuild criterion's displacements, before a checkpoint.
  void share_state() { share(Shared::state); }
  // The tracked particles' records and loads current on every rank, for the files rank 0 writes
  // at a measuring step, and with `wall_listed` those of the particles listed against a wall, whose
  // wall contacts the last rank's snapshot piece draws from their centres (every rank calls it at
  // the same step; nothing in one process).
  void share_tracked(bool wall_listed);
  void synchronize() { share(Shared::all); }
  const RankShare& rank_share() const { return share_; }

 private:
  struct alignas(64) MotionTotals {
    double local_damping = 0.0, body_work = 0.0;
    double driven_work = 0.0;  // done by fixed particles moving at their own velocity
    double largest_displacement2 = 0.0, largest_radius = 0.0;  // for the rebuild criterion
  };

  std::unique_ptr<ContactPassInterface> pass_;
  World& w_;
  std::optional<OverlapFault> overlap_fault_;
  ContactTable<Pair> pairs_;
  ContactTable<WallPair> wall_pairs_;
  std::vector<Block> blocks_;
  std::vector<Export> exports_;
  std::vector<std::uint32_t> import_slot_, import_target_;  // by target block, then target, then slot
  std::vector<BlockTotals> totals_;
  std::vector<MotionTotals> motion_totals_;
  std::vector<measure::ParticleSums> particle_totals_;  // a measuring step's, by block
  // Reference for the rebuild criterion.
  std::vector<Vec3> displacement_;  // fluctuating displacement since the last activation
  double largest_displacement_ = 0.0, largest_radius_ = 0.0;  // over the particles, after the last step
  Mat3 edges_at_rebuild_, edges_at_activation_;
  double moved_before_activation_ = 0.0;  // the largest displacements of the activations since the rebuild, summed
  std::vector<Vec3> wall_points_at_rebuild_;
  std::size_t inactive_pairs_ = 0;
  std::size_t listed_total_ = 0, inactive_total_ = 0, export_total_ = 0;  // over the ranks
  double inner_fraction_ = smallest_inner_skin_fraction;
  std::int64_t step_at_rebuild_ = 0;
  std::int64_t rebuilds_ = 0, activations_ = 0;
  std::int64_t rebuild_every_ = 0;
  std::int64_t sort_interval_ = 0;
  // An MPI run's share of the blocks (distribution.cpp): this rank evaluates and moves
  // [first_own_block_, end_own_block_), every block in one process.
  bool distributed_ = false;
  RankShare share_;
  std::size_t first_own_block_ = 0, end_own_block_ = 0;
  std::vector<std::uint32_t> glued_indices_;  // the rough walls' glued spheres, ascending store indices
  // What every rank holds current: everything, the whole list too (after construction, a load, a
  // synchronize); the particles' records, loads and displacements (a re-sort's need); their
  // records and loads; their records; or only what its own blocks read (after a step).
  enum class Shared { none, bodies, particles, state, all };
  Shared shared_ = Shared::all;
  // Whether this rank's list holds every rank's pairs (from construction, a load or a share of
  // everything to the next step or cut), or its own blocks' alone (distribution.hpp); always in
  // one process.
  bool whole_list_ = true;
  bool cut_on_empty_list_ = false;  // the last cut was made before any pair was found (by the particles alone)
  // The step at which this rank raises a RankFault of its own (GRANITE_TEST_RANK_FAULT=RANK:STEP,
  // for the test that every rank stops when one fails alone); -1: none.
  std::int64_t rank_fault_step_ = -1;

  [[noreturn]] void report_overlap_fault() const;
  void pair_forces(measure::ContactSums* sums);
  void place_records(measure::ContactSums& full);
  void close_up_records(measure::ContactSums& full);
  void integrate();
  void integrate_block(std::size_t b);
  void sum_particles(measure::ContactSums& sums);
  void send_contact_counts(std::vector<std::uint16_t>& contacts);
  double pair_closing(double moved, const Mat3& edges_then) const;
  bool needs_rebuild() const;
  bool needs_activation() const;
  double inner_skin() const;
  // Whether pair p's surfaces are closer than `inner`, in the cell of edges H.
  bool within(const Pair& p, const Mat3& H, double inner) const;
  void rebuild();
  void activate(bool fresh_list);
  void make_blocks();
  void block_ranges();
  void make_exports();
  void keep_own_pairs();
  void put_active_first() { arrange(true); }
  void list_order();
  void arrange(bool active_first);
  void sort_particles();
  bool resort_due() const { return sort_interval_ > 0 && w_.step % sort_interval_ == 0; }  // at the end of a step
  std::vector<Pair> find_listed_pairs(const std::vector<std::uint32_t>* current) const;
  std::vector<std::uint32_t> refresh_halo();
  void refresh_listed();
  bool has_cut() const;
  bool cut_among_ranks();
  void move_pairs_to_owners();
  std::size_t make_peer_lists(const std::vector<std::uint32_t>& slot_targets, std::vector<std::uint32_t>& received_targets);
  void count_totals(std::size_t own_slots);
  void send_ghosts();
  void send_exports();
  void share_block_totals(bool full);
  void share_motion_totals();
  void share_glued_loads();
  void share_lists();
  void gather_own_pairs(ContactTable<Pair>& whole) const;
  void save_besides_pairs(BinaryWriter& out) const;
  void share(Shared level);
  template <class T>
  void share_ranges(std::vector<T>& values, std::size_t (Engine::*first_of)(std::size_t) const);
  std::size_t rank_first_block(std::size_t r) const;
  std::size_t rank_first_particle(std::size_t r) const;
  std::size_t own_first_pair() const;
  std::size_t own_end_pair() const;
  std::size_t owner_of_particle(std::uint32_t p) const;
};

// Each rank's part of a per-block or per-particle array to every rank, in place.
template <class T>
inline void Engine::share_ranges(std::vector<T>& values, std::size_t (Engine::*first_of)(std::size_t) const) {
  const std::size_t ranks = share_.first_block.size() - 1;
  std::vector<std::size_t> counts(ranks);
  for (std::size_t r = 0; r < ranks; ++r) counts[r] = ((this->*first_of)(r + 1) - (this->*first_of)(r)) * sizeof(T);
  parallel::ranks().gather_all(values.data(), counts);
}

}  // namespace granite::engine
