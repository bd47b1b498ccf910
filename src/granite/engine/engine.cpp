// The engine's law-free parts (engine.hpp says what a step does): the step's schedule, the pair
// forces' totals, the integrator and the checkpoint. The lists (rebuild and activation, blocks,
// export slots, the re-sort) are in lists.cpp, the MPI part in distribution.cpp, halo.cpp,
// measuring.cpp and state_shares.cpp.
#include "granite/engine/engine.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "granite/engine/fault.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::engine {

namespace {

// Imports ahead (about 20 particles' worth), as measured best (bench/README.md, "The engine's
// constants").
constexpr std::size_t import_prefetch_distance = 16;

// Cundall's local damping: -alpha |F| sign(v), per component.
Vec3 local_damping_force(const Vec3& f, const Vec3& v, double alpha) {
  auto component = [alpha](double fk, double vk) { return vk == 0.0 ? 0.0 : -alpha * std::abs(fk) * (vk > 0 ? 1.0 : -1.0); };
  return {component(f.x, v.x), component(f.y, v.y), component(f.z, v.z)};
}

// Adds particle p's imports, which start at import k, in slot order. The imports are in the order
// of their targets, so the loads are read in sequence; their export slots are scattered over the
// neighbouring blocks' ranges (a cache miss each beyond the caches): asked for early.
[[gnu::always_inline]] inline void add_imports(Load& load, std::uint32_t p, std::size_t& k, std::size_t end,
                                               const std::vector<Export>& exports, const std::vector<std::uint32_t>& import_slot,
                                               const std::vector<std::uint32_t>& import_target) {
  for (; k < end && import_target[k] == p; ++k) {
    __builtin_prefetch(&exports[import_slot[std::min(k + import_prefetch_distance, end - 1)]]);
    const Export& e = exports[import_slot[k]];
    load.f += e.force;
    load.t += e.torque;
  }
}

}  // namespace

Engine::Engine(std::unique_ptr<ContactPassInterface> pass, World& world)
    : pass_(std::move(pass)), w_(world), pairs_(pass_->make_histories(), pass_->make_resistance_histories()),
      wall_pairs_(pass_->make_histories(), pass_->make_resistance_histories()) {
  distributed_ = parallel::ranks().distributed();
  rank_fault_step_ = distributed_ ? rank_fault_step(parallel::ranks().rank()) : -1;
  sort_interval_ = w_.particles.size() >= spatial_sort_threshold ? default_spatial_sort_interval : 0;
  if (sort_interval_ > 0) sort_particles();
  rebuild();
}

void Engine::restart_lists() {
  shared_ = Shared::all;  // every rank has just been given the same particles
  pairs_.replace({});
  wall_pairs_.replace({});
  whole_list_ = true;
  inactive_pairs_ = inactive_total_ = 0;  // the blocks are the old list's until the rebuild makes them
  rebuilds_ = activations_ = 0;
  inner_fraction_ = smallest_inner_skin_fraction;
  if (sort_interval_ > 0) sort_particles();
  rebuild();
}

void Engine::set_rebuild_every(std::int64_t steps) {
  rebuild_every_ = steps;
  if (steps > 0 && inactive_total_ > 0) share(Shared::bodies), activate(false);
}

// In an MPI run each rank first refreshes the records its pairs read, and sends the forces its
// pairs put on other ranks' particles before it moves its own (distribution.hpp).
void Engine::step(measure::ContactSums* sums) {
  if (w_.step == rank_fault_step_) [[unlikely]]
    throw RankFault(fmt::format("a fault raised on rank {} alone at step {}, as GRANITE_TEST_RANK_FAULT asks", parallel::ranks().rank(),
                                w_.step));
  if (distributed_) keep_own_pairs(), send_ghosts();
  pair_forces(sums);
  const std::size_t pair_records = sums ? sums->records.size() : 0;
  pass_->wall_forces(w_, wall_pairs_, sums, overlap_fault_);
  if (sums && sums->full && sums->records_local) {  // this rank's part of a snapshot: the wall contacts are the last rank's
    sums->first_own_particle = rank_first_particle(static_cast<std::size_t>(parallel::ranks().rank()));
    sums->end_own_particle = rank_first_particle(static_cast<std::size_t>(parallel::ranks().rank()) + 1);
    if (parallel::ranks().rank() + 1 < parallel::ranks().size())
      sums->records.resize(pair_records), sums->record_histories.resize(pair_records * sums->history_width);
  }
  if (overlap_fault_) report_overlap_fault();
  if (distributed_) send_exports();
  integrate();
  if (sums && sums->full) sum_particles(*sums);
  if (distributed_) shared_ = Shared::none;
  ++w_.step;
  w_.time += w_.time_step;
  if (resort_due()) share(Shared::state), sort_particles();
  if ((rebuild_every_ > 0 && w_.step % rebuild_every_ == 0) || needs_rebuild()) {
    rebuild();
  } else if (inactive_total_ > 0 && needs_activation()) {
    if (distributed_ && shared_ < Shared::bodies) refresh_listed();
    activate(false);
  }
}

