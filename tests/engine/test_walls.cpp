// Walls with a periodic cell and walls servoed to a stress, on small systems with closed forms
// (docs/theory.md, "Walls"): what bounds the domain, images only along the periodic axes, the
// glued spheres of a rough wall, the wall servo against Hertz, and the gas the stages compress.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "granite/engine/domain.hpp"
#include "granite/engine/neighbors.hpp"
#include "granite/engine/runner.hpp"
#include "granite/engine/simulation.hpp"
#include "granite/io/case_file.hpp"
#include "granite/packing/random.hpp"
#include "support/case_text.hpp"

using namespace granite;

namespace {

struct Quiet : engine::RunObserver {
  void measured(const engine::StageSetup&, const measure::Measurement&, const measure::ContactSums&, bool) override {}
  void progress(const engine::StageSetup&, double, std::int64_t) override {}
};

engine::Setup read(const std::string& text) {
  return io::read_case_text(granite_test::paper_rock_hertz_mindlin + text, "t.toml");
}

}  // namespace

TEST(Domain, TwoWallsFacingEachOtherBoundANonPeriodicAxis) {
  const std::vector<Vec3> normals{{0, 0, 1}, {0, 0, -1}, {1, 0, 0}};
  const engine::DomainBounds b = engine::domain_bounds({true, true, false}, normals);
  EXPECT_TRUE(b[0].periodic && b[1].periodic);
  ASSERT_TRUE(b[2].walled());
  EXPECT_EQ(*b[2].low, 0u);
  EXPECT_EQ(*b[2].high, 1u);
  // Without a cell: x has one wall only, so nothing bounds it.
  const engine::DomainBounds open = engine::domain_bounds({false, false, false}, normals);
  EXPECT_FALSE(open[0].bounded());
  EXPECT_TRUE(open[2].walled());
  // Two walls facing the same way: which one bounds the axis is not known.
  EXPECT_FALSE(engine::domain_bounds({false, false, false}, {{0, 0, 1}, {0, 0, 1}, {0, 0, -1}})[2].walled());
  EXPECT_EQ(engine::normal_axis({0, -1, 0}), 1);
  EXPECT_EQ(engine::normal_axis(Vec3{1, 1, 0} / std::sqrt(2.0)), -1);
}

TEST(Neighbours, ImagesAreTakenAlongThePeriodicAxesOnly) {
  // Two pairs of spheres 0.2 apart across the cell's faces: across x (periodic) they touch through
  // the image, across z (walled) they are 0.8 apart and do not.
  engine::ParticleStore ps;
  ps.add({0.05, 0.5, 0.2}, {}, {}, 0.1, 1.0, 0);
  ps.add({0.95, 0.5, 0.2}, {}, {}, 0.1, 1.0, 0);
  ps.add({0.5, 0.5, 0.05}, {}, {}, 0.1, 1.0, 0);
  ps.add({0.5, 0.5, 0.85}, {}, {}, 0.1, 1.0, 0);
  boundary::PeriodicCell cell;
  cell.periodic = {true, true, false};
  const std::vector<engine::Pair> pairs = engine::find_pairs(ps, &cell, 0.01);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].i, 0u);
  EXPECT_EQ(pairs[0].j, 1u);
  EXPECT_EQ(pairs[0].image(), (std::array<int, 3>{-1, 0, 0}));
  // The geometry wraps and takes minimum images along x and y only.
  const boundary::CellGeometry g = cell.geometry();
  const Vec3 w = g.wrap({1.25, -0.25, 1.5});
  EXPECT_DOUBLE_EQ(w.x, 0.25);
  EXPECT_DOUBLE_EQ(w.y, 0.75);
  EXPECT_DOUBLE_EQ(w.z, 1.5);
  EXPECT_DOUBLE_EQ(g.minimum_image({0.9, 0.0, 0.9}).x, 0.9 - 1.0);
  EXPECT_DOUBLE_EQ(g.minimum_image({0.9, 0.0, 0.9}).z, 0.9);
}

TEST(RoughWall, GluedSpheresTileThePeriodicPlaneAndMoveWithTheWall) {
  engine::Setup s = read(R"(
[[particle]]
position = ["0.5mm", "0.5mm", "0.5mm"]
radius = "0.1mm"
[cell]
size = ["1mm", "0.7mm", "2mm"]
periodic_axes = "xy"
[[wall]]
name = "floor"
point = [0, 0, "0.1mm"]
normal = [0, 0, 1]
velocity = ["1mm/s", 0, 0]
glued_radius = "0.15mm"
[[stage]]
steps = 10
)");
  engine::Simulation sim(s);
  const engine::World& w = sim.world();
  // 3 x 2 spheres of 0.15 mm fit 1 mm x 0.7 mm at a spacing of at least a diameter.
  ASSERT_EQ(w.glued[0].count, 6u);
  EXPECT_EQ(w.glued[0].first, 1u);
  const engine::ParticleStore& ps = w.particles;
  for (std::uint32_t id = 1; id < 7; ++id) {
    const std::size_t k = ps.index_of(id);
    EXPECT_TRUE(ps.fixed(k));
    EXPECT_DOUBLE_EQ(ps.radius(k), 1.5e-4);
    EXPECT_NEAR(ps.position(k).z, 1e-4 + 1.5e-4, 1e-15);  // touching the plane from the domain's side
  }
  sim.advance(10);
  for (std::uint32_t id = 1; id < 7; ++id) EXPECT_DOUBLE_EQ(ps.velocity(ps.index_of(id)).x, 1e-3);
  EXPECT_NEAR(ps.position(ps.index_of(1)).x - (1.0 / 6.0) * 1e-3, 10 * w.time_step * 1e-3, 1e-15);
}

