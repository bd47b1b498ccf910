#pragma once
// The part of a time step that depends on the contact law: ContactPass<Law> evaluates a block of
// listed sphere pairs (gather, a vectorised pass for the kinematics and the law, scatter of the
// forces) and the particle-wall contacts. It is the engine's only per-law template; the engine
// (engine.hpp) calls it through ContactPassInterface, once per block and once for the walls per
// step. The law is copied in, with the run's rolling and twisting resistance, which adds its
// moments to a batch once the law is done (contact/rolling_resistance.hpp); every other piece of
// state is the engine's, handed in.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "granite/contact/kinematics.hpp"
#include "granite/contact/pair.hpp"
#include "granite/contact/rolling_resistance.hpp"
#include "granite/core/vec3.hpp"
#include "granite/engine/contact_table.hpp"
#include "granite/engine/history_table.hpp"
#include "granite/engine/pair_blocks.hpp"
#include "granite/engine/resistance_lanes.hpp"
#include "granite/engine/world.hpp"
#include "granite/measure/contact_sums.hpp"

namespace granite::engine {

class ContactPassInterface {
 public:
  virtual ~ContactPassInterface() = default;
  virtual std::string_view law_name() const = 0;
  virtual std::unique_ptr<HistoryStore> make_histories() const = 0;
  // The rolling and twisting resistance's histories; null in a run without it.
  virtual std::unique_ptr<HistoryStore> make_resistance_histories() const = 0;
  // The doubles of a contact record's history (contact::history_width).
  virtual std::size_t record_history_width() const = 0;
  // Block b's active pairs: the forces on its own particles (their loads zeroed first), its export
  // slots, its totals. Blocks are evaluated in parallel; a block touches only its own particles,
  // its slots, its totals and its pairs' rows.
  virtual void evaluate_block(const PairPassContext& step, const Block& block, BlockTotals& totals) const = 0;
  // The particle-wall contacts in list order (one thread): forces, the walls' reactions, energies
  // and, on a full measuring step, their measurements.
  virtual void wall_forces(World& w, ContactTable<WallPair>& contacts, measure::ContactSums* sums,
                           std::optional<OverlapFault>& fault) const = 0;
};

template <class Law>
class ContactPass final : public ContactPassInterface {
 public:
  using History = typename Law::History;

  explicit ContactPass(Law law, const contact::Resistance& resistance = {}) : law_(std::move(law)), resistance_(resistance) {}
  const Law& law() const { return law_; }
  std::string_view law_name() const override { return Law::name; }
  std::unique_ptr<HistoryStore> make_histories() const override { return std::make_unique<LawHistories<Law>>(); }
  std::unique_ptr<HistoryStore> make_resistance_histories() const override {
    if (!resistance_.on()) return nullptr;
    return std::make_unique<LawHistories<contact::ResistanceHistories>>();
  }
  std::size_t record_history_width() const override { return contact::history_width<Law>(); }

  void evaluate_block(const PairPassContext& step, const Block& block, BlockTotals& totals) const override {
    BlockTotals t;
    t.records = {totals.records.records, totals.records.histories, 0};
    ParticleStore& ps = step.world.particles;
    std::fill(ps.load.begin() + block.first, ps.load.begin() + block.end, Load{});
    RowSum row;
    std::size_t slot = block.first_export;
    Batch batch;
    const bool one_material = step.world.materials.size() == 1;
    if (one_material) {  // the same elastic constants in every lane: set once, not gathered
      const contact::ElasticPair& e = step.world.material_pairs[0];
      std::fill_n(batch.young, batch_size, e.young), std::fill_n(batch.shear, batch_size, e.shear);
      std::fill_n(batch.friction, batch_size, e.friction);
    }
    HistoryTable<Law>& history = step.pairs.template histories_of<Law>();
    ResistanceTable* const resistance = step.pairs.resistance_histories();
    for (std::size_t c0 = block.first_pair; c0 < block.end_active; c0 += batch_size) {
      const std::size_t count = std::min(batch_size, block.end_active - c0);
      if (one_material)
        gather<true>(step, batch, c0, count);
      else
        gather<false>(step, batch, c0, count);
      evaluate_batch(batch, history, c0, count, step.L_last, step.dt);
      if (resistance) resist_batch(batch, *resistance, c0, count, step.dt);
      scatter(step, batch, history, resistance, c0, count, block, slot, row, t);
    }
    row.flush(ps);
    totals = std::move(t);
  }

