#pragma once
// Runs a case's stages in order. Each stage applies its boundary settings, then steps until its
// first end condition holds; at the stage's first step, every output interval and at the stage's
// last step the state is measured and handed to the observer, which writes whatever outputs it
// keeps, and tells it how far the stage has come (stage_progress). The runner stops a run that
// has gone wrong (non-finite state, a controller that misses its target, a particle through a
// wall) with a NumericalFault, and asks the observer for checkpoints.
#include <climits>
#include <cmath>
#include <csignal>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "granite/engine/fault.hpp"
#include "granite/engine/simulation.hpp"

namespace granite::engine {

struct StageReport {
  std::string name;
  std::int64_t steps = 0;
  double time = 0.0;      // s simulated in the stage
  std::string ended_by;   // duration | steps | strain | unbalanced_force | stress_reached | cycles | step_cap | observer
  // Under a stress-path control: the largest drift of the mean stress (relative) and of the Lode
  // parameter (where q > 0.05 p: below that the Lode parameter is ill-conditioned) seen at the
  // outputs, and the inertial number of the driven strain rate.
  // path_stress_error: the largest |sigma_c - target_c| / p over the servoed components, which is
  // how far the state is off the path in stress (the Lode parameter itself is ill-conditioned
  // while q is small).
  double mean_stress_drift = 0.0, lode_drift = 0.0, path_stress_error = 0.0, inertial_number = 0.0;
  std::vector<control::CycleResult> cycles;  // a cyclic stage's loops, in order
};

// Where a run stands between two steps: all a checkpoint needs besides the simulation.
struct RunState {
  std::uint64_t stage = 0;          // index of the current stage
  bool stage_started = false;       // its boundary settings are applied and the fields below set
  std::int64_t first_step = 0;      // the stage's first step
  double first_time = 0.0;
  double strain_start = 0.0;        // the end-condition strain component at the stage's start
  std::int64_t last_snapshot = -1;  // step of the last VTK snapshot
  double unbalanced = 1e300;        // unbalanced force at the last output
  StageReport current;
  std::vector<StageReport> finished;
  control::CyclicProgress cyclic;   // a cyclic stage's turning points and loop so far
};

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  // `snapshot` asks for a VTK snapshot; then sums.records holds the contacts (in an MPI run, this
  // rank's own unless keep_contacts asked for all).
  virtual void measured(const StageSetup& stage, const measure::Measurement& m, const measure::ContactSums& sums,
                        bool snapshot) = 0;
  // The stage's first step when it is not an output step of its own (a later stage starts where
  // the one before ended): measured for the outputs only, as an unmeasured step for the run
  // (Simulation::step_and_observe; no end condition, servo or drift sees it). A row like the rest
  // unless an observer says otherwise.
  virtual void stage_started(const StageSetup& stage, const measure::Measurement& m, const measure::ContactSums& sums) {
    measured(stage, m, sums, false);
  }
  // `stage_fraction`: stage_progress() of the stage's end conditions, never less than at the
  // stage's last report.
  virtual void progress(const StageSetup& stage, double stage_fraction, std::int64_t step) = 0;
  // Called between steps at the output's checkpoint interval and when an interrupt is asked for.
  virtual void checkpoint(const Simulation&, const RunState&) {}
  // Called with the state at which a NumericalFault was found, before it propagates.
  virtual void fault(const Simulation&, const RunState&) {}
  // Asked after each output's measured(): true ends the stage there, as its own end condition
  // would ("observer" in StageReport::ended_by; a script's criterion, the Python module's).
  virtual bool end_stage() { return false; }
  // Whether a measurement keeps its contact records (measure::ContactSums::records) for the
  // observer besides a snapshot's; `closing`: a stage's closing measurement.
  virtual bool keep_contacts(bool closing) const {
    (void)closing;
    return false;
  }
};

struct RunReport {
  std::vector<StageReport> stages;
  measure::Measurement final;
  std::int64_t steps = 0;
  double wall_seconds = 0.0;
};

// Set (from a signal handler) to stop at the next step: the runner asks for a checkpoint, then
// throws Interrupted.
inline volatile std::sig_atomic_t interrupt_requested = 0;
struct Interrupted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A cyclic stage's step interval between history rows: the output's, cut to give at least the
// stage's rows per cycle; and the steps it is expected to take (its first loading and cycles).
std::int64_t cyclic_output_interval(const control::CyclicLoading& c, std::int64_t interval, double time_step);
double cyclic_expected_steps(const control::CyclicLoading& c, double time_step);

// Runs the stages from `resume` (a default RunState starts at the beginning).
RunReport run_stages(Simulation& sim, const std::vector<StageSetup>& stages, const OutputSetup& output, RunObserver& observer,
                     RunState resume = {});

// Where a run driven piece by piece (the Python module) pauses: before stage `before_stage` starts,
// or between two steps once the clock reaches `at_step`, within a stage that then goes on where it
// stopped when run_stages is called again with the same state (the bits of a run that never
// paused, as a checkpoint's resume).
struct RunPause {
  std::size_t before_stage = SIZE_MAX;
  std::int64_t at_step = INT64_MAX;
};
// The same on `state`, which follows the run as it goes, so that it says where the run stands
// however run_stages returns or throws. The report's stages are the finished ones.
RunReport run_stages(Simulation& sim, const std::vector<StageSetup>& stages, const OutputSetup& output, RunObserver& observer,
                     RunState& state, const RunPause& pause);

// A quantity on its way from `first` (at the stage's first measurement) to `target`.
struct Approach {
  double first = 0.0, now = 0.0, target = 0.0;
};
// The part of the way covered, (now - first) / (target - first), in [0, 1] (1 when first is the
// target).
double linear_progress(const Approach& a);
// For a positive quantity falling towards its target over decades (a servo's stress error, the
// unbalanced force): log(first / now) / log(first / target) in [0, 1]; 1 once now <= target, 0
// while now >= first or when the stage started within the target (no scale to measure by).
double log_progress(const Approach& a);

// How far a stage has come towards its end, in [0, 1], from each of its end conditions: the stage
// ends on the first condition met, so the most advanced one says where it is.
struct StageProgress {
  double steps = 0.0;                     // steps done / its steps or duration's steps; 0 under the default cap (no estimate)
  std::optional<Approach> strain;         // the strain component, linear_progress
  std::optional<Approach> stress_error;   // stress_reached: the servo's stress error towards its tolerance, log_progress
  std::optional<Approach> unbalanced;     // unbalanced_force: towards its target, log_progress
  // Under stress_reached, unbalanced_force is part of the stress target (both must hold): the less
  // advanced of the two counts.
  bool unbalanced_with_stress = false;
};
double stage_progress(const StageProgress& p);

// The strain component 0..5 (xx yy zz xy yz xz) of a measurement's engineering strain.
double strain_component(const Mat3& strain, int component);

// The rate (1/s, compression positive) at which a stage drives the strain component its strain
// end condition watches, for a cell of deformation F moving with velocity gradient L (the stage's
// control's prescribed rate where it has one); NaN where a servo sets it (not known in advance).
double driven_strain_rate(const StageSetup& stage, const Mat3& velocity_gradient, const Mat3& deformation);

// Whether a strain driven at `rate` from `start` ever reaches `target` (a NaN rate, set by a
// servo, may; a target already reached is).
inline bool strain_target_reachable(double rate, double start, double target) {
  const double ahead = target - start;
  return std::isnan(rate) || ahead == 0.0 || (rate != 0.0 && (ahead > 0.0) == (rate > 0.0));
}

}  // namespace granite::engine
