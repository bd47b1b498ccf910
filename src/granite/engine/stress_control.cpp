#include "granite/engine/stress_control.hpp"

namespace granite::engine {

void StressPathControl::after_step(World& world, const measure::ContactSums& sums, const measure::Measurement* measured) {
  const double volume = world.cell->volume();
  const Mat3 stress = sums.force_branch * (1.0 / volume);
  const double unbalanced = measured ? measured->unbalanced_force : unbalanced_;
  if (ending_.on_target && servo_.stress_error(stress) < servo_.path().stress_tolerance &&
      (!ending_.unbalanced_force || unbalanced < *ending_.unbalanced_force)) {
    reached_ = true;
    return;
  }
  world.cell->velocity_gradient = servo_.velocity_gradient(stress, sums.stiffness * (1.0 / volume), world.time_step);
}

}  // namespace granite::engine
