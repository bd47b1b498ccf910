// What `granite study cyclic` writes: summary.json, cycles.csv, loops/<law>_<amplitude>.csv and
// report.md (the plots come from scripts/plot_cyclic.py, which reads these).
#include <fmt/format.h>

#include <cmath>
#include <string>

#include "granite/contact/laws.hpp"
#include "granite/io/cycles_csv.hpp"
#include "granite/io/files.hpp"
#include "granite/io/summary.hpp"
#include "granite/study/cyclic_study.hpp"

namespace granite::study {

namespace {

nlohmann::json optional_json(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

std::string amplitude_label(double a) { return fmt::format("{:.0e}", a); }

// The first amplitude whose reported h exceeds `threshold`, or none.
std::optional<double> first_amplitude_above(const CyclicRun& r, double threshold) {
  for (const CyclicAmplitude& a : r.amplitudes)
    if (a.reported().damping_ratio > threshold) return a.amplitude;
  return std::nullopt;
}

// A Markdown table's head: the law, then one column per amplitude.
std::string table_head(const std::vector<double>& amplitudes) {
  std::string head = "| law |", rule = "|---|";
  for (const double a : amplitudes) head += fmt::format(" {:.0e} |", a), rule += "---|";
  return head + "\n" + rule + "\n";
}

std::string report(const CyclicStudyResult& s) {
  const CyclicStudyOptions& o = s.options;
  const CyclicRun& md = s.runs.front();
  std::string r = "# Cyclic triaxial study: modulus degradation and damping of each contact law\n\n";
  r += fmt::format(
      "The paper's rock (E = 5e5 kgf/cm2, nu = 0.2, d = 2e-2 cm, friction angle 25 deg) on {}, consolidated isotropically to "
      "p = 5 kgf/cm2. From that state, for each law and each amplitude eps_a, {} strain-controlled cycles of the axial strain "
      "between -eps_a and +eps_a at constant lateral stress; the last cycle is reported. E_eq = (q_max - q_min) / "
      "(eps_max - eps_min), h = Delta W / (4 pi W) with Delta W the work on the sample over the cycle and W = E_eq eps_a^2 / 2. "
      "The linear laws take k_n = {:.4g} N/m from the calibration (eqs 6-8); linear-fit takes k_t/k_n = {:.3f}, the value "
      "that best matches Mindlin-Deresiewicz in monotonic shear (`granite study paper`).\n\n",
      o.random_packing ? fmt::format("a random polydisperse packing of {} spheres (free particles, coordination {:.2f})",
                                     o.particles, s.coordination)
                       : "the FCC array (affine kinematics, the paper's simple model)",
      o.cycles, s.calibration.normal_stiffness, s.kt_over_kn_fit);
  r += "## Findings\n\n";
  const CyclicAmplitude& smallest = md.amplitudes.front();
  r += fmt::format(
      "- Mindlin-Deresiewicz dissipates from the smallest amplitude: h = {:.3g} at eps_a = {:.0e}, growing in proportion to the "
      "amplitude while E/E_0 stays near 1 (Masing loops: the dissipation of a microslip annulus grows as the cube of the "
      "tangential force amplitude, the stored energy as its square). E/E_0 = {:.3f} and h = {:.3f} at eps_a = {:.0e}.\n",
      smallest.reported().damping_ratio, smallest.amplitude, md.amplitudes.back().reported().modulus / md.E_0,
      md.amplitudes.back().reported().damping_ratio, md.amplitudes.back().amplitude);
  for (const CyclicRun& run : s.runs) {
    const std::optional<double> onset = first_amplitude_above(run, 1e-3), strong = first_amplitude_above(run, 0.01);
    r += fmt::format("- {}: h exceeds 0.1% {}{}; E_0 = {:.4g} Pa (measured at {:.0e}: {:.4g} Pa); E/E_0 = 0.5 {}.\n", run.name,
                     onset ? fmt::format("from eps_a = {:.0e}", *onset) : std::string("at no amplitude tested"),
                     strong ? fmt::format(" and 1% from {:.0e}", *strong) : std::string(""), run.E_0, smallest.amplitude,
                     run.E_0_measured,
                     run.strain_at_half ? fmt::format("at eps_r = {:.3g}", *run.strain_at_half) : "is not reached");
  }
  r += "\nDamping ratio h against Mindlin-Deresiewicz's, amplitude by amplitude:\n\n" + table_head(o.amplitudes);
  for (const CyclicRun& run : s.runs) {
    r += "| " + run.name + " |";
    for (std::size_t k = 0; k < run.amplitudes.size(); ++k)
      r += fmt::format(" {:.3g} ({:+.3g}) |", run.amplitudes[k].reported().damping_ratio,
                       run.amplitudes[k].reported().damping_ratio - md.amplitudes[k].reported().damping_ratio);
    r += "\n";
  }
  r += "\n(in brackets: h minus Mindlin-Deresiewicz's h)\n\nE_eq / E_0:\n\n" + table_head(o.amplitudes);
  for (const CyclicRun& run : s.runs) {
    r += "| " + run.name + " |";
    for (const CyclicAmplitude& a : run.amplitudes) r += fmt::format(" {:.4f} |", a.reported().modulus / run.E_0);
    r += "\n";
  }
  r += fmt::format(
      "\n## Hardin-Drnevich fit to Mindlin-Deresiewicz\n\nE/E_0 = 1 / (1 + eps_a / eps_r) with eps_r = {:.4g} (RMS residual "
      "{:.3g}); h = h_max (1 - E/E_0) with h_max = {:.4g} (RMS residual {:.3g}). Hardin & Drnevich (1972) give h_max of "
      "0.2 to 0.3 for sands; a regular array of spheres sliding at its contacts gives the value above.\n",
      s.fit.reference_strain, s.fit.rms_modulus, s.fit.max_damping, s.fit.rms_damping);
  if (!s.half_speed.empty()) {
    r += "\n## Quasi-static check\n\nThe largest amplitude rerun at half the strain rate:\n\n";
    for (const HalfSpeedCheck& h : s.half_speed)
      r += fmt::format("- {}: E_eq {:.4g} Pa against {:.4g} Pa ({:+.2f}%), h {:.4f} against {:.4f} ({:+.2f}%).\n", h.law,
                       h.modulus_half, h.modulus, 100.0 * (h.modulus_half / h.modulus - 1.0), h.damping_half, h.damping,
                       100.0 * (h.damping_half / h.damping - 1.0));
  }
  r += fmt::format("\nWall time {:.1f} s.\n", s.wall_seconds);
  return r;
}

}  // namespace

nlohmann::json cyclic_study_summary(const CyclicStudyResult& s) {
  nlohmann::json runs = nlohmann::json::object();
  for (const CyclicRun& run : s.runs) {
    nlohmann::json amplitudes = nlohmann::json::array(), modulus = amplitudes, ratio = amplitudes, damping = amplitudes,
                   loop = amplitudes, inertial = amplitudes, cycles = amplitudes;
    for (const CyclicAmplitude& a : run.amplitudes) {
      amplitudes.push_back(a.amplitude);
      modulus.push_back(a.reported().modulus);
      ratio.push_back(a.reported().modulus / run.E_0);
      damping.push_back(a.reported().damping_ratio);
      loop.push_back(a.reported().loop_energy);
      inertial.push_back(a.inertial_number);
      nlohmann::json each = nlohmann::json::array();
      for (const control::CycleResult& c : a.cycles) each.push_back(io::cycle_json(c));
      cycles.push_back(each);
    }
    runs[run.name] = {{"law", io::law_json(run.law)},
                      {"E_0", run.E_0},
                      {"E_0_measured", run.E_0_measured},
                      {"eps_r", optional_json(run.strain_at_half)},
                      {"amplitudes", amplitudes},
                      {"E_eq", modulus},
                      {"E_ratio", ratio},
                      {"h", damping},
                      {"loop_energy", loop},
                      {"inertial_number", inertial},
                      {"mean_normal_force_isotropic", run.mean_normal_force},
                      {"cycles", cycles},
                      {"wall_time", run.wall_seconds}};
  }
  nlohmann::json half = nlohmann::json::array();
  for (const HalfSpeedCheck& h : s.half_speed)
    half.push_back({{"law", h.law},
                    {"amplitude", h.amplitude},
                    {"E_eq", h.modulus},
                    {"E_eq_half_speed", h.modulus_half},
                    {"h", h.damping},
                    {"h_half_speed", h.damping_half}});
  return {{"study", "cyclic"},
          {"version", GRANITE_VERSION},
          {"units", "SI; stress and strain compression positive; E in Pa, loop energies in J/m3"},
          {"packing", s.options.random_packing ? "random" : "fcc"},
          {"kinematics", s.options.random_packing ? "free" : "affine"},
          {"particles", s.options.random_packing ? s.options.particles : 4},
          {"cycles_per_amplitude", s.options.cycles},
          {"rolling_friction", s.options.rolling_friction},
          {"coordination", s.coordination},
          {"solid_fraction", s.solid_fraction},
          {"normal_stiffness_calibrated", s.calibration.normal_stiffness},
          {"kt_over_kn_fit", s.kt_over_kn_fit},
          {"hardin_drnevich",
           {{"law", "mindlin-deresiewicz"},
            {"eps_r", s.fit.reference_strain},
            {"h_max", s.fit.max_damping},
            {"rms_E_ratio", s.fit.rms_modulus},
            {"rms_h", s.fit.rms_damping}}},
          {"half_speed_check", half},
          {"runs", runs},
          {"wall_time", s.wall_seconds}};
}

void write_cyclic_study_outputs(const CyclicStudyResult& s, const std::filesystem::path& dir) {
  io::write_json(dir / "summary.json", cyclic_study_summary(s));
  std::string table = "law,amplitude,E_0_Pa,E_ratio," + io::cycle_csv_header() + "\n";
  for (const CyclicRun& run : s.runs)
    for (const CyclicAmplitude& a : run.amplitudes)
      for (const control::CycleResult& c : a.cycles)
        table += fmt::format("{},{:.6g},{:.10g},{:.10g},{}\n", run.name, a.amplitude, run.E_0, c.modulus / run.E_0,
                             io::cycle_csv_values(c));
  io::write_file_atomically(dir / "cycles.csv", table, "write the cycles table");
  io::create_output_directories(dir / "loops");
  for (const CyclicRun& run : s.runs)
    for (const CyclicAmplitude& a : run.amplitudes) {
      std::string loop = "strain,q_Pa\n";
      for (const LoopPoint& p : a.loop) loop += fmt::format("{:.10g},{:.10g}\n", p.strain, p.stress);
      io::write_file_atomically(dir / "loops" / fmt::format("{}_{}.csv", run.name, amplitude_label(a.amplitude)), loop,
                                "write a loop");
    }
  io::write_file_atomically(dir / "report.md", report(s), "write the report");
}

}  // namespace granite::study
