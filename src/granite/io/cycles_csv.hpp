#pragma once
// cycles.csv and summary.json's "cycles": each loop of a cyclic stage (control/cyclic.hpp), its
// equivalent modulus, loop energy and damping ratio.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "granite/control/cyclic.hpp"
#include "granite/engine/runner.hpp"

namespace granite::io {

nlohmann::json cycle_json(const control::CycleResult& c);
// The columns after the caller's own (stage, or the study's law and amplitude), and a row's values.
std::string cycle_csv_header();
std::string cycle_csv_values(const control::CycleResult& c);
// One row per cycle of every cyclic stage, written atomically; nothing when no stage cycled.
void write_cycles_csv(const std::filesystem::path& file, const std::vector<engine::StageReport>& stages);

}  // namespace granite::io
