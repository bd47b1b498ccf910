#include "granite/engine/runner.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "granite/engine/cyclic_control.hpp"
#include "granite/engine/stress_control.hpp"
#include "granite/engine/wall_control.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::engine {

double strain_component(const Mat3& e, int c) {
  static constexpr int row[6] = {0, 1, 2, 0, 1, 0}, column[6] = {0, 1, 2, 1, 2, 2};
  return e(row[c], column[c]);
}

double linear_progress(const Approach& a) {
  if (a.target == a.first) return 1.0;
  const double f = (a.now - a.first) / (a.target - a.first);
  return std::isfinite(f) ? std::clamp(f, 0.0, 1.0) : 0.0;
}

double log_progress(const Approach& a) {
  if (!(a.now > a.target)) return a.now <= a.target ? 1.0 : 0.0;  // on target (a NaN is not)
  if (!(a.first > a.target) || !(a.now < a.first) || !std::isfinite(a.first) || !(a.target > 0.0)) return 0.0;
  return std::clamp(std::log(a.first / a.now) / std::log(a.first / a.target), 0.0, 1.0);
}

double stage_progress(const StageProgress& p) {
  double f = std::clamp(p.steps, 0.0, 1.0);
  if (p.strain) f = std::max(f, linear_progress(*p.strain));
  const std::optional<double> stress = p.stress_error ? std::optional(log_progress(*p.stress_error)) : std::nullopt;
  const std::optional<double> unbalanced = p.unbalanced ? std::optional(log_progress(*p.unbalanced)) : std::nullopt;
  if (stress && unbalanced && p.unbalanced_with_stress) return std::max(f, std::min(*stress, *unbalanced));
  if (stress) f = std::max(f, *stress);
  if (unbalanced && !p.unbalanced_with_stress) f = std::max(f, *unbalanced);
  return f;
}

std::int64_t cyclic_output_interval(const control::CyclicLoading& c, std::int64_t interval, double time_step) {
  const double per_row = c.period() / time_step / static_cast<double>(c.rows_per_cycle);
  return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::min(per_row, 1e18)), 1, interval);
}
double cyclic_expected_steps(const control::CyclicLoading& c, double time_step) {
  return (static_cast<double>(c.cycles) + 0.25) * c.period() / time_step;
}

double driven_strain_rate(const StageSetup& stage, const Mat3& L, const Mat3& F) {
  const int c = stage.end.strain->component;
  if (stage.control) {
    const control::StressPath& path = *stage.control;
    if (path.kind == control::StressPath::Kind::lode_shear && c == 0) return path.axial_strain_rate;
    if (path.kind == control::StressPath::Kind::mixed && path.components[c].kind == control::ComponentTarget::strain_rate)
      return path.components[c].value;
    return std::numeric_limits<double>::quiet_NaN();
  }
  // d/dt (I - sym F) = -sym(L F).
  return 0.0 - strain_component(symmetric_part(L * F), c);  // 0 - x: no "-0" in messages
}

