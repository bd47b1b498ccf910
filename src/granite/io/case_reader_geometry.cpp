// The case reader's cell, walls and listed particles, and the checks across them (case_reader.hpp).
#include "granite/io/case_reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "granite/boundary/periodic_cell.hpp"
#include "granite/core/clip.hpp"

namespace granite::io::case_reader {

namespace {

// ---------------------------------------------------------------------------------------------
// The periodic image of a separation, for the overlap check (the cell's geometry, when there is one).

class Images {
 public:
  explicit Images(const engine::CellSetup& cell) {
    if (cell.periodic) geometry_.emplace(cell.edges, cell.axes);
  }
  Vec3 shortest(const Vec3& d) const { return geometry_ ? geometry_->minimum_image(d) : d; }

 private:
  std::optional<boundary::CellGeometry> geometry_;
};

// Round-off allowance for particles that are meant to touch exactly.
constexpr double touch_tolerance = 1e-9;

// Particles binned on a grid at least one largest diameter wide (in the cell's fractional
// coordinates when it is periodic, on the bounding box otherwise), so that every particle within
// a diameter of another lies in its bin or one of the 26 around it.
class ParticleBins {
 public:
  ParticleBins(const engine::CellSetup& cell, const std::vector<engine::ParticleSetup>& ps)
      : periodic_(cell.periodic), wraps_(cell.periodic ? cell.axes : std::array<bool, 3>{}), ps_(ps) {
    double diameter = 0.0;
    for (const auto& p : ps) diameter = std::max(diameter, 2.0 * p.radius);
    if (periodic_) {
      inverse_ = inverse(cell.edges);
      const double volume = std::abs(determinant(cell.edges));
      for (int a = 0; a < 3; ++a) {
        const Vec3 u = cell.edges.column((a + 1) % 3), v = cell.edges.column((a + 2) % 3);
        count_[a] = bins_along(volume / norm(cross(u, v)), diameter);
      }
    } else {
      for (int a = 0; a < 3; ++a) low_[a] = high_[a] = ps.empty() ? 0.0 : at(ps[0].position, a);
      for (const auto& p : ps)
        for (int a = 0; a < 3; ++a)
          low_[a] = std::min(low_[a], at(p.position, a)), high_[a] = std::max(high_[a], at(p.position, a));
      for (int a = 0; a < 3; ++a) count_[a] = bins_along(high_[a] - low_[a], diameter);
    }
  }

  void add(std::size_t p) { bins_[key(bin_of(p))].push_back(p); }

  // Calls visit(i) for each added particle in p's bin and those around it (each bin once).
  template <class Visit>
  void for_neighbours(std::size_t p, Visit visit) const {
    const std::array<std::int64_t, 3> b = bin_of(p);
    std::array<std::int64_t, 27> seen{};
    std::size_t count = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          std::array<std::int64_t, 3> n{b[0] + dx, b[1] + dy, b[2] + dz};
          bool inside = true;
          for (int a = 0; a < 3; ++a) {
            if (wraps_[a]) n[a] = ((n[a] % count_[a]) + count_[a]) % count_[a];
            inside = inside && n[a] >= 0 && n[a] < count_[a];
          }
          if (!inside) continue;
          const std::int64_t k = key(n);
          if (std::find(seen.begin(), seen.begin() + count, k) != seen.begin() + count) continue;  // wrapped onto one seen
          seen[count++] = k;
          if (const auto it = bins_.find(k); it != bins_.end())
            for (const std::size_t i : it->second) visit(i);
        }
  }