TEST(WallServo, SqueezesASphereToTheHertzOverlapOfItsStress) {
  // One sphere between a fixed floor and a servoed roof, periodic in x and y (4R wide, so it has
  // no neighbour): the roof's stress sigma over the area A is the force F on both contacts, and a
  // rigid wall's Hertz contact gives F = (4/3) E/(1 - nu^2) sqrt(R) delta^(3/2).
  engine::Setup s = read(R"(
[[particle]]
position = ["0.5mm", "0.5mm", "0.1mm"]
radius = "0.1mm"
[cell]
size = ["0.4mm", "0.4mm", "1mm"]
periodic_axes = "xy"
[[wall]]
name = "floor"
point = [0, 0, 0]
normal = [0, 0, 1]
[[wall]]
name = "roof"
point = [0, 0, "0.21mm"]
normal = [0, 0, -1]
[integration]
local_damping = 0.7
[[stage]]
stress_reached = true
unbalanced_force = 1e-4
steps = 200000
[stage.wall_servo]
stress = { roof = "5kgf/cm2" }
stress_tolerance = 1e-4
)");
  engine::Simulation sim(s);
  Quiet quiet;
  const engine::RunReport report = engine::run_stages(sim, s.stages, s.output, quiet);
  EXPECT_EQ(report.stages[0].ended_by, "stress_reached");
  const engine::World& w = sim.world();
  const double sigma = 5.0 * 9.80665e4, area = 0.4e-3 * 0.4e-3, r = 1e-4;
  const contact::Material& rock = w.materials[0];
  const double e_star = rock.young / (1.0 - rock.poisson * rock.poisson);
  const double delta = std::pow(3.0 * sigma * area / (4.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  const double gap = w.walls[1].point.z - w.walls[0].point.z;
  EXPECT_NEAR((2.0 * r - gap) / (2.0 * delta), 1.0, 1e-3);
  EXPECT_NEAR(engine::wall_stress(w, 1) / sigma, 1.0, 1e-4);
  EXPECT_NEAR(engine::wall_area(w, 1), area, 1e-18);
  // The floor carries the same force: the sphere is in equilibrium.
  EXPECT_NEAR(engine::wall_stress(w, 0) / sigma, 1.0, 1e-3);
  // The box: 0.4 mm x 0.4 mm x the gap; the strain along z from the gap's change.
  EXPECT_NEAR(engine::domain_volume(w), area * gap, 1e-22);
  EXPECT_NEAR(report.final.strain(2, 2), 1.0 - gap / 0.21e-3, 1e-12);
}

TEST(Gas, PlacesEverySphereWithoutOverlapInsideTheBox) {
  packing::GasSpec g;
  g.count = 300;
  g.sizes.min_radius = 0.8e-4, g.sizes.max_radius = 1.2e-4;
  g.box = {1.5e-3, 1.5e-3, 3e-3};
  g.periodic = {true, true, false};
  const auto ps = packing::gas_packing(g);
  ASSERT_EQ(ps.size(), 300u);
  for (std::size_t i = 0; i < ps.size(); ++i) {
    EXPECT_GE(ps[i].position.z, ps[i].radius);  // clear of both z faces
    EXPECT_LE(ps[i].position.z, g.box[2] - ps[i].radius);
    EXPECT_GE(ps[i].position.x, 0.0);
    EXPECT_LT(ps[i].position.x, g.box[0]);
    for (std::size_t j = 0; j < i; ++j) {
      Vec3 d = ps[j].position - ps[i].position;
      d.x -= g.box[0] * std::round(d.x / g.box[0]), d.y -= g.box[1] * std::round(d.y / g.box[1]);
      EXPECT_GE(norm(d), ps[i].radius + ps[j].radius);
    }
  }
  // The same seed, the same gas.
  EXPECT_EQ(packing::gas_packing(g)[17].position, ps[17].position);
  g.box = {1e-3, 1e-3, 1e-3};  // 1.3 mm3 of spheres in 1 mm3: beyond what random placement reaches
  EXPECT_THROW(packing::gas_packing(g), std::invalid_argument);
}