namespace {

void apply_stage(World& w, const StageSetup& stage) {
  if (stage.velocity_gradient) w.cell->velocity_gradient = *stage.velocity_gradient;
  for (const auto& [wall, velocity] : stage.wall_velocities) w.walls[wall].velocity = velocity;
  if (stage.gravity) w.gravity = *stage.gravity;
}

// I = (strain rate) (mean diameter) sqrt(rho / p).
double inertial_number(const World& w, double rate, double p) {
  const ParticleStore& ps = w.particles;
  double diameter = 0.0, mass = 0.0, volume = 0.0;
  for (std::size_t p = 0; p < ps.size(); ++p) {
    diameter += 2.0 * ps.radius(p);
    if (!ps.fixed(p)) mass += ps.mass(p);
    volume += 4.0 / 3.0 * std::numbers::pi * std::pow(ps.radius(p), 3);
  }
  return p > 0.0 ? std::abs(rate) * diameter / static_cast<double>(ps.size()) * std::sqrt(mass / volume / p) : 0.0;
}
// For a path's driven or largest servo rate.
double inertial_number(const World& w, const control::StressPath& path) {
  const double rate = path.kind == control::StressPath::Kind::lode_shear ? path.axial_strain_rate : path.max_strain_rate;
  return inertial_number(w, rate, path.mean_stress);
}

void track_drift(StageReport& r, const control::CellServo& servo, const measure::Measurement& m) {
  const control::StressPath& path = servo.path();
  r.path_stress_error = std::max(r.path_stress_error, servo.stress_error(m.stress));
  if (path.mean_stress > 0.0) r.mean_stress_drift = std::max(r.mean_stress_drift, std::abs(m.p - path.mean_stress) / path.mean_stress);
  if (path.kind == control::StressPath::Kind::lode_shear && m.q > 0.05 * m.p) r.lode_drift = std::max(r.lode_drift, std::abs(m.lode - path.lode));
}

double current_strain(const World& w, int component) {
  return strain_component(Mat3::identity() - symmetric_part(deformation(w)), component);
}

// The rate a stage drives the strain component at: a walled axis's from its walls' velocities
// (NaN while a servo moves one), the cell's otherwise.
double stage_strain_rate(const World& w, const StageSetup& stage, int component) {
  if (component < 3 && w.bounds[component].walled()) {
    const AxisBounds& b = w.bounds[component];
    if (stage.wall_servo)
      for (const WallStress& s : stage.wall_servo->walls)
        if (s.wall == *b.low || s.wall == *b.high) return std::numeric_limits<double>::quiet_NaN();
    return 0.0 - axis_component(w.walls[*b.high].velocity - w.walls[*b.low].velocity, component) / w.initial_extent[component];
  }
  if (!w.cell) throw std::invalid_argument(fmt::format("stage '{}': a strain end condition needs a periodic cell or two walls", stage.name));
  return driven_strain_rate(stage, w.cell->velocity_gradient, w.cell->deformation());
}

}  // namespace

