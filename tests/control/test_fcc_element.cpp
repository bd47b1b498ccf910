// Element tests on the FCC array against its analytic answers (docs/theory.md): the
// isotropic state, the small-strain elastic constants, the affine path of a free lattice, and
// the stress-path servo.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "granite/engine/runner.hpp"
#include "granite/contact/hertz.hpp"
#include "granite/contact/laws.hpp"
#include "granite/packing/fcc.hpp"
#include "support/contact_harness.hpp"

using namespace granite;

namespace {
constexpr double radius = 1e-4, pressure = 4.903325e5;

class Recorder : public engine::RunObserver {
 public:
  std::vector<measure::Measurement> rows;
  void measured(const engine::StageSetup&, const measure::Measurement& m, const measure::ContactSums&, bool) override {
    rows.push_back(m);
  }
  void progress(const engine::StageSetup&, double, std::int64_t) override {}
};

engine::Setup fcc(const engine::LawSetup& law, std::array<int, 3> cubes, double overlap, bool affine) {
  packing::FccLattice f{cubes, radius, overlap, 0};
  engine::Setup s;
  s.materials = {test::paper_rock()};
  s.law = law;
  s.particles = packing::fcc_particles(f);
  s.cell = packing::fcc_cell(f);
  s.integration.affine = affine;
  s.output.vtk = false;
  return s;
}
engine::LawSetup linear(double kn, double kt) {
  return engine::LawSetup::of<contact::LinearLaw>({.normal_stiffness = kn, .tangential_stiffness = kt});
}
}  // namespace

// C11 = sqrt2 (k_n + k_t)/d and C12 = (k_n - k_t)/(sqrt2 d), d the centre distance: a 1e-6
// uniaxial strain on the array, affine and free. These are the constants of the contact network
// alone; a prestress p adds geometric terms (volume change, rotating contact forces) of relative
// size p / C12, 0.4% at the paper's 5 kgf/cm2, so the array is barely prestressed here
// (overlap 1e-11 m, p = 0.06 Pa) and the constants must match to 0.1%, tighter than the 0.5% asked;
// friction is raised so that no contact slides (the constants are those of sticking contacts).
TEST(FccElastic, SmallStrainModuliMatchTheAnalyticConstants) {
  const double kn = 1.107e5, kt = 0.7 * kn, overlap = 1e-11;
  for (bool affine : {true, false}) {
    engine::Setup s = fcc(linear(kn, kt), affine ? std::array<int, 3>{1, 1, 1} : std::array<int, 3>{2, 2, 2}, overlap, affine);
    s.materials[0].friction = 1e6;
    engine::Simulation sim(s);
    const double dt = sim.world().time_step;
    engine::StageSetup squeeze;
    squeeze.name = "uniaxial";
    squeeze.velocity_gradient = Mat3::diagonal(-1e-6 / (200 * dt), 0, 0);
    squeeze.end.steps = 200;
    s.output.interval = 1000;
    Recorder r;
    engine::run_stages(sim, {squeeze}, s.output, r);
    const measure::Measurement &a = r.rows.front(), &b = r.rows.back();
    const double d = 2 * radius - overlap, strain = b.strain(0, 0) - a.strain(0, 0);
    const double c11 = std::numbers::sqrt2 * (kn + kt) / d, c12 = (kn - kt) / (std::numbers::sqrt2 * d);
    EXPECT_NEAR((b.stress(0, 0) - a.stress(0, 0)) / strain / c11, 1.0, 1e-3) << (affine ? "affine" : "free");
    EXPECT_NEAR((b.stress(1, 1) - a.stress(1, 1)) / strain / c12, 1.0, 1e-3) << (affine ? "affine" : "free");
    EXPECT_NEAR((b.stress(2, 2) - a.stress(2, 2)) / strain / c12, 1.0, 1e-3) << (affine ? "affine" : "free");
  }
}

