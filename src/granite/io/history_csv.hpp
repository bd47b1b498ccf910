#pragma once
// history.csv: one row per output interval. Stress and strain SI, compression positive; strain
// components are tensor components (eps_xy, not the engineering shear gamma_xy = 2 eps_xy);
// energies in J; the columns are listed in docs/output.md.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "granite/io/row_file.hpp"
#include "granite/measure/measurement.hpp"

namespace granite::io {

// A numeric column of history.csv (every one after `stage`), in order: its name, the significant
// digits it is written with (0: an integer) and its value in a measurement. The Python module's
// history takes its keys and values from here too.
struct HistoryColumn {
  std::string_view name;
  int digits;
  double (*value)(const measure::Measurement&);
};
std::span<const HistoryColumn> history_columns();

class HistoryCsv {
 public:
  explicit HistoryCsv(const std::filesystem::path& file) : file_(file, header()) {}
  // Continues a file after a checkpoint: cut it back to the rows written by then, append.
  HistoryCsv(const std::filesystem::path& file, const FileExtent& extent) : file_(file, extent) {}
  const FileExtent& extent() const { return file_.extent(); }  // written so far, whole rows

  // Writes one complete row and flushes it, so a killed run leaves whole rows only.
  void write(const std::string& stage, const measure::Measurement& m);
  static std::string header();

 private:
  RowFile file_;
};

}  // namespace granite::io
