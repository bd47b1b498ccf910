// Cyclic element tests (control/cyclic.hpp, engine/cyclic_control.hpp, study/cyclic_study.hpp):
// the loop measurement against Mindlin-Deresiewicz's closed form at one contact, the linear FCC
// array's elastic loops and analytic modulus, the degradation and damping of the
// Mindlin-Deresiewicz array, cyclic simple shear, and the constant-p option.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "granite/contact/laws.hpp"
#include "granite/contact/masing.hpp"
#include "granite/engine/runner.hpp"
#include "granite/packing/fcc.hpp"
#include "granite/study/cyclic_study.hpp"
#include "support/contact_harness.hpp"

using namespace granite;

namespace {

// The loop of one Mindlin-Deresiewicz contact at constant N, cycled in displacement between -s*
// and s* (s* reaching T* on the virgin curve), measured as the cyclic control measures a cell's.
control::CycleResult contact_cycle(double t) {
  const contact::PairProperties pair = test::equal_spheres(test::paper_rock(), test::paper_radius);
  const double overlap = 1.2e-7, N = contact::hertz::normal_force(pair.young, pair.radius, overlap);
  const double muN = pair.friction * N, k0 = 8.0 * pair.shear * std::sqrt(pair.radius * overlap);
  const contact::MindlinDeresiewiczLaw law({});
  auto d = test::drive(law, pair);
  d.overlap = overlap;
  d.step(overlap, {});
  const double s_star = 1.5 * (1.0 - std::pow(1.0 - t, 2.0 / 3.0)) * muN / k0;
  const Vec3 x{1.0, 0.0, 0.0};
  const int n = 4000;
  d.ramp(overlap, x * s_star, n);
  control::LoopSums loop;
  double s = s_star;
  const auto add = [&] { loop.add(s, d.tangential_along(x), {s, 0, 0, 0, 0, 0}, {d.tangential_along(x), 0, 0, 0, 0, 0}); };
  add();
  for (int k = 0; k < 2 * n; ++k) d.step(overlap, x * (-s_star / n)), s -= s_star / n, add();
  for (int k = 0; k < 2 * n; ++k) d.step(overlap, x * (s_star / n)), s += s_star / n, add();
  control::CycleResult r = loop.close(1, 0.0);
  r.loop_energy /= muN * muN / k0;  // normalised as masing::cycle_energy
  return r;
}

struct Curve {
  std::vector<double> amplitudes, ratio, damping;
  study::CyclicRun run;
};
Curve curve(const std::string& name, const engine::LawSetup& law, std::vector<double> amplitudes, std::int64_t steps = 4000) {
  study::CyclicStudyOptions o;
  o.amplitudes = amplitudes;
  o.steps_per_cycle = steps;
  Curve c{amplitudes, {}, {}, study::run_fcc_cyclic(name, law, o)};
  for (const auto& a : c.run.amplitudes)
    c.ratio.push_back(a.reported().modulus / c.run.E_0), c.damping.push_back(a.reported().damping_ratio);
  return c;
}

// C11 = sqrt2 (k_n + k_t) / l, C12 = (k_n - k_t) / (sqrt2 l) (tests/control/test_fcc_element.cpp);
// E along a cube axis at constant lateral stress = 1 / S11 = C11 - 2 C12^2 / (C11 + C12).
double fcc_modulus(double kn, double kt, double l) {
  const double c11 = std::numbers::sqrt2 * (kn + kt) / l, c12 = (kn - kt) / (std::numbers::sqrt2 * l);
  return c11 - 2.0 * c12 * c12 / (c11 + c12);
}

}  // namespace

TEST(CyclicLoop, OneMindlinDeresiewiczContactGivesTheClosedFormLoop) {
  for (double t : {0.1, 0.5, 0.9}) {
    const control::CycleResult r = contact_cycle(t);
    EXPECT_NEAR(r.loop_energy / contact::masing::cycle_energy(t), 1.0, 1e-4) << "T*/(mu N) = " << t;
    EXPECT_NEAR(r.strain_gap, 0.0, 1e-12 * r.strain_max);
  }
  // h -> t / (9 pi) as t -> 0: Delta W -> (2/9) T*^3 / (mu N k0), W -> T*^2 / (2 k0).
  const double h2 = contact_cycle(1e-2).damping_ratio, h3 = contact_cycle(1e-3).damping_ratio;
  EXPECT_NEAR(h3 / 1e-3 * 9.0 * std::numbers::pi, 1.0, 2e-3);
  EXPECT_NEAR(h2 / 1e-2 * 9.0 * std::numbers::pi, 1.0, 2e-2);
  EXPECT_NEAR(h2 / h3, 10.0, 0.2);  // linear in the amplitude
}

