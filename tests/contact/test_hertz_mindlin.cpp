#include <gtest/gtest.h>

#include <cmath>

#include "granite/contact/hertz_mindlin.hpp"
#include "support/contact_harness.hpp"

using namespace granite;
using namespace granite::contact;

namespace {
const Material rock = test::paper_rock();
const PairProperties pair = test::equal_spheres(rock, test::paper_radius);
const Vec3 x_axis{1.0, 0.0, 0.0};
const Vec3 z_axis{0.0, 0.0, 1.0};
}  // namespace

TEST(HertzNormal, ForceAndTangentStiffnessFollowTheClosedForm) {
  const HertzMindlinLaw law({});
  for (double overlap : {1e-9, 1e-8, 1e-7, 1e-6}) {
    auto d = test::drive(law, pair);
    d.overlap = overlap;  // jump there with no rate, so no dashpot
    const double f = d.step(overlap, {}).normal_force;
    EXPECT_NEAR(f / ((4.0 / 3.0) * pair.young * std::sqrt(pair.radius) * std::pow(overlap, 1.5)), 1.0, 1e-14);
    // Central difference of the law's own force: truncation error ~ (h/delta)^2 / 24 = 4e-8.
    const double h = 1e-3 * overlap;
    auto up = test::drive(law, pair), down = test::drive(law, pair);
    up.overlap = overlap + h;
    down.overlap = overlap - h;
    const double k = (up.step(overlap + h, {}).normal_force - down.step(overlap - h, {}).normal_force) / (2 * h);
    EXPECT_NEAR(k / (2.0 * pair.young * std::sqrt(pair.radius * overlap)), 1.0, 1e-7);
  }
}

// Eqs (1)-(4) of the paper for two equal spheres of radius r, written as printed.
TEST(HertzNormal, EqualSpheresReduceToThePapersEquations) {
  const double r = test::paper_radius, E = rock.young, nu = rock.poisson, G = rock.shear_modulus();
  const double K = 3.0 * (1.0 - nu * nu) / (4.0 * E);  // eq (2)
  for (double pn : {1e-4, 6.93e-3, 1.386e-2, 1.0}) {
    const double a = std::cbrt(K * pn * r);                         // eq (1)
    const double delta = 2.0 * std::pow(K * pn / std::sqrt(r), 2.0 / 3.0);  // eq (3)
    const double kn = 2.0 * G * a / (1.0 - nu);                     // eq (4)
    // Eq (4)'s middle form is printed as (1/3) (K^2 / (r p_n))^(1/3); the derivative of eq (3),
    // and the printed (1 - nu) / (2 G a) beside it, are 4/3 of that: the 1/3 is a misprint.
    const double c_n_printed = std::cbrt(K * K / (r * pn)) / 3.0;
    const double c_n = 4.0 * c_n_printed;
    EXPECT_NEAR(c_n * 2.0 * G * a / (1.0 - nu), 1.0, 1e-14);
    EXPECT_NEAR(hertz::contact_radius_from_force(pair.young, pair.radius, pn) / a, 1.0, 1e-14);
    EXPECT_NEAR(hertz::overlap_from_force(pair.young, pair.radius, pn) / delta, 1.0, 1e-14);
    EXPECT_NEAR(hertz::normal_stiffness(pair.young, a) / kn, 1.0, 1e-14);
    EXPECT_NEAR(kn * c_n, 1.0, 1e-14);
    EXPECT_NEAR(hertz::normal_force(pair.young, pair.radius, delta) / pn, 1.0, 1e-13);
    EXPECT_NEAR(hertz::tangential_stiffness(pair.shear, a) / (4.0 * G * a / (2.0 - nu)), 1.0, 1e-14);  // eq (5)
  }
}

TEST(HertzMindlin, NoSlipStiffnessIsMindlinsAndCoulombCapsIt) {
  const HertzMindlinLaw law({});
  const double overlap = 2e-7;
  auto d = test::drive(law, pair);
  d.overlap = overlap;
  const double a = std::sqrt(pair.radius * overlap);
  const double kt = 8.0 * pair.shear * a;
  const double N = d.step(overlap, {}).normal_elastic;
  const double ds = 1e-3 * pair.friction * N / kt;
  for (int s = 1; s <= 500; ++s) d.step(overlap, x_axis * ds);
  EXPECT_NEAR(d.tangential_along(x_axis) / (kt * 500 * ds), 1.0, 1e-12);
  EXPECT_FALSE(d.last.sliding);
  for (int s = 0; s < 1000; ++s) d.step(overlap, x_axis * ds);  // 1.5 x the slip displacement
  EXPECT_TRUE(d.last.sliding);
  EXPECT_NEAR(d.tangential_along(x_axis) / (pair.friction * N), 1.0, 1e-14);
  EXPECT_NEAR(d.last.friction_work / (pair.friction * N * ds), 1.0, 1e-9);  // slides by ds per step
}

