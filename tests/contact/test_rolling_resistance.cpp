// The rolling and twisting resistance alone (contact/rolling_resistance.hpp), against closed forms:
// the elastic-perfectly-plastic loop of the epsd spring, the constant-torque model's moment, the
// default stiffnesses and the dashpot, and a rigid rotation of the pair, which must not change
// the stored moments.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "granite/contact/rolling_resistance.hpp"

using namespace granite;
using namespace granite::contact;

namespace {

constexpr double normal_force = 2.0, radius = 1e-3, mu = 0.1, stiffness = 5e-3;  // N, m, -, N m/rad
constexpr double limit = mu * radius * normal_force;                             // M_m, N m
constexpr double yield = limit / stiffness;                                      // rad

ResistanceInput contact_along_z(const Vec3& relative_spin, double dt) {
  ResistanceInput in;
  in.normal = {0, 0, 1};
  in.relative_spin = relative_spin;
  in.dt = dt;
  in.normal_force = normal_force;
  in.radius = radius;
  in.overlap = 1e-6;
  in.normal_stiffness = 3e6, in.tangential_stiffness = 2.5e6;
  in.rolling_inertia = 1e-9, in.twisting_inertia = 4e-10;
  return in;
}

Resistance epsd(double given_stiffness, double damping = 0.0) {
  Resistance r;
  r.rolling = {true, ResistanceModel::epsd, mu, given_stiffness, damping};
  r.twisting = r.rolling;
  return r;
}

// Cycles the relative rotation about `axis` between -amplitude and +amplitude, `cycles` times
// after a first loading from zero, in steps that land on the yield rotation exactly; returns the
// dissipation of the full cycles (the first quarter excluded) and checks the moment on the way.
double cycle(const Resistance& model, const Vec3& axis, double amplitude, int cycles, bool twisting) {
  const int per_yield = 50;
  const double step = yield / per_yield;
  const int quarter = static_cast<int>(std::lround(amplitude / step));
  const double dt = 1e-4, rate = step / dt;
  ResistanceHistory h;
  double dissipated = 0.0;
  double theta = 0.0;
  auto advance = [&](double sign, int steps, bool count) {
    for (int s = 0; s < steps; ++s) {
      const ResistanceResult r = resist(model, contact_along_z(axis * (sign * rate), dt), h);
      theta += sign * step;
      if (count) dissipated += r.friction_work;
      const double moment = twisting ? r.moment_on_i.z : dot(r.moment_on_i, axis);
      EXPECT_LE(std::abs(moment), limit * (1 + 1e-12));
    }
  };
  advance(1.0, quarter, false);
  for (int c = 0; c < cycles; ++c) advance(-1.0, 2 * quarter, true), advance(1.0, 2 * quarter, true);
  EXPECT_NEAR(theta, amplitude, 1e-9 * amplitude);
  return dissipated;
}

}  // namespace

// Beyond the limit, each cycle dissipates the area of the elastic-perfectly-plastic loop,
// 4 M_m (theta_a - M_m / k_r); within it, nothing: no closed path creates or loses energy.
TEST(EpsdResistance, CycleDissipatesTheElasticPlasticLoop) {
  const Vec3 axis{std::sqrt(0.5), std::sqrt(0.5), 0.0};
  for (const bool twisting : {false, true}) {
    Resistance model = epsd(stiffness);
    (twisting ? model.rolling : model.twisting).enabled = false;
    const Vec3 spin_axis = twisting ? Vec3{0, 0, 1} : axis;
    for (const double amplitude : {3.0 * yield, 10.0 * yield}) {
      const double loop = 4.0 * limit * (amplitude - yield);
      EXPECT_NEAR(cycle(model, spin_axis, amplitude, 3, twisting), 3.0 * loop, 1e-9 * loop) << "twisting " << twisting;
    }
    const double elastic = 0.5 * stiffness * (0.8 * yield) * (0.8 * yield);
    EXPECT_NEAR(cycle(model, spin_axis, 0.8 * yield, 3, twisting), 0.0, 1e-12 * elastic) << "twisting " << twisting;
  }
}

// The constant-torque model: the full moment against the rolling (and twisting) spin, whatever
// its size, nothing without spin; its work is all dissipated.
TEST(ConstantTorqueResistance, OpposesTheSpinAtTheLimit) {
  Resistance model;
  model.rolling = {true, ResistanceModel::constant_torque, mu, 0.0, 0.0};
  model.twisting = model.rolling;
  ResistanceHistory h;
  const double dt = 1e-5;
  const Vec3 spin{3.0, -4.0, 2.0};  // rolling part (3, -4, 0), twisting part 2
  const ResistanceResult r = resist(model, contact_along_z(spin, dt), h);
  EXPECT_NEAR(r.moment_on_i.x, -limit * 0.6, 1e-15);
  EXPECT_NEAR(r.moment_on_i.y, limit * 0.8, 1e-15);
  EXPECT_NEAR(r.moment_on_i.z, -limit, 1e-15);
  // Its work over a step is the trapezoid between the moments of this step and the last (none).
  EXPECT_NEAR(r.friction_work, 0.5 * limit * (5.0 + 2.0) * dt, 1e-15);
  EXPECT_TRUE(r.rolling_mobilised && r.twisting_mobilised);
  EXPECT_NEAR(resist(model, contact_along_z(spin, dt), h).friction_work, limit * (5.0 + 2.0) * dt, 1e-15);
  const ResistanceResult still = resist(model, contact_along_z({}, dt), h);
  EXPECT_EQ(still.moment_on_i, Vec3{});
}