 private:
  static std::int64_t bins_along(double length, double diameter) {
    if (!(diameter > 0.0) || !(length > 0.0)) return 1;
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::min(length / diameter, 1e6)), 1, 1000);
  }
  std::array<std::int64_t, 3> bin_of(std::size_t p) const {
    std::array<std::int64_t, 3> b{};
    const Vec3& x = ps_[p].position;
    const Vec3 s = periodic_ ? inverse_ * x : x;
    for (int a = 0; a < 3; ++a) {
      // Along a box's non-periodic axis, a fraction outside [0, 1) falls in an end bin (clamped).
      const double f = periodic_ ? at(s, a) - (wraps_[a] ? std::floor(at(s, a)) : 0.0)
                                 : (high_[a] > low_[a] ? (at(x, a) - low_[a]) / (high_[a] - low_[a]) : 0.0);
      b[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(f * static_cast<double>(count_[a])), 0, count_[a] - 1);
    }
    return b;
  }
  std::int64_t key(const std::array<std::int64_t, 3>& b) const { return (b[0] * count_[1] + b[1]) * count_[2] + b[2]; }
  static double at(const Vec3& v, int a) { return a == 0 ? v.x : a == 1 ? v.y : v.z; }

  bool periodic_;
  std::array<bool, 3> wraps_;  // the periodic axes
  const std::vector<engine::ParticleSetup>& ps_;
  Mat3 inverse_;
  std::array<double, 3> low_{}, high_{};
  std::array<std::int64_t, 3> count_{1, 1, 1};
  std::unordered_map<std::int64_t, std::vector<std::size_t>> bins_;
};

}  // namespace

void Reader::read_cell() {
  std::optional<Table> cell = root_.table("cell");
  if (packing_line_ != 0 && !gas_ && !packing_fills_cell_) {
    if (cell) fail_together(packing_line_, "[packing]", cell->line(), "[cell]", "the saved state has no periodic cell");
    return;
  }
  if (!cell) {
    if (gas_)
      cx_.fail(packing_line_,
               "key 'packing': a gas fills the box that [cell] gives: add [cell] with size = [x, y, z] (and "
               "periodic_axes, or periodic = false, for the walls to bound the rest)");
    if (packing_line_ != 0) s_.cell.periodic = true;  // the packing's cell, set by generate() or the saved state
    return;
  }
  engine::CellSetup& c = s_.cell;
  c.periodic = cell->boolean("periodic").value_or(true);
  if (packing_line_ != 0 && !gas_) {
    // The packing sets the cell; [cell] may only add a velocity gradient.
    for (std::string_view key : {"size", "edges", "periodic_axes"})
      if (cell->has(key))
        fail_together(packing_line_, "[packing]", cell->line(key), fmt::format("cell.{}", key),
                      "the packing sets the periodic cell; with [packing], [cell] may only give velocity_gradient");
    if (!c.periodic) cell->fail("periodic", "a [packing] fills a periodic cell: remove periodic = false");
    if (const auto gradient = cell->matrix("velocity_gradient")) c.velocity_gradient = *gradient;
    cell->finish();
    return;
  }
  if (const auto axes = cell->string("periodic_axes")) {
    if (!c.periodic) cell->fail("periodic_axes", "with periodic = false the cell repeats along no axis: remove one of the two");
    c.axes = {false, false, false};
    for (const char a : *axes) {
      const std::size_t k = std::string_view("xyz").find(a);
      if (k == std::string_view::npos || c.axes[k])
        cell->fail("periodic_axes", fmt::format("expected some of the letters x, y, z, each once (\"xy\": periodic along x "
                                                "and y, walls across z), got \"{}\"",
                                                clipped(*axes)));
      c.axes[k] = true;
    }
    if (axes->empty()) cell->fail("periodic_axes", "expected some of the letters x, y, z; for none, set periodic = false");
  }
  const bool box = !fully_periodic();
  if (cell->has("size") && cell->has("edges"))
    cell->fail(cell->line("size") >= cell->line("edges") ? "size" : "edges", "give size or edges, not both");
  if (const auto size = cell->vector("size")) {
    c.edges = Mat3::diagonal(size->x, size->y, size->z);
  } else if (cell->has("edges") && ((c.periodic && box) || gas_)) {
    cell->fail("edges", gas_ && !c.periodic ? "a gas fills an orthogonal box: give size = [x, y, z]"
                                            : "a cell periodic along some axes only is an orthogonal box, its other "
                                              "directions bounded by walls: give size = [x, y, z]");
  } else if (const auto rows = cell->matrix("edges")) {
    c.edges = transpose(*rows);  // edges[k] is the k-th column of H
    const double volume = determinant(c.edges);
    const double scale = norm(c.edges.column(0)) * norm(c.edges.column(1)) * norm(c.edges.column(2));
    if (!(std::abs(volume) > 1e-9 * scale))
      cell->fail("edges", "the three edge vectors are degenerate (coplanar or zero): the cell has no volume");
    if (volume < 0.0) cell->fail("edges", "the three edge vectors are left-handed (det H < 0): swap two of them");
  } else {
    cell->fail_missing("size", "give size = [x, y, z] or edges = [[...], [...], [...]]");
  }
  if (const auto gradient = cell->matrix("velocity_gradient")) {
    if (!c.periodic) cell->fail("velocity_gradient", "needs a periodic cell (cell.periodic is false)");
    check_gradient(*cell, "velocity_gradient", *gradient);
    c.velocity_gradient = *gradient;
  }
  if (gas_) {
    gas_->box = {c.edges(0, 0), c.edges(1, 1), c.edges(2, 2)};
    gas_->periodic = c.periodic ? c.axes : std::array<bool, 3>{};
  }
  cell->finish();
}

