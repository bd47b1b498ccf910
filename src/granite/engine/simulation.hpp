#pragma once
// A run's world and engine: builds the world from a Setup, and the engine with the contact pass of
// its law (law_registry.hpp). The law is chosen once: a virtual call per block, never per contact.
#include <memory>
#include <string>
#include <string_view>

#include "granite/engine/engine.hpp"
#include "granite/engine/setup.hpp"
#include "granite/engine/step_control.hpp"
#include "granite/measure/measurement.hpp"

namespace granite::engine {

class Simulation {
 public:
  using Warn = void (*)(const std::string&);
  explicit Simulation(const Setup& setup, Warn warn = nullptr);
  // The same, but the setup's particle list is freed as soon as the world holds the particles,
  // before the engine makes its lists: a smaller peak memory. The rest of the setup is kept.
  explicit Simulation(Setup&& setup, Warn warn = nullptr);

  World& world() { return *world_; }
  const World& world() const { return *world_; }
  std::string_view law_name() const;
  // What its contact histories follow (law_registry.hpp, contact_history_kind).
  const std::string& history_kind() const { return history_kind_; }
  std::int64_t rebuilds() const;
  std::size_t listed_pairs() const;
  std::size_t active_pairs() const;     // the listed pairs evaluated at each step (engine.hpp, inner list)
  std::int64_t activations() const;     // inner-list updates, rebuilds included
  void set_rebuild_every(std::int64_t steps);  // 0: only when the skin requires it
  // Re-sort the particles along the space-filling curve every `steps` (0: never; the default is
  // every 1,000 steps from 4,096 particles on, see engine.hpp).
  void set_spatial_sort_interval(std::int64_t steps);
  std::size_t blocks() const;        // the fixed blocks the contact pass is cut into
  std::size_t export_slots() const;  // pairs whose second particle lies in another block
  // An MPI run's cut of the blocks among its ranks (engine/distribution.hpp).
  const RankShare& rank_share() const;
  // In an MPI run, makes every rank's copy of the particles and their loads current (each rank
  // moves its own); every rank calls it at the same step. Nothing in one process.
  void share_particles() { engine_->share_particles(); }

  void advance(std::int64_t steps);
  // One step that also measures the state (at the step's force evaluation), keeping `records`.
  measure::Measurement step_and_measure(measure::Records records = measure::Records::none);
  // The same step measured for the caller's outputs only: the control sees an unmeasured step (it
  // keeps the unbalanced force of the last measuring step), so the state after it has the bits
  // advance(1) gives.
  measure::Measurement step_and_observe();
  const measure::ContactSums& last_sums() const { return sums_; }
  // A control called after every step (step_control.hpp); null detaches it. Not owned: it must
  // outlive its attachment.
  void set_control(StepControl* control) { control_ = control; }

  // Checkpoints: the world's changing state and the contact histories. `load` needs a simulation
  // built from the same case.
  void save(BinaryWriter& out) const;
  // The same into rank 0's `out` alone in an MPI run (a file rank 0 writes): every rank calls it
  // at the same step, and no rank holds the whole contact list beyond it (Engine::save_on_root).
  void save_on_root(BinaryWriter& out) const;
  void load(BinaryReader& in);

 private:
  Simulation(World world, const Setup& setup);
  // A case that starts from a saved state: the saved particle order, forces and clock, and with
  // the contacts the saved lists (else lists made afresh).
  void adopt(const StartSetup& start);
  // `measuring`: a measuring step of the caller's, whose measurement the control sees (the
  // first step's measurement, the energy reference, is the simulation's own).
  measure::Measurement measured_step(bool measuring, measure::Records records);
  std::unique_ptr<World> world_;  // the engine keeps a reference: the world must not move
  std::string history_kind_;
  std::unique_ptr<Engine> engine_;
  measure::ContactSums sums_;
  bool initial_energy_set_ = false;
  StepControl* control_ = nullptr;
};

}  // namespace granite::engine
