// `granite study paper [--out DIR] [--packing fcc|random] [--particles N]`: the paper's
// section-3 study end to end (src/granite/study/), then comparison.png through
// scripts/plot_study.py (installed to share/granite; plotting.hpp finds it and a Python with matplotlib).
// `granite study cyclic [--packing fcc|random] [--particles N] [--out DIR]`: modulus degradation
// and damping of every law from cyclic triaxial tests (study/cyclic_study.hpp), then
// degradation.png and loops.png through scripts/plot_cyclic.py.
// `granite study impacts [--out DIR]`: the eight Chung & Ooi impact benchmarks with every law
// (study/chung_ooi.hpp), then test1.png ... test8.png through scripts/plot_impacts.py.
#include <fmt/format.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <vector>

#include "granite/app/commands.hpp"
#include "granite/app/plotting.hpp"
#include "granite/core/memory.hpp"
#include "granite/io/output_directory.hpp"
#include "granite/study/chung_ooi.hpp"
#include "granite/study/cyclic_study.hpp"
#include "granite/study/study_outputs.hpp"

namespace granite::app {

namespace {

using StudyOptions = StudyRequest;

// Checked before the output directory is made.
double rolling_friction_of(const StudyOptions& o) {
  if (!(o.rolling_friction >= 0.0 && o.rolling_friction <= 1.0))
    throw InputError(fmt::format("--rolling-friction {}: expected a coefficient mu_r in [0, 1]", o.rolling_friction));
  return o.rolling_friction;
}

// Refuses a directory that is not a study's own; says what it keeps that an earlier study did not write.
void prepare_study_directory(const std::string& out, bool force) {
  for (const std::string& kept : io::prepare_output_directory(out, io::OutputKind::study, force))
    fmt::print(stderr, "granite: warning: {}: kept {}, which an earlier study did not write\n", out, kept);
}

void run_impact_study(const StudyOptions& o) {
  const std::string out = o.out.empty() ? "results/impacts" : o.out;
  prepare_study_directory(out, o.force);
  const study::ImpactStudyResult result = study::run_impact_study([](const std::string& law) { fmt::print(stderr, "study: {}\n", law); });
  study::write_impact_outputs(result, out);
  plot("plot_impacts.py", {out}, "test1.png ... test8.png");
  fmt::print("impact study: the 8 Chung & Ooi tests with {} laws, {} impacts in {:.1f} s; results in {}\n",
             study::impact_study_laws.size(), result.records.size(), result.wall_seconds, out);
}

void check_particles(const StudyOptions& o) {
  if (o.packing != "fcc" && o.packing != "random")
    throw InputError(fmt::format("--packing {}: expected fcc or random", o.packing));
  if (o.particles < 50) throw InputError("--particles: expected at least 50");
  const std::uint64_t fits = physical_memory_bytes() / peak_bytes_per_sphere;
  if (o.particles > fits)
    throw InputError(fmt::format("--particles {}: more than this machine's memory holds (about {} spheres at {} bytes each)",
                                 o.particles, fits, peak_bytes_per_sphere));
}

// The study's progress lines, on stderr for the command; none for the Python module.
std::function<void(const std::string&)> progress_of(const StudyOptions& o) {
  if (!o.command) return [](const std::string&) {};
  return [](const std::string& what) { fmt::print(stderr, "study: {}\n", what); };
}

nlohmann::json run_cyclic_study(const StudyOptions& given) {
  StudyOptions o = given;
  if (o.out.empty() && o.command) o.out = "results/cyclic-study";
  if (o.particles == 0) o.particles = 1000;
  check_particles(o);
  study::CyclicStudyOptions options;
  options.random_packing = o.packing == "random";
  options.particles = o.particles;
  options.seed = o.seed;
  if (!o.amplitudes.empty()) options.amplitudes = o.amplitudes;
  options.rolling_friction = rolling_friction_of(o);
  if (!std::is_sorted(options.amplitudes.begin(), options.amplitudes.end()) ||
      !(options.amplitudes.front() > 0.0 && options.amplitudes.back() < 0.05))
    throw InputError("--amplitudes: expected increasing strain amplitudes in (0, 0.05)");
  if (!o.out.empty()) prepare_study_directory(o.out, o.force);
  const study::CyclicStudyResult result = study::run_cyclic_study(options, progress_of(o));
  if (!o.out.empty()) study::write_cyclic_study_outputs(result, o.out);
  if (!o.command) return study::cyclic_study_summary(result);
  plot("plot_cyclic.py", {o.out}, "degradation.png and loops.png");
  const study::CyclicRun& md = result.runs.front();
  fmt::print("cyclic study ({}): {} laws x {} amplitudes in {:.1f} s; mindlin-deresiewicz h = {:.3g} at {:.0e}, E/E_0 = 0.5 at "
             "{}; results in {}\n",
             o.packing, result.runs.size(), options.amplitudes.size(), result.wall_seconds,
             md.amplitudes.front().reported().damping_ratio, md.amplitudes.front().amplitude,
             md.strain_at_half ? fmt::format("{:.3g}", *md.strain_at_half) : std::string("no amplitude tested"), o.out);
  return study::cyclic_study_summary(result);
}

nlohmann::json run_paper_study(const StudyOptions& given) {
  StudyOptions o = given;
  if (o.out.empty() && o.command) o.out = "results/paper-study";
  if (o.particles == 0) o.particles = 2000;
  check_particles(o);
  if (!(o.final_strain > 0.0 && o.final_strain < 0.2)) throw InputError("--strain: expected an axial strain in (0, 0.2)");
  const double rolling_friction = rolling_friction_of(o);
  if (!o.out.empty()) prepare_study_directory(o.out, o.force);
  study::PaperStudyOptions options;
  options.random_packing = o.packing == "random";
  options.particles = o.particles;
  options.seed = o.seed;
  options.final_strain = o.final_strain;
  options.free_runs = o.free_runs;
  options.rolling_friction = rolling_friction;
  const study::StudyResult result = study::run_paper_study(options, progress_of(o));
  if (!o.out.empty()) study::write_study_outputs(result, o.out);
  if (!o.command) return study::study_summary(result);
  plot("plot_study.py", {o.out, fmt::format("{}", options.random_packing ? 100.0 * o.final_strain / 2.0 : 0.15)}, "comparison.png");
  fmt::print("paper study ({}): {} runs in {:.1f} s; k_t/k_n fit {:.3f}; results in {}\n", o.packing,
             result.runs.size() + result.free_runs.size(), result.wall_seconds, result.kt_over_kn_fit, o.out);
  return study::study_summary(result);
}

}  // namespace

nlohmann::json run_study(const StudyRequest& request) {
  if (request.which == "impacts") {
    if (!request.command) throw InputError("study: 'impacts' runs from the command line only (granite study impacts)");
    run_impact_study(request);
    return nlohmann::json::object();
  }
  if (request.which == "cyclic") return run_cyclic_study(request);
  if (request.which != "paper") throw InputError(fmt::format("study: unknown study '{}'; available: paper, cyclic, impacts", request.which));
  return run_paper_study(request);
}

void add_study_command(CLI::App& app) {
  auto o = std::make_shared<StudyOptions>();
  CLI::App* study = app.add_subcommand("study", "Run a built-in study: `paper`, the seed paper's section-3 comparison of contact "
                                                "laws; `cyclic`, modulus degradation and damping of every law from cyclic "
                                                "triaxial tests; `impacts`, the eight Chung & Ooi impact benchmarks");
  study->add_option("which", o->which, "the study: paper, cyclic or impacts")->required();
  study->add_option("--out", o->out, "output directory (default results/paper-study, results/cyclic-study, results/impacts)");
  study->add_option("--packing", o->packing,
                    "fcc (default; paper: affine runs plus free runs, cyclic: affine runs) or random (free runs)");
  study->add_option("--particles", o->particles, "spheres in the random packing (default 2000; cyclic: 1000)");
  study->add_option("--seed", o->seed, "seed of the random packing (default 1)");
  study->add_option("--strain", o->final_strain, "axial strain at the end of shear (default 0.005)");
  study->add_flag("!--no-free", o->free_runs, "FCC: skip the free runs beside the affine ones");
  study->add_option("--amplitudes", o->amplitudes,
                    "cyclic: the axial strain amplitudes, increasing (default 1e-6 3e-6 1e-5 3e-5 1e-4 3e-4 1e-3; add 3e-3 "
                    "for the large-strain end)");
  study->add_option("--rolling-friction", o->rolling_friction,
                    "paper, cyclic: mu_r of an epsd rolling resistance on every run (default 0: none; acts on free runs only)");
  study->add_flag("--force", o->force, "replace an earlier Granite study's files in the output directory (only its own)");
  study->callback([o] { run_study(*o); });
}

}  // namespace granite::app
