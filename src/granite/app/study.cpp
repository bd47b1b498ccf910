// `granite study paper [--out DIR] [--packing fcc|random] [--particles N]`: the paper's
// section-3 study end to end (src/granite/study/), then comparison.png through
// scripts/plot_study.py (installed to share/granite; plotting.hpp finds it and a Python with matplotlib).
// `granite study impacts [--out DIR]`: the eight Chung & Ooi impact benchmarks with every law
// (study/chung_ooi.hpp), then test1.png ... test8.png through scripts/plot_impacts.py.
#include <fmt/format.h>

#include <memory>

#include "granite/app/commands.hpp"
#include "granite/app/plotting.hpp"
#include "granite/core/memory.hpp"
#include "granite/io/output_directory.hpp"
#include "granite/study/chung_ooi.hpp"
#include "granite/study/study_outputs.hpp"

namespace granite::app {

namespace {

struct StudyOptions {
  std::string which;
  std::string out;  // default results/paper-study or results/impacts
  std::string packing = "fcc";
  std::size_t particles = 2000;
  std::uint64_t seed = 1;
  double final_strain = 0.005;
  bool free_runs = true;
  bool force = false;
};

void run_impact_study(const StudyOptions& o) {
  const std::string out = o.out.empty() ? "results/impacts" : o.out;
  for (const std::string& kept : io::prepare_output_directory(out, io::OutputKind::study, o.force))
    fmt::print(stderr, "granite: warning: {}: kept {}, which an earlier study did not write\n", out, kept);
  const study::ImpactStudyResult result = study::run_impact_study([](const std::string& law) { fmt::print(stderr, "study: {}\n", law); });
  study::write_impact_outputs(result, out);
  plot("plot_impacts.py", {out}, "test1.png ... test8.png");
  fmt::print("impact study: the 8 Chung & Ooi tests with {} laws, {} impacts in {:.1f} s; results in {}\n",
             study::impact_study_laws.size(), result.records.size(), result.wall_seconds, out);
}

void run_study(const StudyOptions& given) {
  if (given.which == "impacts") return run_impact_study(given);
  if (given.which != "paper") throw InputError(fmt::format("study: unknown study '{}'; available: paper, impacts", given.which));
  StudyOptions o = given;
  if (o.out.empty()) o.out = "results/paper-study";
  if (o.packing != "fcc" && o.packing != "random")
    throw InputError(fmt::format("--packing {}: expected fcc or random", o.packing));
  if (o.particles < 50) throw InputError("--particles: expected at least 50");
  const std::uint64_t fits = physical_memory_bytes() / peak_bytes_per_sphere;
  if (o.particles > fits)
    throw InputError(fmt::format("--particles {}: more than this machine's memory holds (about {} spheres at {} bytes each)",
                                 o.particles, fits, peak_bytes_per_sphere));
  if (!(o.final_strain > 0.0 && o.final_strain < 0.2)) throw InputError("--strain: expected an axial strain in (0, 0.2)");
  for (const std::string& kept : io::prepare_output_directory(o.out, io::OutputKind::study, o.force))
    fmt::print(stderr, "granite: warning: {}: kept {}, which an earlier study did not write\n", o.out, kept);
  study::PaperStudyOptions options;
  options.random_packing = o.packing == "random";
  options.particles = o.particles;
  options.seed = o.seed;
  options.final_strain = o.final_strain;
  options.free_runs = o.free_runs;
  const study::StudyResult result =
      study::run_paper_study(options, [](const std::string& what) { fmt::print(stderr, "study: {}\n", what); });
  study::write_study_outputs(result, o.out);
  plot("plot_study.py", {o.out, fmt::format("{}", options.random_packing ? 100.0 * o.final_strain / 2.0 : 0.15)}, "comparison.png");
  fmt::print("paper study ({}): {} runs in {:.1f} s; k_t/k_n fit {:.3f}; results in {}\n", o.packing,
             result.runs.size() + result.free_runs.size(), result.wall_seconds, result.kt_over_kn_fit, o.out);
}

}  // namespace

void add_study_command(CLI::App& app) {
  auto o = std::make_shared<StudyOptions>();
  CLI::App* study = app.add_subcommand("study", "Run a built-in study: `paper`, the seed paper's section-3 comparison of contact "
                                                "laws; `impacts`, the eight Chung & Ooi impact benchmarks");
  study->add_option("which", o->which, "the study: paper or impacts")->required();
  study->add_option("--out", o->out, "output directory (default results/paper-study, results/impacts)");
  study->add_option("--packing", o->packing, "fcc (default; affine runs plus free runs) or random (free runs)");
  study->add_option("--particles", o->particles, "spheres in the random packing (default 2000)");
  study->add_option("--seed", o->seed, "seed of the random packing (default 1)");
  study->add_option("--strain", o->final_strain, "axial strain at the end of shear (default 0.005)");
  study->add_flag("!--no-free", o->free_runs, "FCC: skip the free runs beside the affine ones");
  study->add_flag("--force", o->force, "replace an earlier Granite study's files in the output directory (only its own)");
  study->callback([o] { run_study(*o); });
}

}  // namespace granite::app
