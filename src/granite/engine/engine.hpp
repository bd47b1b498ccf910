#pragma once
// Past 500 lines: one class template holds the pair pass, the wall pass, the integrator, the
// list rebuild and activation policy, the block and export schedule and the spatial sort, all
// compiled per law; only the two passes depend on the law. The law-free pieces that needed no
// shared state are out already (the history layout, history_table.hpp; the contact kinematics;
// the periodic geometry); the rest share the template's private state (lists, blocks, exports),
// and separating them into a non-template engine with a per-law contact pass is the next step.
//
// The time-stepping kernel for one contact law, statically dispatched: Engine<Law> holds the
// Verlet list with each pair's history and advances the world by leapfrog steps:
//   neighbours -> contact kinematics -> law (updates history) -> forces and torques
//   -> Cundall damping, gravity -> velocities, positions -> cell and walls -> rebuild check.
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
// same bits.
//
// Inner list. Of the listed pairs (surfaces closer than the skin at the last rebuild), only the
// active ones are evaluated at each step: those closer than the inner skin (a tenth of the skin,
// more when the lists are rebuilt often) at the last activation. The others cannot touch before
// two surfaces have closed by that much, which the activation criterion watches as the rebuild
// criterion watches the skin; they hold no history and add no force, so skipping them changes no
// bit. In each block the active pairs come first, in list order. In the dense random packing of
// benchmark B2 a quarter of the listed pairs are inactive.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <optional>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "granite/core/binary.hpp"
#include "granite/engine/engine_interface.hpp"
#include "granite/engine/fault.hpp"
#include "granite/engine/history_table.hpp"
#include "granite/engine/neighbors.hpp"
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

template <class Law>
class Engine final : public EngineInterface {
 public:
  using History = typename Law::History;

  Engine(Law law, World& world) : law_(std::move(law)), w_(world) {
    sort_interval_ = w_.particles.size() >= spatial_sort_threshold ? default_spatial_sort_interval : 0;
    if (sort_interval_ > 0) sort_particles();
    rebuild();
  }

  const Law& law() const { return law_; }
  std::string_view law_name() const override { return Law::name; }
  std::int64_t rebuilds() const override { return rebuilds_; }
  std::int64_t activations() const override { return activations_; }
  std::size_t listed_pairs() const override { return pairs_.size(); }
  std::size_t active_pairs() const override { return pairs_.size() - inactive_pairs_; }
  std::size_t blocks() const override { return blocks_.size(); }
  std::size_t export_slots() const override { return exports_.size(); }
  // Force the next step to rebuild the lists (tests use it to vary the rebuild interval).
  void rebuild_now() { rebuild(); }
  // A forced rebuild interval is for runs that change the radii between steps (a packing that
  // grows its spheres): the activation criterion does not see that, so every listed pair is then
  // active.
  void set_rebuild_every(std::int64_t steps) override {
    rebuild_every_ = steps;
    if (steps > 0 && inactive_pairs_ > 0) activate(false);
  }
  // Re-sort the store along the space-filling curve at every multiple of `steps` (0: never). The
  // sort steps depend on the step count only, so the run does not depend on the rebuild interval.
  void set_spatial_sort_interval(std::int64_t steps) override { sort_interval_ = steps; }

  // One time step; on a measuring step `sums` collects the contact measurements at time t.
  void step(measure::ContactSums* sums) override {
    pair_forces(sums);
    wall_forces(sums);
    if (overlap_fault_) report_overlap_fault();
    integrate();
    ++w_.step;
    w_.time += w_.time_step;
    if (sort_interval_ > 0 && w_.step % sort_interval_ == 0) sort_particles();
    if ((rebuild_every_ > 0 && w_.step % rebuild_every_ == 0) || needs_rebuild())
      rebuild();
    else if (inactive_pairs_ > 0 && needs_activation())
      activate(false);
  }

  // Checkpoints: the whole lists in key order (with each pair's active and touching flags), the
  // histories of the touching contacts, and the state of the rebuild and activation criteria, so
  // a resumed run rebuilds and activates its lists at the same steps as an uninterrupted one and
  // ends with the same lists (forces never depend on when lists are built, their statistics do).
  void save(BinaryWriter& out) const override {
    save_list(out, pairs_, history_);
    save_list(out, wall_pairs_, wall_history_);
    out.put(displacement_), out.put(wall_points_at_rebuild_);
    out.put(largest_displacement_), out.put(largest_radius_), out.put(moved_before_activation_), out.put(inner_fraction_);
    out.put(edges_at_rebuild_), out.put(edges_at_activation_);
    out.put(step_at_rebuild_), out.put(rebuilds_), out.put(activations_);
  }
  void load(BinaryReader& in) override {
    const std::size_t n = w_.particles.size(), walls = w_.walls.size();
    load_list(in, pairs_, history_, [n](const Pair& p) { return p.i < n && p.j < n; });
    load_list(in, wall_pairs_, wall_history_, [n, walls](const WallPair& p) { return p.particle < n && p.wall < walls; });
    in.get(displacement_), in.get(wall_points_at_rebuild_);
    if (displacement_.size() != n || wall_points_at_rebuild_.size() != walls) throw CheckpointError("checkpoint list state is corrupt");
    largest_displacement_ = in.get<double>(), largest_radius_ = in.get<double>();
    moved_before_activation_ = in.get<double>(), inner_fraction_ = in.get<double>();
    edges_at_rebuild_ = in.get<Mat3>(), edges_at_activation_ = in.get<Mat3>();
    step_at_rebuild_ = in.get<std::int64_t>(), rebuilds_ = in.get<std::int64_t>(), activations_ = in.get<std::int64_t>();
    make_blocks();
  }

