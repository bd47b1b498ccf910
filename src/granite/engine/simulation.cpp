#include "granite/engine/simulation.hpp"

#include <stdexcept>

#include "granite/engine/law_registry.hpp"
#include "granite/engine/start_state.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::engine {

namespace {
World release_particles(World&& world, Setup& setup) {
  std::vector<ParticleSetup>().swap(setup.particles);
  return std::move(world);
}
}  // namespace

Simulation::Simulation(const Setup& setup, Warn warn) : Simulation(build_world(setup, warn), setup) {}

Simulation::Simulation(Setup&& setup, Warn warn) : Simulation(release_particles(build_world(setup, warn), setup), setup) {}

Simulation::Simulation(World world, const Setup& setup)
    : world_(std::make_unique<World>(std::move(world))),
      history_kind_(setup.law.history_kind()),
      engine_(std::make_unique<Engine>(setup.law.entry().make_pass(setup.law.values(), setup.law.resistance()), *world_)) {
  if (setup.start) adopt(*setup.start);
}

void Simulation::adopt(const StartSetup& start) {
  const StartState& s = *start.state;
  ParticleStore& ps = world_->particles;
  if (s.particles.size() != ps.size()) throw std::invalid_argument("the saved state holds another number of particles");
  // The world holds the saved particles with the masses of this case's materials, in an order of
  // its own: the saved order back, then the saved records but for the mass.
  std::vector<std::uint32_t> order(ps.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = ps.index_of(s.particles.id(k));
  ps.permute(order);
  apply_order(world_->initial_positions, order);
  for (std::size_t k = 0; k < ps.size(); ++k) {
    const double mass = ps.body[k].mass;
    ps.body[k] = s.particles.body[k];
    ps.body[k].mass = mass;
    ps.load[k] = s.particles.load[k];
  }
  world_->time = s.world.time;
  world_->step = s.world.step;
  if (start.contacts) {
    // The ledger starts at zero; what the saved one held goes into the reference. (Contacts
    // started afresh store another elastic energy: the first step measures the reference then.)
    const EnergyLedger& e = s.world.energy;
    world_->initial_energy =
        s.world.initial_energy + e.boundary_work + e.body_work - e.friction - e.contact_damping - e.local_damping;
    initial_energy_set_ = s.energy_set;
    BinaryReader in(s.lists);
    engine_->load(in);
    if (!in.done()) throw CheckpointError("the saved contact lists have trailing data: corrupt");
  } else {
    engine_->restart_lists();
  }
}

std::string_view Simulation::law_name() const { return engine_->law_name(); }
std::int64_t Simulation::rebuilds() const { return engine_->rebuilds(); }
std::size_t Simulation::listed_pairs() const { return engine_->listed_pairs(); }
std::size_t Simulation::active_pairs() const { return engine_->active_pairs(); }
std::int64_t Simulation::activations() const { return engine_->activations(); }
void Simulation::set_spatial_sort_interval(std::int64_t steps) { engine_->set_spatial_sort_interval(steps); }
std::size_t Simulation::blocks() const { return engine_->blocks(); }
std::size_t Simulation::export_slots() const { return engine_->export_slots(); }
const RankShare& Simulation::rank_share() const { return engine_->rank_share(); }
void Simulation::set_rebuild_every(std::int64_t steps) { engine_->set_rebuild_every(steps); }

void Simulation::advance(std::int64_t steps) {
  if (!initial_energy_set_) {
    measured_step(false, measure::Records::none);
    --steps;
  }
  for (std::int64_t s = 0; s < steps; ++s) {
    if (control_) {
      sums_.reset_stress_only();
      engine_->step(&sums_);
      control_->after_step(*world_, sums_, nullptr);
    } else {
      engine_->step(nullptr);
    }
  }
}

// The engine's part as one string, so that a case starting from the state can take it whole or
// leave it (start_state.hpp).
void Simulation::save(BinaryWriter& out) const {
  engine_->synchronize();  // an MPI run's ranks each hold their part current (engine/distribution.hpp)
  save_state(*world_, out);
  out.put(initial_energy_set_);
  const std::uint64_t lists = out.begin_string();
  engine_->save(out);
  out.end_string(lists);
}

void Simulation::save_on_root(BinaryWriter& out) const {
  engine_->share_state();  // first: the particles' state current on every rank
  const bool root = parallel::ranks().root();
  std::uint64_t lists = 0;
  if (root) save_state(*world_, out), out.put(initial_energy_set_), lists = out.begin_string();
  engine_->save_on_root(out);  // written on rank 0 alone
  if (root) out.end_string(lists);
}

void Simulation::load(BinaryReader& in) {
  load_state(*world_, in);
  initial_energy_set_ = in.get<bool>();
  const std::string lists = in.get_string();
  BinaryReader list_reader(lists);
  engine_->load(list_reader);
  if (!list_reader.done()) throw CheckpointError("checkpoint contact lists have trailing data: corrupt");
}

measure::Measurement Simulation::step_and_measure(measure::Records records) { return measured_step(true, records); }
measure::Measurement Simulation::step_and_observe() { return measured_step(false, measure::Records::none); }

measure::Measurement Simulation::measured_step(bool measuring, measure::Records records) {
  const bool one_process = !parallel::ranks().distributed();  // where this rank's contacts are all of them
  sums_.reset(world_->particles.size(), one_process && records == measure::Records::this_rank ? measure::Records::all : records);
  if (!initial_energy_set_) {
    // The energy reference: kinetic energy before the first step plus what the contacts store.
    const ParticleStore& ps = world_->particles;
    double kinetic = 0.0;
    for (std::size_t p = 0; p < ps.size(); ++p)
      if (!ps.fixed(p))
        kinetic += 0.5 * (ps.mass(p) * dot(ps.velocity(p), ps.velocity(p)) + ps.inertia(p) * dot(ps.spin(p), ps.spin(p)));
    engine_->step(&sums_);
    world_->initial_energy = kinetic + sums_.elastic_normal + sums_.elastic_tangential + sums_.elastic_rolling;
    initial_energy_set_ = true;
  } else {
    engine_->step(&sums_);
  }
  // The measurement is the blocks' sums; rank 0 writes the tracked particles. A snapshot in
  // pieces reads its own particles and, on the last rank, those of the wall contacts; the
  // contacts every rank keeps (the Python module's) read the records their contacts name.
  if (records == measure::Records::all)
    engine_->share_particles();
  else
    engine_->share_tracked(records == measure::Records::this_rank);
  const measure::Measurement m = measure::measure(*world_, sums_);
  if (control_) control_->after_step(*world_, sums_, measuring ? &m : nullptr);
  return m;
}

}  // namespace granite::engine