namespace {
// Every rank of an MPI run stops at the same step: they agree on the flag every 64 steps (a
// reduction at every step would cost more than the stop is worth).
bool interrupt_agreed(std::int64_t step) {
  parallel::Ranks& group = parallel::ranks();
  if (!group.distributed()) return interrupt_requested != 0;
  return step % 64 == 0 && group.any(interrupt_requested != 0);
}

// Non-finite stress or motion, a particle whose centre went through a wall, or energy created
// from nothing (an unstable integration).
void check_state(const World& w, const StageSetup& stage, const measure::Measurement& m, const measure::ParticleSums& moved) {
  if (!std::isfinite(m.p) || !std::isfinite(m.energy.kinetic()) || !std::isfinite(m.fluctuation))
    throw NumericalFault(fmt::format("non-finite state at step {} (t = {:.6g} s) in stage '{}': the integration diverged; lower "
                                     "integration.time_step_fraction (time step {:.4g} s, critical estimate {:.4g} s)",
                                     m.step, m.time, stage.name, w.time_step, w.critical_time_step));
  if (moved.outside_wall != UINT32_MAX)
    throw NumericalFault(fmt::format(
        "particle {} left the domain through wall '{}' at step {} (t = {:.6g} s) in stage '{}': "
        "the time step ({:.4g} s, critical estimate {:.4g} s) is too large for its speed",
        moved.outside_particle, w.walls[moved.outside_wall].name, m.step, m.time, stage.name, w.time_step, w.critical_time_step));
  if (m.energy.balance_error > w.energy_error_limit)
    throw NumericalFault(fmt::format(
        "energy created from nothing at step {} (t = {:.6g} s) in stage '{}': the energy balance is off by {:+.3g} of its "
        "scale (integration.energy_error_limit = {:.3g}), the mark of an unstable integration; the time step {:.4g} s is "
        "{:.3g} x the critical estimate {:.4g} s: lower integration.time_step_fraction or time_step",
        m.step, m.time, stage.name, m.energy.balance_error, w.energy_error_limit, w.time_step, w.time_step / w.critical_time_step,
        w.critical_time_step));
}
// Whether anything can set still particles in motion: gravity, a moving wall or cell.
bool driven(const World& w) {
  if (norm(w.gravity) > 0.0) return true;
  for (const auto& wall : w.walls)
    if (norm(wall.velocity) > 0.0) return true;
  return w.cell && !(w.cell->velocity_gradient == Mat3{});
}

// The stage's step cap, checked for overflow: its steps, or its duration in steps, or the
// default cap when it gives neither; and the duration's steps alone.
struct StepLimit {
  std::int64_t steps = 0, duration_steps = max_stage_steps;
};
StepLimit step_limit(const World& w, const StageSetup& stage) {
  StepLimit limit;
  if (stage.end.duration) {
    const double steps = std::ceil(*stage.end.duration / w.time_step - 1e-9);
    if (!(steps <= static_cast<double>(max_stage_steps)))
      throw std::invalid_argument(fmt::format("stage '{}': a duration of {:.6g} s is {:.3g} time steps of {:.4g} s, more than "
                                              "the {:.0e} a stage may take: shorten it or raise the time step",
                                              stage.name, *stage.end.duration, steps, w.time_step, double(max_stage_steps)));
    limit.duration_steps = static_cast<std::int64_t>(steps);
  }
  std::int64_t cap = stage.end.step_cap;
  if (stage.cyclic) {  // the cycles end the stage; the cap only stops one that cannot get round them
    const double expected = cyclic_expected_steps(*stage.cyclic, w.time_step);
    if (!(2.0 * expected < static_cast<double>(max_stage_steps)))
      throw std::invalid_argument(fmt::format("stage '{}': {} cycles of period {:.6g} s are {:.3g} time steps of {:.4g} s, more than "
                                              "the {:.0e} a stage may take: raise the strain rate or lower the cycles",
                                              stage.name, stage.cyclic->cycles, stage.cyclic->period(), expected, w.time_step,
                                              double(max_stage_steps)));
    cap = std::max(cap, static_cast<std::int64_t>(2.0 * expected) + 1000);
  }
  limit.steps = stage.end.steps || stage.end.duration ? std::min(stage.end.steps.value_or(max_stage_steps), limit.duration_steps)
                                                      : cap;
  return limit;
}

// A strain target the stage cannot reach from where it starts: behind the loading direction, or
// with nothing driving that component. Servo-driven components are not known in advance.
void check_strain_target(const World& w, const StageSetup& stage, double start) {
  if (!stage.end.strain) return;
  const double rate = stage_strain_rate(w, stage, stage.end.strain->component);
  static constexpr const char* names[6] = {"xx", "yy", "zz", "xy", "yz", "xz"};
  const StageEnd::Strain& strain = *stage.end.strain;
  const double target = strain.target(start);
  const std::string given = strain.change ? fmt::format("strain.change = {:.6g} (to {:.6g})", strain.value, target)
                                          : fmt::format("strain.value = {:.6g}", target);
  if (strain.component < 3 && target >= 1.0)
    throw std::invalid_argument(fmt::format("stage '{}': {} ({}, compression positive) can never be reached: a normal strain of 1 "
                                            "shrinks the cell's edge to nothing",
                                            stage.name, given, names[strain.component]));
  if (!strain_target_reachable(rate, start, target))
    throw std::invalid_argument(fmt::format(
        "stage '{}': {} ({}, compression positive) can never be reached: the strain is {:.6g} at the stage's "
        "start and the stage drives it at {:.3g} /s{}; the stage would not end",
        stage.name, given, names[strain.component], start, rate,
        rate == 0.0 ? "" : ", away from the target: flip the sign of the target or of the rate"));
}

}  // namespace