void Engine::save(BinaryWriter& out) const {
  pairs_.save(out);
  save_besides_pairs(out);
}

void Engine::save_besides_pairs(BinaryWriter& out) const {
  wall_pairs_.save(out);
  out.put(displacement_), out.put(wall_points_at_rebuild_);
  out.put(largest_displacement_), out.put(largest_radius_), out.put(moved_before_activation_), out.put(inner_fraction_);
  out.put(edges_at_rebuild_), out.put(edges_at_activation_);
  out.put(step_at_rebuild_), out.put(rebuilds_), out.put(activations_);
}

void Engine::load(BinaryReader& in) {
  shared_ = Shared::all;  // every rank reads the same checkpoint
  whole_list_ = true;
  const std::size_t n = w_.particles.size(), walls = w_.walls.size();
  pairs_.load(in, [n](const Pair& p) { return p.i < n && p.j < n; });
  wall_pairs_.load(in, [n, walls](const WallPair& p) { return p.particle < n && p.wall < walls; });
  in.get(displacement_), in.get(wall_points_at_rebuild_);
  if (displacement_.size() != n || wall_points_at_rebuild_.size() != walls) throw CheckpointError("checkpoint list state is corrupt");
  largest_displacement_ = in.get<double>(), largest_radius_ = in.get<double>();
  moved_before_activation_ = in.get<double>(), inner_fraction_ = in.get<double>();
  edges_at_rebuild_ = in.get<Mat3>(), edges_at_activation_ = in.get<Mat3>();
  step_at_rebuild_ = in.get<std::int64_t>(), rebuilds_ = in.get<std::int64_t>(), activations_ = in.get<std::int64_t>();
  make_blocks();
}

void Engine::report_overlap_fault() const {
  const OverlapFault& f = *overlap_fault_;
  const ParticleStore& ps = w_.particles;
  const std::string what = f.j == UINT32_MAX ? fmt::format("particle {} and wall '{}'", ps.id(f.i), w_.walls[f.wall].name)
                                             : fmt::format("particles {} and {}", ps.id(f.i), ps.id(f.j));
  if (w_.step == 0)
    throw NumericalFault(fmt::format("{} start overlapping by {:.3g}% of the smaller radius (limit {:.3g}%): move them apart, "
                                     "or raise integration.max_overlap if the overlap is intended",
                                     what, 100.0 * f.ratio, 100.0 * w_.overlap_limit));
  throw NumericalFault(fmt::format(
      "runaway overlap: {} overlap by {:.3g}% of the smaller radius (limit {:.3g}%) at step {} (t = {:.6g} s). The "
      "time step ({:.4g} s; critical estimate {:.4g} s) is too large for the impact speeds, or the loading too fast "
      "for the contact stiffness: lower integration.time_step_fraction or the loading rate, or raise "
      "integration.max_overlap if such overlaps are intended",
      what, 100.0 * f.ratio, 100.0 * w_.overlap_limit, w_.step, w_.time, w_.time_step, w_.critical_time_step));
}

// ---- pair forces ------------------------------------------------------------------------------

