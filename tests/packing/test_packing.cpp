#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "granite/engine/simulation.hpp"
#include "granite/packing/fcc.hpp"
#include "granite/packing/random.hpp"
#include "support/contact_harness.hpp"

using namespace granite;

TEST(FccPacking, LatticeHasTwelveEqualContactsPerSphere) {
  packing::FccLattice f{{3, 2, 2}, 1e-4, 1e-7, 0};
  const auto particles = packing::fcc_particles(f);
  ASSERT_EQ(particles.size(), 4u * 12u);
  engine::Setup s;
  s.materials = {test::paper_rock()};
  s.particles = particles;
  s.cell = packing::fcc_cell(f);
  engine::Simulation sim(s);
  const measure::Measurement m = sim.step_and_measure();
  EXPECT_EQ(m.contacts, 6 * 48);  // 12 per sphere, each shared by two
  EXPECT_DOUBLE_EQ(m.coordination, 12.0);
  // Solid fraction of the lattice: pi / (3 sqrt2) for touching spheres, scaled by (2r/l)^3.
  const double l = packing::fcc_spacing(f);
  const double phi = 48 * 4.0 / 3.0 * std::numbers::pi * std::pow(1e-4, 3) / m.volume;
  EXPECT_NEAR(phi / (std::numbers::pi / (3 * std::numbers::sqrt2) * std::pow(2e-4 / l, 3)), 1.0, 1e-12);
  // Isotropic: equal normal stresses, no shear, fabric = I/3.
  EXPECT_NEAR(m.stress(0, 0) / m.stress(1, 1), 1.0, 1e-12);
  EXPECT_NEAR(m.stress(0, 1) / m.stress(0, 0), 0.0, 1e-12);
  EXPECT_NEAR(m.fabric(2, 2), 1.0 / 3.0, 1e-12);
}

TEST(RandomPacking, SameSeedSamePackingAndTargetReached) {
  packing::RandomPackingSpec spec;
  spec.count = 300;
  spec.sizes.min_radius = 0.8e-4;
  spec.sizes.max_radius = 1.2e-4;
  spec.seed = 42;
  // Above jamming for this friction (phi_J is about 0.58-0.59 at mu = 0.3): at 0.58 the packing
  // may stay jammed or slowly unjam to zero stress, depending on round-off in the growth.
  spec.solid_fraction = 0.59;
  spec.packing_friction = 0.3;
  spec.material = test::paper_rock();
  const packing::RandomPacking a = packing::random_packing(spec), b = packing::random_packing(spec);
  ASSERT_EQ(a.particles.size(), 300u);
  for (std::size_t p = 0; p < a.particles.size(); ++p) {
    ASSERT_EQ(a.particles[p].position, b.particles[p].position);
    ASSERT_EQ(a.particles[p].radius, b.particles[p].radius);
  }
  EXPECT_NEAR(a.solid_fraction, 0.59, 1e-9);
  EXPECT_GT(a.coordination, 3.0);  // a dense, load-bearing packing
  spec.seed = 43;
  EXPECT_NE(packing::random_packing(spec).particles[0].position, a.particles[0].position);
}

TEST(RandomPacking, PressureTargetReached) {
  packing::RandomPackingSpec spec;
  spec.count = 300;
  spec.sizes.radii = {1e-4, 1.5e-4};
  spec.sizes.fractions = {0.7, 0.3};
  spec.seed = 7;
  spec.pressure = 4.9e5;
  spec.packing_friction = 0.1;
  spec.material = test::paper_rock();
  const packing::RandomPacking r = packing::random_packing(spec);
  EXPECT_NEAR(r.pressure / 4.9e5, 1.0, 0.02);
  int large = 0;
  for (const auto& p : r.particles) large += p.radius > 1.2e-4;
  EXPECT_EQ(large, 90);  // exact class counts
}

// Stiff grains at a low target stress (E = 70 GPa at 1 kgf/cm2): the slow growth is scaled by
// sqrt(p / G), so the packing settles on the target instead of overshooting it.
TEST(RandomPacking, LowPressureTargetOnStiffGrains) {
  packing::RandomPackingSpec spec;
  spec.count = 100;
  spec.sizes.min_radius = 1e-4;
  spec.sizes.max_radius = 1.5e-4;
  spec.pressure = 9.80665e4;
  spec.packing_friction = 0.3;
  spec.material = {"sand", 7e10, 0.25, 2650.0, 0.5};
  const packing::RandomPacking r = packing::random_packing(spec);
  EXPECT_NEAR(r.pressure / spec.pressure, 1.0, 0.02);
  EXPECT_GT(r.coordination, 3.0);
}

TEST(RandomPacking, APackingStoppedBeforeItSettlesIsAnErrorNotASubstitute) {
  // Growth at 2e-4 a step needs thousands of steps to reach a solid fraction of 0.59: stopped
  // after 100, the packing is not the one asked for. It used to be returned as it was.
  packing::RandomPackingSpec spec;
  spec.count = 50;
  spec.sizes.min_radius = spec.sizes.max_radius = 1e-4;
  spec.solid_fraction = 0.59;
  spec.packing_friction = 0.3;
  spec.material = test::paper_rock();
  spec.max_steps = 100;
  try {
    packing::random_packing(spec);
    ADD_FAILURE() << "an unsettled packing was returned";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("did not settle at its target within 100 steps (solid fraction 0.2"));
    EXPECT_THAT(e.what(), testing::HasSubstr("of 0.59"));
  }
}
