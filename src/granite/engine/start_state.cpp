#include "granite/engine/start_state.hpp"

#include "granite/engine/simulation.hpp"

namespace granite::engine {

void write_start_state(const Simulation& sim, BinaryWriter& out) {
  const World& w = sim.world();
  out.put(sim.history_kind());
  out.put<std::uint64_t>(w.walls.size());
  for (const auto& wall : w.walls) out.put(wall.name);
  out.put(static_cast<std::uint32_t>(w.materials.size()));
  sim.save_on_root(out);
}

StartHeader read_start_header(BinaryReader& in) {
  StartHeader h;
  h.law = in.get_string();
  const auto walls = in.get<std::uint64_t>();
  if (walls > max_walls) throw CheckpointError("the saved wall table is corrupt");
  for (std::uint64_t k = 0; k < walls; ++k) h.walls.push_back(in.get_string());
  h.materials = in.get<std::uint32_t>();
  return h;
}

StartState read_start_state(BinaryReader& in) {
  StartState s;
  s.header = read_start_header(in);
  s.world = read_saved_world(in, s.particles);
  s.energy_set = in.get<bool>();
  s.lists = in.get_string();
  const std::size_t n = s.particles.size();
  if (n == 0 || s.world.initial_positions.size() != n || s.world.walls.size() != s.header.walls.size())
    throw CheckpointError("the saved state is corrupt");
  for (std::size_t p = 0; p < n; ++p)
    if (s.particles.material(p) >= s.header.materials) throw CheckpointError("the saved particle tables are corrupt");
  return s;
}

std::vector<ParticleSetup> particles_by_id(const StartState& s) {
  const ParticleStore& ps = s.particles;
  std::vector<ParticleSetup> out(ps.size());
  for (std::size_t k = 0; k < ps.size(); ++k) {
    ParticleSetup& p = out[ps.id(k)];
    p.position = ps.position(k);
    p.velocity = ps.velocity(k);
    p.angular_velocity = ps.spin(k);
    p.radius = ps.radius(k);
    p.material = ps.material(k);
    p.fixed = ps.fixed(k);
  }
  for (const std::uint32_t id : s.world.tracked) out[id].tracked = true;
  return out;
}

CellSetup cell_of(const StartState& s) {
  CellSetup c;
  c.periodic = true;
  c.axes = s.world.cell->periodic;
  c.edges = s.world.cell->edges;
  c.velocity_gradient = s.world.cell->velocity_gradient;
  c.last_velocity_gradient = s.world.cell->last_velocity_gradient;
  return c;
}

}  // namespace granite::engine
