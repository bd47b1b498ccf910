// What `granite run` and `granite study` may delete or overwrite, and how they fail when the
// disk does: through the real binary, in scratch directories. A directory is replaced (--force)
// only when a Granite run marked it as its own, only in the files Granite writes, never when it is
// or contains /, the working directory or the case file; a full or read-only disk, or an --out
// under a file, ends with exit 2 naming the file, and no CSV keeps a partial row.
#include <gtest/gtest.h>
#include <sys/mount.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "granite/io/output_directory.hpp"
#include "support/granite_process.hpp"

namespace fs = std::filesystem;
using granite_test::Exit;
using granite_test::run_granite;
using granite_test::slurp;

namespace {

fs::path scratch(const std::string& name) { return granite_test::scratch("output-safety", name); }

fs::path example(const std::string& name) { return fs::path(GRANITE_SOURCE_DIR) / "examples" / (name + ".toml"); }

// The two-sphere impact example under another case name.
fs::path impact_named(const fs::path& dir, const std::string& name) {
  std::string text = slurp(example("two-sphere-impact"));
  const auto at = text.find("name = \"two-sphere-impact\"");
  EXPECT_NE(at, std::string::npos);
  text.replace(at, 26, "name = \"" + name + "\"");
  const fs::path file = dir / "case.toml";
  std::ofstream(file) << text;
  return file;
}

void touch(const fs::path& f, const std::string& text = "a user's file\n") { std::ofstream(f) << text; }

bool ends_in_whole_row(const fs::path& csv) {
  const std::string text = slurp(csv);
  return !text.empty() && text.back() == '\n';
}

}  // namespace

TEST(OutputSafety, CaseNamesThatLeaveResultsAreRefused) {
  const fs::path d = scratch("names");
  touch(d / "precious.txt");
  fs::create_directories(d / "results");
  touch(d / "results" / "other-run.csv");
  for (const std::string name : {"..", ".", "a/b", "..\\\\x"}) {
    const Exit e = run_granite({"run", impact_named(d, name).string(), "--force"}, {.cwd = d});
    EXPECT_EQ(e.code, 2) << name << ": " << e.stderr_text;
    EXPECT_NE(e.stderr_text.find("key 'name'"), std::string::npos) << e.stderr_text;
  }
  EXPECT_TRUE(fs::exists(d / "precious.txt"));
  EXPECT_TRUE(fs::exists(d / "results" / "other-run.csv"));
}

TEST(OutputSafety, ForceNeverClearsTheWorkingDirectoryOrTheRoot) {
  const fs::path d = scratch("cwd");
  touch(d / "precious.txt");
  const fs::path c = impact_named(d, "impact");
  Exit e = run_granite({"run", c.string(), "--out", ".", "--force"}, {.cwd = d});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("working directory"), std::string::npos) << e.stderr_text;
  fs::create_directories(d / "deep" / "er");
  e = run_granite({"run", c.string(), "--out", "..", "--force"}, {.cwd = d / "deep"});  // contains the working directory
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("working directory"), std::string::npos) << e.stderr_text;
  EXPECT_TRUE(fs::exists(d / "precious.txt"));
  // The root is asked about through the check alone: a regression must not be able to touch it.
  EXPECT_NE(granite::io::why_not_replace("/").find("root directory"), std::string::npos);
  EXPECT_NE(granite::io::why_not_replace(fs::current_path().parent_path()).find("working directory"), std::string::npos);
  EXPECT_EQ(granite::io::why_not_replace(d / "deep" / "er"), "");
  EXPECT_TRUE(fs::exists(c));
}

