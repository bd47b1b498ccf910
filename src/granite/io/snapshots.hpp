#pragma once
// particles.csv (the tracked particles at every output interval) and the VTK snapshots: per
// snapshot a multiblock .vtm tying together the particles (.vtp, vertices), the contacts (.vtp,
// lines between the centres) and the periodic cell (.vtu, one hexahedron), each a dataset of its
// own so that a reader keeps every array of each, and a contacts table (.csv) for scripts; the
// .vtm files are listed in a .pvd collection that ParaView opens as a time series. Each file's
// text goes to it as it is made (TextFile), so a snapshot holds a megabyte of it at a time.
//
// An MPI run's ranks write a snapshot in pieces, each its own: the particles it moves and the
// contacts it evaluates (the wall contacts, which every rank evaluates, are the last rank's), as
// a .vtp of each and a table; rank 0's .vtm holds the particles and the contacts as multipiece
// blocks of the pieces (VTK's parallel multiblock layout), and a parallel .pvtp of each ties its
// pieces into one dataset for a reader that wants it whole. No rank gathers another's contacts,
// and the pieces in rank order are one process's datasets and table, point for point and row for row.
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

// A snapshot of the series, as checkpoints keep it.
struct SnapshotEntry {
  double time = 0.0;         // simulated time, s
  std::string file;          // its .vtm, in the vtk folder
  std::uint32_t pieces = 0;  // the ranks that wrote it in pieces; 0: one process's whole datasets
};

// The files of a snapshot, relative to the vtk folder: the .vtm first, then its datasets (the
// cell's only with a cell; an MPI run's parallel .pvtp files), then the contacts table, or each
// rank's pieces (snapshot_piece_files) in rank order.
std::vector<std::string> snapshot_files(const SnapshotEntry& entry, bool cell);
// Rank r's pieces of the snapshot whose .vtm is `name`: its particles, its contacts, its table.
std::vector<std::string> snapshot_piece_files(const std::string& name, std::uint32_t rank);

class VtkSeries {
 public:
  explicit VtkSeries(const std::filesystem::path& directory);
  // A snapshot of the instant of the last force evaluation, as particles.csv's rows. In an MPI
  // run every rank calls it at the same step, with its own records (measure::Records::this_rank);
  // a rank that cannot write its part fails every rank, and none leaves a file of the snapshot.
  void write(const engine::World& world, const measure::ContactSums& sums);
  std::size_t count() const { return entries_.size(); }
  // The snapshots listed so far, kept in checkpoints.
  const std::vector<SnapshotEntry>& entries() const { return entries_; }
  void restore(std::vector<SnapshotEntry> entries) { entries_ = std::move(entries); }

 private:
  std::filesystem::path directory_;
  std::vector<SnapshotEntry> entries_;
  void write_collection() const;
};

}  // namespace granite::io
