#pragma once
// walls.csv: one row per wall per output interval (long format: filter on `wall`): where its plane
// is (the point it was given, moved with it), m; the force the particles exert on it, its plane
// and its glued spheres, N; its normal stress, compression positive, Pa (empty where its area is
// not known: docs/output.md).
#include <filesystem>
#include <string>
#include <vector>

#include "granite/io/row_file.hpp"
#include "granite/measure/measurement.hpp"

namespace granite::io {

class WallsCsv {
 public:
  WallsCsv(const std::filesystem::path& file, std::vector<std::string> names) : file_(file, header()), names_(std::move(names)) {}
  // Continues a file after a checkpoint (row_file.hpp).
  WallsCsv(const std::filesystem::path& file, const FileExtent& extent, std::vector<std::string> names)
      : file_(file, extent), names_(std::move(names)) {}
  const FileExtent& extent() const { return file_.extent(); }

  // The step's rows, written and flushed at once.
  void write(const std::string& stage, const measure::Measurement& m);
  static std::string header();

 private:
  RowFile file_;
  std::vector<std::string> names_;
};

}  // namespace granite::io