TEST(OutputSafety, ForceReplacesOnlyAGraniteRunsOwnFiles) {
  const fs::path d = scratch("own");
  const fs::path c = impact_named(d, "impact"), out = d / "out";
  ASSERT_EQ(run_granite({"run", c.string(), "--out", out.string()}).code, 0);
  ASSERT_TRUE(fs::exists(out / ".granite-output"));
  touch(out / "notes.md");
  touch(out / "vtk" / "my-view.pvsm");
  // A snapshot's files that this run does not write again (a cell, another step) are its own too.
  for (const char* own : {"snapshot_999999999.vtm", "snapshot_999999999_particles.vtp", "snapshot_999999999_cell.vtu",
                          "snapshot_999999999_contacts.csv"})
    touch(out / "vtk" / own);
  const std::string first = slurp(out / "history.csv");
  const Exit e = run_granite({"run", c.string(), "--out", out.string(), "--force"});
  EXPECT_EQ(e.code, 0) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("kept 2 entries"), std::string::npos) << e.stderr_text;
  EXPECT_EQ(slurp(out / "notes.md"), "a user's file\n");
  EXPECT_TRUE(fs::exists(out / "vtk" / "my-view.pvsm"));
  EXPECT_FALSE(fs::exists(out / "vtk" / "snapshot_999999999_cell.vtu"));
  EXPECT_FALSE(fs::exists(out / "vtk" / "snapshot_999999999_contacts.csv"));
  EXPECT_EQ(slurp(out / "history.csv"), first);  // written again, the same
}

TEST(OutputSafety, ForceLeavesADirectoryGraniteDidNotMake) {
  const fs::path d = scratch("foreign");
  const fs::path c = impact_named(d, "impact");
  fs::create_directories(d / "thesis");
  touch(d / "thesis" / "history.csv", "my own history.csv\n");
  const Exit e = run_granite({"run", c.string(), "--out", (d / "thesis").string(), "--force"});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("not a Granite output directory"), std::string::npos) << e.stderr_text;
  EXPECT_EQ(slurp(d / "thesis" / "history.csv"), "my own history.csv\n");
  // The study keeps to the same rule, before it runs anything.
  const Exit s = run_granite({"study", "paper", "--out", (d / "thesis").string(), "--force"});
  EXPECT_EQ(s.code, 2);
  EXPECT_EQ(slurp(d / "thesis" / "history.csv"), "my own history.csv\n");
}

TEST(OutputSafety, ForceLeavesADirectoryHoldingTheCaseFile) {
  const fs::path d = scratch("holds-case");
  const fs::path out = d / "out";
  ASSERT_EQ(run_granite({"run", impact_named(d, "impact").string(), "--out", out.string()}).code, 0);
  const fs::path c = impact_named(out, "impact");  // the case file moved into the marked directory
  const Exit e = run_granite({"run", c.string(), "--out", out.string(), "--force"});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("contains"), std::string::npos) << e.stderr_text;
  EXPECT_TRUE(fs::exists(c));
  EXPECT_TRUE(fs::exists(out / "history.csv"));
}

TEST(OutputSafety, OutUnderAFileIsAnError) {
  const fs::path d = scratch("under-file");
  touch(d / "file");
  const Exit e = run_granite({"run", impact_named(d, "impact").string(), "--out", (d / "file" / "out").string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("cannot create the directory"), std::string::npos) << e.stderr_text;
}

// A study refuses its bad options before it makes or touches its output directory.
TEST(OutputSafety, AStudyWithBadOptionsMakesNoDirectory) {
  const fs::path d = scratch("study-bad-options");
  const Exit e = run_granite({"study", "cyclic", "--amplitudes", "0.1", "--out", (d / "cyclic").string()});
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.stderr_text.find("--amplitudes"), std::string::npos) << e.stderr_text;
  EXPECT_FALSE(fs::exists(d / "cyclic"));
}

// Writes past RLIMIT_FSIZE fail with EFBIG, as writes on a full disk fail with ENOSPC: each kind
// of output in turn meets the limit first.
TEST(DiskFull, HistoryRowsStayWholeAndTheFileIsNamed) {
  const fs::path d = scratch("full-history");
  std::string text = slurp(example("sphere-wall-oblique"));
  text += "\n";
  std::ofstream(d / "case.toml") << text;
  const Exit e = run_granite({"run", (d / "case.toml").string(), "--out", (d / "out").string()}, {.file_size_limit = 20000});
  EXPECT_EQ(e.code, 2) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("history.csv: cannot write a row"), std::string::npos) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("File too large"), std::string::npos) << e.stderr_text;
  EXPECT_TRUE(ends_in_whole_row(d / "out" / "history.csv"));
  EXPECT_LE(fs::file_size(d / "out" / "history.csv"), 20000u);
}

