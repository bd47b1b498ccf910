#pragma once
// summary.json: what a run was and how it ended, for people and scripts.
#include <filesystem>

#include <nlohmann/json.hpp>

#include "granite/engine/runner.hpp"
#include "granite/engine/setup.hpp"

namespace granite::io {

nlohmann::json measurement_json(const measure::Measurement& m);
// The law and every parameter it runs with (SI), as the law's schema names them.
nlohmann::json law_json(const engine::LawSetup& law);
nlohmann::json run_summary(const engine::Setup& setup, const engine::Simulation& sim, const engine::RunReport& report);
// Writes atomically (temporary file, then rename), so a reader never sees half a summary.
void write_json(const std::filesystem::path& file, const nlohmann::json& j);

}  // namespace granite::io
