#include "granite/io/snapshots.hpp"

#include <fmt/format.h>

#include <cmath>
#include <optional>

#include "granite/io/files.hpp"

namespace granite::io {

namespace {
Vec3 total_velocity(const engine::World& w, std::size_t p) {
  const Vec3 v = w.particles.velocity(p);
  return w.cell ? v + w.cell->affine_velocity(w.particles.position(p)) : v;
}
}  // namespace

// Called just after a measuring step: the forces are those of the positions before it, so the
// row is written for that instant, t = time - dt: x(t) = x(t + dt) - (v + L x(t)) dt, and the
// leapfrog's velocity at t, v(t + dt/2) - a(t) dt/2 (a from the contact forces and gravity).
void ParticlesCsv::write(const engine::World& w) {
  const engine::ParticleStore& ps = w.particles;
  const double dt = w.time_step;
  const Mat3 back = w.cell ? inverse(Mat3::identity() + w.cell->velocity_gradient * dt) : Mat3::identity();
  std::string rows;
  for (const std::uint32_t id : w.tracked) {
    const std::uint32_t p = ps.index_of(id);
    const Vec3 f = ps.force(p);
    const Vec3 x = back * (ps.position(p) - ps.velocity(p) * dt);
    const bool driven = ps.fixed(p) || w.affine;  // moved by their own velocity or the cell, not by forces
    const Vec3 v_fluctuating = driven ? ps.velocity(p) : ps.velocity(p) - (f / ps.mass(p) + w.gravity) * (0.5 * dt);
    const Vec3 v = w.cell ? v_fluctuating + w.cell->velocity_gradient * x : v_fluctuating;
    const Vec3 s = driven ? ps.spin(p) : ps.spin(p) - ps.torque(p) * (0.5 * dt / ps.inertia(p));
    rows += fmt::format("{},{:.10g},{},{:.12g},{:.12g},{:.12g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g}\n",
                        w.step - 1, w.time - dt, ps.id(p), x.x, x.y, x.z, v.x, v.y, v.z, s.x, s.y, s.z, f.x, f.y, f.z);
  }
  file_.write(rows);
}

VtkSeries::VtkSeries(const std::filesystem::path& directory) : directory_(directory) {
  create_output_directories(directory_);
}

void VtkSeries::write(const engine::World& w, const measure::ContactSums& sums) {
  const engine::ParticleStore& ps = w.particles;
  const std::string name = fmt::format("snapshot_{:09d}.vtp", w.step);
  // Piece 1: particles as vertices. Piece 2: contacts as lines between the two centres (the
  // second centre is j's periodic image, so a line never spans the cell).
  const std::size_t n = ps.size(), c = sums.records.size();
  // Positions in the cell: its geometry (the inverse of H) once for the snapshot.
  const std::optional<boundary::CellGeometry> cell = w.cell ? std::optional(w.cell->geometry()) : std::nullopt;
  const auto wrapped = [&cell](const Vec3& x) { return cell ? cell->wrap(x) : x; };
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData>\n";
  s += fmt::format("<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", n, n);
  s += "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (std::size_t p = 0; p < n; ++p) {
    const Vec3 x = wrapped(ps.position(p));
    s += fmt::format("{:.9g} {:.9g} {:.9g}\n", x.x, x.y, x.z);
  }
  s += "</DataArray></Points>\n<PointData Scalars=\"radius\" Vectors=\"velocity\">\n";
  s += "<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n";
  for (std::size_t p = 0; p < n; ++p) s += fmt::format("{:.9g}\n", ps.radius(p));
  s += "</DataArray>\n";
  auto vectors = [&](const char* label, auto get) {
    s += fmt::format("<DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"3\" format=\"ascii\">\n", label);
    for (std::size_t p = 0; p < n; ++p) {
      const Vec3 v = get(p);
      s += fmt::format("{:.9g} {:.9g} {:.9g}\n", v.x, v.y, v.z);
    }
    s += "</DataArray>\n";
  };
  vectors("velocity", [&](std::size_t p) { return total_velocity(w, p); });
  vectors("angular_velocity", [&](std::size_t p) { return ps.spin(p); });
  vectors("force", [&](std::size_t p) { return ps.force(p); });
  s += "<DataArray type=\"UInt32\" Name=\"material\" format=\"ascii\">\n";
  for (std::size_t p = 0; p < n; ++p) s += fmt::format("{}\n", ps.material(p));
  s += "</DataArray>\n<DataArray type=\"UInt32\" Name=\"id\" format=\"ascii\">\n";
  for (std::size_t p = 0; p < n; ++p) s += fmt::format("{}\n", ps.id(p));
  s += "</DataArray>\n</PointData>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t p = 0; p < n; ++p) s += fmt::format("{}\n", p);
  s += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t p = 0; p < n; ++p) s += fmt::format("{}\n", p + 1);
  s += "</DataArray>\n</Verts>\n</Piece>\n";

  s += fmt::format("<Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n", 2 * c, c);
  s += "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& r : sums.records) {
    const Vec3 a = wrapped(ps.position(r.i)), b = a + r.branch;
    s += fmt::format("{:.9g} {:.9g} {:.9g}\n{:.9g} {:.9g} {:.9g}\n", a.x, a.y, a.z, b.x, b.y, b.z);
  }
  s += "</DataArray></Points>\n<CellData Scalars=\"normal_force\" Vectors=\"force\">\n";
  s += "<DataArray type=\"Float64\" Name=\"force\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const auto& r : sums.records) s += fmt::format("{:.9g} {:.9g} {:.9g}\n", r.force_on_j.x, r.force_on_j.y, r.force_on_j.z);
  s += "</DataArray>\n<DataArray type=\"Float64\" Name=\"normal_force\" format=\"ascii\">\n";
  for (const auto& r : sums.records) {
    const double length = norm(r.branch);
    s += fmt::format("{:.9g}\n", length > 0 ? dot(r.force_on_j, r.branch) / length : 0.0);
  }
  s += "</DataArray>\n</CellData>\n<Lines>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < c; ++k) s += fmt::format("{} {}\n", 2 * k, 2 * k + 1);
  s += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t k = 0; k < c; ++k) s += fmt::format("{}\n", 2 * k + 2);
  s += "</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  write_file_atomically(directory_ / name, s, "write the VTK snapshot");
  entries_.emplace_back(w.time, name);
  write_collection();
}

void VtkSeries::write_collection() const {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const auto& [time, file] : entries_) s += fmt::format("<DataSet timestep=\"{:.10g}\" file=\"{}\"/>\n", time, file);
  s += "</Collection>\n</VTKFile>\n";
  write_file_atomically(directory_ / "snapshots.pvd", s, "write the VTK collection");
}

}  // namespace granite::io
