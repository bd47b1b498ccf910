#include "granite/io/snapshots.hpp"

#include <fmt/format.h>

#include <cassert>
#include <cmath>
#include <exception>
#include <functional>
#include <iterator>
#include <optional>
#include <span>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "granite/io/files.hpp"
#include "granite/parallel/ranks.hpp"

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

// A DataArray's declaration: its name, VTK type and components; the same in a piece and in the
// parallel file that ties the pieces together.
struct ArrayName {
  std::string_view name, type;
  int components;
};
constexpr ArrayName position_array{"position", "Float64", 3};
constexpr ArrayName particle_arrays[] = {{"id", "UInt32", 1},        {"radius", "Float64", 1},
                                         {"velocity", "Float64", 3}, {"angular_velocity", "Float64", 3},
                                         {"force", "Float64", 3},    {"material", "UInt32", 1}};
constexpr ArrayName contact_arrays[] = {
    {"id_i", "UInt32", 1},    {"id_j", "Int64", 1},           {"wall", "Int64", 1},
    {"force", "Float64", 3},  {"normal_force", "Float64", 1}, {"tangential_force", "Float64", 3},
    {"normal", "Float64", 3}, {"branch", "Float64", 3},       {"sliding", "UInt8", 1}};
constexpr ArrayName connectivity_array{"connectivity", "Int64", 1}, offsets_array{"offsets", "Int64", 1};