void Engine::pair_forces(measure::ContactSums* sums) {
  const bool periodic = w_.cell.has_value();
  const bool stress = sums != nullptr;
  measure::ContactSums* const full = sums && sums->full ? sums : nullptr;
  const PairPassContext step{w_,
                             pairs_,
                             exports_,
                             periodic,
                             periodic ? w_.cell->edges : Mat3{},
                             periodic ? w_.cell->velocity_gradient : Mat3{},
                             periodic ? w_.cell->last_velocity_gradient : Mat3{},
                             w_.time_step,
                             stress,
                             full};
  const ContactPassInterface& pass = *pass_;
  const std::ptrdiff_t b0 = static_cast<std::ptrdiff_t>(first_own_block_), b1 = static_cast<std::ptrdiff_t>(end_own_block_);
  // Static, as the integration: a thread keeps the same blocks, whose particles stay in its
  // core's caches (a dynamic schedule moved them between cores and cost a third of the speed).
  // A measuring step too: each block sums its own part, and the parts are added in block order.
  const bool records = full && full->keep_records;
  if (records) place_records(*full);
#pragma omp parallel for schedule(static) if (b1 - b0 > 1)
  for (std::ptrdiff_t b = b0; b < b1; ++b) pass.evaluate_block(step, blocks_[b], totals_[b]);
  if (records) close_up_records(*full);
  if (distributed_) {
    share_block_totals(full != nullptr);
    if (full) send_contact_counts(full->per_particle);
    if (records && !full->records_local) {  // every rank's, in rank order: the blocks' order
      full->records = parallel::ranks().gather_all(full->records);
      full->record_histories = parallel::ranks().gather_all(full->record_histories);
      full->records.reserve(full->records.size() + wall_pairs_.size());
      full->record_histories.reserve(full->record_histories.size() + wall_pairs_.size() * full->history_width);
    }
  }
  double boundary_power = 0.0;
  for (BlockTotals& t : totals_) {
    w_.energy.friction += t.friction;
    w_.energy.contact_damping += t.contact_damping;
    boundary_power += t.boundary_power;
    if (stress) sums->force_branch += t.force_branch, sums->stiffness += t.stiffness;
    if (full) full->add_part(t.measured);
    if (t.fault && !overlap_fault_) overlap_fault_ = t.fault;
  }
  w_.energy.boundary_work += boundary_power * step.dt;
}

// A measuring step's contact records go straight into its list: each of this rank's blocks
// writes from the place of its first active pair on (it has a record for each touching one), and
// the gaps are closed after, in block order. The list holds them once, with room for the walls'.
void Engine::place_records(measure::ContactSums& full) {
  const std::size_t width = pass_->record_history_width();
  std::size_t places = 0;
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b) places += blocks_[b].end_active - blocks_[b].first_pair;
  full.history_width = width;
  full.records.clear(), full.record_histories.clear();
  full.records.reserve(places + wall_pairs_.size()), full.record_histories.reserve((places + wall_pairs_.size()) * width);
  full.records.resize(places), full.record_histories.resize(places * width);
  std::size_t at = 0;
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b) {
    totals_[b].records = {full.records.data() + at, full.record_histories.data() + at * width, 0};
    at += blocks_[b].end_active - blocks_[b].first_pair;
  }
}

void Engine::close_up_records(measure::ContactSums& full) {
  const std::size_t width = full.history_width;
  std::size_t at = 0;
  for (std::size_t b = first_own_block_; b < end_own_block_; ++b) {
    const RecordWindow& written = totals_[b].records;
    // Forward copies to places no later than their own: no record is overwritten before it is read.
    std::copy(written.records, written.records + written.count, full.records.data() + at);
    std::copy(written.histories, written.histories + written.count * width, full.record_histories.data() + at * width);
    at += written.count;
    totals_[b].records = {};
  }
  full.records.resize(at), full.record_histories.resize(at * width);
}

// ---- integration ------------------------------------------------------------------------------

