#include "granite/io/summary.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <stdexcept>

#include "granite/io/cycles_csv.hpp"
#include "granite/io/files.hpp"

namespace granite::io {

namespace {
nlohmann::json tensor(const Mat3& t) {
  return {{t(0, 0), t(0, 1), t(0, 2)}, {t(1, 0), t(1, 1), t(1, 2)}, {t(2, 0), t(2, 1), t(2, 2)}};
}
}  // namespace

nlohmann::json measurement_json(const measure::Measurement& m) {
  const auto& e = m.energy;
  return {{"step", m.step},
          {"time", m.time},
          {"stress", tensor(m.stress)},
          {"kinetic_stress", tensor(m.kinetic_stress)},
          {"strain", tensor(m.strain)},
          {"log_strain", tensor(m.log_strain)},
          {"principal_stress", m.principal},
          {"p", m.p},
          {"q", m.q},
          {"lode", m.lode},
          {"volumetric_strain", m.volumetric_strain},
          {"coordination", m.coordination},
          {"mechanical_coordination", m.mechanical_coordination},
          {"sliding_fraction", m.sliding_fraction},
          {"contacts", m.contacts},
          {"wall_contacts", m.wall_contacts},
          {"mean_normal_force", m.mean_normal_force},
          {"unbalanced_force", m.unbalanced_force},
          {"fabric", tensor(m.fabric)},
          {"energy",
           {{"kinetic_translational", e.kinetic_translational},
            {"kinetic_rotational", e.kinetic_rotational},
            {"elastic_normal", e.elastic_normal},
            {"elastic_tangential", e.elastic_tangential},
            {"elastic_rolling", e.elastic_rolling},
            {"dissipated_friction", e.friction},
            {"dissipated_contact_damping", e.contact_damping},
            {"dissipated_local_damping", e.local_damping},
            {"boundary_work", e.boundary_work},
            {"body_work", e.body_work},
            {"balance_error", e.balance_error}}}};
}

nlohmann::json law_json(const engine::LawSetup& setup) {
  nlohmann::json law = {{"name", setup.name()}};
  const engine::LawEntry& entry = setup.entry();
  const std::any resolved = entry.resolved(setup.values());
  for (std::size_t i = 0; i < entry.parameters.size(); ++i) {
    const contact::ParameterInfo& p = entry.parameters[i];
    const contact::ParameterValue v = entry.get(resolved, i);
    switch (p.kind) {
      case contact::ParameterKind::number: law[std::string(p.key)] = v.number; break;
      case contact::ParameterKind::flag: law[std::string(p.key)] = v.flag; break;
      case contact::ParameterKind::choice: law[std::string(p.key)] = std::string(p.choices[v.choice]); break;
    }
  }
  // The resistance, where the case has it: its keys as [law.rolling] and [law.twisting] take them
  // (a stiffness of 0 is the model's default, which depends on the contact).
  const auto resistance = [](const contact::ResistanceParameters& r) {
    nlohmann::json j = {{"model", std::string(contact::resistance_model_names[static_cast<std::size_t>(r.model)])},
                        {"friction", r.friction}};
    if (r.model == contact::ResistanceModel::epsd) {
      j["stiffness"] = r.stiffness > 0.0 ? nlohmann::json(r.stiffness) : nlohmann::json("default");
      j["damping"] = r.damping;
    }
    return j;
  };
  if (setup.resistance().rolling.on()) law["rolling"] = resistance(setup.resistance().rolling);
  if (setup.resistance().twisting.on()) law["twisting"] = resistance(setup.resistance().twisting);
  return law;
}

namespace {
// The last measurement, with the domain's volume and the solid fraction (the spheres' volume, the
// rough walls' glued ones left out, over the cell's or the walled box's; null where the domain is
// open), which a sweep over a packing's parameters compares; and each wall's last reading.
nlohmann::json final_json(const engine::World& w, const measure::Measurement& m) {
  nlohmann::json j = measurement_json(m);
  double spheres = 0.0;
  std::size_t glued = 0;
  for (const engine::World::GluedLayer& layer : w.glued) glued += layer.count;
  for (std::size_t i = 0; i < w.particles.size(); ++i)
    if (w.particles.id(i) < w.particles.size() - glued) spheres += 4.0 / 3.0 * std::numbers::pi * std::pow(w.particles.radius(i), 3);
  j["volume"] = m.volume;
  j["solid_fraction"] = m.volume > 0.0 ? nlohmann::json(spheres / m.volume) : nlohmann::json(nullptr);
  nlohmann::json walls = nlohmann::json::array();
  for (std::size_t k = 0; k < m.walls.size(); ++k) {
    const measure::Measurement::WallReading& r = m.walls[k];
    walls.push_back({{"name", w.walls[k].name},
                     {"point", {r.point.x, r.point.y, r.point.z}},
                     {"force", {r.force.x, r.force.y, r.force.z}},
                     {"stress", std::isfinite(r.stress) ? nlohmann::json(r.stress) : nlohmann::json(nullptr)},
                     {"glued_spheres", w.glued[k].count}});
  }
  if (!walls.empty()) j["walls"] = walls;
  return j;
}
}  // namespace

nlohmann::json ranks_summary(const engine::RankShare& share, const std::vector<parallel::Traffic>& traffic, std::int64_t steps) {
  nlohmann::json blocks = nlohmann::json::array(), bytes = nlohmann::json::array(), messages = nlohmann::json::array(),
                 received = nlohmann::json::array();
  for (std::size_t r = 0; r + 1 < share.first_block.size(); ++r) blocks.push_back(share.first_block[r + 1] - share.first_block[r]);
  const double per = 1.0 / static_cast<double>(std::max<std::int64_t>(steps, 1));
  for (const parallel::Traffic& t : traffic)
    bytes.push_back(static_cast<double>(t.bytes) * per), messages.push_back(static_cast<double>(t.messages) * per),
        received.push_back(static_cast<double>(t.received) * per);
  return {{"count", traffic.size()},
          {"blocks", blocks},
          {"imbalance", share.imbalance},
          {"largest_imbalance", share.largest_imbalance},
          {"cuts", share.cuts},
          {"rebalance_threshold", engine::rebalance_threshold},
          {"whole_state_shares", share.whole_shares},
          {"halo_refreshes", share.halo_refreshes},
          {"bytes_per_step", bytes},
          {"received_bytes_per_step", received},
          {"messages_per_step", messages}};
}

nlohmann::json run_summary(const engine::Setup& setup, const engine::Simulation& sim, const engine::RunReport& report,
                           double wall_seconds) {
  const engine::World& w = sim.world();
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : report.stages) {
    nlohmann::json stage = {{"name", s.name}, {"steps", s.steps}, {"time", s.time}, {"ended_by", s.ended_by}};
    if (!s.cycles.empty()) {  // a cyclic stage: its loops and how quasi-static its drive was
      stage["inertial_number"] = s.inertial_number;
      stage["cycles"] = nlohmann::json::array();
      for (const control::CycleResult& c : s.cycles) stage["cycles"].push_back(cycle_json(c));
    }
    stages.push_back(stage);
  }
  const double particle_steps = static_cast<double>(w.particles.size()) * static_cast<double>(report.steps);
  const nlohmann::json law = law_json(setup.law);
  nlohmann::json summary = {{"case", setup.name},
                            {"version", GRANITE_VERSION},
                            {"units", "SI; stress and strain compression positive"},
                            {"law", law},
                            {"counts",
                             {{"particles", w.particles.size()},
                              {"materials", w.materials.size()},
                              {"walls", w.walls.size()},
                              {"contacts", report.final.contacts},
                              {"wall_contacts", report.final.wall_contacts},
                              {"listed_pairs", sim.listed_pairs()},
                              {"neighbour_rebuilds", sim.rebuilds()},
                              {"inner_list_updates", sim.activations() - sim.rebuilds()}}},
                            {"time_step", w.time_step},
                            {"critical_time_step", w.critical_time_step},
                            {"mass_scaling", w.mass_scaling},
                            {"local_damping", w.local_damping},
                            {"affine", w.affine},
                            {"periodic", w.cell.has_value()},
                            {"steps", report.steps},
                            {"simulated_time", w.time},
                            {"wall_time", wall_seconds},
                            {"wall_time_packing", setup.packing_wall_seconds},
                            {"wall_time_stages", report.wall_seconds},
                            {"particle_steps_per_second", report.wall_seconds > 0.0 ? particle_steps / report.wall_seconds : 0.0},
                            {"stages", stages},
                            {"final", final_json(w, report.final)}};
  // The final cell as a case writes it (`[cell] edges`: the edge vectors, m; `velocity_gradient`,
  // 1/s), so a state can be turned back into a case; and the state the run started from.
  if (w.cell) {
    const Mat3& H = w.cell->edges;
    const Mat3& L = w.cell->velocity_gradient;
    nlohmann::json edges = nlohmann::json::array(), gradient = nlohmann::json::array();
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = H.column(k);
      edges.push_back({e.x, e.y, e.z});
      gradient.push_back({L(k, 0), L(k, 1), L(k, 2)});
    }
    summary["cell"] = {
        {"edges", edges}, {"velocity_gradient", gradient}, {"periodic_axes", engine::axis_letters(w.cell->periodic)}};
  }
  if (setup.start) summary["started_from"] = setup.start->source.string();
  return summary;
}

void write_json(const std::filesystem::path& file, const nlohmann::json& j) {
  write_file_atomically(file, j.dump(2) + "\n", "write the summary");
}

}  // namespace granite::io
