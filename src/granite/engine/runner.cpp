#include "granite/engine/runner.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

namespace granite::engine {

double strain_component(const Mat3& e, int c) {
  static constexpr int row[6] = {0, 1, 2, 0, 1, 0}, column[6] = {0, 1, 2, 1, 2, 2};
  return e(row[c], column[c]);
}

namespace {

void apply_stage(World& w, const StageSetup& stage) {
  if (stage.velocity_gradient) w.cell->velocity_gradient = *stage.velocity_gradient;
  for (const auto& [wall, velocity] : stage.wall_velocities) w.walls[wall].velocity = velocity;
  if (stage.gravity) w.gravity = *stage.gravity;
}

// I = (strain rate) (mean diameter) sqrt(rho / p) for the path's driven or largest servo rate.
double inertial_number(const World& w, const control::StressPath& path) {
  const ParticleStore& ps = w.particles;
  double diameter = 0.0, mass = 0.0, volume = 0.0;
  for (std::size_t p = 0; p < ps.size(); ++p) {
    diameter += 2.0 * ps.radius(p);
    mass += ps.mass(p);
    volume += 4.0 / 3.0 * std::numbers::pi * std::pow(ps.radius(p), 3);
  }
  const double rate = path.kind == control::StressPath::Kind::lode_shear ? path.axial_strain_rate : path.max_strain_rate;
  return path.mean_stress > 0.0 ? std::abs(rate) * diameter / static_cast<double>(ps.size()) * std::sqrt(mass / volume / path.mean_stress) : 0.0;
}

void track_drift(StageReport& r, const control::CellServo& servo, const measure::Measurement& m) {
  const control::StressPath& path = servo.path();
  r.path_stress_error = std::max(r.path_stress_error, servo.stress_error(m.stress));
  if (path.mean_stress > 0.0) r.mean_stress_drift = std::max(r.mean_stress_drift, std::abs(m.p - path.mean_stress) / path.mean_stress);
  if (path.kind == control::StressPath::Kind::lode_shear && m.q > 0.05 * m.p) r.lode_drift = std::max(r.lode_drift, std::abs(m.lode - path.lode));
}

double current_strain(const World& w, int component) {
  return w.cell ? strain_component(Mat3::identity() - symmetric_part(w.cell->deformation()), component) : 0.0;
}

}  // namespace

namespace {
// Non-finite stress or motion, or a particle whose centre went through a wall.
void check_state(const World& w, const StageSetup& stage, const measure::Measurement& m) {
  if (!std::isfinite(m.p) || !std::isfinite(m.energy.kinetic()) || !std::isfinite(m.fluctuation))
    throw NumericalFault(fmt::format("non-finite state at step {} (t = {:.6g} s) in stage '{}': the integration diverged; lower "
                                     "integration.time_step_fraction (time step {:.4g} s, critical estimate {:.4g} s)",
                                     m.step, m.time, stage.name, w.time_step, w.critical_time_step));
  for (std::size_t k = 0; k < w.walls.size(); ++k)
    for (std::size_t p = 0; p < w.particles.size(); ++p)
      if (w.walls[k].distance(w.particles.position(p)) < 0.0)
        throw NumericalFault(fmt::format("particle {} left the domain through wall '{}' at step {} (t = {:.6g} s) in stage '{}': "
                                         "the time step ({:.4g} s, critical estimate {:.4g} s) is too large for its speed",
                                         w.particles.id(p), w.walls[k].name, m.step, m.time, stage.name, w.time_step, w.critical_time_step));
}
}  // namespace

namespace {
RunReport run_from(Simulation& sim, const std::vector<StageSetup>& stages, const OutputSetup& out, RunObserver& observer,
                   RunState& state) {
  const auto started = std::chrono::steady_clock::now();
  World& w = sim.world();
  RunReport report;
  auto snapshot_due = [&](bool final) {
    if (!out.vtk) return false;
    if (state.last_snapshot < 0 || final) return true;
    return out.vtk_interval > 0 && w.step - state.last_snapshot >= out.vtk_interval;
  };
  auto measure_and_report = [&](const StageSetup& stage, bool final) {
    const bool snapshot = snapshot_due(final);
    const measure::Measurement m = sim.step_and_measure(snapshot);
    check_state(w, stage, m);
    if (snapshot) state.last_snapshot = m.step;
    observer.measured(stage, m, sim.last_sums(), snapshot);
    return m;
  };

  for (; state.stage < stages.size(); ++state.stage) {
    const StageSetup& stage = stages[state.stage];
    StageReport& r = state.current;
    if (!state.stage_started) {
      apply_stage(w, stage);
      state.stage_started = true;
      state.first_step = w.step;
      state.first_time = w.time;
      state.strain_start = stage.end.strain ? current_strain(w, stage.end.strain->component) : 0.0;
      state.unbalanced = 1e300;
      r = StageReport{};
      r.name = stage.name;
    }
    const std::int64_t step_limit =
        stage.end.duration ? static_cast<std::int64_t>(std::ceil(*stage.end.duration / w.time_step - 1e-9)) : INT64_MAX;
    const std::int64_t steps_wanted = std::min(stage.end.steps.value_or(INT64_MAX), step_limit);
    const bool last_stage = state.stage + 1 == stages.size();
    std::optional<control::CellServo> servo;
    if (stage.control) {
      if (!w.cell) throw std::invalid_argument("stage '" + stage.name + "': a stress-path control needs a periodic cell");
      servo.emplace(*stage.control);
      r.inertial_number = inertial_number(w, *stage.control);
    }
    for (;;) {
      if (interrupt_requested) {
        observer.checkpoint(sim, state);
        throw Interrupted(fmt::format("interrupted at step {} (t = {:.6g} s) in stage '{}'", w.step, w.time, stage.name));
      }
      if (out.checkpoint_interval > 0 && w.step % out.checkpoint_interval == 0 && w.step > 0) observer.checkpoint(sim, state);
      const std::int64_t done = w.step - state.first_step;
      if (done + 1 >= steps_wanted) {  // the stage's closing measurement is its last step
        r.ended_by = done + 1 >= step_limit ? "duration" : "steps";
        break;
      }
      if (stage.end.strain) {
        const double now = current_strain(w, stage.end.strain->component), target = stage.end.strain->value;
        if ((now - target) * (state.strain_start - target) <= 0.0) {
          r.ended_by = "strain";
          break;
        }
      }
      const measure::ContactSums* sums = nullptr;
      if (w.step % out.interval == 0) {
        const measure::Measurement m = measure_and_report(stage, false);
        sums = &sim.last_sums();
        state.unbalanced = m.unbalanced_force;
        if (servo) track_drift(r, *servo, m);
        if (!servo && stage.end.unbalanced_force && m.contacts > 0 && m.unbalanced_force < *stage.end.unbalanced_force) {
          r.ended_by = "unbalanced_force";
          break;
        }
        double fraction = steps_wanted < INT64_MAX ? double(done) / double(steps_wanted) : 0.0;
        if (stage.end.strain && stage.end.strain->value != state.strain_start)
          fraction = std::max(fraction, (current_strain(w, stage.end.strain->component) - state.strain_start) /
                                            (stage.end.strain->value - state.strain_start));
        observer.progress(stage, fraction, w.step);
      } else if (servo) {
        sums = &sim.step_with_stress();
      } else {
        sim.advance(1);
      }
      if (servo) {
        const double volume = w.cell->volume();
        const Mat3 stress = sums->force_branch * (1.0 / volume);
        if (stage.end.stress_reached && servo->stress_error(stress) < stage.control->stress_tolerance &&
            (!stage.end.unbalanced_force || state.unbalanced < *stage.end.unbalanced_force)) {
          r.ended_by = "stress_reached";
          break;
        }
        w.cell->velocity_gradient = servo->velocity_gradient(stress, sums->stiffness * (1.0 / volume), w.time_step);
      }
    }
    report.final = measure_and_report(stage, last_stage);
    if (servo) track_drift(r, *servo, report.final);
    if (stage.end.stress_reached && r.ended_by != "stress_reached" && r.ended_by != "strain")
      throw NumericalFault(fmt::format(
          "stage '{}': the controller did not reach its stress target within {} steps (off by {:.3g}% of the target, "
          "tolerance {:.3g}%): raise the stage's steps or duration, the control's max_strain_rate, or lower its "
          "relaxation_steps",
          stage.name, w.step - state.first_step, 100.0 * servo->stress_error(report.final.stress),
          100.0 * stage.control->stress_tolerance));
    r.steps = w.step - state.first_step;
    r.time = w.time - state.first_time;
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
  try {
    return run_from(sim, stages, out, observer, state);
  } catch (const NumericalFault&) {
    observer.fault(sim, state);
    throw;
  }
}

}  // namespace granite::engine