namespace {
// Attaches a control to the simulation for a scope: detached when the scope ends however it ends
// (a fault, an interrupt), or before by detach().
class ControlAttachment {
 public:
  ControlAttachment(Simulation& sim, StepControl* control) : sim_(sim) { sim_.set_control(control); }
  ~ControlAttachment() { detach(); }
  ControlAttachment(const ControlAttachment&) = delete;
  ControlAttachment& operator=(const ControlAttachment&) = delete;
  void detach() { sim_.set_control(nullptr); }

 private:
  Simulation& sim_;
};

RunReport run_from(Simulation& sim, const std::vector<StageSetup>& stages, const OutputSetup& out, RunObserver& observer,
                   RunState& state, const RunPause& pause) {
  const auto started = std::chrono::steady_clock::now();
  World& w = sim.world();
  RunReport report;
  auto snapshot_due = [&](bool final) {
    if (!out.vtk) return false;
    if (state.last_snapshot < 0 || final) return true;
    return out.vtk_interval > 0 && w.step - state.last_snapshot >= out.vtk_interval;
  };
  auto measure_and_report = [&](const StageSetup& stage, bool final, bool closing) {
    const bool snapshot = snapshot_due(final);
    // A snapshot of an MPI run is written in pieces, each rank its own contacts' (io/snapshots.hpp).
    const measure::Records records = observer.keep_contacts(closing) ? measure::Records::all
                                     : snapshot                      ? measure::Records::this_rank
                                                                     : measure::Records::none;
    const measure::Measurement m = sim.step_and_measure(records);
    check_state(w, stage, m, sim.last_sums().particles);
    if (snapshot) state.last_snapshot = m.step;
    observer.measured(stage, m, sim.last_sums(), snapshot);
    return m;
  };

  const std::size_t end = std::min(stages.size(), pause.before_stage);
  for (; state.stage < end; ++state.stage) {
    const StageSetup& stage = stages[state.stage];
    StageReport& r = state.current;
    if (!state.stage_started) {
      apply_stage(w, stage);
      state.stage_started = true;
      state.first_step = w.step;
      state.first_time = w.time;
      state.strain_start = stage.end.strain ? current_strain(w, stage.end.strain->component) : 0.0;
      state.unbalanced = 1e300;
      state.cyclic = {};
      r = StageReport{};
      r.name = stage.name;
      check_strain_target(w, stage, state.strain_start);
    }
    const StepLimit limit = step_limit(w, stage);
    const std::int64_t steps_wanted = limit.steps;
    const bool capped = !stage.end.steps && !stage.end.duration;  // the default cap, not the user's
    const bool last_stage = state.stage + 1 == stages.size();
    std::optional<StressPathControl> control;
    std::optional<CyclicControl> cyclic;
    if (stage.control) {
      if (!w.cell) throw std::invalid_argument("stage '" + stage.name + "': a stress-path control needs a periodic cell");
      if (stage.cyclic) {
        cyclic.emplace(w, *stage.control, *stage.cyclic, state.cyclic);
      } else {
        control.emplace(*stage.control, StressPathControl::Ending{stage.end.stress_reached, stage.end.unbalanced_force}, state.unbalanced);
        r.inertial_number = inertial_number(w, *stage.control);  // a cyclic stage's: at its end, from its p
      }
    }
    std::optional<WallServoControl> walls;
    if (stage.wall_servo)
      walls.emplace(w, *stage.wall_servo, WallServoControl::Ending{stage.end.stress_reached, stage.end.unbalanced_force},
                    state.unbalanced);
    const control::CellServo* const servo = control ? &control->servo() : cyclic ? &cyclic->servo() : nullptr;
    const bool servoed = servo || walls;
    StepControl* const attached_control = control ? static_cast<StepControl*>(&*control)
                                          : cyclic ? static_cast<StepControl*>(&*cyclic)
                                          : walls  ? static_cast<StepControl*>(&*walls)
                                                   : nullptr;
    // The servo's stress error and its tolerance, for the progress and the closing check.
    const auto stress_error = [&](const measure::Measurement& m) { return walls ? walls->stress_error(w) : servo->stress_error(m.stress); };
    const double stress_tolerance = walls ? stage.wall_servo->stress_tolerance : stage.control ? stage.control->stress_tolerance : 0.0;
    const std::int64_t interval = stage.cyclic ? cyclic_output_interval(*stage.cyclic, out.interval, w.time_step) : out.interval;
    // The stage's progress (stage_progress), from its first measurement in this process; never
    // reported less than before.
    const bool unbalanced_ends = stage.end.unbalanced_force && (!servoed || stage.end.stress_reached);
    double first_error = std::numeric_limits<double>::quiet_NaN(), first_unbalanced = first_error, shown = 0.0;
    auto report_progress = [&](const measure::Measurement& m, std::int64_t done) {
      StageProgress p;
      p.steps = capped ? 0.0 : double(done) / double(steps_wanted);  // the cap is no estimate
      if (stage.cyclic) p.steps = std::max(p.steps, double(done) / cyclic_expected_steps(*stage.cyclic, w.time_step));
      if (stage.end.strain)
        p.strain = Approach{state.strain_start, current_strain(w, stage.end.strain->component),
                            stage.end.strain->target(state.strain_start)};
      if (servoed && stage.end.stress_reached) {
        const double error = stress_error(m);
        if (std::isnan(first_error)) first_error = error;
        p.stress_error = Approach{first_error, error, stress_tolerance};
      }
      if (unbalanced_ends && m.contacts > 0) {
        if (std::isnan(first_unbalanced)) first_unbalanced = m.unbalanced_force;
        p.unbalanced = Approach{first_unbalanced, m.unbalanced_force, *stage.end.unbalanced_force};
      }
      p.unbalanced_with_stress = servoed;
      shown = std::max(shown, stage_progress(p));
      observer.progress(stage, shown, w.step);
    };
    // The control drives the cell at every step of the stage's loop; the closing measurement
    // sees the cell as the loop left it.
    ControlAttachment attached(sim, attached_control);
    for (;;) {
      if (w.step >= pause.at_step) {  // paused inside the stage: it goes on from here when called again
        report.stages = state.finished;
        report.steps = w.step;
        report.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        return report;
      }
      if (interrupt_agreed(w.step)) {
        observer.checkpoint(sim, state);
        throw Interrupted(fmt::format("interrupted at step {} (t = {:.6g} s) in stage '{}'", w.step, w.time, stage.name));
      }
      if (out.checkpoint_interval > 0 && w.step % out.checkpoint_interval == 0 && w.step > 0) observer.checkpoint(sim, state);
      const std::int64_t done = w.step - state.first_step;
      if (done + 1 >= steps_wanted) {  // the stage's closing measurement is its last step
        r.ended_by = capped ? "step_cap" : done + 1 >= limit.duration_steps ? "duration" : "steps";
        break;
      }
      if (stage.end.strain) {
        const double now = current_strain(w, stage.end.strain->component), target = stage.end.strain->target(state.strain_start);
        if ((now - target) * (state.strain_start - target) <= 0.0) {
          r.ended_by = "strain";
          break;
        }
      }
      if (w.step % interval == 0) {
        const measure::Measurement m = measure_and_report(stage, false, false);
        state.unbalanced = m.unbalanced_force;
        if (servo) track_drift(r, *servo, m);
        if (observer.end_stage()) {
          r.ended_by = "observer";
          break;
        }
        if (!servoed && stage.end.unbalanced_force && m.contacts > 0 && m.unbalanced_force < *stage.end.unbalanced_force) {
          r.ended_by = "unbalanced_force";
          break;
        }
        if (stage.end.unbalanced_force && m.contacts == 0 && m.energy.kinetic() == 0.0 && !driven(w))
          throw std::invalid_argument(fmt::format(
              "stage '{}': unbalanced_force can never be reached: at step {} no particle touches another or a wall, none "
              "moves and nothing drives them (no gravity, no moving wall or cell)",
              stage.name, w.step));
        report_progress(m, done);
      } else if (done == 0) {
        // The stage's start row: its first step's force evaluation, its boundary settings applied.
        const measure::Measurement m = sim.step_and_observe();
        check_state(w, stage, m, sim.last_sums().particles);
        observer.stage_started(stage, m, sim.last_sums());
        report_progress(m, done);
      } else {
        sim.advance(1);
      }
      if ((control && control->reached()) || (walls && walls->reached())) {
        r.ended_by = "stress_reached";
        break;
      }
      if (cyclic && cyclic->finished()) {
        r.ended_by = "cycles";
        break;
      }
    }
    attached.detach();
    report.final = measure_and_report(stage, last_stage, true);
    if (servo) track_drift(r, *servo, report.final);
    // A servoed wall stops along its normal with its stage (the rest of its velocity stays).
    if (stage.wall_servo)
      for (const WallStress& s : stage.wall_servo->walls) {
        boundary::Wall& wall = w.walls[s.wall];
        wall.velocity = wall.in_plane(wall.velocity);
      }
    if (r.ended_by == "step_cap" && !stage.end.stress_reached && !stage.cyclic)
      throw NumericalFault(fmt::format(
          "stage '{}': its end condition ({}) was not met within {} steps, the cap of a stage that gives neither steps nor "
          "duration (docs/case-file.md): give the stage steps or duration to let it run longer",
          stage.name, stage.end.strain ? "strain" : "unbalanced_force", stage.end.step_cap));
    if (stage.end.stress_reached && r.ended_by != "stress_reached" && r.ended_by != "strain" && r.ended_by != "observer")
      throw NumericalFault(fmt::format(
          "stage '{}': the controller did not reach its stress target within {} steps (off by {:.3g}% of the target, "
          "tolerance {:.3g}%): raise the stage's steps or duration, the max_strain_rate of its control or wall_servo, or lower its "
          "relaxation_steps",
          stage.name, w.step - state.first_step, 100.0 * stress_error(report.final), 100.0 * stress_tolerance));
    r.steps = w.step - state.first_step;
    r.time = w.time - state.first_time;
    if (stage.cyclic) {
      r.cycles = state.cyclic.cycles;
      const double rate = stage.cyclic->shear() ? 0.5 * stage.cyclic->strain_rate : stage.cyclic->strain_rate;
      r.inertial_number = inertial_number(w, rate, report.final.p);
      if (r.ended_by == "step_cap")
        throw NumericalFault(fmt::format("stage '{}': its {} cycles were not done within {} steps (twice the steps they should take)",
                                         stage.name, stage.cyclic->cycles, r.steps));
    }
    state.finished.push_back(r);
    state.stage_started = false;
  }
  report.stages = state.finished;
  report.steps = w.step;
  report.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return report;
}
}  // namespace

RunReport run_stages(Simulation& sim, const std::vector<StageSetup>& stages, const OutputSetup& out, RunObserver& observer,
                     RunState state) {
  return run_stages(sim, stages, out, observer, state, RunPause{});
}

RunReport run_stages(Simulation& sim, const std::vector<StageSetup>& stages, const OutputSetup& out, RunObserver& observer,
                     RunState& state, const RunPause& pause) {
  try {
    return run_from(sim, stages, out, observer, state, pause);
  } catch (const RankFault&) {
    throw;  // the other ranks are not there to share the state at it
  } catch (const NumericalFault&) {
    try {
      observer.fault(sim, state);
    } catch (const std::exception&) {
      // The fault is the news; a record of it that cannot be written (disk full) must not hide it.
    }
    throw;
  }
}

}  // namespace granite::engine
