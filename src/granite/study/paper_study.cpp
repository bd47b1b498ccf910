#include "granite/study/paper_study.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "granite/contact/hertz.hpp"
#include "granite/contact/laws.hpp"
#include "granite/packing/fcc.hpp"
#include "granite/packing/random.hpp"

namespace granite::study {

using Clock = std::chrono::steady_clock;

contact::Material rock(const PaperConstants& c) {
  return {"rock", c.young, c.poisson, c.density, std::tan(c.friction_angle_deg * std::numbers::pi / 180.0)};
}

engine::LawSetup linear(double kn, double ratio) {
  return engine::LawSetup::of<contact::LinearLaw>({.normal_stiffness = kn, .tangential_stiffness = ratio * kn});
}
engine::LawSetup hertz_law(const std::string& name, double ratio) {
  engine::LawSetup l(name);
  if (ratio > 0.0) l.set_number("kt_over_kn", ratio);
  return l;
}

// The overlap at which an FCC array of this law carries the mean stress p:
// p_n = p l^2 / (2 sqrt2), l = 2r - delta (24 contacts per cell), solved by fixed point.
double fcc_isotropic_overlap(const PaperConstants& c, const engine::LawSetup& law) {
  const contact::PairProperties pair = contact::reduce(contact::Body::sphere(c.radius, 1.0, rock(c)),
                                                       contact::Body::sphere(c.radius, 1.0, rock(c)));
  double overlap = 0.0;
  for (int k = 0; k < 50; ++k) {
    const double l = 2.0 * c.radius - overlap;
    const double pn = c.mean_stress * l * l / (2.0 * std::numbers::sqrt2);
    const auto* linear_law = law.parameters<contact::LinearLaw>();
    overlap = linear_law ? pn / linear_law->normal_stiffness : contact::hertz::overlap_from_force(pair.young, pair.radius, pn);
  }
  return overlap;
}

engine::StageSetup isotropic_stage(const PaperConstants& c, bool affine, double rate) {
  control::StressPath iso;
  iso.kind = control::StressPath::Kind::isotropic;
  iso.mean_stress = c.mean_stress;
  iso.relaxation_steps = affine ? 2.0 : 10.0;
  iso.max_strain_rate = affine ? 0.0 : 10.0 * rate;
  iso.stress_tolerance = affine ? 1e-7 : 1e-4;
  engine::StageSetup compress;
  compress.name = "isotropic";
  compress.control = iso;
  compress.end.stress_reached = true;
  if (!affine) compress.end.unbalanced_force = 1e-4;
  compress.end.steps = affine ? 20000 : 400000;
  return compress;
}

packing::RandomPacking paper_random_packing(const PaperConstants& c, std::size_t count, std::uint64_t seed) {
  packing::RandomPackingSpec spec;
  spec.count = count;
  spec.sizes.min_radius = 0.8 * c.radius;
  spec.sizes.max_radius = 1.2 * c.radius;
  spec.seed = seed;
  spec.pressure = c.mean_stress;
  spec.packing_friction = 0.1;
  spec.material = rock(c);
  return packing::random_packing(spec);
}

contact::CalibrationInput random_packing_calibration_input(const PaperConstants& c, const packing::RandomPacking& pk) {
  double mean_radius = 0.0;
  for (const auto& p : pk.particles) mean_radius += p.radius;
  return {c.young, c.poisson, mean_radius / static_cast<double>(pk.particles.size()), c.mean_stress,
          contact::GeneralPacking{pk.coordination, pk.solid_fraction}};
}

namespace {

double interpolate(const std::vector<CurvePoint>& c, double strain, double CurvePoint::*field) {
  if (c.empty()) return 0.0;
  if (strain <= c.front().strain) return c.front().*field;
  for (std::size_t k = 1; k < c.size(); ++k)
    if (c[k].strain >= strain) {
      const double span = c[k].strain - c[k - 1].strain;
      const double t = span > 0.0 ? (strain - c[k - 1].strain) / span : 1.0;
      return c[k - 1].*field + t * (c[k].*field - c[k - 1].*field);
    }
  return c.back().*field;
}

// Collects the measurements of a run in memory.
class Recorder : public engine::RunObserver {
 public:
  std::vector<std::pair<std::string, measure::Measurement>> rows;
  void measured(const engine::StageSetup& stage, const measure::Measurement& m, const measure::ContactSums&, bool) override {
    if (!std::isfinite(m.p)) throw std::runtime_error(fmt::format("study: non-finite stress in stage '{}' at step {}", stage.name, m.step));
    rows.emplace_back(stage.name, m);
  }
  // A stage's start row goes into runs/*.csv as in a history.csv, but not into the shear curve,
  // whose moduli are taken from its first outputs at the interval.
  std::vector<std::size_t> starts;
  void stage_started(const engine::StageSetup& stage, const measure::Measurement& m, const measure::ContactSums& sums) override {
    starts.push_back(rows.size());
    measured(stage, m, sums, false);
  }
  void progress(const engine::StageSetup&, double, std::int64_t) override {}
};

struct Start {
  std::vector<engine::ParticleSetup> particles;
  engine::CellSetup cell;
};

RunResult run_one(const std::string& name, const engine::LawSetup& law, const Start& start, bool affine,
                  const PaperConstants& c, const PaperStudyOptions& o) {
  const auto started = Clock::now();
  engine::Setup s;
  s.name = name;
  s.materials = {rock(c)};
  s.law = law;
  if (o.rolling_friction > 0.0) s.law.set_resistance(contact::epsd_rolling(o.rolling_friction));
  s.particles = start.particles;
  s.cell = start.cell;
  s.integration.affine = affine;
  s.integration.local_damping = affine ? 0.0 : 0.05;
  s.output.vtk = false;
  s.output.progress = false;

  const double dt = engine::build_world(s, nullptr).time_step;  // the step the engine will choose
  double mean_diameter = 0.0;
  for (const auto& p : s.particles) mean_diameter += 2.0 * p.radius;
  mean_diameter /= static_cast<double>(s.particles.size());
  // Affine kinematics has no inertia: any rate is quasi-static; 2.5e-7 strain per step keeps the
  // servo's one-step lag on sigma_yy, sigma_zz below 0.1% of p. A free run is sheared at the
  // inertial number asked for, I = rate d sqrt(rho / p).
  const double rate = affine ? 2.5e-7 / dt : o.inertial_number / (mean_diameter * std::sqrt(c.density / c.mean_stress));
  const auto steps_for = [&](double strain) { return static_cast<std::int64_t>(strain / (rate * dt)); };

  const engine::StageSetup compress = isotropic_stage(c, affine, rate);
  const control::StressPath& iso = *compress.control;

  control::StressPath shear_path = iso;
  shear_path.kind = control::StressPath::Kind::lode_shear;
  shear_path.lode = c.lode;
  shear_path.axial_strain_rate = rate;
  engine::StageSetup shear;
  shear.name = "shear";
  shear.control = shear_path;
  shear.end.strain = engine::StageEnd::Strain{0, 0.0};  // set below from the isotropic strain
  shear.end.steps = 3 * steps_for(o.final_strain) + 1000;
  s.output.interval = affine ? 8 : std::max<std::int64_t>(1, steps_for(o.final_strain) / 2000);

  engine::Simulation sim(s);
  Recorder recorder;
  const engine::RunReport first = engine::run_stages(sim, {compress}, s.output, recorder);
  const measure::Measurement iso_end = recorder.rows.back().second;  // a copy: the rows grow below
  shear.end.strain->value = iso_end.strain(0, 0) + o.final_strain;
  const engine::RunReport second = engine::run_stages(sim, {shear}, s.output, recorder);

  RunResult r;
  r.name = name;
  r.law = law;
  r.affine = affine;
  r.particles = static_cast<std::int64_t>(s.particles.size());
  r.history = recorder.rows;
  r.isotropic = first.stages.front();
  r.shear_stage = second.stages.front();
  r.mean_normal_force_isotropic = iso_end.mean_normal_force;
  const double e0 = iso_end.strain(0, 0), v0 = 1.0 - iso_end.volumetric_strain;
  for (std::size_t k = 0; k < recorder.rows.size(); ++k) {
    const auto& [stage, m] = recorder.rows[k];
    if (stage != "shear" || std::find(recorder.starts.begin(), recorder.starts.end(), k) != recorder.starts.end()) continue;
    r.shear.push_back({m.strain(0, 0) - e0, m.p > 0 ? m.q / m.p : 0.0, 1.0 - (1.0 - m.volumetric_strain) / v0, m.p, m.lode,
                       m.stress(0, 0), m.q, m.fluctuation, m.sliding_fraction});
  }
  if (r.shear.size() < 3) throw std::runtime_error("study: run '" + name + "' produced too few shear outputs");
  // The small-strain moduli: tangent from the first outputs (strain ~ 2e-6), secant at 1e-4.
  const CurvePoint& a = r.shear[0];
  const CurvePoint& b = r.shear[1];
  r.tangent_modulus_xx = (b.sigma_xx - a.sigma_xx) / (b.strain - a.strain);
  r.secant_young_modulus = (interpolate(r.shear, 1e-4, &CurvePoint::q) - a.q) / (1e-4 - a.strain);
  for (const CurvePoint& pt : r.shear)
    if (pt.stress_ratio > r.peak_stress_ratio) r.peak_stress_ratio = pt.stress_ratio, r.strain_at_peak = pt.strain;
  r.wall_seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return r;
}

}  // namespace

double rms_difference(const std::vector<CurvePoint>& a, const std::vector<CurvePoint>& b, double up_to) {
  constexpr int samples = 1000;
  double sum = 0.0;
  for (int k = 0; k <= samples; ++k) {
    const double e = up_to * k / samples;
    const double d = interpolate(a, e, &CurvePoint::stress_ratio) - interpolate(b, e, &CurvePoint::stress_ratio);
    sum += d * d;
  }
  return std::sqrt(sum / (samples + 1));
}

StudyResult run_paper_study(const PaperStudyOptions& o, const Progress& progress) {
  const auto started = Clock::now();
  StudyResult result;
  result.options = o;
  const PaperConstants& c = result.paper;
  const double kt_mindlin = 2.0 * (1.0 - c.poisson) / (2.0 - c.poisson);

  // The packing and its calibration (eqs 1-8; the 24-contact count for the FCC array, the
  // measured coordination and solid fraction for a random packing).
  Start random_start;
  contact::CalibrationInput input{c.young, c.poisson, c.radius, c.mean_stress, contact::FccPacking{24}};
  if (o.random_packing) {
    progress(fmt::format("packing {} spheres (seed {})", o.particles, o.seed));
    const packing::RandomPacking pk = paper_random_packing(c, o.particles, o.seed);
    random_start = {pk.particles, pk.cell};
    result.coordination = pk.coordination;
    result.solid_fraction = pk.solid_fraction;
    input = random_packing_calibration_input(c, pk);
  } else {
    result.solid_fraction = std::numbers::pi / (3.0 * std::numbers::sqrt2);
  }
  result.calibration = contact::calibrate(input);
  const double kn = result.calibration.normal_stiffness;

  const std::vector<std::pair<std::string, engine::LawSetup>> laws = {
      {"mindlin-deresiewicz", hertz_law("mindlin-deresiewicz")},
      {"mindlin", hertz_law("mindlin")},
      {"hertz-mindlin", hertz_law("hertz-mindlin")},
      {"linear-kt0.5", linear(kn, 0.5)},
      {"linear-kt0.7", linear(kn, 0.7)},
      {"linear-kt0.889", linear(kn, kt_mindlin)},
      {"linear-kt1.0", linear(kn, 1.0)},
      {"linear-paper-kt0.7", linear(c.printed_normal_stiffness, 0.7)},
      {"hertz-kt0.7", hertz_law("hertz-mindlin", 0.7)},
  };
  auto start_for = [&](const engine::LawSetup& law, bool affine) {
    if (o.random_packing) return random_start;
    packing::FccLattice f;
    f.cubes = affine ? std::array<int, 3>{1, 1, 1} : std::array<int, 3>{2, 2, 2};
    f.radius = c.radius;
    f.overlap = fcc_isotropic_overlap(c, law);
    return Start{packing::fcc_particles(f), packing::fcc_cell(f)};
  };
  const bool affine = !o.random_packing;
  for (const auto& [name, law] : laws) {
    progress(fmt::format("{} ({})", name, affine ? "affine" : "free"));
    result.runs.push_back(run_one(name, law, start_for(law, affine), affine, c, o));
  }
  const std::vector<CurvePoint>& reference = result.runs.front().shear;
  for (RunResult& r : result.runs) r.rms_vs_mindlin_deresiewicz = rms_difference(r.shear, reference, o.final_strain);

  if (affine && o.free_runs) {
    for (const auto& [name, law] : laws) {
      progress(fmt::format("{} (free)", name));
      result.free_runs.push_back(run_one(name, law, start_for(law, false), false, c, o));
      RunResult& f = result.free_runs.back();
      f.rms_vs_mindlin_deresiewicz = rms_difference(f.shear, reference, o.final_strain);
      // Where the free array leaves the affine path: the first output at which some particle is
      // more than 1e-6 d from where the cell's homogeneous deformation puts it (round-off alone
      // stays below 1e-12 d here), beside where its first contact slides.
      double parted = -1.0, sliding = -1.0;
      for (const CurvePoint& pt : f.shear) {
        if (parted < 0.0 && pt.fluctuation > 1e-6 * 2.0 * c.radius) parted = pt.strain;
        if (sliding < 0.0 && pt.sliding_fraction > 0.0) sliding = pt.strain;
      }
      result.first_sliding_strain.push_back(sliding);
      result.parting_strain.push_back(parted);
    }
  }

  // k_t/k_n of the linear law (k_n calibrated) that best matches Mindlin-Deresiewicz: a
  // golden-section search on the RMS difference of q/p over [0.2, 1.6].
  progress("fitting k_t/k_n");
  auto rms_for = [&](double ratio) {
    const RunResult r = run_one("fit", linear(kn, ratio), start_for(linear(kn, ratio), affine), affine, c, o);
    const double rms = rms_difference(r.shear, reference, o.final_strain);
    result.fit_trials.emplace_back(ratio, rms);
    return rms;
  };
  const double golden = (std::sqrt(5.0) - 1.0) / 2.0;
  double lo = 0.2, hi = 1.6;
  double x1 = hi - golden * (hi - lo), x2 = lo + golden * (hi - lo);
  double f1 = rms_for(x1), f2 = rms_for(x2);
  while (hi - lo > (affine ? 2e-3 : 2e-2)) {
    if (f1 < f2) {
      hi = x2, x2 = x1, f2 = f1;
      x1 = hi - golden * (hi - lo);
      f1 = rms_for(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2;
      x2 = lo + golden * (hi - lo);
      f2 = rms_for(x2);
    }
  }
  result.kt_over_kn_fit = f1 < f2 ? x1 : x2;
  result.rms_at_fit = std::min(f1, f2);
  result.wall_seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return result;
}

}  // namespace granite::study
