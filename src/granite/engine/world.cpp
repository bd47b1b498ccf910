#include "granite/engine/world.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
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

namespace {
// The lattice of a rough wall: a square one across the cell's two periodic axes in the wall's
// plane, as many spheres along each as fit at a spacing of at least a diameter, so the layer
// repeats with the cell; each sphere touches the plane on the domain side.
std::vector<Vec3> glued_lattice(const WallSetup& wall, const boundary::PeriodicCell* cell) {
  const int k = normal_axis(wall.normal);
  if (!cell || k < 0 || !cell->periodic[(k + 1) % 3] || !cell->periodic[(k + 2) % 3])
    throw std::invalid_argument(fmt::format("wall '{}': glued spheres need the cell periodic along both axes in the wall's plane",
                                            wall.name));
  const double r = wall.glued_radius;
  const int a = (k + 1) % 3, b = (k + 2) % 3;
  const double la = cell->width(a), lb = cell->width(b);
  const auto fit = [r](double length) { return std::max<long long>(1, static_cast<long long>(std::floor(length / (2.0 * r)))); };
  const long long na = fit(la), nb = fit(lb);
  if (na * nb > static_cast<long long>(max_glued_spheres))
    throw std::invalid_argument(fmt::format("wall '{}': {} x {} glued spheres, more than the {} a wall may carry: raise glued_radius",
                                            wall.name, na, nb, max_glued_spheres));
  std::vector<Vec3> centres;
  centres.reserve(static_cast<std::size_t>(na * nb));
  const Vec3 ea = cell->edges.column(a) * (1.0 / double(na)), eb = cell->edges.column(b) * (1.0 / double(nb));
  const Vec3 lift = wall.normal * r;
  for (long long i = 0; i < na; ++i)
    for (long long j = 0; j < nb; ++j) {
      Vec3 x = ea * (double(i) + 0.5) + eb * (double(j) + 0.5);
      // On the plane: the wall's coordinate along its axis, then lifted by a radius.
      if (k == 0) x.x = wall.point.x;
      if (k == 1) x.y = wall.point.y;
      if (k == 2) x.z = wall.point.z;
      centres.push_back(x + lift);
    }
  return centres;
}
}  // namespace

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

  if (s.cell.periodic) {
    boundary::PeriodicCell c;
    c.edges = c.reference = s.cell.edges;
    c.velocity_gradient = s.cell.velocity_gradient;
    c.last_velocity_gradient = s.cell.last_velocity_gradient.value_or(s.cell.velocity_gradient);
    c.periodic = s.cell.axes;
    if (!(c.volume() > 0.0)) throw std::invalid_argument("the periodic cell has no volume");
    if (c.fully_periodic() && !s.walls.empty()) throw std::invalid_argument("walls inside a cell periodic along all three axes");
    w.cell = c;
  }
  std::vector<Vec3> normals;
  for (const WallSetup& ws : s.walls) {
    boundary::Wall wall;
    wall.name = ws.name;
    wall.point = ws.point;
    wall.normal = ws.normal / norm(ws.normal);
    wall.velocity = ws.velocity;
    wall.material = ws.material;
    wall.rigid = ws.rigid;
    if (w.cell) {
      const int k = normal_axis(wall.normal);
      if (k < 0 || w.cell->periodic[k])
        throw std::invalid_argument(fmt::format("wall '{}': with a periodic cell, a wall's normal lies along a non-periodic axis", ws.name));
    }
    if (ws.material >= w.materials.size()) throw std::invalid_argument(fmt::format("wall '{}': no material {}", ws.name, ws.material));
    normals.push_back(wall.normal);
    w.walls.push_back(wall);
  }

  // The particles: the case's, then each rough wall's glued spheres.
  std::vector<ParticleSetup> glued;
  w.glued.assign(s.walls.size(), {});
  for (std::size_t k = 0; k < s.walls.size(); ++k) {
    if (!(s.walls[k].glued_radius > 0.0)) continue;
    WallSetup ws = s.walls[k];
    ws.normal = w.walls[k].normal;
    w.glued[k] = {static_cast<std::uint32_t>(s.particles.size() + glued.size()), 0};
    for (const Vec3& x : glued_lattice(ws, w.cell ? &*w.cell : nullptr)) {
      ParticleSetup q;
      q.position = x, q.velocity = ws.velocity, q.radius = ws.glued_radius, q.material = ws.material, q.fixed = true;
      glued.push_back(q);
      ++w.glued[k].count;
    }
  }
  double diameter_sum = 0.0;
  // Exact sizes: a growing vector would hold up to twice its data.
  const std::size_t n = s.particles.size() + glued.size();
  allocate_or_report(fmt::format("the particle store of {} spheres", n), n * (sizeof(Body) + sizeof(Load)),
                     [&] { w.particles.reserve(n), w.initial_positions.reserve(n); });
  for (std::size_t p = 0; p < n; ++p) {
    const ParticleSetup& q = p < s.particles.size() ? s.particles[p] : glued[p - s.particles.size()];
    if (q.material >= w.materials.size()) throw std::invalid_argument(fmt::format("particle {}: no material {}", p, q.material));
    const double mass = q.fixed ? fixed_particle_mass
                                : w.materials[q.material].density * sphere_volume(q.radius) * w.mass_scaling;
    w.particles.add(q.position, q.velocity, q.angular_velocity, q.radius, mass, q.material);
    if (q.tracked) w.tracked.push_back(static_cast<std::uint32_t>(p));
    if (p < s.particles.size()) diameter_sum += 2.0 * q.radius;
  }
  if (s.particles.empty()) throw std::invalid_argument("no particles");
  for (const Body& b : w.particles.body) w.initial_positions.push_back(b.x);
  w.skin = s.integration.skin > 0.0 ? s.integration.skin : 0.1 * diameter_sum / static_cast<double>(s.particles.size());

  w.bounds = domain_bounds(w.cell ? w.cell->periodic : std::array<bool, 3>{}, normals);
  for (int k = 0; k < 3; ++k) w.initial_extent[k] = extent(w, k);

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