// One ascii DataArray of n values get(k): doubles, Vec3s (3 components) or integers.
template <class Get>
void data_array(TextFile& out, const ArrayName& a, std::size_t n, Get get) {
  using Value = decltype(get(std::size_t{}));
  assert(a.components == (std::is_same_v<Value, Vec3> ? 3 : 1));
  std::string& s = out.text();
  fmt::format_to(std::back_inserter(s), "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">\n",
                 a.type, a.name, a.components);
  for (std::size_t k = 0; k < n; ++k) {
    if constexpr (std::is_integral_v<Value>)
      append(s, static_cast<std::int64_t>(get(k)));
    else
      append(s, get(k));
    s += '\n';
    out.flush_if_full();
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

// The particles [first, first + x.size()) of the store, at x, v and spin.
void particles_vtp(TextFile& out, const engine::ParticleStore& ps, std::size_t first, const std::vector<Vec3>& x,
                   const std::vector<Vec3>& v, const std::vector<Vec3>& spin) {
  const std::size_t n = x.size();
  std::string& s = out.text();
  s += fmt::format(vtk_header, "PolyData", "0.1");
  s += fmt::format(
      "<PolyData>\n<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"0\">\n",
      n, n);
  s += "<Points>\n";
  data_array(out, position_array, n, [&](std::size_t k) { return x[k]; });
  s += "</Points>\n<PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  const ArrayName* a = particle_arrays;
  data_array(out, *a++, n, [&](std::size_t k) { return ps.id(first + k); });
  data_array(out, *a++, n, [&](std::size_t k) { return ps.radius(first + k); });
  data_array(out, *a++, n, [&](std::size_t k) { return v[k]; });
  data_array(out, *a++, n, [&](std::size_t k) { return spin[k]; });
  data_array(out, *a++, n, [&](std::size_t k) { return ps.force(first + k); });
  data_array(out, *a++, n, [&](std::size_t k) { return ps.material(first + k); });
  s += "</PointData>\n<Verts>\n";
  data_array(out, connectivity_array, n, [](std::size_t k) { return k; });
  data_array(out, offsets_array, n, [](std::size_t k) { return k + 1; });
  s += "</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n";
}

// The contacts as lines from i's centre (centre[k] for record k) along the branch (to j's image
// centre, so a line never spans the cell, or to the contact point on a wall).
// The forces are split anew for each array that shows them, rather than held for all contacts.
void contacts_vtp(TextFile& out, const engine::ParticleStore& ps, const std::vector<measure::ContactRecord>& records,
                  const std::vector<Vec3>& centre) {
  const std::size_t c = records.size();
  std::string& s = out.text();
  s += fmt::format(vtk_header, "PolyData", "0.1");
  s += fmt::format(
      "<PolyData>\n<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"0\">\n",
      2 * c, c);
  s += "<Points>\n";
  data_array(out, position_array, 2 * c,
             [&](std::size_t e) { return e % 2 == 0 ? centre[e / 2] : centre[e / 2] + records[e / 2].branch; });
  s += "</Points>\n<CellData Scalars=\"normal_force\" Vectors=\"force\">\n";
  const auto wall = [&](std::size_t k) { return records[k].j == UINT32_MAX; };
  const ArrayName* a = contact_arrays;
  data_array(out, *a++, c, [&](std::size_t k) { return ps.id(records[k].i); });
  data_array(out, *a++, c, [&](std::size_t k) { return wall(k) ? std::int64_t{-1} : std::int64_t{ps.id(records[k].j)}; });
  data_array(out, *a++, c, [&](std::size_t k) { return wall(k) ? std::int64_t{records[k].wall} : std::int64_t{-1}; });
  data_array(out, *a++, c, [&](std::size_t k) { return records[k].force_on_j; });
  data_array(out, *a++, c, [&](std::size_t k) { return split(records[k]).magnitude; });
  data_array(out, *a++, c, [&](std::size_t k) { return split(records[k]).tangential_force; });
  data_array(out, *a++, c, [&](std::size_t k) { return split(records[k]).normal; });
  data_array(out, *a++, c, [&](std::size_t k) { return records[k].branch; });
  data_array(out, *a++, c, [&](std::size_t k) { return std::uint8_t{records[k].sliding}; });
  s += "</CellData>\n<Lines>\n";
  data_array(out, connectivity_array, 2 * c, [](std::size_t e) { return e; });
  data_array(out, offsets_array, c, [](std::size_t k) { return 2 * k + 2; });
  s += "</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
}

// The parallel file of a dataset in pieces: its arrays declared as in each piece (`data` point or
// cell data, with the pieces' Scalars and Vectors), then the pieces, in rank order.
std::string parallel_vtp(bool point_data, std::span<const ArrayName> arrays, std::string_view scalars, std::string_view vectors,
                         const std::vector<std::string>& pieces) {
  const auto declare = [](std::string& s, const ArrayName& a) {
    fmt::format_to(std::back_inserter(s), "<PDataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"/>\n", a.type, a.name,
                   a.components);
  };
  const std::string_view data = point_data ? "PPointData" : "PCellData";
  std::string s = fmt::format(vtk_header, "PPolyData", "0.1");
  s += "<PPolyData GhostLevel=\"0\">\n<PPoints>\n";
  declare(s, position_array);
  s += fmt::format("</PPoints>\n<{} Scalars=\"{}\" Vectors=\"{}\">\n", data, scalars, vectors);
  for (const ArrayName& a : arrays) declare(s, a);
  s += fmt::format("</{}>\n", data);
  for (const std::string& piece : pieces) s += fmt::format("<Piece Source=\"{}\"/>\n", piece);
  s += "</PPolyData>\n</VTKFile>\n";
  return s;
}

// The same contacts, one row each, for scripts (docs/output.md gives the units).
void contacts_csv(TextFile& out, const engine::ParticleStore& ps, const std::vector<measure::ContactRecord>& records) {
  std::string& s = out.text();
  s += "id_i,id_j,wall,branch_x,branch_y,branch_z,normal_force_x,normal_force_y,normal_force_z,"
       "tangential_force_x,tangential_force_y,tangential_force_z,normal_force,sliding\n";
  for (const measure::ContactRecord& r : records) {
    const ContactForces f = split(r);
    const bool wall = r.j == UINT32_MAX;
    fmt::format_to(std::back_inserter(s), "{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", ps.id(r.i),
                   wall ? std::int64_t{-1} : std::int64_t{ps.id(r.j)}, wall ? std::int64_t{r.wall} : std::int64_t{-1}, r.branch.x,
                   r.branch.y, r.branch.z, f.normal_force.x, f.normal_force.y, f.normal_force.z, f.tangential_force.x,
                   f.tangential_force.y, f.tangential_force.z, f.magnitude, int{r.sliding});
    out.flush_if_full();
  }
}

// The cell as one hexahedron: the corners H s for s in {0, 1}^3, in VTK's order (the face s3 = 0
// counter-clockwise, then s3 = 1), with its volume and H.
void cell_vtu(TextFile& out, const Mat3& h) {
  constexpr int corners[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  std::string& s = out.text();
  s += fmt::format(vtk_header, "UnstructuredGrid", "0.1");
  s += "<UnstructuredGrid>\n<Piece NumberOfPoints=\"8\" NumberOfCells=\"1\">\n<Points>\n";
  data_array(out, position_array, 8,
             [&](std::size_t k) { return boundary::image_shift(h, corners[k][0], corners[k][1], corners[k][2]); });
  s += "</Points>\n<CellData>\n";
  data_array(out, {"volume", "Float64", 1}, 1, [&](std::size_t) { return std::abs(determinant(h)); });
  s += "<DataArray type=\"Float64\" Name=\"edges\" NumberOfComponents=\"9\" format=\"ascii\">\n";
  for (int i = 0; i < 3; ++i) fmt::format_to(std::back_inserter(s), "{} {} {}\n", h(i, 0), h(i, 1), h(i, 2));
  s += "</DataArray>\n</CellData>\n<Cells>\n";
  data_array(out, connectivity_array, 8, [](std::size_t k) { return k; });
  data_array(out, offsets_array, 1, [](std::size_t) { return 8; });
  data_array(out, {"types", "UInt8", 1}, 1, [](std::size_t) { return 12; });  // VTK_HEXAHEDRON
  s += "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
}

// The snapshot's datasets, `files` as snapshot_files lists them; in pieces, each of the particles
// and the contacts a multipiece block of the ranks' pieces (VTK's parallel multiblock layout).
std::string multiblock_vtm(const std::vector<std::string>& files, std::uint32_t pieces, bool cell) {
  std::string s = fmt::format(vtk_header, "vtkMultiBlockDataSet", "1.0");
  s += "<vtkMultiBlockDataSet>\n";
  constexpr std::string_view names[] = {"particles", "contacts", "cell"};
  for (std::size_t k = 0; k < (cell ? 3u : 2u); ++k) {
    if (pieces == 0 || k == 2) {
      s += fmt::format("<DataSet index=\"{}\" name=\"{}\" file=\"{}\"/>\n", k, names[k], files[k + 1]);
      continue;
    }
    s += fmt::format("<Piece index=\"{}\" name=\"{}\">\n", k, names[k]);
    for (std::uint32_t r = 0; r < pieces; ++r)
      s += fmt::format("<DataSet index=\"{}\" file=\"{}\"/>\n", r, snapshot_piece_files(files[0], r)[k]);
    s += "</Piece>\n";
  }
  s += "</vtkMultiBlockDataSet>\n</VTKFile>\n";
  return s;
}

// A file of the snapshot: its name in the folder, and what writes its text (as it is made).
using Parts = std::vector<std::pair<std::string, std::function<void(TextFile&)>>>;

void remove_parts(const std::filesystem::path& directory, const Parts& parts, std::size_t count) {
  std::error_code ignored;
  for (std::size_t k = 0; k < count; ++k) std::filesystem::remove(directory / parts[k].first, ignored);
}

// Writes each part in turn; on a failure removes those it wrote (no snapshot in part) and
// returns what failed.
std::exception_ptr write_parts(const std::filesystem::path& directory, const Parts& parts) {
  std::size_t written = 0;
  try {
    for (; written < parts.size(); ++written) {
      TextFile out(directory / parts[written].first,
                   parts[written].first.ends_with(".csv") ? "write the contacts table" : "write the VTK snapshot");
      parts[written].second(out);
      out.commit();
    }
  } catch (...) {
    remove_parts(directory, parts, written);
    return std::current_exception();
  }
  return nullptr;
}

}  // namespace

std::vector<std::string> snapshot_files(const SnapshotEntry& entry, bool cell) {
  const std::string stem = std::filesystem::path(entry.file).stem().string();
  const std::string_view dataset = entry.pieces > 0 ? ".pvtp" : ".vtp";
  std::vector<std::string> files{entry.file, fmt::format("{}_particles{}", stem, dataset),
                                 fmt::format("{}_contacts{}", stem, dataset)};
  if (cell) files.push_back(stem + "_cell.vtu");
  if (entry.pieces == 0) files.push_back(stem + "_contacts.csv");
  for (std::uint32_t r = 0; r < entry.pieces; ++r)
    for (std::string& piece : snapshot_piece_files(entry.file, r)) files.push_back(std::move(piece));
  return files;
}

std::vector<std::string> snapshot_piece_files(const std::string& name, std::uint32_t rank) {
  const std::string stem = std::filesystem::path(name).stem().string();
  return {fmt::format("{}_particles_r{}.vtp", stem, rank), fmt::format("{}_contacts_r{}.vtp", stem, rank),
          fmt::format("{}_contacts_r{}.csv", stem, rank)};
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
  parallel::Ranks& group = parallel::ranks();
  // In pieces where each rank holds its own contacts; where every rank holds all of them (one
  // process, or an MPI run whose observer kept them all), rank 0 writes the whole datasets.
  const std::uint32_t pieces = sums.records_local ? static_cast<std::uint32_t>(group.size()) : 0;
  if (pieces == 0 && !group.root()) return;
  const engine::ParticleStore& ps = w.particles;
  const Rewind rewind(w);
  const std::size_t first = pieces > 0 ? sums.first_own_particle : 0, end = pieces > 0 ? sums.end_own_particle : ps.size();
  std::vector<Vec3> x(end - first), v(end - first), spin(end - first);
  for (std::size_t k = 0; k < x.size(); ++k) {
    const auto p = static_cast<std::uint32_t>(first + k);
    x[k] = rewind.position(p);
    v[k] = rewind.velocity(p, x[k]);
    spin[k] = rewind.spin(p);
  }
  const std::optional<Mat3> edges = w.cell ? std::optional(rewind.edges()) : std::nullopt;
  // Positions wrapped into the cell as it was at that instant (along its periodic axes).
  const std::optional<boundary::CellGeometry> cell =
      edges ? std::optional<boundary::CellGeometry>(std::in_place, *edges, w.cell->periodic) : std::nullopt;
  if (cell)
    for (Vec3& at : x) at = cell->wrap(at);
  std::vector<Vec3> centre(sums.records.size());  // each contact's i, another rank's for a wall contact of the last rank
  for (std::size_t k = 0; k < centre.size(); ++k) {
    const std::uint32_t i = sums.records[k].i;
    centre[k] = i >= first && i < end ? x[i - first] : cell ? cell->wrap(rewind.position(i)) : rewind.position(i);
  }
  const std::string name = fmt::format("snapshot_{:09d}.vtm", w.step - 1);
  const std::vector<std::string> files = snapshot_files({0.0, name, pieces}, edges.has_value());
  // The datasets and the tables first and the .vtm last, so a .vtm is only ever beside its files.
  Parts parts;
  if (pieces == 0) {
    parts = {{files[1], [&](TextFile& out) { particles_vtp(out, ps, first, x, v, spin); }},
             {files[2], [&](TextFile& out) { contacts_vtp(out, ps, sums.records, centre); }}};
    if (edges) parts.emplace_back(files[3], [&](TextFile& out) { cell_vtu(out, *edges); });
    parts.emplace_back(files.back(), [&](TextFile& out) { contacts_csv(out, ps, sums.records); });
  } else {
    const std::vector<std::string> mine = snapshot_piece_files(name, static_cast<std::uint32_t>(group.rank()));
    parts = {{mine[0], [&](TextFile& out) { particles_vtp(out, ps, first, x, v, spin); }},
             {mine[1], [&](TextFile& out) { contacts_vtp(out, ps, sums.records, centre); }},
             {mine[2], [&](TextFile& out) { contacts_csv(out, ps, sums.records); }}};
    if (group.root()) {
      std::vector<std::string> particle_pieces, contact_pieces;
      for (std::uint32_t r = 0; r < pieces; ++r) {
        const std::vector<std::string> theirs = snapshot_piece_files(name, r);
        particle_pieces.push_back(theirs[0]), contact_pieces.push_back(theirs[1]);
      }
      parts.emplace_back(files[1], [particle_pieces](TextFile& out) {
        out.text() = parallel_vtp(true, particle_arrays, "radius", "velocity", particle_pieces);
      });
      parts.emplace_back(files[2], [contact_pieces](TextFile& out) {
        out.text() = parallel_vtp(false, contact_arrays, "normal_force", "force", contact_pieces);
      });
      if (edges) parts.emplace_back(files[3], [&](TextFile& out) { cell_vtu(out, *edges); });
    }
  }
  const std::exception_ptr failed = write_parts(directory_, parts);
  if (pieces > 0) {  // every rank learns whether each wrote its part, so that all fail together
    std::string why;
    if (failed) try {
        std::rethrow_exception(failed);
      } catch (const std::exception& e) {
        why = fmt::format("rank {}: {}\n", group.rank(), e.what());
      }
    const std::string all = group.gather_all(why);
    if (!all.empty()) {
      if (!failed) remove_parts(directory_, parts, parts.size());
      throw OutputError(all.substr(0, all.find('\n')));
    }
  } else if (failed) {
    std::rethrow_exception(failed);
  }
  if (group.root()) try {
      write_file_atomically(directory_ / files[0], multiblock_vtm(files, pieces, edges.has_value()), "write the VTK snapshot");
    } catch (...) {
      remove_parts(directory_, parts, parts.size());
      throw;
    }
  entries_.push_back({w.time - w.time_step, name, pieces});
  if (group.root()) write_collection();
}

void VtkSeries::write_collection() const {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const SnapshotEntry& e : entries_) s += fmt::format("<DataSet timestep=\"{}\" file=\"{}\"/>\n", e.time, e.file);
  s += "</Collection>\n</VTKFile>\n";
  write_file_atomically(directory_ / "snapshots.pvd", s, "write the VTK collection");
}

}  // namespace granite::io
