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
#include "granite/engine/start_state.hpp"
#include "granite/io/case_file.hpp"
#include "granite/io/checkpoint.hpp"
#include "granite/io/cycles_csv.hpp"
#include "granite/io/files.hpp"
#include "granite/io/history_csv.hpp"
#include "granite/io/walls_csv.hpp"
#include "granite/io/output_directory.hpp"
#include "granite/io/snapshots.hpp"
#include "granite/io/summary.hpp"

namespace granite::app {

namespace {

void warn(const std::string& message) { fmt::print(stderr, "granite: warning: {}\n", message); }

extern "C" void request_interrupt(int) { engine::interrupt_requested = 1; }

// What the output files held at a checkpoint, so a resumed run continues them exactly.
struct OutputState {
  io::FileExtent history, particles, walls;
  std::vector<std::pair<double, std::string>> snapshots;
};

void put_extent(BinaryWriter& w, const io::FileExtent& e) { w.put(e.bytes), w.put(e.hash); }
io::FileExtent get_extent(BinaryReader& in) {
  io::FileExtent e;
  e.bytes = in.get<std::uint64_t>();
  e.hash = in.get<std::uint64_t>();
  return e;
}

void put_cycles(BinaryWriter& w, const std::vector<control::CycleResult>& cycles) {
  w.put<std::uint64_t>(cycles.size());
  for (const control::CycleResult& c : cycles) {
    w.put(c.cycle), w.put(c.strain_max), w.put(c.strain_min), w.put(c.stress_max), w.put(c.stress_min), w.put(c.modulus);
    w.put(c.loop_energy), w.put(c.loop_area), w.put(c.elastic_energy), w.put(c.damping_ratio), w.put(c.strain_gap), w.put(c.stress_gap);
    w.put(c.mean_stress), w.put(c.steps);
  }
}
std::vector<control::CycleResult> get_cycles(BinaryReader& in) {
  const auto n = in.get<std::uint64_t>();
  if (n > 100000000) throw CheckpointError("checkpoint is corrupt");
  std::vector<control::CycleResult> cycles(n);
  for (control::CycleResult& c : cycles) {
    c.cycle = in.get<std::int64_t>();
    for (double* v : {&c.strain_max, &c.strain_min, &c.stress_max, &c.stress_min, &c.modulus, &c.loop_energy, &c.loop_area, &c.elastic_energy,
                      &c.damping_ratio, &c.strain_gap, &c.stress_gap, &c.mean_stress})
      *v = in.get<double>();
    c.steps = in.get<std::int64_t>();
  }
  return cycles;
}

void put_progress(BinaryWriter& w, const control::CyclicProgress& g) {
  w.put(g.leg), w.put(g.at_turn), w.put(g.started), w.put(g.finished), w.put(g.origin), w.put(g.strain);
  for (const double e : g.strain_tensor) w.put(e);
  for (const double h : g.held) w.put(h);
  w.put(g.mean_stress);
  const control::LoopSums& l = g.loop;
  w.put(l.points), w.put(l.first_strain), w.put(l.first_stress), w.put(l.last_strain), w.put(l.last_stress);
  w.put(l.strain_max), w.put(l.strain_min), w.put(l.stress_max), w.put(l.stress_min), w.put(l.area), w.put(l.work);
  for (const auto* t : {&l.first_strain_tensor, &l.first_stress_tensor, &l.last_strain_tensor, &l.last_stress_tensor})
    for (const double v : *t) w.put(v);
  put_cycles(w, g.cycles);
}
control::CyclicProgress get_progress(BinaryReader& in) {
  control::CyclicProgress g;
  g.leg = in.get<std::int64_t>();
  g.at_turn = in.get<bool>(), g.started = in.get<bool>(), g.finished = in.get<bool>();
  g.origin = in.get<double>(), g.strain = in.get<double>();
  for (double& e : g.strain_tensor) e = in.get<double>();
  for (double& h : g.held) h = in.get<double>();
  g.mean_stress = in.get<double>();
  control::LoopSums& l = g.loop;
  l.points = in.get<std::int64_t>();
  for (double* v : {&l.first_strain, &l.first_stress, &l.last_strain, &l.last_stress, &l.strain_max, &l.strain_min, &l.stress_max,
                    &l.stress_min, &l.area, &l.work})
    *v = in.get<double>();
  for (auto* t : {&l.first_strain_tensor, &l.first_stress_tensor, &l.last_strain_tensor, &l.last_stress_tensor})
    for (double& v : *t) v = in.get<double>();
  g.cycles = get_cycles(in);
  return g;
}

void put_report(BinaryWriter& w, const engine::StageReport& r) {
  w.put(r.name), w.put(r.steps), w.put(r.time), w.put(r.ended_by);
  w.put(r.mean_stress_drift), w.put(r.lode_drift), w.put(r.path_stress_error), w.put(r.inertial_number);
  put_cycles(w, r.cycles);
}
engine::StageReport get_report(BinaryReader& in) {
  engine::StageReport r;
  r.name = in.get_string();
  r.steps = in.get<std::int64_t>();
  r.time = in.get<double>();
  r.ended_by = in.get_string();
  r.mean_stress_drift = in.get<double>(), r.lode_drift = in.get<double>(), r.path_stress_error = in.get<double>();
  r.inertial_number = in.get<double>();
  r.cycles = get_cycles(in);
  return r;
}

class OutputWriter : public engine::RunObserver {
 public:
  OutputWriter(const std::filesystem::path& dir, const engine::World& w, bool vtk, ProgressLine* progress,
               std::uint64_t fingerprint, const OutputState* resume)
      : dir_(dir), world_(w), history_(resume ? io::HistoryCsv(dir / "history.csv", resume->history) : io::HistoryCsv(dir / "history.csv")),
        progress_(progress), fingerprint_(fingerprint) {
    if (!w.tracked.empty())
      particles_ = resume ? std::make_unique<io::ParticlesCsv>(dir / "particles.csv", resume->particles)
                          : std::make_unique<io::ParticlesCsv>(dir / "particles.csv");
    if (!w.walls.empty()) {
      std::vector<std::string> names;
      for (const auto& wall : w.walls) names.push_back(wall.name);
      walls_ = resume ? std::make_unique<io::WallsCsv>(dir / "walls.csv", resume->walls, std::move(names))
                      : std::make_unique<io::WallsCsv>(dir / "walls.csv", std::move(names));
    }
    if (vtk) {
      vtk_ = std::make_unique<io::VtkSeries>(dir / "vtk");
      if (resume) vtk_->restore(resume->snapshots);
    }
  }

