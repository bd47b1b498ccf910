#pragma once
// The files a run writes in its output directory (docs/output.md) and its checkpoints: history.csv
// every output, particles.csv for tracked particles, walls.csv with walls, the VTK series, and
// checkpoint.bin (on its interval and on an interrupt) or fault.bin (the state at a fault). A
// checkpoint holds the simulation's section (engine/start_state.hpp), where the run stands
// (engine::RunState) and how far each output file had been written, so a resumed run cuts each
// back to that point and continues it byte for byte. `granite run` and the Python module write
// them the same way.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "granite/engine/runner.hpp"
#include "granite/engine/setup.hpp"
#include "granite/io/history_csv.hpp"
#include "granite/io/row_file.hpp"
#include "granite/io/snapshots.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::io {

class WallsCsv;

// What the output files held at a checkpoint, so a resumed run continues them exactly.
struct OutputState {
  FileExtent history, particles, walls;
  std::vector<SnapshotEntry> snapshots;
};

class RunFiles : public engine::RunObserver {
 public:
  // Called with each progress report (a progress line); may be empty.
  using Progress = std::function<void(const engine::StageSetup&, double fraction, std::int64_t step)>;
  // Creates the files in `dir` (which must exist), or with `resume` continues them from a
  // checkpoint's extents. `fingerprint` identifies the case in the checkpoints written.
  RunFiles(const std::filesystem::path& dir, const engine::World& w, bool vtk, std::uint64_t fingerprint,
           const OutputState* resume, Progress progress = {});
  ~RunFiles() override;

  void measured(const engine::StageSetup& stage, const measure::Measurement& m, const measure::ContactSums& sums,
                bool snapshot) override;
  void progress(const engine::StageSetup& stage, double fraction, std::int64_t step) override;
  void checkpoint(const engine::Simulation& sim, const engine::RunState& state) override;
  // A record of the state when a fault was found, beside (not over) the last good checkpoint.
  void fault(const engine::Simulation& sim, const engine::RunState& state) override;

  const std::filesystem::path& directory() const { return dir_; }
  OutputState written() const;  // how far each file is written
  // The world the files read from, after the caller rebuilt its simulation (the same particles).
  void rebind(const engine::World& w) { world_ = &w; }

 private:
  std::filesystem::path dir_;
  const engine::World* world_;
  HistoryCsv history_;
  std::unique_ptr<ParticlesCsv> particles_;
  std::unique_ptr<WallsCsv> walls_;
  std::unique_ptr<VtkSeries> vtk_;
  Progress progress_;
  std::uint64_t fingerprint_;
};

// What a rank other than 0 of an MPI run observes, where rank 0's RunFiles writes: its own
// pieces of each VTK snapshot (io/snapshots.hpp), and its part in each checkpoint's state, which
// it sends rank 0 (engine::Simulation::save_on_root).
class RankFollower : public engine::RunObserver {
 public:
  // `vtk`: the run writes snapshots of `w` in `dir`/vtk (which rank 0 made).
  RankFollower(const std::filesystem::path& dir, const engine::World& w, bool vtk)
      : world_(&w), vtk_(vtk ? std::make_unique<VtkSeries>(dir / "vtk") : nullptr) {}
  void measured(const engine::StageSetup&, const measure::Measurement&, const measure::ContactSums& sums,
                bool snapshot) override {
    if (snapshot && vtk_) vtk_->write(*world_, sums);
  }
  void progress(const engine::StageSetup&, double, std::int64_t) override {}
  void checkpoint(const engine::Simulation& sim, const engine::RunState&) override { take_part(sim); }
  void fault(const engine::Simulation& sim, const engine::RunState&) override { take_part(sim); }
  void rebind(const engine::World& w) { world_ = &w; }  // as RunFiles::rebind
  // This rank's part in a checkpoint rank 0 writes.
  static void take_part(const engine::Simulation& sim) {
    BinaryWriter nothing;
    sim.save_on_root(nothing);
  }

 private:
  const engine::World* world_ = nullptr;
  std::unique_ptr<VtkSeries> vtk_;
};

// A checkpoint of `sim` at `state`, with the extents of the output files (empty ones where there
// are none), written atomically to `file` (io/checkpoint.hpp).
void write_run_checkpoint(const std::filesystem::path& file, std::uint64_t fingerprint, const engine::Simulation& sim,
                          const engine::RunState& state, const OutputState& outputs);
// Reads a checkpoint's run and output state; the simulation's part (the section a case may also
// start from, engine/start_state.hpp) is loaded into `sim`. Throws CheckpointError.
std::pair<engine::RunState, OutputState> load_run_checkpoint(const std::string& payload, engine::Simulation& sim);

// The run's end, after its last stage, called by every rank of an MPI run (the final state and
// the traffic are shared): the summary (run_summary, `overrides` and the ranks' traffic since
// `traffic_before`, over the `steps` this process ran); with `dir`, rank 0 writes state.bin,
// cycles.csv and summary.json there.
nlohmann::json close_run(const engine::Setup& setup, const engine::Simulation& sim, const engine::RunReport& report,
                         double wall_seconds, const nlohmann::json& overrides, const parallel::Traffic& traffic_before,
                         std::int64_t steps, const std::filesystem::path* dir, std::uint64_t fingerprint);

// A resumed run appends to history.csv, particles.csv and walls.csv and lists the VTK snapshots:
// each must be the file the checkpoint was written beside, and every file of a listed snapshot
// must be there, or the resume is refused (CheckpointError) before anything changes.
void verify_outputs(const std::filesystem::path& dir, const OutputState& outputs, bool particles, bool walls, bool cell);

}  // namespace granite::io