TEST(DiskFull, ASnapshotThatDoesNotFitLeavesNoPartialFile) {
  const fs::path d = scratch("full-vtk");
  std::string text = slurp(example("triaxial-random"));
  text.replace(text.find("vtk = false"), 11, "vtk = true");  // 300 spheres: about 60 kB a snapshot
  std::ofstream(d / "case.toml") << text;
  const Exit e = run_granite({"run", (d / "case.toml").string(), "--out", (d / "out").string()}, {.file_size_limit = 30000});
  EXPECT_EQ(e.code, 2) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find(".vtp.tmp: cannot write the VTK snapshot"), std::string::npos) << e.stderr_text;
  for (const auto& entry : fs::directory_iterator(d / "out" / "vtk")) ADD_FAILURE() << "left behind: " << entry.path();
}

TEST(DiskFull, ACheckpointThatDoesNotFitKeepsTheLastOne) {
  const fs::path d = scratch("full-checkpoint");
  std::ofstream(d / "case.toml") << slurp(example("triaxial-random"));  // no VTK
  const Exit e = run_granite({"run", (d / "case.toml").string(), "--out", (d / "out").string(), "--checkpoint-every", "100"},
                             {.file_size_limit = 30000});
  EXPECT_EQ(e.code, 2) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("checkpoint.bin.tmp: cannot write the checkpoint"), std::string::npos) << e.stderr_text;
  EXPECT_FALSE(fs::exists(d / "out" / "checkpoint.bin.tmp"));
  EXPECT_TRUE(ends_in_whole_row(d / "out" / "history.csv"));
}

namespace {
// A small tmpfs mounted for one test (root only), unmounted after it.
struct Tmpfs {
  fs::path dir;
  bool mounted = false;
  Tmpfs(const fs::path& d, const std::string& options) : dir(d) {
    fs::create_directories(dir);
    mounted = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, options.c_str()) == 0;
  }
  ~Tmpfs() {
    if (mounted) ::umount2(dir.c_str(), MNT_DETACH);
  }
};
}  // namespace

TEST(DiskFull, ARealFullFileSystemEndsWithExit2) {
  const fs::path d = scratch("tmpfs-full");
  const Tmpfs disk(d / "disk", "size=64k");
  if (!disk.mounted) GTEST_SKIP() << "cannot mount a tmpfs here (needs root): the RLIMIT_FSIZE tests cover the same paths";
  std::ofstream(d / "case.toml") << slurp(example("triaxial-random"));
  const Exit e = run_granite({"run", (d / "case.toml").string(), "--out", (disk.dir / "out").string()});
  EXPECT_EQ(e.code, 2) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("No space left on device"), std::string::npos) << e.stderr_text;
  if (fs::exists(disk.dir / "out" / "history.csv")) {
    EXPECT_TRUE(ends_in_whole_row(disk.dir / "out" / "history.csv"));
  }
}

TEST(DiskFull, AReadOnlyFileSystemEndsWithExit2) {
  const fs::path d = scratch("tmpfs-ro");
  const Tmpfs disk(d / "disk", "size=64k");
  if (!disk.mounted) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
  ASSERT_EQ(::mount("tmpfs", disk.dir.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY, "size=64k"), 0);
  const Exit e = run_granite({"run", impact_named(d, "impact").string(), "--out", (disk.dir / "out").string()});
  EXPECT_EQ(e.code, 2) << e.stderr_text;
  EXPECT_NE(e.stderr_text.find("Read-only file system"), std::string::npos) << e.stderr_text;
}