// The paper's section 4: k_t = ratio x the current tangent k_n, at several p_n.
TEST(HertzMindlin, ChosenStiffnessRatioFollowsTheNormalLoad) {
  const HertzMindlinLaw law({.restitution = 1.0, .kt_over_kn = 0.7});
  for (double pn : {1e-3, 6.93e-3, 5e-2}) {
    const double overlap = hertz::overlap_from_force(pair.young, pair.radius, pn);
    auto d = test::drive(law, pair);
    d.overlap = overlap;
    d.step(overlap, {});
    const double a = hertz::contact_radius_from_force(pair.young, pair.radius, pn);
    const double kn = 2.0 * rock.shear_modulus() * a / (1.0 - rock.poisson);  // eq (4)
    const double ds = 1e-10;
    d.step(overlap, x_axis * ds);
    EXPECT_NEAR(d.tangential_along(x_axis) / (0.7 * kn * ds), 1.0, 1e-12) << "p_n = " << pn;
  }
  // Without a ratio the law keeps Mindlin's 8 G* a = 2 (1 - nu)/(2 - nu) k_n.
  const HertzMindlinLaw mindlin({});
  EXPECT_NEAR(mindlin.tangential_stiffness(pair, 1e-6) / hertz::normal_stiffness(pair.young, 1e-6),
              2.0 * (1.0 - rock.poisson) / (2.0 - rock.poisson), 1e-14);
}

// The two tangential forms differ when only the overlap changes.
TEST(HertzMindlin, IncrementalForceDoesNotJumpWhenTheOverlapGrows) {
  const double overlap = 1e-7, ds = 1e-10;
  for (auto form : {TangentialUpdate::incremental, TangentialUpdate::total_displacement}) {
    const HertzMindlinLaw law({.update = form});
    auto d = test::drive(law, pair);
    d.overlap = overlap;
    d.step(overlap, x_axis * ds);
    const double before = d.tangential_along(x_axis);
    d.step(4.0 * overlap, {});  // k_t doubles
    const double grown = d.tangential_along(x_axis);
    d.step(overlap, {});        // and halves back
    const double back = d.tangential_along(x_axis);
    if (form == TangentialUpdate::incremental) {
      EXPECT_NEAR(grown / before, 1.0, 1e-14);
      EXPECT_NEAR(back / before, 0.5, 1e-14);  // scaled with k_t when the contact shrinks
    } else {
      EXPECT_NEAR(grown / before, 2.0, 1e-14);
      EXPECT_NEAR(back / before, 1.0, 1e-14);
    }
  }
}

// A separating damped contact: the dashpot lowers the total normal force, and with it the
// Coulomb limit (the default bound), or leaves the limit at mu times the elastic force.
TEST(HertzMindlin, CoulombBoundIsTheTotalNormalForceOrOnRequestTheElastic) {
  for (const FrictionBound bound : {FrictionBound::total, FrictionBound::elastic}) {
    const HertzMindlinLaw law({.restitution = 0.3, .friction_bound = bound});
    auto d = test::drive(law, pair);
    d.ramp(2e-7, {}, 10);
    d.step(1.9e-7, x_axis * 1e-6);  // separate quickly while shearing hard
    EXPECT_TRUE(d.last.sliding);
    EXPECT_LT(d.last.normal_force, d.last.normal_elastic);
    const double normal = bound == FrictionBound::total ? d.last.normal_force : d.last.normal_elastic;
    EXPECT_NEAR(d.tangential_along(x_axis) / (pair.friction * normal), 1.0, 1e-14);
    // Out of contact: nothing, and the history is gone.
    d.step(-1e-9, x_axis * 1e-9);
    EXPECT_EQ(d.last.normal_force, 0.0);
    EXPECT_EQ(norm(d.last.tangential_force), 0.0);
    EXPECT_EQ(norm(d.history.spring), 0.0);
  }
  // While the dashpot holds the total force at zero, the default bound transmits no friction.
  const HertzMindlinLaw law({.restitution = 0.3});
  HertzMindlinLaw::History h;
  const double overlap = 2e-7, dt = 1e-9;
  const HertzNormal n({overlap, z_axis, {}, 0.0, dt}, pair, law.damping_coefficient());
  const double c = law.damping_coefficient() * std::sqrt(pair.mass * n.stiffness);
  law.evaluate({overlap, z_axis, x_axis * 1e-3, 0.0, dt}, pair, h);  // a loaded spring
  ASSERT_GT(norm(h.spring), 0.0);
  const ContactResult r = law.evaluate({overlap, z_axis, x_axis * 1e-3 - z_axis * (2.0 * n.elastic / c), 0.0, dt}, pair, h);
  EXPECT_EQ(r.normal_force, 0.0);
  EXPECT_GT(r.normal_elastic, 0.0);
  EXPECT_EQ(norm(r.tangential_force), 0.0);
  EXPECT_GT(r.friction_work, 0.0);  // the spring's energy is released, not lost from the ledger
}

// Tangential load at one normal force, unload at another, in both orders: the contact never
// returns more work than it took (Elata & Berryman 1996 show the plain incremental form fails).
TEST(HertzMindlin, ChangingNormalLoadNeverCreatesEnergy) {
  const HertzMindlinLaw law({});
  for (auto [first, second] : {std::pair{1e-7, 4e-7}, std::pair{4e-7, 1e-7}}) {
    auto d = test::drive(law, pair);
    d.ramp(first, {}, 100);
    d.ramp(first, x_axis * 2e-9, 200);
    d.ramp(second, {}, 200);
    d.ramp(second, x_axis * -2e-9, 200);
    d.ramp(first, {}, 200);
    // Back where it started: what stays stored can only come from work done on the contact.
    const double stored = law.elastic_energy(first, pair, d.history).tangential;
    const double scale = law.tangential_stiffness(pair, std::sqrt(pair.radius * second)) * 4e-18;  // k_t s^2
    EXPECT_GT(d.tangential_work_in - stored, 1e-3 * scale);  // strictly dissipative on this path
  }
}
