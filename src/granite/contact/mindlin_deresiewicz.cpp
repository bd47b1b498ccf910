#include "granite/contact/mindlin_deresiewicz.hpp"

namespace granite::contact {

double TurningPoints::advance(double& now, double dz) {
  {  // the common step first, so that a lane's result does not depend on the path that took it
    TurningPoints trial = *this;
    double moved = now;
    double done = 0.0;
    const double slip = trial.advance_common(moved, dz, done);
    if (done != 0.0) {
      *this = trial, now = moved;
      return slip;
    }
  }
  return walk(now, dz);
}

double TurningPoints::walk(double& now, double dz) {
  // Each pass either finishes dz, or stops at a turning point (reversal or a closed loop).
  for (int guard = 0; dz != 0.0 && guard < 4 * depth + 8; ++guard) {
    const double d = dz > 0.0 ? 1.0 : -1.0;
    const double step = std::abs(dz);
    if (count == 0.0) {
      if (now * d < 0.0) {  // reversal on the virgin curve
        push_if(true, now, d);
        continue;
      }
      const masing::BranchStep s = masing::branch_step(now, 0.0, d, false, step, false, 0.0);
      now = s.xi;
      return s.reached ? masing::overshoot(s, step, 0.0, 1.0) : 0.0;  // the slip
    }
    if (direction != d) {
      push_if(true, now, d);
      continue;
    }
    const masing::BranchStep s = masing::branch_step(now, xi[0], d, true, step, has_target(d), target());
    now = s.xi;
    if (!s.reached) return 0.0;
    dz = masing::overshoot(s, step, masing::u23_of(s.stop_u), 2.0) * d;
    close_if(true);
  }
  return 0.0;
}

}  // namespace granite::contact
