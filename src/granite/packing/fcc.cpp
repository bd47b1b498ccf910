#include "granite/packing/fcc.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "granite/core/memory.hpp"

namespace granite::packing {

double fcc_spacing(const FccLattice& f) {
  if (!(f.radius > 0.0) || !(f.overlap >= 0.0) || !(f.overlap < f.radius))
    throw std::invalid_argument("fcc: radius must be > 0 and the overlap in [0, radius)");
  for (int n : f.cubes)
    if (n < 1) throw std::invalid_argument("fcc: at least one cube along each axis");
  return 2.0 * f.radius - f.overlap;
}

std::vector<engine::ParticleSetup> fcc_particles(const FccLattice& f) {
  const double edge = std::numbers::sqrt2 * fcc_spacing(f);
  static constexpr double basis[4][3] = {{0.25, 0.25, 0.25}, {0.25, 0.75, 0.75}, {0.75, 0.25, 0.75}, {0.75, 0.75, 0.25}};
  std::vector<engine::ParticleSetup> out;
  const std::size_t count = 4u * f.cubes[0] * f.cubes[1] * f.cubes[2];
  allocate_or_report(fmt::format("the FCC lattice of {} spheres", count), count * sizeof(engine::ParticleSetup),
                     [&] { out.reserve(count); });
  for (int k = 0; k < f.cubes[2]; ++k)
    for (int j = 0; j < f.cubes[1]; ++j)
      for (int i = 0; i < f.cubes[0]; ++i)
        for (const auto& b : basis) {
          engine::ParticleSetup p;
          p.position = Vec3{i + b[0], j + b[1], k + b[2]} * edge;
          p.radius = f.radius;
          p.material = f.material;
          out.push_back(p);
        }
  return out;
}

engine::CellSetup fcc_cell(const FccLattice& f) {
  const double edge = std::numbers::sqrt2 * fcc_spacing(f);
  engine::CellSetup c;
  c.periodic = true;
  c.edges = Mat3::diagonal(f.cubes[0] * edge, f.cubes[1] * edge, f.cubes[2] * edge);
  return c;
}

}  // namespace granite::packing
