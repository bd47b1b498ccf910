// particles.csv: every row is one instant, that of its step's force evaluation, and the first
// row is step 0.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "granite/engine/simulation.hpp"
#include "granite/io/snapshots.hpp"
#include "support/contact_harness.hpp"

using namespace granite;

TEST(ParticlesCsv, ARowHoldsPositionVelocityAndForceOfOneInstant) {
  const double radius = 1e-4, v0 = 0.1;
  engine::Setup s;
  s.materials = {test::paper_rock()};
  s.law = engine::LawSetup("hertz-mindlin");
  s.walls.push_back({"floor", {0, 0, 0}, {0, 0, 1}, {}, 0, true});
  s.particles.push_back({{0, 0, radius * 1.001}, {0, 0, -v0}, {}, radius, 0, true});
  s.integration.time_step_fraction = 0.02;
  engine::Simulation sim(s);
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("granite-particles-" + std::to_string(getpid()) + ".csv");
  {
    io::ParticlesCsv csv(file);
    for (int k = 0; k < 3000; ++k) {
      sim.step_and_measure();
      csv.write(sim.world());
    }
  }
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  const contact::PairProperties pair = contact::reduce(contact::Body::sphere(radius, sim.world().particles.mass(0), s.materials[0]),
                                                       contact::Body::wall(s.materials[0], true));
  const double dt = sim.world().time_step;
  int row = 0, touching = 0;
  for (; std::getline(in, line); ++row) {
    std::stringstream fields(line);
    std::vector<double> v;
    for (std::string f; std::getline(fields, f, ',');) v.push_back(std::stod(f));
    ASSERT_EQ(v.size(), 15u);
    EXPECT_EQ(v[0], row);  // step
    EXPECT_NEAR(v[1], row * dt, 1e-9 * dt * (row + 1));
    if (row == 0) {
      EXPECT_DOUBLE_EQ(v[5], radius * 1.001);  // the starting position
      EXPECT_DOUBLE_EQ(v[8], -v0);
    }
    const double overlap = radius - v[5];
    // The force of this row's position: Hertz's at its overlap.
    const double hertz = overlap > 0.0 ? contact::hertz::normal_force(pair.young, pair.radius, overlap) : 0.0;
    EXPECT_NEAR(v[14], hertz, 1e-6 * contact::hertz::normal_force(pair.young, pair.radius, 0.01 * radius)) << "row " << row;
    touching += overlap > 0.0;
  }
  EXPECT_EQ(row, 3000);
  EXPECT_GT(touching, 50);
  std::filesystem::remove(file);
}
