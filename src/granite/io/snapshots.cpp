#include "granite/io/snapshots.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iterator>
#include <optional>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "granite/io/files.hpp"

namespace granite::io {

namespace {

// Called just after a measuring step, whose forces are those of the positions before it: the
// outputs are written for that instant, t = time - dt. x(t) = (I + L dt)^-1 (x(t + dt) - v dt),
// H(t) = (I + L dt)^-1 H(t + dt), and the leapfrog's velocity and spin at t are the half-step
// values less a(t) dt/2 (a from the contact forces and gravity).
class Rewind {
 public:
  explicit Rewind(const engine::World& w)
      : w_(w), back_(w.cell ? inverse(Mat3::identity() + w.cell->velocity_gradient * w.time_step) : Mat3::identity()) {}
  Vec3 position(std::uint32_t p) const { return back_ * (w_.particles.position(p) - w_.particles.velocity(p) * w_.time_step); }
  // Total velocity, v' + L x, at the particle's position x(t).
  Vec3 velocity(std::uint32_t p, const Vec3& x) const {
    const engine::ParticleStore& ps = w_.particles;
    const Vec3 v = driven(p) ? ps.velocity(p) : ps.velocity(p) - (ps.force(p) / ps.mass(p) + w_.gravity) * (0.5 * w_.time_step);
    return w_.cell ? v + w_.cell->velocity_gradient * x : v;
  }
  Vec3 spin(std::uint32_t p) const {
    const engine::ParticleStore& ps = w_.particles;
    return driven(p) ? ps.spin(p) : ps.spin(p) - ps.torque(p) * (0.5 * w_.time_step / ps.inertia(p));
  }
  Mat3 edges() const { return back_ * w_.cell->edges; }

