#pragma once
// summary.json: what a run was and how it ended, for people and scripts.
#include <cstdint>
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "granite/engine/runner.hpp"
#include "granite/engine/setup.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::io {

nlohmann::json measurement_json(const measure::Measurement& m);
// The law and every parameter it runs with (SI), as the law's schema names them.
nlohmann::json law_json(const engine::LawSetup& law);
// `wall_seconds`: the whole run's (wall_time), of which the packing's (Setup::packing_wall_seconds)
// and the stages' (RunReport::wall_seconds) are parts.
nlohmann::json run_summary(const engine::Setup& setup, const engine::Simulation& sim, const engine::RunReport& report,
                           double wall_seconds);
// An MPI run's ranks (engine/distribution.hpp): how the blocks were cut among them (the cost
// imbalance, the cuts) and what each sent per step of the stages (`traffic` over `steps`).
nlohmann::json ranks_summary(const engine::RankShare& share, const std::vector<parallel::Traffic>& traffic, std::int64_t steps);
// Writes atomically (temporary file, then rename), so a reader never sees half a summary.
void write_json(const std::filesystem::path& file, const nlohmann::json& j);

}  // namespace granite::io
