// The tangential role of the spring laws (tangential_spring.hpp) on its own, against closed forms:
// an elastic step stores all its work; a slip from rest dissipates the trapezoid work less what
// the spring keeps; a falling stiffness scales an incremental spring by k_new / k_old and
// releases |S|^2 (k_old - k_new) / (2 k_old^2); with total-displacement S = k_t U and the energy
// the jump puts in or takes out is (k_old - k_new) |U|^2 / 2; the dashpot works only while the
// slider holds.
#include <gtest/gtest.h>

#include <cmath>

#include "granite/contact/tangential_spring.hpp"

using namespace granite;
using namespace granite::contact;

namespace {
constexpr double dt = 1e-6;
constexpr double no_dashpot = 0.0;

template <bool with_dashpot = false, class Before>
TangentialStep step(const Vec3& spring, const Before& before, double kt, const Vec3& du, double limit,
                    TangentialUpdate update = TangentialUpdate::incremental, double dashpot = no_dashpot) {
  return tangential_spring_step<with_dashpot>(spring, dot(spring, spring), before, kt, du, dashpot, dt, limit, update);
}
}  // namespace

TEST(TangentialSpring, AnElasticStepStoresAllItsWork) {
  const double kt = 2e5;
  const Vec3 s0{0.3, -0.1, 0.0}, du{1e-7, 2e-7, 0.0};
  for (const bool constant : {true, false}) {
    const TangentialStep t =
        constant ? step(s0, ConstantStiffness{kt}, kt, du, 1e3) : step(s0, PreviousStiffness{kt}, kt, du, 1e3);
    EXPECT_FALSE(t.sliding);
    EXPECT_EQ(t.history, s0 + du * kt);
    EXPECT_EQ(t.force, s0 + du * kt);
    EXPECT_NEAR(t.stored_before, dot(s0, s0) / (2 * kt), 1e-18);
    EXPECT_NEAR(t.friction_work, 0.0, 1e-12 * t.stored_before) << constant;
    EXPECT_EQ(t.dashpot_work, 0.0);
  }
}

TEST(TangentialSpring, ASlipFromRestDissipatesWhatTheSpringDoesNotKeep) {
  const double kt = 1e5, limit = 0.02;
  const Vec3 du{3e-7, -4e-7, 0.0};  // k_t |du| = 0.05 > limit
  const TangentialStep t = step(Vec3{}, ConstantStiffness{kt}, kt, du, limit);
  ASSERT_TRUE(t.sliding);
  EXPECT_NEAR(norm(t.force) / limit, 1.0, 1e-15);
  EXPECT_NEAR(dot(t.force, du) / (limit * norm(du)), 1.0, 1e-15);  // along the motion
  EXPECT_EQ(t.history, t.force);                                   // the spring takes the slider's force
  const double work = 0.5 * limit * norm(du), kept = limit * limit / (2 * kt);
  EXPECT_NEAR(t.friction_work / (work - kept), 1.0, 1e-12);
}

TEST(TangentialSpring, AShrinkingContactScalesAnIncrementalSpringAndReleasesTheDifference) {
  const double k_old = 3e5, k_new = 2e5;
  const Vec3 s{0.4, 0.3, 0.0};
  const TangentialStep t = step(s, PreviousStiffness{k_old}, k_new, Vec3{}, 1e3);
  EXPECT_NEAR(norm(t.history - s * (k_new / k_old)), 0.0, 1e-16);
  EXPECT_NEAR(t.friction_work / (dot(s, s) * (k_old - k_new) / (2 * k_old * k_old)), 1.0, 1e-12);
  // A growing contact keeps its spring: the stiffer spring stores less for the same force.
  const TangentialStep grown = step(s, PreviousStiffness{k_new}, k_old, Vec3{}, 1e3);
  EXPECT_EQ(grown.history, s);
  EXPECT_NEAR(grown.friction_work / (dot(s, s) * (1 / k_new - 1 / k_old) / 2), 1.0, 1e-12);
}

TEST(TangentialSpring, TotalDisplacementScalesTheForceWithTheStiffness) {
  const double k_old = 3e5, k_new = 2e5;
  const Vec3 u{1e-6, -2e-6, 0.0}, du{1e-7, 0.0, 0.0};
  const TangentialStep t = step(u, PreviousStiffness{k_old}, k_new, du, 1e3, TangentialUpdate::total_displacement);
  EXPECT_EQ(t.history, u + du);
  EXPECT_NEAR(norm(t.force - (u + du) * k_new), 0.0, 1e-15);
  // The energy the jump puts in or takes out, plus the trapezoid work of the step, is booked.
  const double jump = 0.5 * (k_old - k_new) * dot(u, u);
  const double work = 0.5 * dot(u * k_old + (u + du) * k_new, du);
  const double stored_change = 0.5 * k_new * dot(u + du, u + du) - 0.5 * k_new * dot(u, u);
  EXPECT_NEAR(t.friction_work / (jump + work - stored_change), 1.0, 1e-9);
}

TEST(TangentialSpring, TheDashpotWorksOnlyWhileTheSliderHolds) {
  const double kt = 1e5, c = 2.0;
  const Vec3 du{1e-8, 0.0, 0.0};
  const TangentialStep held = step<true>(Vec3{}, ConstantStiffness{kt}, kt, du, 1e3, TangentialUpdate::incremental, c);
  EXPECT_FALSE(held.sliding);
  EXPECT_NEAR(held.dashpot_work / (c * dot(du, du) / dt), 1.0, 1e-14);
  EXPECT_EQ(held.history, du * kt);  // the spring keeps its own part, not the dashpot's
  const TangentialStep slid = step<true>(Vec3{}, ConstantStiffness{kt}, kt, du, 1e-6, TangentialUpdate::incremental, c);
  EXPECT_TRUE(slid.sliding);
  EXPECT_EQ(slid.dashpot_work, 0.0);
}
