#pragma once
// The stress-path servo of the periodic cell as a step control (step_control.hpp): after each
// step it turns the contact stress and stiffness into the cell's velocity gradient for the next
// step (control/stress_path.hpp), unless the stage ends on its stress target and the target is
// met: then it holds the cell's motion, says so (reached), and the stage's closing measurement
// sees the step the target was met in.
#include <optional>

#include "granite/control/stress_path.hpp"
#include "granite/engine/step_control.hpp"

namespace granite::engine {

class StressPathControl final : public StepControl {
 public:
  struct Ending {
    bool on_target = false;                  // the stage ends once the stresses are on target
    std::optional<double> unbalanced_force;  // ... and the unbalanced force is below this
  };
  // `unbalanced` is the unbalanced force at the run's last measuring step, read between them.
  StressPathControl(const control::StressPath& path, Ending ending, const double& unbalanced)
      : servo_(path), ending_(ending), unbalanced_(unbalanced) {}

  const control::CellServo& servo() const { return servo_; }
  bool reached() const { return reached_; }

  void after_step(World& world, const measure::ContactSums& sums, const measure::Measurement* measured) override;

 private:
  control::CellServo servo_;
  Ending ending_;
  const double& unbalanced_;
  bool reached_ = false;
};

}  // namespace granite::engine
