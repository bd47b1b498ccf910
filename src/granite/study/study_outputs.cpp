#include "granite/study/study_outputs.hpp"

#include <fmt/format.h>

#include <string>

#include "granite/contact/laws.hpp"
#include "granite/io/files.hpp"
#include "granite/io/history_csv.hpp"
#include "granite/io/summary.hpp"

namespace granite::study {

namespace {

constexpr double kgf_cm2 = 9.80665e4;  // Pa

double kt_over_kn(const engine::LawSetup& law) {
  if (const auto* p = law.parameters<contact::LinearLaw>()) return p->resolved_tangential_stiffness() / p->normal_stiffness;
  if (const auto* p = law.parameters<contact::HertzMindlinLaw>()) return p->kt_over_kn;
  return 0.0;  // Mindlin's own k_t
}

double linear_normal_stiffness(const engine::LawSetup& law) {
  const auto* p = law.parameters<contact::LinearLaw>();
  return p ? p->normal_stiffness : 0.0;
}

nlohmann::json run_json(const RunResult& r) {
  nlohmann::json j = {{"law", r.law.name()},
                      {"kinematics", r.affine ? "affine" : "free"},
                      {"particles", r.particles},
                      {"mean_normal_force_isotropic", r.mean_normal_force_isotropic},
                      {"tangent_modulus_xx", r.tangent_modulus_xx},
                      {"tangent_modulus_xx_kgf_cm2", r.tangent_modulus_xx / kgf_cm2},
                      {"secant_young_modulus", r.secant_young_modulus},
                      {"secant_young_modulus_kgf_cm2", r.secant_young_modulus / kgf_cm2},
                      {"peak_stress_ratio", r.peak_stress_ratio},
                      {"strain_at_peak", r.strain_at_peak},
                      {"rms_vs_mindlin_deresiewicz", r.rms_vs_mindlin_deresiewicz},
                      {"mean_stress_drift", r.shear_stage.mean_stress_drift},
                      {"lode_drift", r.shear_stage.lode_drift},
                      {"path_stress_error", r.shear_stage.path_stress_error},
                      {"inertial_number", r.shear_stage.inertial_number},
                      {"isotropic_ended_by", r.isotropic.ended_by},
                      {"shear_steps", r.shear_stage.steps},
                      {"wall_time", r.wall_seconds}};
  if (linear_normal_stiffness(r.law) > 0.0) j["normal_stiffness"] = linear_normal_stiffness(r.law);
  if (kt_over_kn(r.law) > 0.0) j["kt_over_kn"] = kt_over_kn(r.law);
  return j;
}

void write_history(const RunResult& r, const std::filesystem::path& file) {
  io::HistoryCsv csv(file);
  for (const auto& [stage, m] : r.history) csv.write(stage, m);
}

std::string percent(double x) { return fmt::format("{:.3f}%", 100.0 * x); }

}  // namespace

nlohmann::json study_summary(const StudyResult& s) {
  nlohmann::json runs = nlohmann::json::object(), free = nlohmann::json::object();
  for (const RunResult& r : s.runs) runs[r.name] = run_json(r);
  for (std::size_t k = 0; k < s.free_runs.size(); ++k) {
    free[s.free_runs[k].name] = run_json(s.free_runs[k]);
    free[s.free_runs[k].name]["parts_from_affine_at_strain"] = s.parting_strain[k];
    free[s.free_runs[k].name]["first_sliding_at_strain"] = s.first_sliding_strain[k];
  }
  nlohmann::json trials = nlohmann::json::array();
  for (const auto& [ratio, rms] : s.fit_trials) trials.push_back({{"kt_over_kn", ratio}, {"rms", rms}});
  const contact::Calibration& c = s.calibration;
  return {{"study", "paper"},
          {"units", "SI (Pa, N, m); stress and strain compression positive"},
          {"packing", s.options.random_packing ? "random" : "fcc"},
          {"coordination", s.coordination},
          {"solid_fraction", s.solid_fraction},
          {"rolling_friction", s.options.rolling_friction},
          {"paper",
           {{"young", s.paper.young},
            {"poisson", s.paper.poisson},
            {"diameter", 2.0 * s.paper.radius},
            {"friction_angle_deg", s.paper.friction_angle_deg},
            {"mean_stress", s.paper.mean_stress},
            {"lode", s.paper.lode},
            {"final_axial_strain", s.options.final_strain}}},
          {"calibration",
           {{"normal_force", c.normal_force},
            {"normal_stiffness", c.normal_stiffness},
            {"tangential_stiffness", c.tangential_stiffness},
            {"kt_over_kn", c.kt_over_kn},
            {"overlap", c.overlap}}},
          {"runs", runs},
          {"free_runs", free},
          {"kt_over_kn_fit", s.kt_over_kn_fit},
          {"rms_at_fit", s.rms_at_fit},
          {"fit_trials", trials},
          {"wall_time", s.wall_seconds}};
}

void write_study_outputs(const StudyResult& s, const std::filesystem::path& dir) {
  io::create_output_directories(dir / "runs");
  for (const RunResult& r : s.runs) write_history(r, dir / "runs" / (r.name + ".csv"));
  for (const RunResult& r : s.free_runs) write_history(r, dir / "runs" / (r.name + "-free.csv"));

  std::string csv =
      "run,kinematics,law,kt_over_kn,normal_stiffness,mean_normal_force_isotropic,tangent_modulus_xx,"
      "tangent_modulus_xx_kgf_cm2,secant_young_modulus,secant_young_modulus_kgf_cm2,peak_stress_ratio,strain_at_peak,"
      "rms_vs_mindlin_deresiewicz,mean_stress_drift,lode_drift,path_stress_error,inertial_number,parts_from_affine_at_strain\n";
  auto row = [&](const RunResult& r, double parted) {
    csv += fmt::format("{},{},{},{:.6g},{:.6g},{:.8g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.3g},{:.3g},{:.3g},{:.3g},{:.6g}\n",
                       r.name, r.affine ? "affine" : "free", r.law.name(), kt_over_kn(r.law),
                       linear_normal_stiffness(r.law), r.mean_normal_force_isotropic,
                       r.tangent_modulus_xx, r.tangent_modulus_xx / kgf_cm2, r.secant_young_modulus,
                       r.secant_young_modulus / kgf_cm2, r.peak_stress_ratio, r.strain_at_peak,
                       r.rms_vs_mindlin_deresiewicz, r.shear_stage.mean_stress_drift, r.shear_stage.lode_drift,
                       r.shear_stage.path_stress_error, r.shear_stage.inertial_number, parted);
  };
  for (const RunResult& r : s.runs) row(r, 0.0);
  for (std::size_t k = 0; k < s.free_runs.size(); ++k) row(s.free_runs[k], s.parting_strain[k]);
  io::write_file_atomically(dir / "comparison.csv", csv, "write the comparison table");

  io::write_json(dir / "summary.json", study_summary(s));

  // report.md: the findings in words, with the numbers.
  const RunResult& md = s.runs.front();
  auto find = [&](const std::string& name) -> const RunResult* {
    for (const RunResult& r : s.runs)
      if (r.name == name) return &r;
    return nullptr;
  };
  std::string t;
  t += fmt::format("# The paper's study ({} packing)\n\n", s.options.random_packing ? "random" : "FCC");
  t += fmt::format("E = {:.4g} Pa (5e5 kgf/cm2), nu = {}, d = {:.3g} m, friction angle {} deg, p = {:.6g} Pa (5 kgf/cm2), "
                   "Lode parameter {}, sheared to an axial strain of {}. ",
                   s.paper.young, s.paper.poisson, 2 * s.paper.radius, s.paper.friction_angle_deg, s.paper.mean_stress,
                   s.paper.lode, percent(s.options.final_strain));
  if (s.options.random_packing)
    t += fmt::format("Random packing of {} spheres (radii uniform in [0.8, 1.2] r, seed {}), coordination {:.3f}, solid "
                     "fraction {:.4f}; free kinematics.\n\n",
                     s.options.particles, s.options.seed, s.coordination, s.solid_fraction);
  else
    t += "FCC array, affine kinematics (the paper's simple model); free runs of a 2x2x2-cube array beside them.\n\n";
  t += fmt::format("## Calibration\nFor this packing eqs (1)-(8) give p_n = {:.4g} N and k_n = {:.4g} N/m ({:.4g} kgf/cm); "
                   "the paper's printed k_n = 142.2 kgf/cm comes from eq (7) counting 12 contacts per cell, which halves "
                   "the p_n a DEM run of the array carries.\n",
                   s.calibration.normal_force, s.calibration.normal_stiffness, s.calibration.normal_stiffness * 0.01 / 9.80665);
  t += fmt::format("Mean normal force in the isotropic state (Mindlin-Deresiewicz run): {:.5g} N.\n\n", md.mean_normal_force_isotropic);
  t += "## Results\n\n| run | peak q/p | strain at peak | d sigma_xx/d eps_xx (kgf/cm2) | E_sec at 0.01% (kgf/cm2) | RMS q/p vs M-D |\n"
       "|---|---|---|---|---|---|\n";
  for (const RunResult& r : s.runs)
    t += fmt::format("| {} | {:.4f} | {} | {:.4g} | {:.4g} | {:.4f} |\n", r.name, r.peak_stress_ratio, percent(r.strain_at_peak),
                     r.tangent_modulus_xx / kgf_cm2, r.secant_young_modulus / kgf_cm2, r.rms_vs_mindlin_deresiewicz);
  t += "\n## Findings\n";
  const RunResult* best_linear = nullptr;
  for (const RunResult& r : s.runs)
    if (r.law.name() == contact::LinearLaw::name &&
        (!best_linear || r.rms_vs_mindlin_deresiewicz < best_linear->rms_vs_mindlin_deresiewicz))
      best_linear = &r;
  if (best_linear)
    t += fmt::format("- Of the constant-stiffness linear runs, {} comes closest to Mindlin-Deresiewicz (RMS difference of q/p "
                     "{:.4f}).\n",
                     best_linear->name, best_linear->rms_vs_mindlin_deresiewicz);
  t += fmt::format("- A 1-D search over k_t/k_n (k_n calibrated) finds the best match at k_t/k_n = {:.3f} (RMS {:.4f}); the "
                   "paper reports 0.7.\n",
                   s.kt_over_kn_fit, s.rms_at_fit);
  if (const RunResult* h = find("hertz-kt0.7"))
    t += fmt::format("- Section 4's p_n-dependent law with k_t/k_n = 0.7 (hertz-kt0.7) differs from Mindlin-Deresiewicz by an RMS "
                     "{:.4f} in q/p, against {:.4f} for linear-kt0.7 and {:.4f} for the no-slip hertz-mindlin: {}.\n",
                     h->rms_vs_mindlin_deresiewicz, find("linear-kt0.7")->rms_vs_mindlin_deresiewicz,
                     find("hertz-mindlin")->rms_vs_mindlin_deresiewicz,
                     h->rms_vs_mindlin_deresiewicz < 0.01 * md.peak_stress_ratio
                         ? "within 1% of the peak q/p, so the paper's claim of almost the same deformation as Mindlin holds"
                         : fmt::format("{:.1f}% of the peak q/p", 100.0 * h->rms_vs_mindlin_deresiewicz / md.peak_stress_ratio));
  if (const RunResult* m = find("mindlin"))
    t += fmt::format("- Eq (5) alone (mindlin) differs from Mindlin-Deresiewicz by an RMS {:.2g} in q/p{}.\n", m->rms_vs_mindlin_deresiewicz,
                     m->rms_vs_mindlin_deresiewicz < 1e-6 ? ": no contact's tangential load reverses on this monotonic path, so "
                                                             "the unloading branches never come into play"
                                                           : "");
  t += fmt::format("- Assembly moduli (Mindlin-Deresiewicz): secant Young's modulus at 0.01% strain {:.3g} kgf/cm2, secant to "
                   "the peak (q_peak / strain at peak) {:.3g} kgf/cm2, tangent d sigma_xx / d eps_xx {:.3g} kgf/cm2. The paper "
                   "calls its modulus \"of the order of 10^3 kgf/cm2\"; the FCC array's analytic small-strain C11 for these "
                   "contacts is sqrt2 (k_n + k_t) / d.\n",
                   md.secant_young_modulus / kgf_cm2,
                   md.strain_at_peak > 0 ? md.peak_stress_ratio * s.paper.mean_stress / md.strain_at_peak / kgf_cm2 : 0.0,
                   md.tangent_modulus_xx / kgf_cm2);
  double p_drift = 0.0, lode_drift = 0.0, path_error = 0.0, inertial = 0.0;
  for (const RunResult& r : s.runs) {
    p_drift = std::max(p_drift, r.shear_stage.mean_stress_drift);
    lode_drift = std::max(lode_drift, r.shear_stage.lode_drift);
    path_error = std::max(path_error, r.shear_stage.path_stress_error);
    inertial = std::max(inertial, r.shear_stage.inertial_number);
  }
  t += fmt::format("- Control: during shear p stayed within {} of its target, sigma_yy and sigma_zz within {} of p of the "
                   "values the Lode parameter asks for, and the Lode parameter within {:.4f} of -0.5 (where q > 0.05 p)",
                   percent(p_drift), percent(path_error), lode_drift);
  t += s.options.random_packing ? fmt::format("; inertial number {:.2g}.\n", inertial) : " (affine runs: no inertia).\n";
  if (!s.free_runs.empty()) {
    t += "- Free runs of the FCC array (2x2x2 cubes) stay on the affine path until contacts slide, then part from it. "
         "Axial strain where a particle first departs from the affine motion by more than 1e-6 d / where the first "
         "contact slides:";
    for (std::size_t k = 0; k < s.free_runs.size(); ++k)
      t += fmt::format(" {} {} / {};", s.free_runs[k].name, s.parting_strain[k] < 0 ? "never" : percent(s.parting_strain[k]),
                       s.first_sliding_strain[k] < 0 ? "never" : percent(s.first_sliding_strain[k]));
    t += " Beyond that point a free perfect lattice follows round-off, not physics; the affine runs are the study's "
         "reference.\n";
  }
  t += fmt::format("\nWall time {:.1f} s. Files: runs/*.csv (granite run history columns), comparison.csv, summary.json, "
                   "comparison.png.\n",
                   s.wall_seconds);
  io::write_file_atomically(dir / "report.md", t, "write the report");
}

}  // namespace granite::study