// The isotropic servo brings the array to p; then every contact carries p l^2 / (2 sqrt2).
TEST(FccIsotropic, MeanNormalForceIsTheLoveWeberValue) {
  for (const char* law : {"hertz-mindlin", "mindlin-deresiewicz", "linear"}) {
    const engine::LawSetup l = std::string(law) == "linear" ? linear(1.107e5, 0.7 * 1.107e5) : engine::LawSetup(law);
    engine::Setup s = fcc(l, {2, 2, 2}, 2e-8, false);  // starts below the target stress
    s.integration.local_damping = 0.3;
    engine::StageSetup iso;
    iso.name = "isotropic";
    control::StressPath path;
    path.kind = control::StressPath::Kind::isotropic;
    path.mean_stress = pressure;
    path.max_strain_rate = 50.0;
    path.stress_tolerance = 1e-4;
    iso.control = path;
    iso.end.stress_reached = true;
    iso.end.unbalanced_force = 1e-4;
    iso.end.steps = 200000;
    s.output.interval = 100;
    engine::Simulation sim(s);
    Recorder r;
    const engine::RunReport report = engine::run_stages(sim, {iso}, s.output, r);
    EXPECT_EQ(report.stages[0].ended_by, "stress_reached") << law;
    const measure::Measurement& m = r.rows.back();
    EXPECT_NEAR(m.p / pressure, 1.0, 2e-4) << law;
    // Centre distance from the cell: the cube edge is sqrt2 l and the cell holds two cubes.
    const double spacing = sim.world().cell->edges(0, 0) / (2 * std::numbers::sqrt2);
    EXPECT_NEAR(m.mean_normal_force / (m.p * spacing * spacing / (2 * std::numbers::sqrt2)), 1.0, 1e-3) << law;
    EXPECT_EQ(m.contacts, 6 * 32);
  }
}

namespace {
// The overlap at which a Hertz FCC array carries p: p_n = p l^2 / (2 sqrt2), l = 2r - overlap.
double hertz_isotropic_overlap() {
  const contact::PairProperties pair = test::equal_spheres(test::paper_rock(), radius);
  double overlap = 0.0;
  for (int k = 0; k < 30; ++k) {
    const double l = 2 * radius - overlap;
    overlap = contact::hertz::overlap_from_force(pair.young, pair.radius, pressure * l * l / (2 * std::numbers::sqrt2));
  }
  return overlap;
}

// Shear at constant p and Lode -0.5, from the isotropic state at p (the lattice built with the
// Hertz overlap that carries it), at strain rate `rate`.
std::vector<measure::Measurement> lode_shear(bool affine, double rate_factor, double final_strain) {
  const engine::LawSetup law("mindlin-deresiewicz");
  const double overlap = hertz_isotropic_overlap();
  engine::Setup s = fcc(law, affine ? std::array<int, 3>{1, 1, 1} : std::array<int, 3>{2, 2, 2}, overlap, affine);
  s.integration.local_damping = affine ? 0.0 : 0.05;
  engine::Simulation sim(s);
  const double dt = sim.world().time_step;
  // Free: inertial number 1e-4 (6.8/s) times the factor; affine: 2.5e-7 strain per step.
  const double rate = (affine ? 2.5e-7 / dt : 6.8) * rate_factor;
  control::StressPath path;
  path.kind = control::StressPath::Kind::lode_shear;
  path.mean_stress = pressure;
  path.lode = -0.5;
  path.axial_strain_rate = rate;
  path.relaxation_steps = affine ? 2.0 : 100.0;
  path.max_strain_rate = affine ? 0.0 : 10.0 * rate;
  engine::StageSetup shear;
  shear.name = "shear";
  shear.control = path;
  shear.end.strain = engine::StageEnd::Strain{0, final_strain};
  shear.end.steps = 10000000;
  s.output.interval = std::max<std::int64_t>(1, static_cast<std::int64_t>(final_strain / (rate * dt) / 400));
  Recorder r;
  engine::run_stages(sim, {shear}, s.output, r);
  return r.rows;
}
double ratio_at(const std::vector<measure::Measurement>& rows, double strain) {
  for (std::size_t k = 1; k < rows.size(); ++k)
    if (rows[k].strain(0, 0) >= strain) {
      const auto &a = rows[k - 1], &b = rows[k];
      const double t = (strain - a.strain(0, 0)) / (b.strain(0, 0) - a.strain(0, 0));
      return a.q / a.p + t * (b.q / b.p - a.q / a.p);
    }
  return rows.back().q / rows.back().p;
}
}  // namespace