  void measured(const engine::StageSetup& stage, const measure::Measurement& m, const measure::ContactSums& sums,
                bool snapshot) override {
    history_.write(stage.name, m);
    if (particles_) particles_->write(world_);
    if (walls_) walls_->write(stage.name, m);
    if (snapshot && vtk_) vtk_->write(world_, sums);
  }
  void progress(const engine::StageSetup& stage, double fraction, std::int64_t step) override {
    if (progress_) progress_->report(stage.name, fraction, step, world_.particles.size());
  }
  void checkpoint(const engine::Simulation& sim, const engine::RunState& state) override {
    write(dir_ / "checkpoint.bin", sim, state);
  }
  // A record of the state when a fault was found, beside (not over) the last good checkpoint.
  void fault(const engine::Simulation& sim, const engine::RunState& state) override { write(dir_ / "fault.bin", sim, state); }

 private:
  void write(const std::filesystem::path& file, const engine::Simulation& sim, const engine::RunState& state) {
    BinaryWriter w;
    engine::write_start_state(sim, w);
    w.put(state.stage), w.put(state.stage_started), w.put(state.first_step), w.put(state.first_time), w.put(state.strain_start);
    w.put(state.last_snapshot), w.put(state.unbalanced);
    put_report(w, state.current);
    w.put<std::uint64_t>(state.finished.size());
    for (const auto& r : state.finished) put_report(w, r);
    put_progress(w, state.cyclic);
    put_extent(w, history_.extent());
    put_extent(w, particles_ ? particles_->extent() : io::FileExtent{});
    put_extent(w, walls_ ? walls_->extent() : io::FileExtent{});
    const auto snapshots = vtk_ ? vtk_->entries() : std::vector<std::pair<double, std::string>>{};
    w.put<std::uint64_t>(snapshots.size());
    for (const auto& [time, name] : snapshots) w.put(time), w.put(name);
    io::write_checkpoint(file, fingerprint_, w.bytes());
  }