double extent(const World& w, int k) {
  const AxisBounds& b = w.bounds[k];
  if (b.periodic) return w.cell->width(k);
  if (b.walled()) return axis_component(w.walls[*b.high].point - w.walls[*b.low].point, k);
  return std::numeric_limits<double>::quiet_NaN();
}

double domain_volume(const World& w) {
  if (w.cell && w.cell->fully_periodic()) return w.cell->volume();
  double v = 1.0;
  for (int k = 0; k < 3; ++k) {
    if (!w.bounds[k].bounded()) return 0.0;
    v *= extent(w, k);
  }
  return v;
}

double initial_domain_volume(const World& w) {
  if (w.cell && w.cell->fully_periodic()) return std::abs(determinant(w.cell->reference));
  return w.initial_extent[0] * w.initial_extent[1] * w.initial_extent[2];
}

Mat3 deformation(const World& w) {
  Mat3 F = w.cell ? w.cell->deformation() : Mat3::identity();
  for (int k = 0; k < 3; ++k)
    if (w.bounds[k].walled()) F(k, k) = extent(w, k) / w.initial_extent[k];
  return F;
}

Vec3 wall_load(const World& w, std::size_t wall) {
  Vec3 f = w.walls[wall].force;
  const World::GluedLayer& layer = w.glued[wall];
  for (std::uint32_t id = layer.first; id < layer.first + layer.count; ++id) f += w.particles.force(w.particles.index_of(id));
  return f;
}

double wall_area(const World& w, std::size_t wall) {
  const int k = normal_axis(w.walls[wall].normal);
  if (k < 0) return std::numeric_limits<double>::quiet_NaN();
  return extent(w, (k + 1) % 3) * extent(w, (k + 2) % 3);
}

double wall_stress(const World& w, std::size_t wall) { return wall_stress(w, wall, wall_load(w, wall)); }

double wall_stress(const World& w, std::size_t wall, const Vec3& load) {
  return -dot(load, w.walls[wall].normal) / wall_area(w, wall);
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
  if (s.cell.has_value() != w.cell.has_value() || (s.cell && s.cell->periodic != w.cell->periodic))
    throw CheckpointError("checkpoint and case disagree on the periodic cell");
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