  void wall_forces(World& w, ContactTable<WallPair>& contacts, measure::ContactSums* sums,
                   std::optional<OverlapFault>& fault) const override {
    ParticleStore& ps = w.particles;
    HistoryTable<Law>& history = contacts.template histories_of<Law>();
    ResistanceTable* const resistance = contacts.resistance_histories();
    const double dt = w.time_step;
    for (auto& wall : w.walls) wall.force = {};
    for (std::size_t c = 0; c < contacts.size(); ++c) {
      WallPair& pair = contacts[c];
      const std::uint32_t i = pair.particle;
      if (ps.fixed(i)) continue;  // a fixed particle and a wall are both driven: nothing to resolve
      boundary::Wall& wall = w.walls[pair.wall];
      const double gap = wall.distance(ps.position(i));
      if (gap >= ps.radius(i)) {
        if (pair.touching) {  // the contact opens and releases what its spring stored
          w.energy.friction += law_.stored_tangential_energy(history.get(c));
          history.set(c, History{}), pair.touching = 0;
          if (resistance) w.energy.friction += contact::stored_energy(resistance->get(c)), resistance->set(c, {});
        }
        continue;
      }
      pair.touching = 1;
      const double arm = gap;  // centre to the contact point on the plane
      const Vec3 wi = ps.spin(i);
      const contact::ContactKinematics k =
          contact::contact_kinematics(-wall.normal, ps.radius(i) - gap, ps.velocity(i) - wall.velocity, wi * arm, Vec3{}, wi, dt);
      if (k.overlap > w.overlap_limit * ps.radius(i) && !fault) fault = OverlapFault{i, UINT32_MAX, pair.wall, k.overlap / ps.radius(i)};
      const contact::PairProperties props = contact::reduce(w.elastic_wall(ps.material(i), pair.wall), 1.0 / ps.radius(i), 1.0 / ps.mass(i));
      History h = history.get(c);
      const contact::ContactResult r = law_.evaluate(k, props, h);
      history.set(c, h);
      const Vec3 f = r.force_on_i(k.normal);
      ps.load[i].f += f;
      ps.load[i].t += cross(k.normal * arm, r.tangential_force);
      wall.force -= f;
      w.energy.friction += r.friction_work;
      w.energy.contact_damping += r.damping_work;
      if (resistance) {  // the wall neither spins nor moves in rotation: I_j infinite
        const double mass = ps.mass(i), inertia = ps.inertia(i), radius = ps.radius(i);
        const contact::ResistanceInput in{k.normal, wi, k.twist, dt, r.normal_force, radius, k.overlap, r.normal_stiffness,
                                          r.tangential_stiffness, inertia + mass * radius * radius, inertia};
        contact::ResistanceHistory rh = resistance->get(c);
        const contact::ResistanceResult m = contact::resist(resistance_, in, rh);
        resistance->set(c, rh);
        ps.load[i].t += m.moment_on_i;
        w.energy.friction += m.friction_work;
        w.energy.contact_damping += m.damping_work;
      }
      w.energy.boundary_work += dot(f, wall.velocity) * dt;
      if (sums) {  // a box's stress and modulus count its walls' contacts, branch from the centre to the plane
        sums->force_branch += outer(-f, k.normal * arm);
        measure::add_contact_stiffness(sums->stiffness, k.normal, arm, r.normal_stiffness, r.tangential_stiffness);
      }
      if (sums && sums->full) {
        ++sums->wall_contacts;
        const auto energy = law_.elastic_energy(k.overlap, props, h);
        sums->add_state(r.sliding, r.normal_force, energy.normal, energy.tangential);
        if (resistance) sums->elastic_rolling += contact::stored_energy(resistance->get(c));
        ++sums->per_particle[i];
        if (sums->keep_records) {
          sums->records.push_back({i, UINT32_MAX, ps.position(i) + k.normal * arm, -f, k.normal * arm, pair.wall, r.sliding});
          sums->history_width = contact::append_history<Law>(sums->record_histories, h);
        }
      }
    }
  }