 private:
  static constexpr std::size_t batch_size = 64;
  // Pairs ahead, and imports ahead (about 20 particles' worth), as measured best
  // (bench/README.md, "The engine's constants").
  static constexpr std::size_t prefetch_distance = 32;
  static constexpr std::size_t import_prefetch_distance = 16;

  struct WallPair {
    std::uint32_t particle, wall;
    std::uint8_t touching = 0;  // in contact at the last force evaluation (not part of the key)
    friend bool operator<(const WallPair& a, const WallPair& b) {
      return a.particle != b.particle ? a.particle < b.particle : a.wall < b.wall;
    }
    friend bool same_contact(const WallPair& a, const WallPair& b) { return a.particle == b.particle && a.wall == b.wall; }
  };
  struct OverlapFault {
    std::uint32_t i, j;  // j = UINT32_MAX: a wall, index `wall`
    std::size_t wall;
    double ratio;
  };
  struct Block {
    std::uint32_t first = 0, end = 0;            // particles [first, end)
    std::size_t first_pair = 0, end_pair = 0;    // pairs whose i it holds
    std::size_t end_active = 0;                  // [first_pair, end_active): the active ones
    std::size_t first_export = 0;                // its first export slot
    std::size_t first_import = 0, end_import = 0;
    bool holds(std::uint32_t p) const { return p >= first && p < end; }
  };
  struct Export {
    Vec3 force, torque;  // on the pair's j
  };
  // What a block sums, then added over the blocks in order. Summed in a local and stored once,
  // on a cache line of its own: threads never write to the same line while they run.
  struct alignas(64) BlockTotals {
    double friction = 0.0, contact_damping = 0.0, boundary_power = 0.0;
    Mat3 force_branch, stiffness;
    std::optional<OverlapFault> fault;
    measure::ContactSums measured;  // on a full measuring step: fabric, counts, energies, records
  };
  struct alignas(64) MotionTotals {
    double local_damping = 0.0, body_work = 0.0;
    double driven_work = 0.0;  // done by fixed particles moving at their own velocity
    double largest_displacement2 = 0.0, largest_radius = 0.0;  // for the rebuild criterion
  };
  // One batch of pairs in structure-of-arrays form, on the stack of the thread that evaluates it.
  struct Lanes3 {
    alignas(64) double x[batch_size], y[batch_size], z[batch_size];
    Vec3 get(std::size_t l) const { return {x[l], y[l], z[l]}; }
    void set(std::size_t l, const Vec3& v) { x[l] = v.x, y[l] = v.y, z[l] = v.z; }
  };
  struct Batch {
    // gathered
    Lanes3 branch, velocity, spin_i, spin_j;  // velocity: v_i - v_j
    alignas(64) double radius_i[batch_size], radius_j[batch_size], mass_i[batch_size], mass_j[batch_size];
    alignas(64) double young[batch_size], shear[batch_size], friction[batch_size];
    // results
    Lanes3 normal, force, torque_i, torque_j;
    alignas(64) double overlap[batch_size], distance[batch_size], arm_i[batch_size];
    alignas(64) double normal_force[batch_size], friction_work[batch_size], damping_work[batch_size];
    alignas(64) double normal_stiffness[batch_size], tangential_stiffness[batch_size];
    // Flags as 0 or 1 in doubles: as wide as the rest, so the loop vectorises at 8 lanes, not 64.
    alignas(64) double sliding[batch_size], touching[batch_size], large_twist[batch_size];
  };
  struct Frame {
    bool periodic;
    Mat3 H, L;
    double dt;
  };

  Law law_;
  World& w_;
  std::optional<OverlapFault> overlap_fault_;
  std::vector<Pair> pairs_;
  HistoryTable<Law> history_;
  std::vector<WallPair> wall_pairs_;
  HistoryTable<Law> wall_history_;
  std::vector<Block> blocks_;
  std::vector<Export> exports_;
  std::vector<std::uint32_t> import_slot_, import_target_;  // by target block, then target, then slot
  std::vector<BlockTotals> totals_;
  std::vector<MotionTotals> motion_totals_;
  // Reference for the rebuild criterion.
  std::vector<Vec3> displacement_;  // fluctuating displacement since the last activation
  double largest_displacement_ = 0.0, largest_radius_ = 0.0;  // over the particles, after the last step
  Mat3 edges_at_rebuild_, edges_at_activation_;
  double moved_before_activation_ = 0.0;  // the largest displacements of the activations since the rebuild, summed
  std::vector<Vec3> wall_points_at_rebuild_;
  std::size_t inactive_pairs_ = 0;
  double inner_fraction_ = smallest_inner_skin_fraction;
  std::int64_t step_at_rebuild_ = 0;
  std::int64_t rebuilds_ = 0, activations_ = 0;
  std::int64_t rebuild_every_ = 0;
  std::int64_t sort_interval_ = 0;

