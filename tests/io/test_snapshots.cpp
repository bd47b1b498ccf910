// VTK snapshots: a snapshot whose last file cannot be written leaves none of its files, and the
// collection does not list it.
#include <gtest/gtest.h>

#include <filesystem>
#include <unistd.h>

#include "granite/engine/simulation.hpp"
#include "granite/io/files.hpp"
#include "granite/io/snapshots.hpp"
#include "support/contact_harness.hpp"

using namespace granite;
namespace fs = std::filesystem;

TEST(VtkSeries, ASnapshotThatFailsPartWayLeavesNoneOfItsFiles) {
  const double radius = 1e-4;
  engine::Setup s;
  s.materials = {test::paper_rock()};
  s.law = engine::LawSetup("hertz-mindlin");
  s.particles.push_back({{0, 0, 0}, {}, {}, radius, 0, true});
  s.particles.push_back({{1.999 * radius, 0, 0}, {}, {}, radius, 0, true});
  s.integration.allow_initial_overlap = true;
  engine::Simulation sim(s);
  const fs::path dir = fs::temp_directory_path() / ("granite-snapshots-" + std::to_string(getpid()));
  fs::remove_all(dir);
  io::VtkSeries vtk(dir);
  sim.step_and_measure(measure::Records::this_rank);  // one process: every record
  ASSERT_EQ(sim.last_sums().records.size(), 1u);
  // The .vtm is written last: a directory in the way of its temporary makes that write fail.
  const std::vector<std::string> files = io::snapshot_files({0.0, "snapshot_000000000.vtm", 0}, false);
  ASSERT_EQ(files.size(), 4u);
  fs::create_directory(dir / (files[0] + ".tmp"));
  EXPECT_THROW(vtk.write(sim.world(), sim.last_sums()), io::OutputError);
  for (const std::string& f : files) EXPECT_FALSE(fs::exists(dir / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "snapshots.pvd"));
  EXPECT_EQ(vtk.count(), 0u);

  fs::remove(dir / (files[0] + ".tmp"));
  vtk.write(sim.world(), sim.last_sums());
  for (const std::string& f : files) EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
  EXPECT_EQ(vtk.count(), 1u);
  fs::remove_all(dir);
}
