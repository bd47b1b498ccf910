// The engine's law-free parts (engine.hpp says what a step does): the step's schedule, the
// integrator, the rebuild and activation criteria, the lists' blocks and export slots, the
// spatial re-sort and the checkpoint.
// Past 500 lines (about 540): these share the engine's private state and the step's order, and
// the MPI part is already in distribution.cpp, halo.cpp and measuring.cpp; the split that would
// pay next is the lists (rebuild, activation, blocks, export slots) into a file of their own, a
// move of its own.
#include "granite/engine/engine.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <tuple>
#include <utility>

#include <fmt/format.h>

#include "granite/engine/fault.hpp"
#include "granite/engine/neighbors.hpp"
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

Vec3 branch(const Body& i, const Body& j, const Pair& p, const Mat3& H) {
  return j.x - i.x + boundary::image_shift(H, p.image_x, p.image_y, p.image_z);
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
#pragma omp parallel for schedule(static) if (b1 - b0 > 1)
  for (std::ptrdiff_t b = b0; b < b1; ++b) pass.evaluate_block(step, blocks_[b], totals_[b]);
  if (distributed_) {
    share_block_totals(full != nullptr, full && !full->records_local);
    if (full) send_contact_counts(full->per_particle);
  }
  double boundary_power = 0.0;
  if (full && full->keep_records) {  // the whole list's size first (the walls' after), so that the parts are copied once
    std::size_t records = wall_pairs_.size(), doubles = 0, width = 0;
    for (const BlockTotals& t : totals_) {
      records += t.measured.records.size(), doubles += t.measured.record_histories.size();
      if (!t.measured.records.empty()) width = t.measured.history_width;
    }
    full->records.reserve(records), full->record_histories.reserve(doubles + wall_pairs_.size() * width);
  }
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
  for (std::size_t k = 0; k < w_.walls.size(); ++k) wall_travel = std::max(wall_travel, norm(w_.walls[k].point - wall_points_at_rebuild_[k]));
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
  const std::size_t count = about < 4 ? std::max<std::size_t>(about, 1) : std::min<std::size_t>((about + 2) / 4 * 4, most / 4 * 4);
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
    for (std::size_t k = imports[b]; k < imports[b + 1]; ++k) std::tie(import_target_[k], import_slot_[k]) = by_target[k - imports[b]];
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
  pairs_.sort_by_key();  // list order; make_blocks puts the active pairs first again
  for (WallPair& p : wall_pairs_.keys()) p.particle = index_of[p.particle];
  wall_pairs_.sort_by_key();
  make_blocks();
}

}  // namespace granite::engine