  [[noreturn]] void report_overlap_fault() const {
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

  Frame frame() const {
    const bool periodic = w_.cell.has_value();
    return {periodic, periodic ? w_.cell->edges : Mat3{}, periodic ? w_.cell->velocity_gradient : Mat3{}, w_.time_step};
  }

  // ---- pair forces ---------------------------------------------------------------------------

  void pair_forces(measure::ContactSums* sums) {
    const Frame fr = frame();
    const bool stress = sums != nullptr;
    const std::ptrdiff_t nb = static_cast<std::ptrdiff_t>(blocks_.size());
    measure::ContactSums* const full = sums && sums->full ? sums : nullptr;
    // Static, as the integration: a thread keeps the same blocks, whose particles stay in its
    // core's caches (a dynamic schedule moved them between cores and cost a third of the speed).
    // A measuring step too: each block sums its own part, and the parts are added in block order.
#pragma omp parallel for schedule(static) if (nb > 1)
    for (std::ptrdiff_t b = 0; b < nb; ++b) evaluate_block(static_cast<std::size_t>(b), fr, stress, full);
    double boundary_power = 0.0;
    for (const BlockTotals& t : totals_) {
      w_.energy.friction += t.friction;
      w_.energy.contact_damping += t.contact_damping;
      boundary_power += t.boundary_power;
      if (stress) sums->force_branch += t.force_branch, sums->stiffness += t.stiffness;
      if (full) full->add_part(t.measured);
      if (t.fault && !overlap_fault_) overlap_fault_ = t.fault;
    }
    w_.energy.boundary_work += boundary_power * fr.dt;
  }

  void evaluate_block(std::size_t b, const Frame& fr, bool stress, measure::ContactSums* full) {
    const Block& block = blocks_[b];
    BlockTotals t;
    ParticleStore& ps = w_.particles;
    std::fill(ps.load.begin() + block.first, ps.load.begin() + block.end, Load{});
    RowSum row;
    std::size_t slot = block.first_export;
    Batch batch;
    const bool one_material = w_.materials.size() == 1;
    if (one_material) {  // the same elastic constants in every lane: set once, not gathered
      const contact::ElasticPair& e = w_.material_pairs[0];
      std::fill_n(batch.young, batch_size, e.young), std::fill_n(batch.shear, batch_size, e.shear);
      std::fill_n(batch.friction, batch_size, e.friction);
    }
    for (std::size_t c0 = block.first_pair; c0 < block.end_active; c0 += batch_size) {
      const std::size_t count = std::min(batch_size, block.end_active - c0);
      if (one_material)
        gather<true>(batch, c0, count, fr);
      else
        gather<false>(batch, c0, count, fr);
      evaluate_batch(batch, c0, count, fr);
      scatter(batch, c0, count, block, fr, slot, row, t, stress, full);
    }
    row.flush(ps);
    totals_[b] = std::move(t);
  }

  // Loads what a batch of pairs needs from the particles. Scalar loads: on the AMD machine these
  // figures come from, AVX-512 gathers were slower than the loads they replace (bench/README.md).
  template <bool one_material>
  [[gnu::optimize("no-tree-vectorize")]] void gather(Batch& s, std::size_t c0, std::size_t count, const Frame& fr) const {
    const ParticleStore& ps = w_.particles;
    const Pair* pairs = pairs_.data() + c0;
    const std::size_t last = pairs_.size() - 1;
    const Mat3 H = fr.H;
    const std::size_t materials = w_.materials.size();
    for (std::size_t l = 0; l < count; ++l) {
      // The neighbours are scattered in memory: ask for a later pair's j early (its record's two
      // cache lines).
      const char* ahead = reinterpret_cast<const char*>(&ps.body[pairs_[std::min(c0 + l + prefetch_distance, last)].j]);
      __builtin_prefetch(ahead), __builtin_prefetch(ahead + 64);
      const Body& bi = ps.body[pairs[l].i];
      const Body& bj = ps.body[pairs[l].j];
      s.branch.set(l, branch(bi, bj, pairs[l], H));
      s.velocity.set(l, bi.v - bj.v);
      s.spin_i.set(l, bi.w);
      s.spin_j.set(l, bj.w);
      s.radius_i[l] = bi.radius, s.radius_j[l] = bj.radius;
      s.mass_i[l] = bi.mass, s.mass_j[l] = bj.mass;
      if constexpr (!one_material) {
        const contact::ElasticPair& e = w_.material_pairs[bi.material * materials + bj.material];
        s.young[l] = e.young, s.shear[l] = e.shear, s.friction[l] = e.friction;
      }
    }
  }

  // From i's centre to j's: x_j - x_i + H image. H is zero without a cell: the image shift then
  // adds exact zeros.
  [[gnu::always_inline]] static Vec3 branch(const Body& i, const Body& j, const Pair& p, const Mat3& H) {
    return j.x - i.x + boundary::image_shift(H, p.image_x, p.image_y, p.image_z);
  }

  struct LaneKinematics {
    contact::ContactKinematics k;
    double distance, arm_i, arm_j;
    bool touching;
  };
  [[gnu::always_inline]] static LaneKinematics kinematics(const Batch& s, std::size_t l, const Mat3& L, double dt) {
    LaneKinematics q;
    const Vec3 branch = s.branch.get(l);
    const double distance2 = dot(branch, branch);
    const double reach = s.radius_i[l] + s.radius_j[l];
    q.touching = distance2 < reach * reach;
    q.distance = std::sqrt(distance2);
    const Vec3 normal = branch * (1.0 / q.distance);
    const double overlap = reach - q.distance;
    q.arm_i = s.radius_i[l] - 0.5 * overlap, q.arm_j = s.radius_j[l] - 0.5 * overlap;
    const Vec3 wi = s.spin_i.get(l), wj = s.spin_j.get(l);
    q.k = contact::contact_kinematics(normal, overlap, s.velocity.get(l), wi * q.arm_i + wj * q.arm_j, L * branch, wi + wj, dt);
    return q;
  }

  // Kinematics and law over a batch, in one loop. For a VectorisableLaw it vectorises, reading and
  // writing the history columns in place: the stored spring is turned by the series form of the
  // twist rotation, and the rare lane whose twist is too large for it keeps its history, to be
  // evaluated again afterwards by the law's scalar form.
  void evaluate_batch(Batch& s, std::size_t c0, std::size_t count, const Frame& fr) {
    if constexpr (VectorisableLaw<Law>) {
      // One instantiation per option that adds work to every lane, so the loop stays branch-free.
      if (law_.tangential_dashpot())
        evaluate_vectorised<true>(s, c0, count, fr);
      else
        evaluate_vectorised<false>(s, c0, count, fr);
    } else {
      for (std::size_t l = 0; l < count; ++l) {
        const LaneKinematics q = kinematics(s, l, fr.L, fr.dt);
        store(s, l, q, law_.evaluate(q.k, properties(s, l), history_[c0 + l]));
      }
    }
  }

  template <bool with_tangential_dashpot>
  void evaluate_vectorised(Batch& s, std::size_t c0, std::size_t count, const Frame& fr) {
    const Mat3 L = fr.L;
    const double dt = fr.dt;
    using Columns = HistoryColumns<Law>;
    constexpr auto spring = std::get<tangent_field_index<Law>()>(Columns::schema).member;
    const Law law = law_;  // a local copy: the batch's stores cannot alias its parameters
    const typename Columns::Pointers columns = history_.columns(c0);
#pragma GCC ivdep
    for (std::size_t l = 0; l < count; ++l) {
      const LaneKinematics q = kinematics(s, l, L, dt);
      History h = Columns::load(columns, l);
      const History before = h;
      const double length2 = dot(h.*spring, h.*spring);
      const bool large_twist = !is_small_rotation(q.k.twist);
      s.large_twist[l] = large_twist ? 1.0 : 0.0;
      h.*spring = rotate_about_small(h.*spring, q.k.normal, q.k.twist);
      store(s, l, q, law.template evaluate_turned<with_tangential_dashpot>(q.k, properties(s, l), h, length2));
      Columns::store(columns, l, large_twist, before, h);
    }
    for (std::size_t l = 0; l < count; ++l)
      if (s.large_twist[l] != 0.0) {
        const LaneKinematics q = kinematics(s, l, L, dt);
        History h = history_.get(c0 + l);
        store(s, l, q, law_.evaluate(q.k, properties(s, l), h));
        history_.set(c0 + l, h);
      }
  }

  [[gnu::always_inline]] static void store(Batch& s, std::size_t l, const LaneKinematics& q, const contact::ContactResult& r) {
    const Vec3& n = q.k.normal;
    s.touching[l] = q.touching ? 1.0 : 0.0;
    s.normal.set(l, n);
    s.overlap[l] = q.k.overlap, s.distance[l] = q.distance, s.arm_i[l] = q.arm_i;
    s.force.set(l, r.force_on_i(n));
    s.torque_i.set(l, cross(n * q.arm_i, r.tangential_force));
    s.torque_j.set(l, cross(n * q.arm_j, r.tangential_force));
    s.normal_force[l] = r.normal_force, s.friction_work[l] = r.friction_work, s.damping_work[l] = r.damping_work;
    s.normal_stiffness[l] = r.normal_stiffness, s.tangential_stiffness[l] = r.tangential_stiffness;
    s.sliding[l] = r.sliding ? 1.0 : 0.0;
  }

  [[gnu::always_inline]] static contact::PairProperties properties(const Batch& s, std::size_t l) {
    return contact::reduce_spheres({s.young[l], s.shear[l], s.friction[l]}, s.radius_i[l], s.radius_j[l], s.mass_i[l], s.mass_j[l]);
  }

  // The force and torque on a row's particle i, summed over its pairs and added once: a row's
  // pairs are consecutive in the list, so the sum does not depend on where batches begin.
  struct RowSum {
    std::uint32_t particle = UINT32_MAX;
    Vec3 force, torque;
    void flush(ParticleStore& ps) {
      if (particle == UINT32_MAX) return;
      ps.load[particle].f += force;
      ps.load[particle].t += torque;
    }
    void add(ParticleStore& ps, std::uint32_t i, const Vec3& f, const Vec3& t) {
      if (i != particle) {
        flush(ps);
        particle = i, force = f, torque = t;
      } else {
        force += f, torque += t;
      }
    }
  };

  void scatter(const Batch& s, std::size_t c0, std::size_t count, const Block& block, const Frame& fr, std::size_t& slot,
               RowSum& row, BlockTotals& t, bool stress, measure::ContactSums* full) {
    ParticleStore& ps = w_.particles;
    const bool deforming = fr.periodic && !(fr.L == Mat3{});
    for (std::size_t l = 0; l < count; ++l) {
      const std::size_t c = c0 + l;
      // Written only when it changes: the key array then stays clean in the caches, with no
      // write-back of 12 bytes per pair per step (it seldom changes).
      const std::uint8_t touching = s.touching[l] != 0.0;
      if (pairs_[c].touching != touching) pairs_[c].touching = touching;
      const std::uint32_t i = pairs_[c].i, j = pairs_[c].j;
      const bool exported = !block.holds(j);
      t.friction += s.friction_work[l];  // an opening contact releases what its spring stored
      if (s.touching[l] == 0.0) {
        if (exported) exports_[slot++] = {};
        continue;
      }
      const Vec3 f = s.force.get(l), tj = s.torque_j.get(l);
      row.add(ps, i, f, s.torque_i.get(l));
      if (exported) {
        exports_[slot++] = {-f, tj};
      } else {
        ps.load[j].f -= f;
        ps.load[j].t += tj;
      }
      t.contact_damping += s.damping_work[l];
      const double smaller = std::min(s.radius_i[l], s.radius_j[l]);
      if (s.overlap[l] > w_.overlap_limit * smaller && !t.fault) t.fault = OverlapFault{i, j, 0, s.overlap[l] / smaller};
      const Vec3 branch = s.branch.get(l);
      if (deforming) t.boundary_power -= dot(-f, fr.L * branch);
      if (stress) {
        t.force_branch += outer(-f, branch);
        measure::add_contact_stiffness(t.stiffness, s.normal.get(l), s.distance[l], s.normal_stiffness[l], s.tangential_stiffness[l]);
      }
      if (full) {  // this block's part; the counts per particle are shared, so added atomically
        measure::ContactSums& m = t.measured;
        const Vec3 n = s.normal.get(l);
        m.fabric += outer(n, n);
        ++m.contacts;
        const auto energy = law_.elastic_energy(s.overlap[l], properties(s, l), history_.get(c));
        m.add_state(s.sliding[l] != 0.0, s.normal_force[l], energy.normal, energy.tangential);
        std::atomic_ref<std::uint16_t>(full->per_particle[i]).fetch_add(1, std::memory_order_relaxed);
        std::atomic_ref<std::uint16_t>(full->per_particle[j]).fetch_add(1, std::memory_order_relaxed);
        if (full->keep_records) m.records.push_back({i, j, ps.position(i) + n * s.arm_i[l], -f, branch});
      }
    }
  }

  void wall_forces(measure::ContactSums* sums) {
    ParticleStore& ps = w_.particles;
    const double dt = w_.time_step;
    for (auto& wall : w_.walls) wall.force = {};
    for (std::size_t c = 0; c < wall_pairs_.size(); ++c) {
      const std::uint32_t i = wall_pairs_[c].particle;
      if (ps.fixed(i)) continue;  // a fixed particle and a wall are both driven: nothing to resolve
      boundary::Wall& wall = w_.walls[wall_pairs_[c].wall];
      const double gap = wall.distance(ps.position(i));
      if (gap >= ps.radius(i)) {
        if (wall_pairs_[c].touching) {  // the contact opens and releases what its spring stored
          w_.energy.friction += law_.stored_tangential_energy(wall_history_.get(c));
          wall_history_.set(c, History{}), wall_pairs_[c].touching = 0;
        }
        continue;
      }
      wall_pairs_[c].touching = 1;
      const double arm = gap;  // centre to the contact point on the plane
      const Vec3 wi = ps.spin(i);
      const contact::ContactKinematics k =
          contact::contact_kinematics(-wall.normal, ps.radius(i) - gap, ps.velocity(i) - wall.velocity, wi * arm, Vec3{}, wi, dt);
      if (k.overlap > w_.overlap_limit * ps.radius(i) && !overlap_fault_)
        overlap_fault_ = OverlapFault{i, UINT32_MAX, wall_pairs_[c].wall, k.overlap / ps.radius(i)};
      const contact::PairProperties props =
          contact::reduce(w_.elastic_wall(ps.material(i), wall_pairs_[c].wall), 1.0 / ps.radius(i), 1.0 / ps.mass(i));
      History h = wall_history_.get(c);
      const contact::ContactResult r = law_.evaluate(k, props, h);
      wall_history_.set(c, h);
      const Vec3 f = r.force_on_i(k.normal);
      ps.load[i].f += f;
      ps.load[i].t += cross(k.normal * arm, r.tangential_force);
      wall.force -= f;
      w_.energy.friction += r.friction_work;
      w_.energy.contact_damping += r.damping_work;
      w_.energy.boundary_work += dot(f, wall.velocity) * dt;
      if (sums && sums->full) {
        ++sums->wall_contacts;
        const auto energy = law_.elastic_energy(k.overlap, props, h);
        sums->add_state(r.sliding, r.normal_force, energy.normal, energy.tangential);
        ++sums->per_particle[i];
        if (sums->keep_records)
          sums->records.push_back({i, UINT32_MAX, ps.position(i) + k.normal * arm, -f, k.normal * arm});
      }
    }
  }

  // ---- integration ---------------------------------------------------------------------------

  // Each block adds its imports (the forces its particles got from other blocks' pairs) as it
  // moves its particles: one parallel pass, one barrier.
  void integrate() {
    const std::ptrdiff_t nb = static_cast<std::ptrdiff_t>(blocks_.size());
#pragma omp parallel for schedule(static) if (nb > 1)
    for (std::ptrdiff_t b = 0; b < nb; ++b) integrate_block(static_cast<std::size_t>(b));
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

  // Adds particle p's imports, which start at import k, in slot order. The imports are in the order
  // of their targets, so the loads are read in sequence; their export slots are scattered over
  // the neighbouring blocks' ranges (a cache miss each beyond the caches): asked for early.
  [[gnu::always_inline]] void add_imports(Load& load, std::uint32_t p, std::size_t& k, std::size_t end) const {
    for (; k < end && import_target_[k] == p; ++k) {
      __builtin_prefetch(&exports_[import_slot_[std::min(k + import_prefetch_distance, end - 1)]]);
      const Export& e = exports_[import_slot_[k]];
      load.f += e.force;
      load.t += e.torque;
    }
  }

  void integrate_block(std::size_t b) {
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
        add_imports(ps.load[p], p, import, block.end_import);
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
      add_imports(ps.load[p], p, import, block.end_import);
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
      if (alpha > 0.0) {  // Cundall's local damping: -alpha |F| sign(v), per component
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

  static Vec3 local_damping_force(const Vec3& f, const Vec3& v, double alpha) {
    auto component = [alpha](double fk, double vk) { return vk == 0.0 ? 0.0 : -alpha * std::abs(fk) * (vk > 0 ? 1.0 : -1.0); };
    return {component(f.x, v.x), component(f.y, v.y), component(f.z, v.z)};
  }

  // ---- lists, blocks, sorting ----------------------------------------------------------------

  // How much two surfaces may have closed since a list was made, when no particle has moved (its
  // fluctuating part) by more than `moved` since: twice that, plus what the cell's deformation
  // since then does to the longest listed branch. The largest displacement and radius come from
  // this step's integration (a re-sort since only permutes them).
  double pair_closing(double moved, const Mat3& edges_then) const {
    double closing = 2.0 * moved;
    if (w_.cell) {
      const Mat3 strain = w_.cell->edges * inverse(edges_then) - Mat3::identity();
      closing += frobenius(strain) * (2.0 * largest_radius_ + w_.skin);
    }
    return closing;
  }
  // Rebuild when two surfaces may have closed by more than the skin since the last rebuild, or a
  // wall travelled that far (the displacement since the rebuild is bounded by the sum of the
  // largest displacements between activations).
  bool needs_rebuild() const {
    const double moved = moved_before_activation_ + largest_displacement_;
    double wall_travel = 0.0;
    for (std::size_t k = 0; k < w_.walls.size(); ++k)
      wall_travel = std::max(wall_travel, norm(w_.walls[k].point - wall_points_at_rebuild_[k]));
    return std::max(pair_closing(moved, edges_at_rebuild_), moved + wall_travel) > w_.skin;
  }
  bool needs_activation() const { return pair_closing(largest_displacement_, edges_at_activation_) > inner_skin(); }
  double inner_skin() const {
    return rebuild_every_ > 0 || inner_fraction_ >= 1.0 ? std::numeric_limits<double>::infinity() : inner_fraction_ * w_.skin;
  }

  // In key order (the list itself is in blocks' active-first order): every key, then the
  // touching ones' histories.
  template <class Key>
  static void save_list(BinaryWriter& out, const std::vector<Key>& keys, const HistoryTable<Law>& history) {
    std::vector<std::uint32_t> order(keys.size());
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&keys](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
    std::vector<Key> sorted;
    std::vector<History> kept;
    sorted.reserve(keys.size());
    for (const std::uint32_t c : order) {
      sorted.push_back(keys[c]);
      if (keys[c].touching) kept.push_back(history.get(c));
    }
    out.put(sorted);
    save_histories<Law>(out, kept);
  }

  // The list as saved (key order, which make_blocks expects), each key checked by `valid`.
  template <class Key, class Valid>
  static void load_list(BinaryReader& in, std::vector<Key>& keys, HistoryTable<Law>& history, Valid valid) {
    std::vector<Key> saved;
    in.get(saved);
    const std::vector<History> kept = load_histories<Law>(in);
    std::size_t touching = 0;
    for (std::size_t c = 0; c < saved.size(); ++c) {
      if (!valid(saved[c]) || (c > 0 && !(saved[c - 1] < saved[c]))) throw CheckpointError("checkpoint contact lists are corrupt");
      touching += saved[c].touching;
    }
    if (touching != kept.size()) throw CheckpointError("checkpoint contact tables are corrupt");
    std::vector<Key>().swap(keys);
    keys = std::move(saved);
    history.resize(keys.size());
    for (std::size_t c = 0, k = 0; c < keys.size(); ++c) history.set(c, keys[c].touching ? kept[k++] : History{});
  }

  void rebuild() {
    if (rebuilds_++ > 0 && w_.step > step_at_rebuild_)
      inner_fraction_ = std::max(smallest_inner_skin_fraction, steps_per_activation / double(w_.step - step_at_rebuild_));
    step_at_rebuild_ = w_.step;
    const ParticleStore& ps = w_.particles;
    list_order();
    carry_histories(pairs_, history_, find_pairs(ps, w_.cell ? &*w_.cell : nullptr, w_.skin));
    std::vector<WallPair> fresh_walls;
    for (std::uint32_t p = 0; p < ps.size(); ++p)
      for (std::uint32_t k = 0; k < w_.walls.size(); ++k)
        if (w_.walls[k].distance(ps.position(p)) < ps.radius(p) + w_.skin) fresh_walls.push_back({p, k, 0});
    carry_histories(wall_pairs_, wall_history_, std::move(fresh_walls));
    if (w_.cell) edges_at_rebuild_ = w_.cell->edges;
    wall_points_at_rebuild_.clear();
    for (const auto& wall : w_.walls) wall_points_at_rebuild_.push_back(wall.point);
    moved_before_activation_ = 0.0;
    largest_displacement_ = 0.0;
    activate(true);
  }

  // Marks the pairs whose surfaces are now closer than the inner skin active; an inactive pair is
  // not touching, so its history is cleared as the law would clear it. Then the blocks (made
  // afresh for a fresh list, which is in key order).
  void activate(bool fresh_list) {
    ++activations_;
    const ParticleStore& ps = w_.particles;
    const Mat3 H = w_.cell ? w_.cell->edges : Mat3{};
    const double inner = inner_skin();
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(pairs_.size());
#pragma omp parallel for schedule(static) if (n > 65536)
    for (std::ptrdiff_t c = 0; c < n; ++c) {
      Pair& p = pairs_[static_cast<std::size_t>(c)];
      const Body& bi = ps.body[p.i];
      const Body& bj = ps.body[p.j];
      const double gap = norm(branch(bi, bj, p, H)) - bi.radius - bj.radius;
      p.active = gap < inner;
      if (!p.active) history_.set(static_cast<std::size_t>(c), History{}), p.touching = 0;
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
  // enough to share among the threads, few enough that most pairs stay inside one block. From 4
  // on, a multiple of 4, so that 2 or 4 threads get equal shares.
  // The list must be in key order; each block's active pairs are then put first.
  void make_blocks() {
    const std::size_t n = w_.particles.size();
    const std::size_t about = n / 2048;
    const std::size_t count = about < 4 ? std::max<std::size_t>(about, 1) : std::min<std::size_t>((about + 2) / 4 * 4, 64);
    blocks_.assign(count, Block{});
    totals_.assign(count, BlockTotals{});
    motion_totals_.assign(count, MotionTotals{});
    for (std::size_t b = 0; b < count; ++b) {
      blocks_[b].first = static_cast<std::uint32_t>(b * n / count);
      blocks_[b].end = static_cast<std::uint32_t>((b + 1) * n / count);
    }
    // Pairs are grouped by i: each block's pairs are one range.
    std::size_t c = 0;
    for (Block& block : blocks_) {
      block.first_pair = c;
      while (c < pairs_.size() && pairs_[c].i < block.end) ++c;
      block.end_pair = block.end_active = c;
    }
    put_active_first();
    make_exports();
  }

  // Export slots in the evaluation order (the active pairs), and each block's imports.
  void make_exports() {
    const std::size_t count = blocks_.size();
    std::vector<std::uint32_t> firsts(count);
    for (std::size_t b = 0; b < count; ++b) firsts[b] = blocks_[b].first;
    auto block_of = [&firsts](std::uint32_t p) {
      return static_cast<std::size_t>(std::upper_bound(firsts.begin(), firsts.end(), p) - firsts.begin()) - 1;
    };
    std::vector<std::size_t> imports(count + 1, 0);
    std::size_t slots = 0;
    for (Block& block : blocks_) {
      block.first_export = slots;
      for (std::size_t k = block.first_pair; k < block.end_active; ++k)
        if (!block.holds(pairs_[k].j)) ++slots, ++imports[block_of(pairs_[k].j) + 1];
    }
    for (std::size_t b = 0; b < count; ++b) imports[b + 1] += imports[b];
    exports_.assign(slots, Export{});
    import_slot_.resize(slots);
    import_target_.resize(slots);
    std::vector<std::size_t> fill(imports.begin(), imports.end() - 1);
    slots = 0;
    for (std::size_t b = 0; b < count; ++b) {
      const Block& block = blocks_[b];
      for (std::size_t k = block.first_pair; k < block.end_active; ++k) {
        const std::uint32_t j = pairs_[k].j;
        if (block.holds(j)) continue;
        const std::size_t at = fill[block_of(j)]++;
        import_slot_[at] = static_cast<std::uint32_t>(slots++);
        import_target_[at] = j;
      }
    }
    // Within a block, by target (stable: a particle still adds its imports in slot order). Two
    // arrays sorted through a scratch vector of pairs, not one array of (target, slot): the
    // latter raised the peak memory (bench/README.md, "The engine's constants").
    std::vector<std::pair<std::uint32_t, std::uint32_t>> by_target;
    for (std::size_t b = 0; b < count; ++b) {
      by_target.clear();
      for (std::size_t k = imports[b]; k < imports[b + 1]; ++k) by_target.emplace_back(import_target_[k], import_slot_[k]);
      std::sort(by_target.begin(), by_target.end());
      for (std::size_t k = imports[b]; k < imports[b + 1]; ++k)
        std::tie(import_target_[k], import_slot_[k]) = by_target[k - imports[b]];
    }
    for (std::size_t b = 0; b < count; ++b) blocks_[b].first_import = imports[b], blocks_[b].end_import = imports[b + 1];
  }

  // Each block's pairs, taken in list order, in a stable partition by the flags: the active ones
  // first. A block is [first_pair, end_active) and [end_active, end_pair), each in list order
  // (the second empty after make_blocks), so list order is their merge. One permutation.
  void put_active_first() { arrange(true); }
  // Back to list (key) order.
  void list_order() {
    if (inactive_pairs_ > 0) arrange(false);
  }
  void arrange(bool active_first) {
    std::vector<std::uint32_t> from(pairs_.size()), active, inactive, in_order;
    const auto by_key = [this](std::uint32_t a, std::uint32_t b) { return pairs_[a] < pairs_[b]; };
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
        if (!active_first || pairs_[c].active) moved |= at != c, from[at++] = c;
      block.end_active = at;
      if (active_first)
        for (const std::uint32_t c : in_order)
          if (!pairs_[c].active) moved |= at != c, from[at++] = c;
      inactive_pairs_ += block.end_pair - block.end_active;
    }
    if (moved) permute_in_place(pairs_, history_, from);
  }

  // Re-sorts the store along the space-filling curve. The lists follow the particles: keys are
  // renumbered (their roles, set by the ids, do not change) and re-sorted in place with their
  // histories, so no rebuild is needed and the re-sort costs little memory.
  void sort_particles() {
    ParticleStore& ps = w_.particles;
    const std::vector<std::uint32_t> order = spatial_order(ps, w_.cell ? &*w_.cell : nullptr, w_.skin);
    std::vector<std::uint32_t> index_of(order.size());
    bool moved = false;
    for (std::size_t k = 0; k < order.size(); ++k) index_of[order[k]] = static_cast<std::uint32_t>(k), moved |= order[k] != k;
    if (!moved) return;
    ps.permute(order);
    apply_order(w_.initial_positions, order);
    if (!displacement_.empty()) apply_order(displacement_, order);
    for (Pair& p : pairs_) p.i = index_of[p.i], p.j = index_of[p.j];
    sort_in_place(pairs_, history_);  // list order; make_blocks puts the active pairs first again
    for (WallPair& p : wall_pairs_) p.particle = index_of[p.particle];
    sort_in_place(wall_pairs_, wall_history_);
    make_blocks();
  }

  // Sorts keys and histories together by key.
  template <class Key>
  static void sort_in_place(std::vector<Key>& keys, HistoryTable<Law>& history) {
    std::vector<std::uint32_t> from(keys.size());
    std::iota(from.begin(), from.end(), 0u);
    std::sort(from.begin(), from.end(), [&keys](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; });
    permute_in_place(keys, history, from);
  }

  // Moves keys and histories together so that position c holds what was at from[c], in place.
  template <class Key>
  static void permute_in_place(std::vector<Key>& keys, HistoryTable<Law>& history, std::vector<std::uint32_t>& from) {
    permute_by_cycles(
        from, [&](std::size_t c) { return std::pair{keys[c], history.get(c)}; },
        [&](std::size_t c, const std::pair<Key, History>& row) { keys[c] = row.first, history.set(c, row.second); });
  }
};

}  // namespace granite::engine
