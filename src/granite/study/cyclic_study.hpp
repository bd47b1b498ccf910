#pragma once
// `granite study cyclic`: the modulus-degradation and damping curves of each contact law, from
// strain-controlled cyclic triaxial tests (control/cyclic.hpp) on the paper's material and state
// (E = 5e5 kgf/cm2, nu = 0.2, d = 2e-2 cm, friction angle 25 deg, isotropic p = 5 kgf/cm2): for
// each law, from the same isotropic state, 3 cycles at each single amplitude eps_a = 1e-6 ...
// 1e-3 at constant lateral stress; the last cycle is reported. The FCC array runs affine (the
// paper's "simple model"), a random polydisperse packing free. The Mindlin-Deresiewicz curve gets
// a Hardin-Drnevich fit, E/E_0 = 1 / (1 + eps_a / eps_r), h = h_max (1 - E/E_0) (Hardin &
// Drnevich 1972).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "granite/control/cyclic.hpp"
#include "granite/study/paper_study.hpp"

namespace granite::study {

struct CyclicStudyOptions {
  bool random_packing = false;   // false: FCC, affine
  std::size_t particles = 1000;  // random packing size
  std::uint64_t seed = 1;
  std::vector<double> amplitudes{1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3};
  std::int64_t cycles = 3;
  double inertial_number = 1e-4;        // random: the drive's at most
  std::int64_t steps_per_cycle = 8000;  // FCC: exactly; random: at least
  bool half_speed_check = true;         // random: rerun the largest amplitude at half the rate
  // mu_r of an epsd rolling resistance on every run (contact/rolling_resistance.hpp); 0: none.
  // The affine FCC runs do not rotate their spheres, so it acts on a random packing only.
  double rolling_friction = 0.0;
  // The linear-fit law's k_t/k_n; absent: fitted as `study paper` does on the affine FCC array.
  std::optional<double> kt_over_kn_fit;
};

// A point of a reported loop: the driven strain and q, Pa.
struct LoopPoint {
  double strain = 0.0, stress = 0.0;
};

struct CyclicAmplitude {
  double amplitude = 0.0;
  std::vector<control::CycleResult> cycles;  // every cycle; the last is reported
  std::vector<LoopPoint> loop;               // the last cycle's history rows
  double inertial_number = 0.0;              // of the drive (0 for affine runs)
  std::int64_t steps = 0;
  const control::CycleResult& reported() const { return cycles.back(); }
};

struct CyclicRun {
  std::string name;
  engine::LawSetup law;
  double E_0 = 0.0;           // small-strain modulus, Pa: analytic for FCC, the smallest amplitude's E_eq for a random packing
  double E_0_measured = 0.0;  // E_eq at the smallest amplitude
  std::optional<double> strain_at_half;  // eps_r: where E_eq / E_0 = 0.5 (log interpolation); none if never
  double mean_normal_force = 0.0;        // N, at the isotropic state
  std::vector<CyclicAmplitude> amplitudes;
  double wall_seconds = 0.0;
};

struct HardinDrnevich {
  double reference_strain = 0.0;                // eps_r of E/E_0 = 1 / (1 + eps_a / eps_r)
  double max_damping = 0.0;                     // h_max of h = h_max (1 - E/E_0)
  double rms_modulus = 0.0, rms_damping = 0.0;  // RMS residuals of the two fits
};

struct HalfSpeedCheck {
  std::string law;
  double amplitude = 0.0;
  double modulus = 0.0, modulus_half = 0.0, damping = 0.0, damping_half = 0.0;
};

struct CyclicStudyResult {
  PaperConstants paper;
  CyclicStudyOptions options;
  contact::Calibration calibration;
  double kt_over_kn_fit = 0.0;
  double coordination = 12.0, solid_fraction = 0.0;
  std::vector<CyclicRun> runs;  // mindlin-deresiewicz first
  HardinDrnevich fit;           // to the mindlin-deresiewicz curve
  std::vector<HalfSpeedCheck> half_speed;
  double wall_seconds = 0.0;
};

CyclicStudyResult run_cyclic_study(const CyclicStudyOptions& options, const Progress& progress);
// One law's curve on the affine FCC array (the study's FCC run).
CyclicRun run_fcc_cyclic(const std::string& name, const engine::LawSetup& law, const CyclicStudyOptions& options);
// summary.json, cycles.csv, loops/<law>_<amplitude>.csv (the reported cycle's e, q) and report.md.
nlohmann::json cyclic_study_summary(const CyclicStudyResult& result);
void write_cyclic_study_outputs(const CyclicStudyResult& result, const std::filesystem::path& dir);

// E along a cube axis of an FCC array of equal spheres at constant lateral stress, with contact
// stiffnesses k_n, k_t and centre distance l (24 contacts per cube of edge sqrt2 l):
// C11 = 2 (k_n + k_t) / a, C12 = (k_n - k_t) / a, E = (C11 - C12)(C11 + 2 C12) / (C11 + C12)
//   = 4 k_n (k_n + 3 k_t) / (a (3 k_n + k_t)),  a = sqrt2 l.
double fcc_young_modulus(double normal_stiffness, double tangential_stiffness, double distance);
HardinDrnevich fit_hardin_drnevich(const std::vector<double>& amplitudes, const std::vector<double>& modulus_ratio,
                                   const std::vector<double>& damping);
// Where a decreasing ratio first crosses 0.5, interpolated in log amplitude.
std::optional<double> strain_at_half(const std::vector<double>& amplitudes, const std::vector<double>& modulus_ratio);

}  // namespace granite::study