 private:
  // Moved by their own velocity or the cell, not by forces.
  bool driven(std::uint32_t p) const { return w_.particles.fixed(p) || w_.affine; }
  const engine::World& w_;
  Mat3 back_;
};

// Shortest representation that reads back to the same double, so tables and snapshots agree.
void append(std::string& s, double value) { fmt::format_to(std::back_inserter(s), "{}", value); }
void append(std::string& s, const Vec3& v) { fmt::format_to(std::back_inserter(s), "{} {} {}", v.x, v.y, v.z); }
void append(std::string& s, std::int64_t value) { fmt::format_to(std::back_inserter(s), "{}", value); }

// One ascii DataArray of n values get(k) of `type`: doubles, Vec3s (3 components) or integers.
template <class Get>
void data_array(std::string& s, std::string_view name, std::string_view type, std::size_t n, Get get) {
  using Value = decltype(get(std::size_t{}));
  const int components = std::is_same_v<Value, Vec3> ? 3 : 1;
  fmt::format_to(std::back_inserter(s), "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">\n", type,
                 name, components);
  for (std::size_t k = 0; k < n; ++k) {
    if constexpr (std::is_integral_v<Value>)
      append(s, static_cast<std::int64_t>(get(k)));
    else
      append(s, get(k));
    s += '\n';
  }
  s += "</DataArray>\n";
}

constexpr std::string_view vtk_header =
    "<?xml version=\"1.0\"?>\n<VTKFile type=\"{}\" version=\"{}\" byte_order=\"LittleEndian\">\n";

// A contact's normal (from i to j, or from i to the wall) and its force on j split along it.
struct ContactForces {
  Vec3 normal, normal_force, tangential_force;
  double magnitude;  // f . n, positive when the contact pushes the two apart
};
ContactForces split(const measure::ContactRecord& r) {
  const double length = norm(r.branch);
  const Vec3 n = length > 0 ? r.branch / length : Vec3{};
  const double fn = dot(r.force_on_j, n);
  return {n, n * fn, r.force_on_j - n * fn, fn};
}

std::string particles_vtp(const engine::ParticleStore& ps, const std::vector<Vec3>& x, const std::vector<Vec3>& v,
                          const std::vector<Vec3>& spin) {
  const std::size_t n = ps.size();
  std::string s = fmt::format(vtk_header, "PolyData", "0.1");
  s += fmt::format(
      "<PolyData>\n<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"0\">\n",
      n, n);
  s += "<Points>\n";
  data_array(s, "position", "Float64", n, [&](std::size_t p) { return x[p]; });
  s += "</Points>\n<PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  data_array(s, "id", "UInt32", n, [&](std::size_t p) { return ps.id(p); });
  data_array(s, "radius", "Float64", n, [&](std::size_t p) { return ps.radius(p); });
  data_array(s, "velocity", "Float64", n, [&](std::size_t p) { return v[p]; });
  data_array(s, "angular_velocity", "Float64", n, [&](std::size_t p) { return spin[p]; });
  data_array(s, "force", "Float64", n, [&](std::size_t p) { return ps.force(p); });
  data_array(s, "material", "UInt32", n, [&](std::size_t p) { return ps.material(p); });
  s += "</PointData>\n<Verts>\n";
  data_array(s, "connectivity", "Int64", n, [](std::size_t p) { return p; });
  data_array(s, "offsets", "Int64", n, [](std::size_t p) { return p + 1; });
  s += "</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  return s;
}

// The contacts as lines from i's centre along the branch (to j's image centre, so a line never
// spans the cell, or to the contact point on a wall).
std::string contacts_vtp(const engine::ParticleStore& ps, const std::vector<measure::ContactRecord>& records,
                         const std::vector<Vec3>& x) {
  const std::size_t c = records.size();
  std::vector<ContactForces> f(c);
  for (std::size_t k = 0; k < c; ++k) f[k] = split(records[k]);
  std::string s = fmt::format(vtk_header, "PolyData", "0.1");
  s += fmt::format(
      "<PolyData>\n<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"0\">\n",
      2 * c, c);
  s += "<Points>\n";
  data_array(s, "position", "Float64", 2 * c, [&](std::size_t e) {
    const measure::ContactRecord& r = records[e / 2];
    return e % 2 == 0 ? x[r.i] : x[r.i] + r.branch;
  });
  s += "</Points>\n<CellData Scalars=\"normal_force\" Vectors=\"force\">\n";
  const auto wall = [&](std::size_t k) { return records[k].j == UINT32_MAX; };
  data_array(s, "id_i", "UInt32", c, [&](std::size_t k) { return ps.id(records[k].i); });
  data_array(s, "id_j", "Int64", c,
             [&](std::size_t k) { return wall(k) ? std::int64_t{-1} : std::int64_t{ps.id(records[k].j)}; });
  data_array(s, "wall", "Int64", c, [&](std::size_t k) { return wall(k) ? std::int64_t{records[k].wall} : std::int64_t{-1}; });
  data_array(s, "force", "Float64", c, [&](std::size_t k) { return records[k].force_on_j; });
  data_array(s, "normal_force", "Float64", c, [&](std::size_t k) { return f[k].magnitude; });
  data_array(s, "tangential_force", "Float64", c, [&](std::size_t k) { return f[k].tangential_force; });
  data_array(s, "normal", "Float64", c, [&](std::size_t k) { return f[k].normal; });
  data_array(s, "branch", "Float64", c, [&](std::size_t k) { return records[k].branch; });
  data_array(s, "sliding", "UInt8", c, [&](std::size_t k) { return std::uint8_t{records[k].sliding}; });
  s += "</CellData>\n<Lines>\n";
  data_array(s, "connectivity", "Int64", 2 * c, [](std::size_t e) { return e; });
  data_array(s, "offsets", "Int64", c, [](std::size_t k) { return 2 * k + 2; });
  s += "</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  return s;
}

// The same contacts, one row each, for scripts (docs/output.md gives the units).
std::string contacts_csv(const engine::ParticleStore& ps, const std::vector<measure::ContactRecord>& records) {
  std::string s =
      "id_i,id_j,wall,branch_x,branch_y,branch_z,normal_force_x,normal_force_y,normal_force_z,"
      "tangential_force_x,tangential_force_y,tangential_force_z,normal_force,sliding\n";
  for (const measure::ContactRecord& r : records) {
    const ContactForces f = split(r);
    const bool wall = r.j == UINT32_MAX;
    fmt::format_to(std::back_inserter(s), "{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", ps.id(r.i),
                   wall ? std::int64_t{-1} : std::int64_t{ps.id(r.j)}, wall ? std::int64_t{r.wall} : std::int64_t{-1}, r.branch.x,
                   r.branch.y, r.branch.z, f.normal_force.x, f.normal_force.y, f.normal_force.z, f.tangential_force.x,
                   f.tangential_force.y, f.tangential_force.z, f.magnitude, int{r.sliding});
  }
  return s;
}

// The cell as one hexahedron: the corners H s for s in {0, 1}^3, in VTK's order (the face s3 = 0
// counter-clockwise, then s3 = 1), with its volume and H.
std::string cell_vtu(const Mat3& h) {
  constexpr int corners[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  std::string s = fmt::format(vtk_header, "UnstructuredGrid", "0.1");
  s += "<UnstructuredGrid>\n<Piece NumberOfPoints=\"8\" NumberOfCells=\"1\">\n<Points>\n";
  data_array(s, "position", "Float64", 8,
             [&](std::size_t k) { return boundary::image_shift(h, corners[k][0], corners[k][1], corners[k][2]); });
  s += "</Points>\n<CellData>\n";
  data_array(s, "volume", "Float64", 1, [&](std::size_t) { return std::abs(determinant(h)); });
  s += "<DataArray type=\"Float64\" Name=\"edges\" NumberOfComponents=\"9\" format=\"ascii\">\n";
  for (int i = 0; i < 3; ++i) fmt::format_to(std::back_inserter(s), "{} {} {}\n", h(i, 0), h(i, 1), h(i, 2));
  s += "</DataArray>\n</CellData>\n<Cells>\n";
  data_array(s, "connectivity", "Int64", 8, [](std::size_t k) { return k; });
  data_array(s, "offsets", "Int64", 1, [](std::size_t) { return 8; });
  data_array(s, "types", "UInt8", 1, [](std::size_t) { return 12; });  // VTK_HEXAHEDRON
  s += "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  return s;
}

std::string multiblock_vtm(const std::vector<std::string>& files, bool cell) {
  std::string s = fmt::format(vtk_header, "vtkMultiBlockDataSet", "1.0");
  s += "<vtkMultiBlockDataSet>\n";
  constexpr std::string_view names[] = {"particles", "contacts", "cell"};
  for (std::size_t k = 0; k < (cell ? 3u : 2u); ++k)
    s += fmt::format("<DataSet index=\"{}\" name=\"{}\" file=\"{}\"/>\n", k, names[k], files[k + 1]);
  s += "</vtkMultiBlockDataSet>\n</VTKFile>\n";
  return s;
}

}  // namespace

std::vector<std::string> snapshot_files(const std::string& name, bool cell) {
  const std::string stem = std::filesystem::path(name).stem().string();
  std::vector<std::string> files{name, stem + "_particles.vtp", stem + "_contacts.vtp"};
  if (cell) files.push_back(stem + "_cell.vtu");
  files.push_back(stem + "_contacts.csv");
  return files;
}

void ParticlesCsv::write(const engine::World& w) {
  const engine::ParticleStore& ps = w.particles;
  const Rewind rewind(w);
  std::string rows;
  for (const std::uint32_t id : w.tracked) {
    const std::uint32_t p = ps.index_of(id);
    const Vec3 f = ps.force(p), x = rewind.position(p), v = rewind.velocity(p, x), s = rewind.spin(p);
    rows += fmt::format(
        "{},{:.10g},{},{:.12g},{:.12g},{:.12g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g}\n",
        w.step - 1, w.time - w.time_step, ps.id(p), x.x, x.y, x.z, v.x, v.y, v.z, s.x, s.y, s.z, f.x, f.y, f.z);
  }
  file_.write(rows);
}

VtkSeries::VtkSeries(const std::filesystem::path& directory) : directory_(directory) { create_output_directories(directory_); }

void VtkSeries::write(const engine::World& w, const measure::ContactSums& sums) {
  const engine::ParticleStore& ps = w.particles;
  const Rewind rewind(w);
  const std::size_t n = ps.size();
  std::vector<Vec3> x(n), v(n), spin(n);
  for (std::uint32_t p = 0; p < n; ++p) {
    x[p] = rewind.position(p);
    v[p] = rewind.velocity(p, x[p]);
    spin[p] = rewind.spin(p);
  }
  const std::optional<Mat3> edges = w.cell ? std::optional(rewind.edges()) : std::nullopt;
  if (edges) {  // positions wrapped into the cell as it was at that instant (along its periodic axes)
    const boundary::CellGeometry cell(*edges, w.cell->periodic);
    for (Vec3& at : x) at = cell.wrap(at);
  }
  const std::string name = fmt::format("snapshot_{:09d}.vtm", w.step - 1);
  const std::vector<std::string> files = snapshot_files(name, edges.has_value());
  // The datasets and the table first and the .vtm last, so a .vtm is only ever beside its files.
  std::vector<std::pair<std::string, std::string>> parts{{files[1], particles_vtp(ps, x, v, spin)},
                                                         {files[2], contacts_vtp(ps, sums.records, x)}};
  if (edges) parts.emplace_back(files[3], cell_vtu(*edges));
  parts.emplace_back(files.back(), contacts_csv(ps, sums.records));
  parts.emplace_back(files[0], multiblock_vtm(files, edges.has_value()));
  std::size_t written = 0;
  try {
    for (; written < parts.size(); ++written)
      write_file_atomically(directory_ / parts[written].first, parts[written].second,
                            parts[written].first.ends_with(".csv") ? "write the contacts table" : "write the VTK snapshot");
  } catch (...) {  // no snapshot in part: what was written of this one goes too
    std::error_code ignored;
    for (std::size_t k = 0; k < written; ++k) std::filesystem::remove(directory_ / parts[k].first, ignored);
    throw;
  }
  entries_.emplace_back(w.time - w.time_step, name);
  write_collection();
}

void VtkSeries::write_collection() const {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const auto& [time, file] : entries_) s += fmt::format("<DataSet timestep=\"{}\" file=\"{}\"/>\n", time, file);
  s += "</Collection>\n</VTKFile>\n";
  write_file_atomically(directory_ / "snapshots.pvd", s, "write the VTK collection");
}

}  // namespace granite::io