TEST(CyclicTriaxial, LinearFccArrayIsElasticBelowSlidingWithTheAnalyticModulus) {
  const double kn = 1.107e5, kt = 0.7 * kn;  // the paper's calibrated k_n
  const Curve c = curve("linear", engine::LawSetup::of<contact::LinearLaw>({.normal_stiffness = kn, .tangential_stiffness = kt}),
                        {1e-6, 1e-5, 1e-4});
  const study::PaperConstants paper;
  const double l = 2.0 * paper.radius - c.run.mean_normal_force / kn;
  EXPECT_NEAR(c.run.E_0 / fcc_modulus(kn, kt, l), 1.0, 1e-12);  // the study's E_0 is this closed form
  for (const auto& a : c.run.amplitudes) {
    const control::CycleResult& r = a.reported();
    // No contact slides: the loop stores and returns. What is left, 1e-7 of 4 pi W, is the
    // integration's (it halves with twice the steps per cycle), far below any law's damping.
    // With the tangential springs a step ahead of the cell (the servo's next motion, not the
    // last) this array showed h = 3e-4.
    EXPECT_LT(std::abs(r.damping_ratio), 1e-6) << "amplitude " << a.amplitude;
    EXPECT_NEAR(r.modulus / fcc_modulus(kn, kt, l), 1.0, 5e-3) << "amplitude " << a.amplitude;
    EXPECT_NEAR(r.strain_amplitude(), a.amplitude, 1e-9 * a.amplitude);  // the turns land on +-A
  }
}

TEST(CyclicTriaxial, MindlinDeresiewiczArrayDegradesAndDissipatesFromTheSmallestAmplitude) {
  const Curve md = curve("mindlin-deresiewicz", engine::LawSetup("mindlin-deresiewicz"), {1e-6, 1e-5, 1e-4, 1e-3});
  EXPECT_GT(md.damping[0], 1e-4);                         // Masing loops at 1e-6 (a linear array: < 1e-6)
  EXPECT_NEAR(md.ratio[0], 1.0, 1e-3);                    // E_eq -> E_0 (analytic) as eps_a -> 0
  EXPECT_NEAR(md.damping[1] / md.damping[0], 10.0, 1.0);  // h linear in eps_a at small amplitudes
  for (std::size_t k = 1; k < md.amplitudes.size(); ++k) {
    EXPECT_LT(md.ratio[k], md.ratio[k - 1]) << "amplitude " << md.amplitudes[k];
    EXPECT_GT(md.damping[k], md.damping[k - 1]) << "amplitude " << md.amplitudes[k];
  }
  EXPECT_LT(md.ratio.back(), 0.8);
  EXPECT_GT(md.damping.back(), 0.05);
  // The third loop closes (1e-4 still ratchets by 0.7% a cycle: the memory of the first loading
  // fades as the normal forces cycle).
  for (std::size_t k : {0u, 1u, 3u}) {
    const control::CycleResult& r = md.run.amplitudes[k].reported();
    EXPECT_LT(std::abs(r.strain_gap), 1e-3 * md.amplitudes[k]) << "amplitude " << md.amplitudes[k];
    EXPECT_LT(std::abs(r.stress_gap), 1e-3 * r.modulus * md.amplitudes[k]) << "amplitude " << md.amplitudes[k];
  }
  // The Hardin-Drnevich fit describes the curve.
  const study::HardinDrnevich fit = study::fit_hardin_drnevich(md.amplitudes, md.ratio, md.damping);
  EXPECT_GT(fit.reference_strain, 1e-3);
  EXPECT_LT(fit.reference_strain, 1e-2);
  EXPECT_LT(fit.rms_modulus, 0.05);
}

TEST(HardinDrnevich, FitRecoversItsOwnCurve) {
  std::vector<double> eps{1e-6, 1e-5, 1e-4, 1e-3, 1e-2}, ratio, h;
  for (double e : eps) ratio.push_back(1.0 / (1.0 + e / 3e-4)), h.push_back(0.25 * (1.0 - ratio.back()));
  const study::HardinDrnevich f = study::fit_hardin_drnevich(eps, ratio, h);
  EXPECT_NEAR(f.reference_strain, 3e-4, 1e-12);
  EXPECT_NEAR(f.max_damping, 0.25, 1e-12);
  EXPECT_NEAR(*study::strain_at_half(eps, ratio), 3e-4, 0.2e-4);  // log interpolation between 1e-4 and 1e-3
  EXPECT_FALSE(study::strain_at_half({1e-6, 1e-5}, {0.99, 0.9}).has_value());
}