// Without a given stiffness: k_r = 2.25 k_n mu^2 R*^2 (Ai et al. 2011) and k_t a^2 / 2 with
// a^2 = R* delta; the dashpot is eta 2 sqrt(I k) and stops at full mobilisation.
TEST(EpsdResistance, DefaultStiffnessesAndDashpot) {
  const double dt = 1e-6, w = 1e-3;  // a rotation far below the yield
  ResistanceInput in = contact_along_z({w, 0, w}, dt);
  const double kr = 2.25 * in.normal_stiffness * mu * mu * radius * radius;
  const double kt = 0.5 * in.tangential_stiffness * radius * in.overlap;
  ResistanceHistory h;
  const ResistanceResult r = resist(epsd(0.0), in, h);
  EXPECT_NEAR(r.moment_on_i.x, -kr * w * dt, 1e-12 * kr * w * dt);
  EXPECT_NEAR(r.moment_on_i.z, -kt * w * dt, 1e-12 * kt * w * dt);
  EXPECT_EQ(h.rolling_stiffness, kr);
  EXPECT_EQ(h.twisting_stiffness, kt);

  const double eta = 0.3;
  ResistanceHistory damped;
  const ResistanceResult d = resist(epsd(stiffness, eta), in, damped);
  const double cr = eta * 2.0 * std::sqrt(in.rolling_inertia * stiffness),
               ct = eta * 2.0 * std::sqrt(in.twisting_inertia * stiffness);
  EXPECT_NEAR(d.moment_on_i.x, -stiffness * w * dt - cr * w, 1e-12 * cr * w);
  EXPECT_NEAR(d.moment_on_i.z, -stiffness * w * dt - ct * w, 1e-12 * ct * w);
  EXPECT_NEAR(d.damping_work, 0.5 * (cr + ct) * w * w * dt, 1e-12 * (cr + ct) * w * w * dt);  // from no moment
  const double again = resist(epsd(stiffness, eta), in, damped).damping_work;
  EXPECT_NEAR(again, (cr + ct) * w * w * dt, 1e-12 * (cr + ct) * w * w * dt);
  // Fully mobilised (a rotation far beyond the yield in one step): the spring's moment alone.
  ResistanceHistory mobilised;
  const ResistanceResult m = resist(epsd(stiffness, eta), contact_along_z({1e5, 0, 0}, dt), mobilised);
  EXPECT_TRUE(m.rolling_mobilised);
  EXPECT_NEAR(m.moment_on_i.x, -limit, 1e-15);
  EXPECT_EQ(m.damping_work, 0.0);
}

// A rigid rotation of the pair (both bodies spin at W, the normal turns with them) leaves the
// relative spin zero: the stored moments keep their size and turn with the pair.
TEST(EpsdResistance, RigidRotationTurnsTheMomentWithThePair) {
  const Resistance model = epsd(stiffness);
  ResistanceHistory h;
  h.rolling = {0.0, 0.6 * limit, 0.0}, h.rolling_stiffness = stiffness;  // tangent to n = z
  h.twisting = -0.4 * limit, h.twisting_stiffness = stiffness;
  const Vec3 W{0.3, -0.5, 0.8};  // rad/s
  const double dt = 1e-4;
  const int steps = 10000;  // a turn of |W| t = 0.99 rad
  Vec3 n{0, 0, 1};
  const auto rotate = [&](const Vec3& v, double angle) {  // Rodrigues about W
    const Vec3 k = W * (1.0 / norm(W));
    return v * std::cos(angle) + cross(k, v) * std::sin(angle) + k * (dot(k, v) * (1.0 - std::cos(angle)));
  };
  for (int s = 1; s <= steps; ++s) {
    n = rotate(Vec3{0, 0, 1}, norm(W) * dt * s);
    ResistanceInput in = contact_along_z({}, dt);
    in.normal = n;
    in.twist = dot(W, n) * dt;  // the mean spin about n, both bodies at W
    const ResistanceResult r = resist(model, in, h);
    EXPECT_NEAR(r.friction_work, 0.0, 1e-12 * limit * limit / stiffness);
  }
  const double t = steps * dt;
  EXPECT_NEAR(norm(h.rolling), 0.6 * limit, 1e-12 * limit);
  EXPECT_LT(norm(h.rolling - rotate(Vec3{0.0, 0.6 * limit, 0.0}, norm(W) * t)), 1e-3 * limit);
  EXPECT_EQ(h.twisting, -0.4 * limit);
}