  std::filesystem::path dir_;
  const engine::World& world_;
  io::HistoryCsv history_;
  std::unique_ptr<io::ParticlesCsv> particles_;
  std::unique_ptr<io::WallsCsv> walls_;
  std::unique_ptr<io::VtkSeries> vtk_;
  ProgressLine* progress_;  // null without progress
  std::uint64_t fingerprint_;
};

// Reads a checkpoint's run and output state; the simulation's part (the section a case may also
// start from, engine/start_state.hpp) is loaded into `sim`.
std::pair<engine::RunState, OutputState> load_checkpoint(const std::string& payload, engine::Simulation& sim) {
  BinaryReader in(payload);
  engine::read_start_header(in);
  sim.load(in);
  engine::RunState s;
  s.stage = in.get<std::uint64_t>();
  s.stage_started = in.get<bool>();
  s.first_step = in.get<std::int64_t>();
  s.first_time = in.get<double>();
  s.strain_start = in.get<double>();
  s.last_snapshot = in.get<std::int64_t>();
  s.unbalanced = in.get<double>();
  s.current = get_report(in);
  const auto finished = in.get<std::uint64_t>();
  if (finished > 10000) throw CheckpointError("checkpoint is corrupt");
  for (std::uint64_t k = 0; k < finished; ++k) s.finished.push_back(get_report(in));
  s.cyclic = get_progress(in);
  OutputState o;
  o.history = get_extent(in);
  o.particles = get_extent(in);
  o.walls = get_extent(in);
  const auto snapshots = in.get<std::uint64_t>();
  if (snapshots > 100000000) throw CheckpointError("checkpoint is corrupt");
  for (std::uint64_t k = 0; k < snapshots; ++k) {
    const double time = in.get<double>();
    o.snapshots.emplace_back(time, in.get_string());
  }
  if (!in.done()) throw CheckpointError("checkpoint has trailing data: corrupt");
  return {s, o};
}

struct RunOptions {
  std::string case_file;
  std::string out;
  std::string resume;
  bool force = false;
  std::int64_t checkpoint_every = -1;
  std::vector<std::string> sets;  // --set KEY=VALUE, in order
};

// A resumed run appends to history.csv, particles.csv and walls.csv and lists the VTK snapshots: each must
// be the file the checkpoint was written beside, and every file of a listed snapshot must be
// there, or the resume is refused before anything changes.
void verify_outputs(const std::filesystem::path& dir, const OutputState& outputs, bool particles, bool walls, bool cell) {
  io::verify_extent(dir / "history.csv", outputs.history);
  if (particles) io::verify_extent(dir / "particles.csv", outputs.particles);
  if (walls) io::verify_extent(dir / "walls.csv", outputs.walls);
  for (const auto& [time, name] : outputs.snapshots)
    for (const std::string& file : io::snapshot_files(name, cell))
      if (!std::filesystem::is_regular_file(dir / "vtk" / file))
        throw CheckpointError(fmt::format("{}: missing; vtk/snapshots.pvd lists its snapshot (restore it, or start the run afresh)",
                                          (dir / "vtk" / file).string()));
}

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
      progress.report("packing", fraction, step, 0);  // the spheres are not counted here: no rate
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
  engine::RunState state;
  OutputState outputs;
  if (resuming) {
    try {
      std::tie(state, outputs) = load_checkpoint(io::read_checkpoint(dir / "checkpoint.bin", fingerprint), sim);
      verify_outputs(dir, outputs, !sim.world().tracked.empty(), !sim.world().walls.empty(), sim.world().cell.has_value());
    } catch (const CheckpointError& e) {
      throw InputError(fmt::format("--resume: {}", e.what()));
    }
  } else {
    if (setup.start && same_directory(dir, setup.start->source))
      throw InputError(fmt::format("{}: the output directory is the one the case starts from (packing.from): give another --out",
                                   dir.string()));
    const std::vector<std::string> kept = io::prepare_output_directory(dir, io::OutputKind::run, o.force, {o.case_file});
    if (!kept.empty())
      warn(fmt::format("{}: kept {} entr{} that an earlier run did not write: {}", dir.string(), kept.size(),
                       kept.size() == 1 ? "y" : "ies",
                       fmt::join(kept.begin(), kept.begin() + std::min<std::size_t>(kept.size(), 5), ", ")));
  }
  OutputWriter writer(dir, sim.world(), setup.output.vtk, setup.output.progress ? &progress : nullptr, fingerprint,
                      resuming ? &outputs : nullptr);
  engine::RunReport report;
  const std::int64_t first_step = sim.world().step;
  try {
    report = engine::run_stages(sim, setup.stages, setup.output, writer, state);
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
  BinaryWriter final_state;
  engine::write_start_state(sim, final_state);
  io::write_checkpoint(dir / "state.bin", fingerprint, final_state.bytes());
  io::write_cycles_csv(dir / "cycles.csv", report.stages);
  const double wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  nlohmann::json summary = io::run_summary(setup, sim, report, wall_seconds);
  summary["overrides"] = nlohmann::json::object();  // each key as given -> its value as given
  for (const io::CaseOverride& v : overrides) summary["overrides"][v.key] = v.value;
  io::write_json(dir / "summary.json", summary);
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
