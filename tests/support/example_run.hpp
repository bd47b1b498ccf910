#pragma once
// The examples in examples/, run through `granite run` exactly as a user would, and their CSV
// outputs read back.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "granite/app/commands.hpp"

namespace granite::test {

struct CsvTable {
  std::map<std::string, std::size_t> column;
  std::vector<std::vector<std::string>> rows;
  double at(std::size_t row, const std::string& name) const { return std::strtod(rows[row][column.at(name)].c_str(), nullptr); }
  const std::string& text(std::size_t row, const std::string& name) const { return rows[row][column.at(name)]; }
};

inline CsvTable read_csv(const std::filesystem::path& file) {
  CsvTable t;
  std::ifstream in(file);
  std::string line, cell;
  std::getline(in, line);
  std::stringstream header(line);
  for (std::size_t k = 0; std::getline(header, cell, ','); ++k) t.column[cell] = k;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::vector<std::string> values;
    while (std::getline(row, cell, ',')) values.push_back(cell);
    t.rows.push_back(values);
  }
  return t;
}

// Runs examples/NAME.toml into a fresh temporary directory, which it returns.
inline std::filesystem::path run_example(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("granite-example-" + name + "-" + std::to_string(getpid()));
  const std::string file = std::string(GRANITE_SOURCE_DIR) + "/examples/" + name + ".toml", out = dir.string();
  const char* argv[] = {"granite", "run", file.c_str(), "--out", out.c_str(), "--force"};
  testing::internal::CaptureStdout();
  const int rc = app::run_cli(6, argv);
  testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 0) << name;
  return dir;
}

}  // namespace granite::test