void Reader::check_gradient(Table& t, std::string_view key, const Mat3& L) const {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (L(i, j) != 0.0 && (!s_.cell.axes[i] || !s_.cell.axes[j]))
        t.fail(key, fmt::format("L[{}][{}] = {} moves the cell along {}, which is not periodic (cell.periodic_axes = "
                                "\"{}\"): walls bound that direction; move them with the stage's wall_velocity",
                                i, j, format_double(L(i, j)), "xyz"[s_.cell.axes[i] ? j : i], periodic_axes()));
}

void Reader::read_walls() {
  std::vector<Table> tables = root_.tables("wall", max_walls, "every wall is checked against every particle");
  if (!tables.empty() && fully_periodic()) {
    if (packing_line_ != 0 && !gas_)
      fail_together(packing_line_, "[packing]", tables.front().line(), "[[wall]]",
                    "the packing fills the whole periodic cell, so a wall would cut through it");
    cx_.fail(tables.front().line(),
             fmt::format("key '{}': the cell is periodic along x, y and z, so a wall would be walled and periodic in the "
                         "same direction: make the walled axes non-periodic (cell.periodic_axes = \"xy\" for walls across z)",
                         tables.front().path()));
  }
  for (Table& w : tables) {
    engine::WallSetup wall;
    wall.name = w.name("name", NameUse::csv_field);  // a field of walls.csv
    for (std::size_t i = 0; i < s_.walls.size(); ++i)
      if (s_.walls[i].name == wall.name)
        w.fail("name", fmt::format("duplicate wall name \"{}\" (wall[{}] has it)", wall.name, i));
    const auto point = w.vector("point");
    if (!point) w.fail_missing("point");
    wall.point = *point;
    wall_lines_.push_back(w.line("point"));
    const auto normal = w.vector("normal");
    if (!normal) w.fail_missing("normal");
    // Scaled by its largest component first: a normal of 1e200s has no representable length.
    const double largest = std::max({std::abs(normal->x), std::abs(normal->y), std::abs(normal->z)});
    if (!(largest > 0.0)) w.fail("normal", "expected a non-zero vector, got [0, 0, 0]");
    const Vec3 scaled = *normal / largest;
    wall.normal = scaled / norm(scaled);
    const int axis = engine::normal_axis(wall.normal);
    if (s_.cell.periodic) {
      std::string walled;
      for (int k = 0; k < 3; ++k)
        if (!s_.cell.axes[k]) walled += fmt::format("{}{}", walled.empty() ? "" : " or ", "xyz"[k]);
      if (axis < 0)
        w.fail("normal", fmt::format("the cell is periodic along {}: a wall must be normal to a non-periodic axis ({}), so "
                                     "that no periodic image reaches through it; got [{}, {}, {}]",
                                     periodic_axes(), walled, format_double(normal->x), format_double(normal->y),
                                     format_double(normal->z)));
      if (s_.cell.axes[axis])
        w.fail("normal", fmt::format("the cell is periodic along {}, so a wall normal to it would be walled and periodic in "
                                     "the same direction: walls go across {} (cell.periodic_axes)",
                                     "xyz"[axis], walled));
    }
    wall.velocity = w.vector("velocity").value_or(Vec3{});
    wall.material = material_of(w);
    wall.rigid = w.boolean("rigid").value_or(true);
    if (const auto glued = w.number("glued_radius")) {
      if (start_)
        w.fail("glued_radius",
               "a case that starts from a saved state takes its particles from it, and a rough wall's glued "
               "spheres are particles the wall makes: prepare and test with rough walls in one case, or "
               "use smooth walls here");
      if (!s_.cell.periodic || axis < 0 || !s_.cell.axes[(axis + 1) % 3] || !s_.cell.axes[(axis + 2) % 3])
        w.fail("glued_radius",
               "a rough wall fills its plane with glued spheres across the periodic cell: it needs the "
               "cell periodic along both axes in the wall's plane (cell.periodic_axes)");
      wall.glued_radius = *glued;
    }
    w.finish();
    s_.walls.push_back(std::move(wall));
  }
}

