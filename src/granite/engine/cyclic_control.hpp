#pragma once
// Strain-controlled cyclic loading (control/cyclic.hpp) as a step control: after each step it
// adds the step's point (driven strain, driving stress) to the loop being traced, turns the
// driven strain at +-A about its start, and sets the cell's velocity gradient for the next step
// from the stage's mixed (or constant-p) servo with the driven component's rate. The step that
// would pass a turning point is shortened to land on it, so every loop spans exactly 2 A (to
// round-off). Its progress lives in the run's state (RunState::cyclic), so a checkpoint taken
// mid-cycle goes on with the same bits.
#include "granite/control/cyclic.hpp"
#include "granite/control/stress_path.hpp"
#include "granite/engine/step_control.hpp"

namespace granite::engine {

class CyclicControl final : public StepControl {
 public:
  // `path`: the stage's control, its driven component's rate to be set here; `progress` default
  // (a new stage) or as a checkpoint left it.
  CyclicControl(const World& w, const control::StressPath& path, const control::CyclicLoading& loading,
                control::CyclicProgress& progress);

  const control::CellServo& servo() const { return servo_; }
  bool finished() const { return progress_.finished; }
  void after_step(World& world, const measure::ContactSums& sums, const measure::Measurement* measured) override;

  // The stress that drives the loop: q = sigma_dd - (sigma_a + sigma_b) / 2, or sigma_ij (Pa).
  static double driving_stress(const control::CyclicLoading& loading, const Mat3& stress);
  // The driven strain e of the cell (eps_dd, or gamma = 2 eps_ij), from the run's start.
  static double driven_strain(const control::CyclicLoading& loading, const World& w);

 private:
  // The servo for the current leg: the held stresses, the driven rate in its direction.
  control::CellServo servo_for_leg() const;

  control::StressPath path_;
  control::CyclicLoading loading_;
  control::CyclicProgress& progress_;
  control::CellServo servo_;
};

}  // namespace granite::engine