 private:
  static constexpr std::size_t batch_size = 64;
  // Pairs ahead (bench/README.md, "The engine's constants").
  static constexpr std::size_t prefetch_distance = 32;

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
    alignas(64) double sliding[batch_size], touching[batch_size];
    // The law's flag, narrower for a lane-flagging law: the loop's smallest type sets how many
    // lanes the vectoriser takes per iteration, and a float makes it 16, two vectors of 8 doubles
    // whose chains of divisions and roots (in series within a lane) overlap. mindlin-deresiewicz's
    // lane is bound by their latency: 16 lanes gain it 25-30% (bench/README.md); the other laws
    // keep the 8 they were measured with.
    alignas(64) std::conditional_t<LaneFlaggingLaw<Law>, float, double> redo[batch_size];
  };

  Law law_;
  contact::Resistance resistance_;
  using ResistanceTable = HistoryTable<contact::ResistanceHistories>;

  // Loads what a batch of pairs needs from the particles. Scalar loads: on the AMD machine these
  // figures come from, AVX-512 gathers were slower than the loads they replace (bench/README.md).
  template <bool one_material>
  [[gnu::optimize("no-tree-vectorize")]] static void gather(const PairPassContext& step, Batch& s, std::size_t c0, std::size_t count) {
    const ParticleStore& ps = step.world.particles;
    const std::vector<Pair>& keys = step.pairs.keys();
    const Pair* pairs = keys.data() + c0;
    const std::size_t last = keys.size() - 1;
    const Mat3 H = step.H;
    const std::size_t materials = step.world.materials.size();
    for (std::size_t l = 0; l < count; ++l) {
      // The neighbours are scattered in memory: ask for a later pair's j early (its record's two
      // cache lines).
      const char* ahead = reinterpret_cast<const char*>(&ps.body[keys[std::min(c0 + l + prefetch_distance, last)].j]);
      __builtin_prefetch(ahead), __builtin_prefetch(ahead + 64);
      const Body& bi = ps.body[pairs[l].i];
      const Body& bj = ps.body[pairs[l].j];
      s.branch.set(l, bj.x - bi.x + boundary::image_shift(H, pairs[l].image_x, pairs[l].image_y, pairs[l].image_z));
      s.velocity.set(l, bi.v - bj.v);
      s.spin_i.set(l, bi.w);
      s.spin_j.set(l, bj.w);
      s.radius_i[l] = bi.radius, s.radius_j[l] = bj.radius;
      s.mass_i[l] = bi.mass, s.mass_j[l] = bj.mass;
      if constexpr (!one_material) {
        const contact::ElasticPair& e = step.world.material_pairs[bi.material * materials + bj.material];
        s.young[l] = e.young, s.shear[l] = e.shear, s.friction[l] = e.friction;
      }
    }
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
  // writing the history columns in place: the stored tangent vectors are turned by the series form
  // of the twist rotation, and a lane that the loop cannot finish (a twist too large for the
  // series, or a lane the law flags) keeps its history, to be evaluated again afterwards by the
  // law's scalar form.
  void evaluate_batch(Batch& s, HistoryTable<Law>& history, std::size_t c0, std::size_t count, const Mat3& L, double dt) const {
    if constexpr (VectorisableLaw<Law>) {
      // One instantiation per option that adds work to every lane, so the loop stays branch-free.
      if constexpr (requires { law_.tangential_dashpot(); }) {
        if (law_.tangential_dashpot()) return evaluate_vectorised<true>(s, history, c0, count, L, dt);
      }
      evaluate_vectorised<false>(s, history, c0, count, L, dt);
    } else {
      for (std::size_t l = 0; l < count; ++l) {
        const LaneKinematics q = kinematics(s, l, L, dt);
        store(s, l, q, law_.evaluate(q.k, properties(s, l), history[c0 + l]));
      }
    }
  }

  // Without partial redundancy elimination and jump threading: on mindlin-deresiewicz's lanes they
  // turn selects back into branches, and booleans into selects between masks, which GCC 12 does not
  // vectorise (the other laws' loops come out the same).
  template <bool with_tangential_dashpot>
  [[gnu::optimize("no-tree-pre", "no-thread-jumps")]] void evaluate_vectorised(Batch& s, HistoryTable<Law>& history,
                                                                               std::size_t c0, std::size_t count,
                                                                               const Mat3& L_in, double dt) const {
    const Mat3 L = L_in;
    using Columns = HistoryColumns<Law>;
    constexpr auto tangents = tangent_field_indices<Law>();
    const Law law = law_;  // a local copy: the batch's stores cannot alias its parameters
    const typename Columns::Pointers columns = history.columns(c0);
    const auto lane = [&](std::size_t l) __attribute__((always_inline)) {
      const LaneKinematics q = kinematics(s, l, L, dt);
      History h = Columns::load(columns, l);
      const History before = h;
      TangentLengths<Law> lengths;
      [&]<std::size_t... T>(std::index_sequence<T...>) {
        (turn(h.*std::get<tangents[T]>(Columns::schema).member, length_at<T>(lengths), q.k), ...);
      }
      (std::make_index_sequence<tangents.size()>{});
      double redo = is_small_rotation(q.k.twist) ? 0.0 : 1.0;
      contact::ContactResult r;
      if constexpr (LaneFlaggingLaw<Law>) {
        double flagged = 0.0;  // 1 for a lane to redo
        r = law.evaluate_turned(q.k, properties(s, l), h, lengths, flagged);
        redo = flagged > redo ? flagged : redo;
      } else {
        r = law.template evaluate_turned<with_tangential_dashpot>(q.k, properties(s, l), h, lengths);
      }
      s.redo[l] = static_cast<std::remove_cvref_t<decltype(s.redo[0])>>(redo);
      store(s, l, q, r);
      Columns::store(columns, l, redo != 0.0, before, h);
    };
#pragma GCC ivdep
    for (std::size_t l = 0; l < count; ++l) lane(l);
    for (std::size_t l = 0; l < count; ++l)
      if (s.redo[l] != 0) {
        const LaneKinematics q = kinematics(s, l, L, dt);
        History h = history.get(c0 + l);
        store(s, l, q, law_.evaluate(q.k, properties(s, l), h));
        history.set(c0 + l, h);
      }
  }

  // Turns a stored tangent vector with the pair's twist (the series form), keeping its squared
  // length before the turn for the law.
  [[gnu::always_inline]] static void turn(Vec3& v, double& length2, const contact::ContactKinematics& k) {
    length2 = dot(v, v);
    v = rotate_about_small(v, k.normal, k.twist);
  }
  template <std::size_t T>
  [[gnu::always_inline]] static double& length_at(TangentLengths<Law>& lengths) {
    if constexpr (std::is_same_v<TangentLengths<Law>, double>)
      return lengths;
    else
      return lengths[T];
  }

  // The resistance's moments on the batch's pairs, added to the law's torques; an opening pair
  // releases what its springs stored. The vectorised loop (resistance_lanes.hpp), then the scalar
  // step for the lanes it flagged.
  void resist_batch(Batch& s, ResistanceTable& history, std::size_t c0, std::size_t count, double dt) const {
    const ResistanceLanes lanes{s.normal.x, s.normal.y, s.normal.z,
                                s.spin_i.x, s.spin_i.y, s.spin_i.z, s.spin_j.x, s.spin_j.y, s.spin_j.z,
                                s.radius_i, s.radius_j, s.mass_i, s.mass_j,
                                s.normal_force, s.overlap, s.normal_stiffness, s.tangential_stiffness, s.touching,
                                s.torque_i.x, s.torque_i.y, s.torque_i.z, s.torque_j.x, s.torque_j.y, s.torque_j.z,
                                s.friction_work, s.damping_work};
    resist_lanes(resistance_, lanes, history.columns(c0), s.redo, count, dt);
    for (std::size_t l = 0; l < count; ++l)
      if (s.redo[l] != 0) {
        contact::ResistanceHistory h = history.get(c0 + l);
        if (s.touching[l] == 0.0) {
          s.friction_work[l] += contact::stored_energy(h);
          history.set(c0 + l, {});
          continue;
        }
        const contact::ResistanceResult r = contact::resist(resistance_, resistance_input(lanes, l, dt), h);
        history.set(c0 + l, h);
        s.torque_i.set(l, s.torque_i.get(l) + r.moment_on_i);
        s.torque_j.set(l, s.torque_j.get(l) - r.moment_on_i);
        s.friction_work[l] += r.friction_work;
        s.damping_work[l] += r.damping_work;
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

  void scatter(const PairPassContext& step, const Batch& s, const HistoryTable<Law>& history, const ResistanceTable* resistance,
               std::size_t c0, std::size_t count, const Block& block, std::size_t& slot, RowSum& row, BlockTotals& t) const {
    ParticleStore& ps = step.world.particles;
    std::vector<Pair>& keys = step.pairs.keys();
    const bool deforming = step.periodic && !(step.L == Mat3{});
    const double overlap_limit = step.world.overlap_limit;
    measure::ContactSums* const full = step.full;
    for (std::size_t l = 0; l < count; ++l) {
      const std::size_t c = c0 + l;
      // Written only when it changes: the key array then stays clean in the caches, with no
      // write-back of 12 bytes per pair per step (it seldom changes).
      const std::uint8_t touching = s.touching[l] != 0.0;
      if (keys[c].touching != touching) keys[c].touching = touching;
      const std::uint32_t i = keys[c].i, j = keys[c].j;
      const bool exported = !block.holds(j);
      t.friction += s.friction_work[l];  // an opening contact releases what its spring stored
      if (s.touching[l] == 0.0) {
        if (exported) step.exports[slot++] = {};
        continue;
      }
      const Vec3 f = s.force.get(l), tj = s.torque_j.get(l);
      row.add(ps, i, f, s.torque_i.get(l));
      if (exported) {
        step.exports[slot++] = {-f, tj};
      } else {
        ps.load[j].f -= f;
        ps.load[j].t += tj;
      }
      t.contact_damping += s.damping_work[l];
      const double smaller = std::min(s.radius_i[l], s.radius_j[l]);
      if (s.overlap[l] > overlap_limit * smaller && !t.fault) t.fault = OverlapFault{i, j, 0, s.overlap[l] / smaller};
      const Vec3 branch = s.branch.get(l);
      if (deforming) t.boundary_power -= dot(-f, step.L * branch);
      if (step.stress) {
        t.force_branch += outer(-f, branch);
        measure::add_contact_stiffness(t.stiffness, s.normal.get(l), s.distance[l], s.normal_stiffness[l], s.tangential_stiffness[l]);
      }
      if (full) {  // this block's part; the counts per particle are shared, so added atomically
        measure::ContactSums& m = t.measured;
        const Vec3 n = s.normal.get(l);
        m.fabric += outer(n, n);
        ++m.contacts;
        const auto energy = law_.elastic_energy(s.overlap[l], properties(s, l), history.get(c));
        m.add_state(s.sliding[l] != 0.0, s.normal_force[l], energy.normal, energy.tangential);
        if (resistance) m.elastic_rolling += contact::stored_energy(resistance->get(c));
        std::atomic_ref<std::uint16_t>(full->per_particle[i]).fetch_add(1, std::memory_order_relaxed);
        std::atomic_ref<std::uint16_t>(full->per_particle[j]).fetch_add(1, std::memory_order_relaxed);
        if (full->keep_records) {
          RecordWindow& out = t.records;
          out.records[out.count] = {i, j, ps.position(i) + n * s.arm_i[l], -f, branch, 0, s.sliding[l] != 0.0};
          contact::write_history<Law>(out.histories + out.count * contact::history_width<Law>(), history.get(c));
          ++out.count;
        }
      }
    }
  }
};

}  // namespace granite::engine
