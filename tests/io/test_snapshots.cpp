// VTK snapshots: a snapshot whose last file cannot be written leaves none of its files, and the
// collection does not list it; a snapshot's text goes to its file as it is made.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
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

// A snapshot's datasets are written through TextFile: past a megabyte the text is in the
// temporary file before the end (memory of a piece, not of the file), the target appears whole
// at commit, and a file not committed leaves nothing.
TEST(TextFile, SendsItsTextOnAsItIsMadeAndReplacesTheFileWhole) {
  const fs::path dir = fs::temp_directory_path() / ("granite-text-file-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "big.vtp", temporary = dir / "big.vtp.tmp";
  std::string expected;
  {
    io::TextFile out(file, "write the test file");
    for (int line = 0; line < 300000; ++line) {
      const std::string row = std::to_string(line) + " 0.123456789012345 -9.87654321e-05\n";
      out.text() += row, expected += row;
      out.flush_if_full();
    }
    ASSERT_GT(expected.size(), 4u << 20);
    EXPECT_FALSE(fs::exists(file));
    ASSERT_TRUE(fs::exists(temporary));
    EXPECT_GE(fs::file_size(temporary), expected.size() - (1u << 20)) << "the text held back is at most a piece";
    EXPECT_LE(out.text().size(), 1u << 20);
    out.commit();
  }
  EXPECT_FALSE(fs::exists(temporary));
  std::ifstream in(file, std::ios::binary);
  const std::string read((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(read, expected);
  {
    io::TextFile abandoned(dir / "abandoned.vtp", "write the test file");
    abandoned.text() = expected;
    abandoned.flush_if_full();
  }
  EXPECT_FALSE(fs::exists(dir / "abandoned.vtp"));
  EXPECT_FALSE(fs::exists(dir / "abandoned.vtp.tmp"));
  fs::remove_all(dir);
}
