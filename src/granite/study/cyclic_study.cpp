#include "granite/study/cyclic_study.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "granite/contact/hertz.hpp"
#include "granite/contact/laws.hpp"
#include "granite/core/binary.hpp"
#include "granite/packing/fcc.hpp"
#include "granite/packing/random.hpp"

namespace granite::study {

using Clock = std::chrono::steady_clock;

double fcc_young_modulus(double kn, double kt, double distance) {
  const double a = std::numbers::sqrt2 * distance;
  return 4.0 * kn * (kn + 3.0 * kt) / (a * (3.0 * kn + kt));
}

HardinDrnevich fit_hardin_drnevich(const std::vector<double>& eps, const std::vector<double>& ratio,
                                   const std::vector<double>& h) {
  // E_0/E - 1 = eps / eps_r and h = h_max (1 - E/E_0): least squares through the origin.
  HardinDrnevich f;
  double xx = 0.0, xy = 0.0, uu = 0.0, uh = 0.0;
  for (std::size_t k = 0; k < eps.size(); ++k) {
    xx += eps[k] * eps[k], xy += eps[k] * (1.0 / ratio[k] - 1.0);
    uu += (1.0 - ratio[k]) * (1.0 - ratio[k]), uh += (1.0 - ratio[k]) * h[k];
  }
  f.reference_strain = xy > 0.0 ? xx / xy : 0.0;
  f.max_damping = uu > 0.0 ? uh / uu : 0.0;
  double sm = 0.0, sh = 0.0;
  for (std::size_t k = 0; k < eps.size(); ++k) {
    const double model = f.reference_strain > 0.0 ? 1.0 / (1.0 + eps[k] / f.reference_strain) : 1.0;
    sm += std::pow(ratio[k] - model, 2), sh += std::pow(h[k] - f.max_damping * (1.0 - ratio[k]), 2);
  }
  f.rms_modulus = std::sqrt(sm / static_cast<double>(eps.size()));
  f.rms_damping = std::sqrt(sh / static_cast<double>(eps.size()));
  return f;
}

std::optional<double> strain_at_half(const std::vector<double>& eps, const std::vector<double>& ratio) {
  for (std::size_t k = 1; k < eps.size(); ++k)
    if (ratio[k - 1] > 0.5 && ratio[k] <= 0.5) {
      const double t = (ratio[k - 1] - 0.5) / (ratio[k - 1] - ratio[k]);
      return std::exp(std::log(eps[k - 1]) + t * (std::log(eps[k]) - std::log(eps[k - 1])));
    }
  return std::nullopt;
}

namespace {

// The cyclic stage's history rows as (e, q).
class LoopRecorder : public engine::RunObserver {
 public:
  std::vector<std::pair<std::int64_t, LoopPoint>> rows;
  double last_p = 0.0, mean_normal_force = 0.0;
  void measured(const engine::StageSetup& stage, const measure::Measurement& m, const measure::ContactSums&, bool) override {
    if (!std::isfinite(m.p))
      throw std::runtime_error(fmt::format("study: non-finite stress in stage '{}' at step {}", stage.name, m.step));
    last_p = m.p, mean_normal_force = m.mean_normal_force;
    if (stage.cyclic) rows.push_back({m.step, {m.strain(0, 0), m.stress(0, 0) - 0.5 * (m.stress(1, 1) + m.stress(2, 2))}});
  }
  void progress(const engine::StageSetup&, double, std::int64_t) override {}
};

struct Start {
  std::vector<engine::ParticleSetup> particles;
  engine::CellSetup cell;
};

// k_n and k_t of a law's contact between two of the paper's spheres carrying N.
std::pair<double, double> contact_stiffnesses(const engine::LawSetup& law, const PaperConstants& c, double normal_force) {
  if (const auto* l = law.parameters<contact::LinearLaw>()) return {l->normal_stiffness, l->tangential_stiffness};
  const contact::Material m = rock(c);
  const contact::PairProperties pair =
      contact::reduce(contact::Body::sphere(c.radius, 1.0, m), contact::Body::sphere(c.radius, 1.0, m));
  const double a = contact::hertz::contact_radius_from_force(pair.young, pair.radius, normal_force);
  const double kn = contact::hertz::normal_stiffness(pair.young, a);
  const auto* hm = law.parameters<contact::HertzMindlinLaw>();
  const double ratio = hm ? hm->kt_over_kn : 0.0;
  return {kn, ratio > 0.0 ? ratio * kn : contact::hertz::tangential_stiffness(pair.shear, a)};
}

CyclicRun run_law(const std::string& name, const engine::LawSetup& law, const Start& start, bool affine, const PaperConstants& c,
                  const CyclicStudyOptions& o, const std::vector<double>& amplitudes) {
  const auto started = Clock::now();
  engine::Setup s;
  s.name = name;
  s.materials = {rock(c)};
  s.law = law;
  if (o.rolling_friction > 0.0) s.law.set_resistance(contact::epsd_rolling(o.rolling_friction));
  s.particles = start.particles;
  s.cell = start.cell;
  s.integration.affine = affine;
  s.integration.local_damping = affine ? 0.0 : 0.05;  // the isotropic stage's; the cycles run without
  s.output.vtk = false;
  s.output.progress = false;
  const double dt = engine::build_world(s, nullptr).time_step;
  double mean_diameter = 0.0;
  for (const auto& p : s.particles) mean_diameter += 2.0 * p.radius;
  mean_diameter /= static_cast<double>(s.particles.size());
  const double quasi_static_rate = o.inertial_number / (mean_diameter * std::sqrt(c.density / c.mean_stress));

  // The isotropic state, once: every amplitude starts from its bits.
  const engine::StageSetup compress = isotropic_stage(c, affine, quasi_static_rate);
  const control::StressPath& iso = *compress.control;
  engine::Simulation prepared(s);
  LoopRecorder iso_rows;
  engine::run_stages(prepared, {compress}, s.output, iso_rows);
  BinaryWriter saved;
  prepared.save(saved);

  CyclicRun run;
  run.name = name;
  run.law = law;
  run.mean_normal_force = iso_rows.mean_normal_force;
  for (const double A : amplitudes) {
    engine::Simulation sim(s);
    BinaryReader in(saved.bytes());
    sim.load(in);
    sim.world().local_damping = 0.0;  // it would dissipate at any rate: only the contacts may
    control::CyclicLoading cyc;
    cyc.amplitude = A;
    cyc.cycles = o.cycles;
    cyc.strain_rate = 4.0 * A / (static_cast<double>(o.steps_per_cycle) * dt);
    if (!affine) cyc.strain_rate = std::min(cyc.strain_rate, quasi_static_rate);
    cyc.hold_start = {false, true, true, false, false, false};
    control::StressPath path;  // mixed: the shear stresses at zero, the lateral ones held
    path.relaxation_steps = iso.relaxation_steps;
    path.max_strain_rate = affine ? 0.0 : 10.0 * cyc.strain_rate;
    engine::StageSetup stage;
    stage.name = "cycles";
    stage.control = path;
    stage.cyclic = cyc;
    engine::OutputSetup out = s.output;
    out.interval = 1 << 30;  // cut to rows_per_cycle by the runner
    LoopRecorder rows;
    const engine::RunReport report = engine::run_stages(sim, {stage}, out, rows);
    CyclicAmplitude a;
    a.amplitude = A;
    a.cycles = report.stages.front().cycles;
    if (a.cycles.size() != static_cast<std::size_t>(o.cycles))
      throw std::runtime_error(
          fmt::format("study: {} at amplitude {:.3g} closed {} cycles of {}", name, A, a.cycles.size(), o.cycles));
    a.inertial_number = affine ? 0.0 : report.stages.front().inertial_number;
    a.steps = report.stages.front().steps;
    const std::int64_t last_start = report.final.step - a.cycles.back().steps - 1;
    for (const auto& [step, point] : rows.rows)
      if (step >= last_start) a.loop.push_back(point);
    run.amplitudes.push_back(std::move(a));
  }
  run.E_0_measured = run.amplitudes.front().reported().modulus;
  if (affine) {
    const auto [kn, kt] = contact_stiffnesses(law, c, run.mean_normal_force);
    const auto* linear_law = law.parameters<contact::LinearLaw>();
    const contact::Material m = rock(c);
    const contact::PairProperties pair =
        contact::reduce(contact::Body::sphere(c.radius, 1.0, m), contact::Body::sphere(c.radius, 1.0, m));
    const double overlap = linear_law ? run.mean_normal_force / kn
                                      : contact::hertz::overlap_from_force(pair.young, pair.radius, run.mean_normal_force);
    run.E_0 = fcc_young_modulus(kn, kt, 2.0 * c.radius - overlap);
  } else {
    run.E_0 = run.E_0_measured;
  }
  std::vector<double> ratio;
  for (const CyclicAmplitude& a : run.amplitudes) ratio.push_back(a.reported().modulus / run.E_0);
  run.strain_at_half = strain_at_half(amplitudes, ratio);
  run.wall_seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return run;
}

Start fcc_start(const PaperConstants& c, const engine::LawSetup& law) {
  packing::FccLattice f;
  f.cubes = {1, 1, 1};
  f.radius = c.radius;
  f.overlap = fcc_isotropic_overlap(c, law);
  return Start{packing::fcc_particles(f), packing::fcc_cell(f)};
}

}  // namespace

CyclicRun run_fcc_cyclic(const std::string& name, const engine::LawSetup& law, const CyclicStudyOptions& options) {
  const PaperConstants c;
  return run_law(name, law, fcc_start(c, law), true, c, options, options.amplitudes);
}

CyclicStudyResult run_cyclic_study(const CyclicStudyOptions& o, const Progress& progress) {
  const auto started = Clock::now();
  if (o.amplitudes.empty() || !std::is_sorted(o.amplitudes.begin(), o.amplitudes.end()) || !(o.amplitudes.front() > 0.0))
    throw std::invalid_argument("cyclic study: the amplitudes must be positive and increasing");
  if (o.cycles < 1) throw std::invalid_argument("cyclic study: at least one cycle");
  CyclicStudyResult result;
  result.options = o;
  const PaperConstants& c = result.paper;

  contact::CalibrationInput input{c.young, c.poisson, c.radius, c.mean_stress, contact::FccPacking{24}};
  Start random_start;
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
  if (o.kt_over_kn_fit) {
    result.kt_over_kn_fit = *o.kt_over_kn_fit;
  } else {
    progress("fitting k_t/k_n to the monotonic Mindlin-Deresiewicz curve (study paper, affine FCC)");
    PaperStudyOptions paper;
    paper.free_runs = false;
    result.kt_over_kn_fit = run_paper_study(paper, [](const std::string&) {}).kt_over_kn_fit;
  }

  const std::vector<std::pair<std::string, engine::LawSetup>> laws = {
      {"mindlin-deresiewicz", hertz_law("mindlin-deresiewicz")},
      {"mindlin", hertz_law("mindlin")},
      {"hertz-mindlin", hertz_law("hertz-mindlin")},
      {"hertz-kt0.7", hertz_law("hertz-mindlin", 0.7)},
      {"linear-kt0.7", linear(kn, 0.7)},
      {"linear-fit", linear(kn, result.kt_over_kn_fit)},
  };
  const bool affine = !o.random_packing;
  auto start_for = [&](const engine::LawSetup& law) { return o.random_packing ? random_start : fcc_start(c, law); };
  for (const auto& [name, law] : laws) {
    progress(fmt::format("{} ({}, {} amplitudes)", name, affine ? "affine FCC" : "free", o.amplitudes.size()));
    result.runs.push_back(run_law(name, law, start_for(law), affine, c, o, o.amplitudes));
  }
  const CyclicRun& md = result.runs.front();
  std::vector<double> ratio, damping;
  for (const CyclicAmplitude& a : md.amplitudes)
    ratio.push_back(a.reported().modulus / md.E_0), damping.push_back(a.reported().damping_ratio);
  result.fit = fit_hardin_drnevich(o.amplitudes, ratio, damping);

  if (!affine && o.half_speed_check) {  // quasi-static: half the rate must not change the loop
    CyclicStudyOptions slow = o;
    slow.inertial_number = 0.5 * o.inertial_number;
    slow.steps_per_cycle = 2 * o.steps_per_cycle;
    for (const std::size_t k : {std::size_t{0}, std::size_t{4}}) {
      const auto& [name, law] = laws[k];
      progress(fmt::format("{} at half speed, amplitude {:.3g}", name, o.amplitudes.back()));
      const CyclicRun half = run_law(name, law, start_for(law), affine, c, slow, {o.amplitudes.back()});
      const control::CycleResult& full = result.runs[k].amplitudes.back().reported();
      const control::CycleResult& h = half.amplitudes.back().reported();
      result.half_speed.push_back({name, o.amplitudes.back(), full.modulus, h.modulus, full.damping_ratio, h.damping_ratio});
    }
  }
  result.wall_seconds = std::chrono::duration<double>(Clock::now() - started).count();
  return result;
}

}  // namespace granite::study