// The servo holds p and the Lode parameter while x is driven, through the peak (affine array).
TEST(StressPathControl, MeanStressAndLodeStayOnTarget) {
  const auto rows = lode_shear(true, 1.0, 0.003);
  double worst_p = 0.0, worst_lode = 0.0, peak = 0.0;
  for (const auto& m : rows) {
    worst_p = std::max(worst_p, std::abs(m.p / pressure - 1.0));
    if (m.q > 0.05 * m.p) worst_lode = std::max(worst_lode, std::abs(m.lode + 0.5));
    peak = std::max(peak, m.q / m.p);
  }
  EXPECT_LT(worst_p, 0.005);   // the 0.5%; the lead-corrected servo holds about 0.02%
  EXPECT_LT(worst_p, 5e-4);
  EXPECT_LT(worst_lode, 0.01);
  EXPECT_GT(peak, 1.5);        // the path went through the peak, sliding included
}

// A free, perfect lattice stays on the affine path (no fluctuation, no spin beyond round-off)
// until its first contact slides; halving the strain rate changes the curve there by less than
// 1e-3 in q/p (quasi-static: inertial number 1e-4 and 5e-5).
TEST(StressPathControl, FreeLatticeIsAffineUntilSlidingAndRateIndependent) {
  const auto fast = lode_shear(false, 1.0, 0.0004), slow = lode_shear(false, 0.5, 0.0004);
  double first_sliding = -1.0;
  for (const auto& m : fast) {
    if (m.sliding_fraction > 0.0) {
      first_sliding = m.strain(0, 0);
      break;
    }
    // Round-off grows under the servo's feedback (the tangential springs see the cell's motion
    // a step after the servo sets it): about 1e-15 d and 1e-5 of the affine velocity difference.
    EXPECT_LT(m.fluctuation, 1e-11 * 2 * radius) << "strain " << m.strain(0, 0);
    // Spin against the affine velocity difference across a sphere, rate x d = 1.4e-3 m/s.
    EXPECT_LT(m.max_spin * radius, 1e-4 * 6.8 * 2 * radius) << "strain " << m.strain(0, 0);
  }
  ASSERT_GT(first_sliding, 0.0);
  EXPECT_LT(first_sliding, 0.0004);
  for (double e : {0.5 * first_sliding, 0.9 * first_sliding})
    EXPECT_NEAR(ratio_at(fast, e), ratio_at(slow, e), 1e-3) << "strain " << e;
  // And the free curve is the affine one before sliding.
  const auto affine = lode_shear(true, 1.0, 0.0004);
  EXPECT_NEAR(ratio_at(fast, 0.9 * first_sliding), ratio_at(affine, 0.9 * first_sliding), 2e-3);
}

// The generic mixed control: a conventional triaxial compression (x at a strain rate, y and z at
// the confining stress, no shear stress) keeps sigma_yy = sigma_zz = p while sigma_xx rises.
TEST(StressPathControl, MixedControlHoldsTheStressedComponents) {
  const engine::LawSetup law("hertz-mindlin");
  const double overlap = hertz_isotropic_overlap();
  engine::Setup s = fcc(law, {1, 1, 1}, overlap, true);
  engine::Simulation sim(s);
  using C = control::ComponentTarget;
  control::StressPath path;
  path.kind = control::StressPath::Kind::mixed;
  path.components = {C{C::strain_rate, 2.5e-7 / sim.world().time_step}, C{C::stress, pressure}, C{C::stress, pressure},
                     C{C::stress, 0.0}, C{C::stress, 0.0}, C{C::stress, 0.0}};
  path.relaxation_steps = 2.0;
  engine::StageSetup triaxial;
  triaxial.name = "triaxial";
  triaxial.control = path;
  triaxial.end.strain = engine::StageEnd::Strain{0, 0.0005};
  triaxial.end.steps = 100000;
  s.output.interval = 20;
  Recorder r;
  engine::run_stages(sim, {triaxial}, s.output, r);
  double worst = 0.0;
  for (std::size_t k = 2; k < r.rows.size(); ++k)
    worst = std::max({worst, std::abs(r.rows[k].stress(1, 1) / pressure - 1.0), std::abs(r.rows[k].stress(2, 2) / pressure - 1.0)});
  EXPECT_LT(worst, 5e-3);  // the one-step lag of the servo behind the driven axis
  EXPECT_GT(r.rows.back().stress(0, 0), 2.0 * pressure);
  EXPECT_NEAR(r.rows.back().lode, -1.0, 0.02);  // axisymmetric compression: s2 = s3
}
