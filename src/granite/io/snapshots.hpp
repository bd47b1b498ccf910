#pragma once
// particles.csv (the tracked particles at every output interval) and the VTK snapshots: per
// snapshot a multiblock .vtm tying together the particles (.vtp, vertices), the contacts (.vtp,
// lines between the centres) and the periodic cell (.vtu, one hexahedron), each a dataset of its
// own so that a reader keeps every array of each, and a contacts table (.csv) for scripts; the
// .vtm files are listed in a .pvd collection that ParaView opens as a time series.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "granite/engine/world.hpp"
#include "granite/io/row_file.hpp"
#include "granite/measure/contact_sums.hpp"

namespace granite::io {

class ParticlesCsv {
 public:
  explicit ParticlesCsv(const std::filesystem::path& file) : file_(file, "step,time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz") {}
  ParticlesCsv(const std::filesystem::path& file, const FileExtent& extent) : file_(file, extent) {}  // continue after a checkpoint
  const FileExtent& extent() const { return file_.extent(); }
  void write(const engine::World& world);  // velocities are total velocities, v' + L x

 private:
  RowFile file_;
};

// The files of the snapshot whose .vtm is `name`, relative to the vtk folder: the .vtm first,
// then its datasets (the cell's only with a cell), then the contacts table.
std::vector<std::string> snapshot_files(const std::string& name, bool cell);

class VtkSeries {
 public:
  explicit VtkSeries(const std::filesystem::path& directory);
  // A snapshot of the instant of the last force evaluation, as particles.csv's rows.
  void write(const engine::World& world, const measure::ContactSums& sums);
  std::size_t count() const { return entries_.size(); }
  // The snapshots listed so far (simulated time, .vtm file name), kept in checkpoints.
  const std::vector<std::pair<double, std::string>>& entries() const { return entries_; }
  void restore(std::vector<std::pair<double, std::string>> entries) { entries_ = std::move(entries); }

 private:
  std::filesystem::path directory_;
  std::vector<std::pair<double, std::string>> entries_;
  void write_collection() const;
};

}  // namespace granite::io
