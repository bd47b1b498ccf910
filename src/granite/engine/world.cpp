#include "granite/engine/world.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "granite/core/memory.hpp"

namespace granite::engine {

namespace {
double sphere_volume(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }

template <class Radius, class Mass, class MaterialOf>
double smallest_critical_time_step(const LawSetup& law, const std::vector<contact::Material>& materials, std::size_t n,
                                   Radius radius, Mass mass, MaterialOf material) {
  double smallest = 1e300;
  for (std::size_t p = 0; p < n; ++p)
    smallest = std::min({smallest, law.entry().critical_time_step(law.values(), radius(p), mass(p), materials[material(p)]),
                         contact::critical_time_step(law.resistance(), radius(p), mass(p))});
  return smallest;
}
}  // namespace

double critical_time_step(const World& w, const LawSetup& law) {
  const ParticleStore& ps = w.particles;
  return smallest_critical_time_step(
      law, w.materials, ps.size(), [&](std::size_t p) { return ps.radius(p); }, [&](std::size_t p) { return ps.mass(p); },
      [&](std::size_t p) { return ps.material(p); });
}

double critical_time_step(const Setup& s) {
  return smallest_critical_time_step(
      s.law, s.materials, s.particles.size(), [&](std::size_t p) { return s.particles[p].radius; },
      [&](std::size_t p) {
        const ParticleSetup& q = s.particles[p];
        if (q.fixed) return fixed_particle_mass;
        return s.materials[q.material].density * sphere_volume(q.radius) * s.integration.mass_scaling;
      },
      [&](std::size_t p) { return s.particles[p].material; });
}

World build_world(const Setup& s, void (*warn)(const std::string&)) {
  World w;
  w.name = s.name;
  w.materials = s.materials;
  if (w.materials.empty()) throw std::invalid_argument("no materials");
  w.local_damping = s.integration.local_damping;
  w.mass_scaling = s.integration.mass_scaling;
  w.affine = s.integration.affine;
  w.overlap_limit = s.integration.max_overlap;
  w.energy_error_limit = s.integration.energy_error_limit;
  w.gravity = s.integration.gravity;

  double diameter_sum = 0.0;
  // Exact sizes: a growing vector would hold up to twice its data.
  const std::size_t n = s.particles.size();
  allocate_or_report(fmt::format("the particle store of {} spheres", n), n * (sizeof(Body) + sizeof(Load)),
                     [&] { w.particles.reserve(n), w.initial_positions.reserve(n); });
  for (std::size_t p = 0; p < s.particles.size(); ++p) {
    const ParticleSetup& q = s.particles[p];
    if (q.material >= w.materials.size()) throw std::invalid_argument(fmt::format("particle {}: no material {}", p, q.material));
    const double mass = q.fixed ? fixed_particle_mass
                                : w.materials[q.material].density * sphere_volume(q.radius) * w.mass_scaling;
    w.particles.add(q.position, q.velocity, q.angular_velocity, q.radius, mass, q.material);
    if (q.tracked) w.tracked.push_back(static_cast<std::uint32_t>(p));
    diameter_sum += 2.0 * q.radius;
  }
  if (w.particles.size() == 0) throw std::invalid_argument("no particles");
  for (const Body& b : w.particles.body) w.initial_positions.push_back(b.x);
  w.skin = s.integration.skin > 0.0 ? s.integration.skin : 0.1 * diameter_sum / static_cast<double>(w.particles.size());

  if (s.cell.periodic) {
    if (!s.walls.empty()) throw std::invalid_argument("walls inside a fully periodic cell are not supported");
    boundary::PeriodicCell c;
    c.edges = c.reference = s.cell.edges;
    c.velocity_gradient = s.cell.velocity_gradient;
    c.last_velocity_gradient = s.cell.last_velocity_gradient.value_or(s.cell.velocity_gradient);
    if (!(c.volume() > 0.0)) throw std::invalid_argument("the periodic cell has no volume");
    w.cell = c;
  }
  for (const WallSetup& ws : s.walls) {
    boundary::Wall wall;
    wall.name = ws.name;
    wall.point = ws.point;
    wall.normal = ws.normal / norm(ws.normal);
    wall.velocity = ws.velocity;
    wall.material = ws.material;
    wall.rigid = ws.rigid;
    w.walls.push_back(wall);
  }

  // Reduced material constants, tabulated once (contact/pair.hpp does the combination).
  const std::size_t nm = w.materials.size();
  for (std::size_t a = 0; a < nm; ++a)
    for (std::size_t b = 0; b < nm; ++b)
      w.material_pairs.push_back(contact::combine(contact::Body::sphere(1.0, 1.0, w.materials[a]),
                                                  contact::Body::sphere(1.0, 1.0, w.materials[b])));
  for (std::size_t a = 0; a < nm; ++a)
    for (const boundary::Wall& wall : w.walls)
      w.wall_pairs.push_back(contact::combine(contact::Body::sphere(1.0, 1.0, w.materials[a]),
                                              contact::Body::wall(w.materials[wall.material], wall.rigid)));

  w.critical_time_step = critical_time_step(w, s.law);
  if (s.integration.time_step > 0.0) {
    w.time_step = s.integration.time_step;
    if (w.time_step > s.integration.time_step_fraction * w.critical_time_step && warn)
      warn(fmt::format("time step {:.4g} s exceeds {} x the critical estimate {:.4g} s", w.time_step,
                       s.integration.time_step_fraction, w.critical_time_step));
  } else {
    w.time_step = s.integration.time_step_fraction * w.critical_time_step;
  }
  return w;
}

void save_state(const World& w, BinaryWriter& out) {
  const ParticleStore& ps = w.particles;
  ps.save(out);
  out.put(w.initial_positions), out.put(w.tracked);
  out.put(w.cell.has_value());
  if (w.cell) out.put(*w.cell);
  out.put<std::uint64_t>(w.walls.size());
  for (const auto& wall : w.walls) out.put(wall.point), out.put(wall.velocity);
  out.put(w.time_step), out.put(w.gravity), out.put(w.time), out.put(w.step), out.put(w.energy), out.put(w.initial_energy);
}

SavedWorld read_saved_world(BinaryReader& in, ParticleStore& ps) {
  SavedWorld s;
  ps.restore(in);
  if (!ps.consistent() || !ps.ids_valid()) throw CheckpointError("the saved particle tables are corrupt");
  in.get(s.initial_positions), in.get(s.tracked);
  if (in.get<bool>()) s.cell = in.get<boundary::PeriodicCell>();
  const auto walls = in.get<std::uint64_t>();
  if (walls > max_walls) throw CheckpointError("the saved wall table is corrupt");
  for (std::uint64_t k = 0; k < walls; ++k) {
    const Vec3 point = in.get<Vec3>();
    s.walls.emplace_back(point, in.get<Vec3>());
  }
  s.time_step = in.get<double>();
  s.gravity = in.get<Vec3>();
  s.time = in.get<double>();
  s.step = in.get<std::int64_t>();
  s.energy = in.get<EnergyLedger>();
  s.initial_energy = in.get<double>();
  return s;
}

void load_state(World& w, BinaryReader& in) {
  ParticleStore& ps = w.particles;
  const std::size_t n = ps.size();
  const auto tracked = w.tracked.size();
  SavedWorld s = read_saved_world(in, ps);
  if (ps.size() != n) throw CheckpointError("checkpoint holds another number of particles than the case");
  if (s.initial_positions.size() != n || s.tracked.size() != tracked) throw CheckpointError("checkpoint particle tables are corrupt");
  for (std::size_t p = 0; p < n; ++p)
    if (ps.material(p) >= w.materials.size()) throw CheckpointError("checkpoint particle tables are corrupt");
  for (std::uint32_t id : s.tracked)
    if (id >= n) throw CheckpointError("checkpoint particle tables are corrupt");
  if (s.cell.has_value() != w.cell.has_value()) throw CheckpointError("checkpoint and case disagree on the periodic cell");
  if (s.walls.size() != w.walls.size()) throw CheckpointError("checkpoint holds another number of walls than the case");
  w.initial_positions = std::move(s.initial_positions);
  w.tracked = std::move(s.tracked);
  if (w.cell) *w.cell = *s.cell;
  for (std::size_t k = 0; k < w.walls.size(); ++k) w.walls[k].point = s.walls[k].first, w.walls[k].velocity = s.walls[k].second;
  w.time_step = s.time_step;
  w.gravity = s.gravity;
  w.time = s.time;
  w.step = s.step;
  w.energy = s.energy;
  w.initial_energy = s.initial_energy;
}

}  // namespace granite::engine
