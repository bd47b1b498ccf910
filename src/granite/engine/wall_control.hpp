#pragma once
// The stress servo of walls, as a step control (step_control.hpp), designed as the cell's
// (control/stress_path.hpp): after each step, each servoed wall takes the velocity along its
// normal that closes its stress gap Delta sigma in about `relaxation_steps` steps,
//   strain rate = Delta sigma / (M tau),   wall speed = strain rate x L x share,
// with M the sample's modulus along the wall's axis from the contacts' tangent stiffnesses
// (ContactSums::stiffness over the domain's volume), tau = relaxation_steps dt, L the domain's
// extent along the axis and share 1/2 when the opposite wall is servoed too (each then closes
// half). The rate is capped at max_strain_rate; without contacts (M = 0, a wall still away from
// the sample) a wall with a stress to reach moves in at the cap. The rest of each wall's velocity
// (a shearing wall's) is the stage's. A stage that ends on its stress target ends once every
// servoed wall is within the tolerance (and, if asked, the unbalanced force below its limit):
// the walls then stop along their normals.
#include <vector>

#include "granite/engine/setup.hpp"
#include "granite/engine/step_control.hpp"

namespace granite::engine {

class WallServoControl final : public StepControl {
 public:
  struct Ending {
    bool on_target = false;
    std::optional<double> unbalanced_force;
  };
  // `unbalanced` is the unbalanced force at the run's last measuring step, read between them.
  WallServoControl(const World& world, const WallServoSetup& setup, Ending ending, const double& unbalanced);

  bool reached() const { return reached_; }
  // The largest |sigma - target| / target over the servoed walls.
  double stress_error(const World& world) const;
  const WallServoSetup& setup() const { return setup_; }

  void after_step(World& world, const measure::ContactSums& sums, const measure::Measurement* measured) override;

 private:
  WallServoSetup setup_;
  // The largest |sigma - target| / target of the walls' stresses, one per servoed wall.
  double error_of(const std::vector<double>& stresses) const;

  std::vector<int> axis_;          // per servoed wall: the axis it moves along
  std::vector<double> share_;      // 1, or 1/2 when its opposite wall is servoed too
  double cap_;                     // 1/s, the largest strain rate a wall imposes
  std::vector<double> stresses_;   // Pa, the servoed walls' stresses at the step, for after_step
  Ending ending_;
  const double& unbalanced_;
  bool reached_ = false;
};

}  // namespace granite::engine
