// `granite run CASE.toml [--set KEY=VALUE ...] [--out DIR] [--force] [--resume DIR] [--checkpoint-every N]`:
// reads and checks the whole case file, then runs its stages and writes history.csv, particles.csv, walls.csv,
// VTK snapshots and summary.json to DIR, with checkpoints to continue a run that was stopped, and at
// the end state.bin, the final state another case may start from ([packing] kind = "file").
// Each --set replaces or adds a key of the case before it is checked (io/case_overrides.hpp); the
// overrides are written to summary.json and are part of the checkpoint's case fingerprint, so a
// --resume must give the same ones.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include "granite/app/commands.hpp"
#include "granite/app/progress_line.hpp"
#include "granite/engine/runner.hpp"
#include "granite/io/case_file.hpp"
#include "granite/io/checkpoint.hpp"
#include "granite/io/files.hpp"
#include "granite/io/output_directory.hpp"
#include "granite/io/run_files.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::app {

namespace {

// Said once in an MPI run, by rank 0 (every rank reads the same case and meets the same warnings).
void warn(const std::string& message) {
  if (parallel::ranks().root()) fmt::print(stderr, "granite: warning: {}\n", message);
}

// Runs `work` on rank 0 only (it touches the output directory); in an MPI run every rank then
// fails with what it threw.
template <class Work>
void on_root(Work&& work) {
  if (const std::string failure = parallel::on_root(work); !failure.empty()) throw InputError(failure);
}

extern "C" void request_interrupt(int) { engine::interrupt_requested = 1; }

struct RunOptions {
  std::string case_file;
  std::string out;
  std::string resume;
  bool force = false;
  std::int64_t checkpoint_every = -1;
  std::vector<std::string> sets;  // --set KEY=VALUE, in order
};

// Whether `dir` is the folder that holds `file` (false when either does not exist yet).
bool same_directory(const std::filesystem::path& dir, const std::filesystem::path& file) {
  std::error_code ec;
  return std::filesystem::equivalent(dir, file.parent_path().empty() ? "." : file.parent_path(), ec);
}

void run_case(const RunOptions& o) {
  // From here on SIGINT/SIGTERM stop the run cleanly, packing generation included.
  std::signal(SIGINT, request_interrupt);
  std::signal(SIGTERM, request_interrupt);
  const auto started = std::chrono::steady_clock::now();
  ProgressLine progress;
  engine::Setup setup;
  std::string case_bytes;
  io::CaseOverrides overrides;
  try {
    overrides = io::parse_overrides(o.sets);
    setup = io::read_case_file(o.case_file, overrides, true, [&progress](double fraction, std::int64_t step) {
      if (parallel::ranks().root()) progress.report("packing", fraction, step, 0);  // the spheres are not counted here: no rate
    });
    progress.end_line();
    for (const std::string& w : setup.warnings) warn(w);
    std::ifstream in(o.case_file, std::ios::binary);
    case_bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } catch (const io::CaseError& e) {
    throw InputError(e.what());
  }
  if (o.checkpoint_every >= 0) setup.output.checkpoint_interval = o.checkpoint_every;
  const std::uint64_t fingerprint = fnv1a(case_bytes + io::fingerprint_text(overrides));
  const bool resuming = !o.resume.empty();
  if (resuming && !o.out.empty() && o.out != o.resume) throw InputError("--resume DIR writes to DIR: leave out --out");
  const std::filesystem::path dir = resuming ? std::filesystem::path(o.resume)
                                    : o.out.empty() ? std::filesystem::path("results") / setup.name
                                                    : std::filesystem::path(o.out);
  engine::Simulation sim(std::move(setup), warn);  // takes only the particle list: the world holds it from here on
  if (const std::size_t ranks = static_cast<std::size_t>(parallel::ranks().size()); sim.blocks() < ranks)
    warn(fmt::format("{} spheres make {} block{} (one per 2,048 spheres): {} of the {} ranks have no work", sim.world().particles.size(),
                     sim.blocks(), sim.blocks() == 1 ? "" : "s", ranks - sim.blocks(), ranks));
  engine::RunState state;
  io::OutputState outputs;
  if (resuming) {
    try {
      std::tie(state, outputs) = io::load_run_checkpoint(io::read_checkpoint(dir / "checkpoint.bin", fingerprint), sim);
      io::verify_outputs(dir, outputs, !sim.world().tracked.empty(), !sim.world().walls.empty(), sim.world().cell.has_value());
    } catch (const CheckpointError& e) {
      throw InputError(fmt::format("--resume: {}", e.what()));
    }
  } else {
    if (setup.start && same_directory(dir, setup.start->source))
      throw InputError(fmt::format("{}: the output directory is the one the case starts from (packing.from): give another --out",
                                   dir.string()));
    on_root([&] {
      const std::vector<std::string> kept = io::prepare_output_directory(dir, io::OutputKind::run, o.force, {o.case_file});
      if (!kept.empty())
        warn(fmt::format("{}: kept {} entr{} that an earlier run did not write: {}", dir.string(), kept.size(),
                         kept.size() == 1 ? "y" : "ies",
                         fmt::join(kept.begin(), kept.begin() + std::min<std::size_t>(kept.size(), 5), ", ")));
    });
  }
  const bool root = parallel::ranks().root();  // in an MPI run rank 0 writes every file
  io::RunFiles::Progress show_progress;
  if (setup.output.progress && root)
    show_progress = [&progress, &sim](const engine::StageSetup& stage, double fraction, std::int64_t step) {
      progress.report(stage.name, fraction, step, sim.world().particles.size());
    };
  std::unique_ptr<io::RunFiles> writer;
  on_root([&] {
    writer = std::make_unique<io::RunFiles>(dir, sim.world(), setup.output.vtk, fingerprint, resuming ? &outputs : nullptr, show_progress);
  });
  io::RankFollower follower(dir, sim.world(), setup.output.vtk);
  engine::RunReport report;
  const std::int64_t first_step = sim.world().step;
  const parallel::Traffic traffic_before = parallel::ranks().traffic();
  try {
    report = engine::run_stages(sim, setup.stages, setup.output, writer ? static_cast<engine::RunObserver&>(*writer) : follower, state);
  } catch (const engine::Interrupted& e) {
    std::string sets;
    for (const io::CaseOverride& v : overrides) sets += " --set " + shell_word(v.key + "=" + v.value);
    throw engine::Interrupted(fmt::format("{}; checkpoint written to {}; continue with: granite run {}{} --resume {}", e.what(),
                                          (dir / "checkpoint.bin").string(), shell_word(o.case_file), sets, shell_word(dir.string())));
  } catch (const engine::NumericalFault& e) {
    const std::filesystem::path checkpoint = dir / "checkpoint.bin", state_at_fault = dir / "fault.bin";
    throw engine::NumericalFault(fmt::format("{}. {}; {}", e.what(),
                                             std::filesystem::is_regular_file(checkpoint)
                                                 ? fmt::format("The last good checkpoint is {}", checkpoint.string())
                                                 : std::string("No checkpoint was written before the fault"),
                                             std::filesystem::is_regular_file(state_at_fault)
                                                 ? fmt::format("the state at the fault is in {}", state_at_fault.string())
                                                 : std::string("the state at the fault could not be written")));
  }
  nlohmann::json overrides_given = nlohmann::json::object();  // each key as given -> its value as given
  for (const io::CaseOverride& v : overrides) overrides_given[v.key] = v.value;
  const double wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  io::close_run(setup, sim, report, wall_seconds, overrides_given, traffic_before, report.steps - first_step, &dir, fingerprint);
  if (!root) return;
  progress.end_line();
  fmt::print("{}: {} particles, {} steps in {:.3g} s (packing {:.3g} s, stages {:.3g} s at {:.3g} particle-steps/s); "
             "results in {}\n",
             setup.name, sim.world().particles.size(), report.steps, wall_seconds, setup.packing_wall_seconds,
             report.wall_seconds,
             static_cast<double>(sim.world().particles.size()) * static_cast<double>(report.steps - first_step) /
                 std::max(report.wall_seconds, 1e-9),
             dir.string());
}

}  // namespace

std::string shell_word(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.,/=+:@%") ==
                           std::string::npos)
    return word;
  std::string quoted = "'";
  for (const char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

void add_run_command(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* run = app.add_subcommand("run", "Run a case file (TOML; see docs/case-file.md)");
  run->add_option("case", options->case_file, "the case file")->required();
  run->add_option("--set", options->sets,
                  "KEY=VALUE: replace or add a key of the case, e.g. --set material[0].friction_angle=30 (repeatable; "
                  "docs/case-file.md, Overrides)")
      ->allow_extra_args(false)
      ->type_name("KEY=VALUE");
  run->add_option("--out", options->out, "output directory (default results/<case name>)");
  run->add_flag("--force", options->force,
                "replace an earlier Granite run's files in the output directory (only its own; docs/output.md)");
  run->add_option("--resume", options->resume, "continue the run whose outputs and checkpoint.bin are in DIR");
  run->add_option("--checkpoint-every", options->checkpoint_every, "steps between checkpoints (default: the case's, 100000; 0 = only on SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  run->callback([options] { run_case(*options); });
}

}  // namespace granite::app
