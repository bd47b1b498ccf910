#pragma once
// The seed paper's section-3 study, end to end: an FCC array (or a random polydisperse packing)
// isotropically compressed to p = 5 kgf/cm2, then sheared along x at constant p and Lode
// parameter mu_sigma = -0.5, once per contact law: mindlin-deresiewicz, mindlin, hertz-mindlin,
// linear springs with k_n from the calibration (eqs 1-8) and k_t/k_n in {0.5, 0.7, 0.889, 1},
// linear with the paper's printed k_n = 142.2 kgf/cm, and the section-4 law hertz-kt0.7. For the
// FCC array the runs use affine kinematics (the paper's "simple model") and, beside them, free
// runs; the study reports where the two part.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "granite/contact/calibration.hpp"
#include "granite/engine/runner.hpp"
#include "granite/packing/random.hpp"

namespace granite::study {

struct PaperStudyOptions {
  bool random_packing = false;     // false: FCC
  std::size_t particles = 2000;    // random packing size
  std::uint64_t seed = 1;          // random packing seed
  double final_strain = 0.005;     // axial (x) strain at the end of shear
  bool free_runs = true;           // FCC: also run the free (non-affine) array
  double inertial_number = 1e-4;   // of the free runs' axial strain rate
  // mu_r of an epsd rolling resistance on every run (contact/rolling_resistance.hpp); 0: none.
  // Affine runs do not rotate their spheres, so it acts in the free runs only.
  double rolling_friction = 0.0;
};

// The paper's data (section 3), SI.
struct PaperConstants {
  double young = 5e5 * 9.80665e4;       // 5e5 kgf/cm2
  double poisson = 0.2;
  double density = 2650.0;              // kg/m3 (not given; quasi-static results do not depend on it)
  double friction_angle_deg = 25.0;
  double radius = 1e-4;                 // d = 2e-2 cm
  double mean_stress = 5.0 * 9.80665e4; // 5 kgf/cm2
  double lode = -0.5;
  double printed_normal_stiffness = 142.2 * 9.80665 / 0.01;  // 1.422e2 kgf/cm
};

struct CurvePoint {
  double strain = 0.0;         // axial strain eps_xx, compression positive
  double stress_ratio = 0.0;   // q / p
  double volumetric = 0.0;     // 1 - V/V0 (compression positive), from the start of shear
  double p = 0.0, lode = 0.0;
  double sigma_xx = 0.0, q = 0.0;  // Pa
  double fluctuation = 0.0;        // m, max departure of a particle from the affine motion
  double sliding_fraction = 0.0;
};

struct RunResult {
  std::string name;
  engine::LawSetup law;
  bool affine = true;
  std::vector<CurvePoint> shear;
  std::vector<std::pair<std::string, measure::Measurement>> history;
  double mean_normal_force_isotropic = 0.0;  // N
  double tangent_modulus_xx = 0.0;           // d sigma_xx / d eps_xx at the start of shear, Pa
  double secant_young_modulus = 0.0;         // q / eps_xx at eps_xx = 1e-4, Pa
  double peak_stress_ratio = 0.0, strain_at_peak = 0.0;
  double rms_vs_mindlin_deresiewicz = 0.0;
  engine::StageReport isotropic, shear_stage;
  std::int64_t particles = 0;
  double wall_seconds = 0.0;
};

struct StudyResult {
  PaperConstants paper;
  PaperStudyOptions options;
  contact::Calibration calibration;   // for the packing the study runs on
  double coordination = 12.0, solid_fraction = 0.0;  // of that packing in its isotropic state
  std::vector<RunResult> runs;        // affine for FCC, free for a random packing
  std::vector<RunResult> free_runs;   // FCC only
  // Per free run: the axial strain at which a particle first departs from the affine motion by
  // more than 1e-6 d (-1: never), and where the run's first contact slides.
  std::vector<double> parting_strain;
  std::vector<double> first_sliding_strain;
  double kt_over_kn_fit = 0.0, rms_at_fit = 0.0;
  std::vector<std::pair<double, double>> fit_trials;  // (k_t/k_n, rms) the search evaluated
  double wall_seconds = 0.0;
};

// The paper's rock as a material; the laws the studies run.
contact::Material rock(const PaperConstants& c);
engine::LawSetup linear(double normal_stiffness, double kt_over_kn);
engine::LawSetup hertz_law(const std::string& name, double kt_over_kn = 0.0);
// The studies' isotropic compression to the paper's p: affine (servo relaxation 2 steps, to 1e-7
// of p) or free (10 steps, rates capped at 10 x `rate`, to 1e-4 of p and an unbalanced force of 1e-4).
engine::StageSetup isotropic_stage(const PaperConstants& c, bool affine, double rate);
// The studies' random packing: radii uniform in [0.8, 1.2] x the paper's, packing friction 0.1,
// packed to the paper's p; and the calibration input from its coordination and solid fraction.
packing::RandomPacking paper_random_packing(const PaperConstants& c, std::size_t count, std::uint64_t seed);
contact::CalibrationInput random_packing_calibration_input(const PaperConstants& c, const packing::RandomPacking& packing);
// The overlap at which an FCC array of this law carries the paper's mean stress.
double fcc_isotropic_overlap(const PaperConstants& c, const engine::LawSetup& law);

using Progress = std::function<void(const std::string&)>;
StudyResult run_paper_study(const PaperStudyOptions& options, const Progress& progress);

// RMS difference of q/p between two shear curves over [0, up_to] of axial strain.
double rms_difference(const std::vector<CurvePoint>& a, const std::vector<CurvePoint>& b, double up_to);

}  // namespace granite::study