engine::DomainBounds Reader::bounds() const {
  std::vector<Vec3> normals;
  for (const engine::WallSetup& w : s_.walls) normals.push_back(w.normal);
  return engine::domain_bounds(s_.cell.periodic ? s_.cell.axes : std::array<bool, 3>{}, normals);
}

void Reader::read_particles() {
  std::vector<Table> tables = root_.tables("particle", max_listed_particles, "use a [packing] for more");
  if (!tables.empty() && packing_line_ != 0)
    fail_together(packing_line_, "[packing]", tables.front().line(), "[[particle]]",
                  "the packing generates the particles; remove one of them");
  for (Table& p : tables) {
    engine::ParticleSetup particle;
    const auto position = p.vector("position");
    if (!position) p.fail_missing("position");
    particle.position = *position;
    particle.velocity = p.vector("velocity").value_or(Vec3{});
    particle.angular_velocity = p.vector("angular_velocity").value_or(Vec3{});
    particle.radius = p.required_number("radius");
    particle.material = material_of(p);
    particle.tracked = p.boolean("track").value_or(false);
    particle.fixed = p.boolean("fixed").value_or(false);
    p.finish();
    position_lines_.push_back(p.line("position"));
    s_.particles.push_back(particle);
  }
}

void Reader::check_particles() const {
  if (packing_line_ != 0) return;  // generated; touching and overlapping by design
  const auto& ps = s_.particles;
  if (ps.empty()) cx_.fail(1, "no particles: add [[particle]] entries or a [packing] table");
  if (s_.integration.allow_initial_overlap) return;
  const char* allow = "set integration.allow_initial_overlap = true to allow it";
  for (std::size_t i = 0; i < ps.size(); ++i)
    for (const engine::WallSetup& w : s_.walls) {
      const double distance = dot(ps[i].position - w.point, w.normal);
      if (distance < wall_reach(w, ps[i].radius) * (1.0 - touch_tolerance))
        cx_.fail(position_lines_[i],
                 fmt::format("particle[{}] overlaps or lies behind wall '{}': its centre is {:.6g} m from the plane, "
                             "less than its radius {:.6g} m{} ({})",
                             i, w.name, distance, ps[i].radius,
                             w.glued_radius > 0.0 ? fmt::format(" plus the glued layer's {:.6g} m", 2.0 * w.glued_radius) : "",
                             allow));
    }
  const Images images(s_.cell);
  const auto overlap = [&](std::size_t i, std::size_t j) {
    const Vec3 d = images.shortest(ps[j].position - ps[i].position);
    const double contact = (ps[i].radius + ps[j].radius) * (1.0 - touch_tolerance);
    return dot(d, d) < contact * contact;
  };
  // The first overlapping pair in (j, then i) order, as the all-pairs loop would find it, but
  // through bins one largest diameter wide: O(N), where that loop took minutes at 10^5 particles.
  ParticleBins bins(s_.cell, ps);
  for (std::size_t j = 0; j < ps.size(); ++j) {
    std::size_t first = j;
    bins.for_neighbours(j, [&](std::size_t i) {
      if (i < first && overlap(i, j)) first = i;
    });
    if (first < j) {
      const Vec3 d = images.shortest(ps[j].position - ps[first].position);
      cx_.fail(position_lines_[j], fmt::format("particle[{}] and particle[{}] overlap: their centres are {:.6g} m apart, less "
                                               "than the sum of their radii {:.6g} m ({})",
                                               first, j, norm(d), ps[first].radius + ps[j].radius, allow));
    }
    bins.add(j);
  }
}