// Each block adds its imports (the forces its particles got from other blocks' pairs) as it moves
// its particles: one parallel pass, one barrier.
void Engine::integrate() {
  // A rough wall's glued spheres move with it, at the velocity a stage or a servo gave it.
  for (std::size_t k = 0; k < w_.glued.size(); ++k)
    for (std::uint32_t id = w_.glued[k].first; id < w_.glued[k].first + w_.glued[k].count; ++id)
      w_.particles.set_velocity(w_.particles.index_of(id), w_.walls[k].velocity);
  const std::ptrdiff_t b0 = static_cast<std::ptrdiff_t>(first_own_block_), b1 = static_cast<std::ptrdiff_t>(end_own_block_);
#pragma omp parallel for schedule(static) if (b1 - b0 > 1)
  for (std::ptrdiff_t b = b0; b < b1; ++b) integrate_block(static_cast<std::size_t>(b));
  if (distributed_) {
    share_motion_totals();
    if (!glued_indices_.empty()) share_glued_loads();
  }
  double largest = 0.0;
  largest_radius_ = 0.0;
  for (const MotionTotals& t : motion_totals_) {
    w_.energy.local_damping += t.local_damping;
    w_.energy.body_work += t.body_work;
    w_.energy.boundary_work += t.driven_work;
    largest = std::max(largest, t.largest_displacement2);
    largest_radius_ = std::max(largest_radius_, t.largest_radius);
  }
  largest_displacement_ = std::sqrt(largest);
  if (w_.cell) w_.cell->advance(w_.time_step);
  for (auto& wall : w_.walls) wall.point += wall.velocity * w_.time_step;
}

void Engine::integrate_block(std::size_t b) {
  ParticleStore& ps = w_.particles;
  const Block& block = blocks_[b];
  const double dt = w_.time_step, alpha = w_.local_damping;
  const bool periodic = w_.cell.has_value();
  const Mat3 L = periodic ? w_.cell->velocity_gradient : Mat3{};
  const Vec3 g = w_.gravity;
  double largest = 0.0, largest_radius = 0.0;
  std::size_t import = block.first_import;
  if (w_.affine) {
    for (std::uint32_t p = block.first; p < block.end; ++p) {
      add_imports(ps.load[p], p, import, block.end_import, exports_, import_slot_, import_target_);
      ps.set_velocity(p, {});
      ps.set_spin(p, {});
      ps.set_position(p, ps.position(p) + L * ps.position(p) * dt);
      largest = std::max(largest, dot(displacement_[p], displacement_[p]));
      largest_radius = std::max(largest_radius, ps.radius(p));
    }
    motion_totals_[b] = {0.0, 0.0, 0.0, largest, largest_radius};
    return;
  }
  double damping = 0.0, body = 0.0, driven = 0.0;
  for (std::uint32_t p = block.first; p < block.end; ++p) {
    add_imports(ps.load[p], p, import, block.end_import, exports_, import_slot_, import_target_);
    const Vec3 x = ps.position(p);
    if (ps.fixed(p)) [[unlikely]] {  // moves at its own velocity; works on what it pushes
      const Vec3 dx = (ps.velocity(p) + L * x) * dt;
      driven -= dot(ps.force(p), ps.velocity(p)) * dt;
      ps.set_position(p, x + dx);
      displacement_[p] += ps.velocity(p) * dt;
      largest = std::max(largest, dot(displacement_[p], displacement_[p]));
      largest_radius = std::max(largest_radius, ps.radius(p));
      continue;
    }
    Vec3 f = ps.force(p) + g * ps.mass(p);
    Vec3 t = ps.torque(p);
    Vec3 v = ps.velocity(p), w = ps.spin(p);
    if (alpha > 0.0) {
      const Vec3 fd = local_damping_force(f, v, alpha), td = local_damping_force(t, w, alpha);
      damping -= (dot(fd, v) + dot(td, w)) * dt;
      f += fd;
      t += td;
    }
    v += f * (dt / ps.mass(p));
    w += t * (dt / ps.inertia(p));
    const Vec3 dx = (v + L * x) * dt;
    body += ps.mass(p) * dot(g, dx);
    ps.set_velocity(p, v);
    ps.set_spin(p, w);
    ps.set_position(p, x + dx);
    displacement_[p] += v * dt;
    largest = std::max(largest, dot(displacement_[p], displacement_[p]));
    largest_radius = std::max(largest_radius, ps.radius(p));
  }
  motion_totals_[b] = {damping, body, driven, largest, largest_radius};
}

}  // namespace granite::engine