namespace {
// One stage of cycles on the affine FCC array after an isotropic stage, its loops and rows.
struct CellRun {
  std::vector<control::CycleResult> cycles;
  std::vector<measure::Measurement> rows;
  std::string ended_by;
};
class Rows : public engine::RunObserver {
 public:
  std::vector<measure::Measurement> rows;
  void measured(const engine::StageSetup& s, const measure::Measurement& m, const measure::ContactSums&, bool) override {
    if (s.cyclic) rows.push_back(m);
  }
  void progress(const engine::StageSetup&, double, std::int64_t) override {}
};
CellRun cycle_cell(const engine::LawSetup& law, const control::CyclicLoading& cyc, control::StressPath path) {
  const study::PaperConstants c;
  packing::FccLattice f{{1, 1, 1}, c.radius, study::fcc_isotropic_overlap(c, law), 0};
  engine::Setup s;
  s.materials = {study::rock(c)};
  s.law = law;
  s.particles = packing::fcc_particles(f);
  s.cell = packing::fcc_cell(f);
  s.integration.affine = true;
  s.output.vtk = false;
  s.output.progress = false;
  engine::Simulation sim(s);
  control::StressPath iso;
  iso.kind = control::StressPath::Kind::isotropic;
  iso.mean_stress = c.mean_stress;
  iso.relaxation_steps = 2.0;
  iso.stress_tolerance = 1e-7;
  engine::StageSetup compress;
  compress.name = "isotropic";
  compress.control = iso;
  compress.end.stress_reached = true;
  compress.end.steps = 20000;
  engine::StageSetup cycles;
  cycles.name = "cycles";
  path.relaxation_steps = 2.0;
  cycles.control = path;
  cycles.cyclic = cyc;
  Rows rows;
  const engine::RunReport r = engine::run_stages(sim, {compress, cycles}, s.output, rows);
  return {r.stages.back().cycles, rows.rows, r.stages.back().ended_by};
}
}  // namespace

TEST(CyclicSimpleShear, LinearArrayStoresAndMindlinDeresiewiczDissipates) {
  control::CyclicLoading cyc;
  cyc.component = 3;  // xy: gamma = 2 eps_xy
  cyc.amplitude = 2e-5;
  cyc.cycles = 2;
  cyc.hold_start = {true, true, true, false, false, false};
  const double dt = 1.9e-7;  // about the step of the paper's spheres
  cyc.strain_rate = 4.0 * cyc.amplitude / (4000 * dt);
  const double kn = 1.107e5;
  const CellRun linear =
      cycle_cell(engine::LawSetup::of<contact::LinearLaw>({.normal_stiffness = kn, .tangential_stiffness = 0.7 * kn}), cyc, {});
  const CellRun md = cycle_cell(engine::LawSetup("mindlin-deresiewicz"), cyc, {});
  ASSERT_EQ(linear.cycles.size(), 2u);
  ASSERT_EQ(md.cycles.size(), 2u);
  EXPECT_EQ(md.ended_by, "cycles");
  EXPECT_LT(std::abs(linear.cycles.back().damping_ratio), 1e-6);
  EXPECT_GT(md.cycles.back().damping_ratio, 3e-4);                    // 7e-4 at gamma = 2e-5
  EXPECT_NEAR(linear.cycles.back().strain_amplitude(), 2e-5, 1e-14);  // gamma, not eps_xy
  for (const measure::Measurement& m : md.rows) {                     // the normal stresses held, the other shears zero
    EXPECT_NEAR(m.stress(0, 0), md.rows.front().stress(0, 0), 1e-4 * m.p);
    EXPECT_NEAR(m.stress(1, 1), md.rows.front().stress(1, 1), 1e-4 * m.p);
    EXPECT_NEAR(m.stress(1, 2), 0.0, 1e-6 * m.p);
  }
}

TEST(CyclicTriaxial, ConstantMeanStressHoldsPAndEqualLateralStresses) {
  control::CyclicLoading cyc;
  cyc.amplitude = 1e-4;
  cyc.cycles = 1;
  cyc.constant_mean = true;
  cyc.strain_rate = 4.0 * cyc.amplitude / (4000 * 1.9e-7);
  control::StressPath path;
  path.kind = control::StressPath::Kind::constant_mean;
  path.driven = 0;
  const CellRun r = cycle_cell(engine::LawSetup("mindlin-deresiewicz"), cyc, path);
  ASSERT_EQ(r.cycles.size(), 1u);
  double q_max = 0.0;
  for (const measure::Measurement& m : r.rows) {
    EXPECT_NEAR(m.p, r.rows.front().p, 1e-4 * m.p);
    EXPECT_NEAR(m.stress(1, 1), m.stress(2, 2), 1e-6 * m.p);
    q_max = std::max(q_max, m.q);
  }
  EXPECT_GT(q_max, 0.1 * r.rows.front().p);  // the axial stress did swing
  EXPECT_NEAR(r.cycles.front().mean_stress, r.rows.front().p, 1e-4 * r.rows.front().p);
}
