#pragma once
// A control: what drives a boundary from what the contacts do, as a step of the simulation.
// Attached to a Simulation (Simulation::set_control), it is called after every step with the
// step's contact sums (the contact stress and stiffness at least; the simulation sums them at
// every step while a control is attached) and, on a measuring step, the step's measurement, and
// sets what drives the boundaries in the next step. The stress servo of the periodic cell
// (stress_control.hpp) is one; docs/architecture.md, "Adding a control", says how to add another.
#include "granite/engine/world.hpp"
#include "granite/measure/contact_sums.hpp"
#include "granite/measure/measurement.hpp"

namespace granite::engine {

class StepControl {
 public:
  virtual ~StepControl() = default;
  // `measured` is null on a step that is not a measuring step.
  virtual void after_step(World& world, const measure::ContactSums& sums, const measure::Measurement* measured) = 0;
};

}  // namespace granite::engine