void Reader::check_gas_clear_of_walls() const {
  if (!gas_) return;
  for (std::size_t k = 0; k < s_.walls.size(); ++k) {
    const engine::WallSetup& w = s_.walls[k];
    for (std::size_t i = 0; i < s_.particles.size(); ++i) {
      const engine::ParticleSetup& p = s_.particles[i];
      const double distance = dot(p.position - w.point, w.normal), reach = wall_reach(w, p.radius);
      if (distance < reach)
        cx_.fail(wall_lines_[k],
                 fmt::format(
                     "key 'wall[{}].point': wall '{}' cuts into the gas: sphere {}'s centre is {:.6g} m from its "
                     "plane, less than {:.6g} m (its radius{}); the gas keeps a radius from every face of the box "
                     "that is not periodic: put the wall on the face{}",
                     k, w.name, i, distance, reach, w.glued_radius > 0.0 ? " and the glued layer" : "",
                     w.glued_radius > 0.0 ? fmt::format(", moved out by the glued layer's {:.6g} m", 2.0 * w.glued_radius) : ""));
    }
  }
}

void Reader::check_derived() {
  const engine::IntegrationSetup& i = s_.integration;
  if (s_.particles.empty()) return;
  const double critical = engine::critical_time_step(s_);
  if (!std::isnormal(critical) || critical >= 1e300)
    cx_.fail(packing_line_ != 0 ? packing_line_ : position_lines_.front(),
             fmt::format("the critical time step estimate comes out as {:.4g} s: the particles' masses or their "
                         "materials' moduli are beyond what double precision can step",
                         critical));
  double largest = 0.0;
  for (const auto& p : s_.particles) largest = std::max(largest, 2.0 * p.radius);
  if (i.skin > max_skin_diameters * largest)
    cx_.fail_key(skin_line_, "integration.skin",
                 fmt::format("expected a skin of at most {} x the largest diameter ({:.4g} m): a wider one lists nearly "
                             "every pair, got {:.4g} m",
                             max_skin_diameters, max_skin_diameters * largest, i.skin));
  if (i.time_step <= 0.0 || i.allow_unstable_time_step) return;
  if (i.time_step > engine::unstable_time_step_factor * critical)
    cx_.fail_key(time_step_line_, "integration.time_step",
                 fmt::format("{} s is {:.3g} x the critical estimate {:.4g} s (more than {} x: the integration would be "
                             "unstable); use time_step_fraction, a smaller time_step, or set "
                             "integration.allow_unstable_time_step = true",
                             format_double(i.time_step), i.time_step / critical, critical, engine::unstable_time_step_factor));
}

}  // namespace granite::io::case_reader
