#include "granite/engine/cyclic_control.hpp"

#include <cmath>

namespace granite::engine {

namespace {
// The tensor strain rate of the driven component for an engineering rate of e.
double tensor_rate(const control::CyclicLoading& c, double rate) { return c.shear() ? 0.5 * rate : rate; }
control::Components components(const Mat3& t) {
  control::Components c;
  for (int k = 0; k < 6; ++k) c[k] = t(control::component_row[k], control::component_column[k]);
  return c;
}
Mat3 strain_of(const World& w) { return Mat3::identity() - symmetric_part(w.cell->deformation()); }
// The strain after the step just made: its rate of deformation sym(L) over dt (compression
// positive), the measure work-conjugate to the Cauchy stress.
control::Components advanced(const control::Components& e, const World& w) {
  const control::Components d = components(symmetric_part(w.cell->last_velocity_gradient));
  control::Components out;
  for (int k = 0; k < 6; ++k) out[k] = e[k] - d[k] * w.time_step;
  return out;
}
}  // namespace

double CyclicControl::driving_stress(const control::CyclicLoading& c, const Mat3& s) {
  const int k = control::component_row[c.component], l = control::component_column[c.component];
  if (c.shear()) return s(k, l);
  return s(k, k) - 0.5 * (s(0, 0) + s(1, 1) + s(2, 2) - s(k, k));
}

double CyclicControl::driven_strain(const control::CyclicLoading& c, const World& w) {
  const Mat3 e = Mat3::identity() - symmetric_part(w.cell->deformation());
  return c.from_tensor(e(control::component_row[c.component], control::component_column[c.component]));
}

CyclicControl::CyclicControl(const World& w, const control::StressPath& path, const control::CyclicLoading& loading,
                             control::CyclicProgress& progress)
    : path_(path), loading_(loading), progress_(progress), servo_(control::StressPath{}) {
  // Until the first step has found the stresses to hold, the cell keeps still.
  if (!progress_.started) {
    progress_.origin = progress_.strain = driven_strain(loading, w);
    progress_.strain_tensor = components(strain_of(w));
  }
  if (progress_.started) servo_ = servo_for_leg();
}

control::CellServo CyclicControl::servo_for_leg() const {
  control::StressPath p = path_;
  const double rate = tensor_rate(loading_, progress_.direction() * loading_.strain_rate);
  for (int c = 0; c < 6; ++c)
    if (loading_.hold_start[c]) p.components[c] = {control::ComponentTarget::stress, progress_.held[c]};
  if (p.kind == control::StressPath::Kind::constant_mean && !(p.mean_stress > 0.0)) p.mean_stress = progress_.mean_stress;
  if (p.kind == control::StressPath::Kind::constant_mean)
    p.axial_strain_rate = rate;
  else
    p.components[loading_.component] = {control::ComponentTarget::strain_rate, rate};
  return control::CellServo(p);
}

void CyclicControl::after_step(World& world, const measure::ContactSums& sums, const measure::Measurement*) {
  control::CyclicProgress& g = progress_;
  const control::CyclicLoading& c = loading_;
  if (g.finished) return;
  const double volume = world.cell->volume();
  const Mat3 stress = sums.force_branch * (1.0 / volume);
  if (!g.started) {  // the stresses the case gave no value are held where the stage found them
    for (int k = 0; k < 6; ++k)
      if (c.hold_start[k]) g.held[k] = stress(control::component_row[k], control::component_column[k]);
    g.mean_stress = (stress(0, 0) + stress(1, 1) + stress(2, 2)) / 3.0;
    g.started = true;
    servo_ = servo_for_leg();
  }

  // This step's point: its forces were evaluated where the cell stood before it moved.
  const double s = driving_stress(c, stress);
  const control::Components sigma = components(stress);
  const auto add_point = [&] { g.loop.add(g.strain, s, g.strain_tensor, sigma); };
  if (g.at_turn) {
    g.at_turn = false;
    const std::int64_t ended = g.leg - 1;  // the leg that ends at this point
    add_point();
    if (ended % 2 == 0 && ended > 0) {  // back at e_0 + A: a cycle is closed, the next begins here
      g.cycles.push_back(g.loop.close(ended / 2, (stress(0, 0) + stress(1, 1) + stress(2, 2)) / 3.0));
      g.loop = {};
      if (ended / 2 == c.cycles) {
        g.finished = true;
        world.cell->velocity_gradient = Mat3{};
        return;
      }
      add_point();
    }
  } else if (g.leg >= 1) {
    add_point();
  }

  // Where the cell now stands, and the next step's motion.
  const double now = driven_strain(c, world);
  if (g.direction() * (now - g.leg_end(c)) >= -1e-9 * c.amplitude) {  // on the turning point
    g.at_turn = true;
    ++g.leg;
    if (g.leg > 2 * c.cycles) {  // the last cycle's end: hold the cell while its point is taken
      world.cell->velocity_gradient = Mat3{};
      g.strain = now;
      g.strain_tensor = advanced(g.strain_tensor, world);
      return;
    }
    servo_ = servo_for_leg();
  }
  const double dt = world.time_step;
  Mat3 L = servo_.velocity_gradient(stress, sums.stiffness * (1.0 / volume), dt);
  // The step's change of e is affine in the driven rate r (L's driven entries are -r): land on
  // the turning point rather than pass it.
  const Mat3 F = world.cell->deformation();
  const int k = control::component_row[c.component], l = control::component_column[c.component];
  const auto change = [&](const Mat3& gradient) { return -dt * c.from_tensor(symmetric_part(gradient * F)(k, l)); };
  const double ahead = now + change(L), target = g.leg_end(c);
  if (g.direction() * (ahead - target) > 0.0) {
    Mat3 unit;
    unit(k, l) = 1.0, unit(l, k) = 1.0;
    const double per_rate = -change(unit);  // de per unit of r
    const double r = -L(k, l) + (target - ahead) / per_rate;
    L(k, l) = -r, L(l, k) = -r;
  }
  world.cell->velocity_gradient = L;
  g.strain = now;
  g.strain_tensor = advanced(g.strain_tensor, world);
}

}  // namespace granite::engine
