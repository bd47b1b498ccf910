#include "granite/io/run_files.hpp"

#include <fmt/format.h>

#include <optional>

#include "granite/engine/start_state.hpp"
#include "granite/io/checkpoint.hpp"
#include "granite/io/cycles_csv.hpp"
#include "granite/io/snapshots.hpp"
#include "granite/io/summary.hpp"
#include "granite/io/walls_csv.hpp"

namespace granite::io {

namespace {

void put_extent(BinaryWriter& w, const FileExtent& e) { w.put(e.bytes), w.put(e.hash); }
FileExtent get_extent(BinaryReader& in) {
  FileExtent e;
  e.bytes = in.get<std::uint64_t>();
  e.hash = in.get<std::uint64_t>();
  return e;
}

void put_cycles(BinaryWriter& w, const std::vector<control::CycleResult>& cycles) {
  w.put<std::uint64_t>(cycles.size());
  for (const control::CycleResult& c : cycles) {
    w.put(c.cycle), w.put(c.strain_max), w.put(c.strain_min), w.put(c.stress_max), w.put(c.stress_min), w.put(c.modulus);
    w.put(c.loop_energy), w.put(c.loop_area), w.put(c.elastic_energy), w.put(c.damping_ratio), w.put(c.strain_gap),
        w.put(c.stress_gap);
    w.put(c.mean_stress), w.put(c.steps);
  }
}
std::vector<control::CycleResult> get_cycles(BinaryReader& in) {
  const auto n = in.get<std::uint64_t>();
  if (n > 100000000) throw CheckpointError("checkpoint is corrupt");
  std::vector<control::CycleResult> cycles(n);
  for (control::CycleResult& c : cycles) {
    c.cycle = in.get<std::int64_t>();
    for (double* v : {&c.strain_max, &c.strain_min, &c.stress_max, &c.stress_min, &c.modulus, &c.loop_energy, &c.loop_area,
                      &c.elastic_energy, &c.damping_ratio, &c.strain_gap, &c.stress_gap, &c.mean_stress})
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

}  // namespace

RunFiles::RunFiles(const std::filesystem::path& dir, const engine::World& w, bool vtk, std::uint64_t fingerprint,
                   const OutputState* resume, Progress progress)
    : dir_(dir),
      world_(&w),
      history_(resume ? HistoryCsv(dir / "history.csv", resume->history) : HistoryCsv(dir / "history.csv")),
      progress_(std::move(progress)),
      fingerprint_(fingerprint) {
  if (!w.tracked.empty())
    particles_ = resume ? std::make_unique<ParticlesCsv>(dir / "particles.csv", resume->particles)
                        : std::make_unique<ParticlesCsv>(dir / "particles.csv");
  if (!w.walls.empty()) {
    std::vector<std::string> names;
    for (const auto& wall : w.walls) names.push_back(wall.name);
    walls_ = resume ? std::make_unique<WallsCsv>(dir / "walls.csv", resume->walls, std::move(names))
                    : std::make_unique<WallsCsv>(dir / "walls.csv", std::move(names));
  }
  if (vtk) {
    vtk_ = std::make_unique<VtkSeries>(dir / "vtk");
    if (resume) vtk_->restore(resume->snapshots);
  }
}

RunFiles::~RunFiles() = default;

void RunFiles::measured(const engine::StageSetup& stage, const measure::Measurement& m, const measure::ContactSums& sums,
                        bool snapshot) {
  history_.write(stage.name, m);
  if (particles_) particles_->write(*world_);
  if (walls_) walls_->write(stage.name, m);
  if (snapshot && vtk_) vtk_->write(*world_, sums);
}

void RunFiles::progress(const engine::StageSetup& stage, double fraction, std::int64_t step) {
  if (progress_) progress_(stage, fraction, step);
}

void RunFiles::checkpoint(const engine::Simulation& sim, const engine::RunState& state) {
  write_run_checkpoint(dir_ / "checkpoint.bin", fingerprint_, sim, state, written());
}

void RunFiles::fault(const engine::Simulation& sim, const engine::RunState& state) {
  write_run_checkpoint(dir_ / "fault.bin", fingerprint_, sim, state, written());
}

OutputState RunFiles::written() const {
  OutputState o;
  o.history = history_.extent();
  if (particles_) o.particles = particles_->extent();
  if (walls_) o.walls = walls_->extent();
  if (vtk_) o.snapshots = vtk_->entries();
  return o;
}

void write_run_checkpoint(const std::filesystem::path& path, std::uint64_t fingerprint, const engine::Simulation& sim,
                          const engine::RunState& state, const OutputState& outputs) {
  CheckpointWriter file(path, fingerprint);
  BinaryWriter& w = file.payload();
  engine::write_start_state(sim, w);
  w.put(state.stage), w.put(state.stage_started), w.put(state.first_step), w.put(state.first_time), w.put(state.strain_start);
  w.put(state.last_snapshot), w.put(state.unbalanced);
  put_report(w, state.current);
  w.put<std::uint64_t>(state.finished.size());
  for (const auto& r : state.finished) put_report(w, r);
  put_progress(w, state.cyclic);
  put_extent(w, outputs.history);
  put_extent(w, outputs.particles);
  put_extent(w, outputs.walls);
  w.put<std::uint64_t>(outputs.snapshots.size());
  for (const SnapshotEntry& e : outputs.snapshots) w.put(e.time), w.put(e.file), w.put(e.pieces);
  file.commit();
}

// Reads a checkpoint's run and output state; the simulation's part (the section a case may also
// start from, engine/start_state.hpp) is loaded into `sim`.
std::pair<engine::RunState, OutputState> load_run_checkpoint(const std::string& payload, engine::Simulation& sim) {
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
    SnapshotEntry& e = o.snapshots.emplace_back();
    e.time = in.get<double>();
    e.file = in.get_string();
    e.pieces = in.get<std::uint32_t>();
  }
  if (!in.done()) throw CheckpointError("checkpoint has trailing data: corrupt");
  return {s, o};
}

void verify_outputs(const std::filesystem::path& dir, const OutputState& outputs, bool particles, bool walls, bool cell) {
  verify_extent(dir / "history.csv", outputs.history);
  if (particles) verify_extent(dir / "particles.csv", outputs.particles);
  if (walls) verify_extent(dir / "walls.csv", outputs.walls);
  for (const SnapshotEntry& entry : outputs.snapshots)
    for (const std::string& file : snapshot_files(entry, cell))
      if (!std::filesystem::is_regular_file(dir / "vtk" / file))
        throw CheckpointError(
            fmt::format("{}: missing; vtk/snapshots.pvd lists its snapshot (restore it, or start the run afresh)",
                        (dir / "vtk" / file).string()));
}

nlohmann::json close_run(const engine::Setup& setup, const engine::Simulation& sim, const engine::RunReport& report,
                         double wall_seconds, const nlohmann::json& overrides, const parallel::Traffic& traffic_before,
                         std::int64_t steps, const std::filesystem::path* dir, std::uint64_t fingerprint) {
  parallel::Ranks& group = parallel::ranks();
  // The final state goes to its file as rank 0 makes it; the other ranks' part of it is theirs
  // in the shares and the pieces (engine::Simulation::save_on_root), their writer stays empty.
  std::optional<CheckpointWriter> state_file;
  BinaryWriter others;
  if (dir && group.root()) state_file.emplace(*dir / "state.bin", fingerprint);
  if (dir) engine::write_start_state(sim, state_file ? state_file->payload() : others);
  const std::vector<parallel::Traffic> traffic = group.gather(group.traffic() - traffic_before);
  nlohmann::json summary = run_summary(setup, sim, report, wall_seconds);
  summary["overrides"] = overrides;
  summary["ranks"] = ranks_summary(sim.rank_share(), traffic, steps);
  if (dir && group.root()) {
    state_file->commit();
    write_cycles_csv(*dir / "cycles.csv", report.stages);
    write_json(*dir / "summary.json", summary);
  }
  return summary;
}

}  // namespace granite::io
