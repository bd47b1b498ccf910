// Where `granite study` looks for its plotting scripts (beside the executable, in a build tree or
// an installed prefix) and for a Python with matplotlib (not simply the first python3 on PATH).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "granite/app/plotting.hpp"

namespace fs = std::filesystem;
using granite::app::find_matplotlib_python;
using granite::app::find_plotting_script;

namespace {

// A fresh directory under the system's temporary one, removed at the end of the test.
struct Scratch {
  fs::path dir = fs::temp_directory_path() / ("granite-plotting-" + std::to_string(getpid()) + "-" +
                                              testing::UnitTest::GetInstance()->current_test_info()->name());
  Scratch() { fs::remove_all(dir), fs::create_directories(dir); }
  ~Scratch() { fs::remove_all(dir); }
};

void write(const fs::path& file, const std::string& text, bool executable = false) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
  if (executable) fs::permissions(file, fs::perms::owner_all, fs::perm_options::add);
}

// Whether Debian's interpreter is here with matplotlib, as the build machines have it.
bool system_python_has_matplotlib() {
  return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0;
}

}  // namespace

TEST(Plotting, ScriptIsFoundInAnInstalledPrefix) {
  Scratch s;
  write(s.dir / "share/granite/plot_study.py", "");
  fs::create_directories(s.dir / "bin");
  const auto lookup = find_plotting_script("plot_study.py", s.dir / "bin");
  ASSERT_TRUE(lookup.found);
  EXPECT_EQ(*lookup.found, (s.dir / "share/granite/plot_study.py").lexically_normal());
}

TEST(Plotting, ScriptIsFoundInABuildTree) {
  Scratch s;  // build/granite beside build/share/granite/
  write(s.dir / "share/granite/plot_impacts.py", "");
  const auto lookup = find_plotting_script("plot_impacts.py", s.dir);
  ASSERT_TRUE(lookup.found);
  EXPECT_EQ(*lookup.found, s.dir / "share/granite/plot_impacts.py");
}

TEST(Plotting, AMissingScriptNamesWhereItWasLookedFor) {
  Scratch s;
  fs::create_directories(s.dir / "bin");
  const auto lookup = find_plotting_script("plot_study.py", s.dir / "bin");
  EXPECT_FALSE(lookup.found);
  ASSERT_EQ(lookup.tried.size(), 2u);
  EXPECT_EQ(lookup.tried[0], (s.dir / "bin/share/granite/plot_study.py").string());
  EXPECT_EQ(lookup.tried[1], (s.dir / "share/granite/plot_study.py").string());
}

TEST(Plotting, ThisBuildsScriptsAreBesideItsBinaries) {
  // granite_tests runs from <build>/tests: <build>/share/granite is its ../share/granite.
  const fs::path self = granite::app::executable_directory();
  ASSERT_FALSE(self.empty());
  for (const char* script : {"plot_study.py", "plot_impacts.py"}) {
    const auto lookup = find_plotting_script(script, self);
    ASSERT_TRUE(lookup.found) << script;
    EXPECT_EQ(lookup.found->parent_path().parent_path().parent_path(), fs::path(GRANITE_BINARY).parent_path()) << script;
  }
}

TEST(Plotting, APythonWithoutMatplotlibFirstOnPathIsPassedOver) {
  if (!system_python_has_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 cannot import matplotlib here";
  Scratch s;
  write(s.dir / "shim/python3", "#!/bin/sh\nexit 1\n", true);  // a pyenv shim or venv without matplotlib
  const std::string path = (s.dir / "shim").string() + ":/usr/bin:/bin";
  const auto lookup = find_matplotlib_python(path);
  ASSERT_TRUE(lookup.found);
  EXPECT_EQ(*lookup.found, "/usr/bin/python3");
  // Without /usr/bin/python3 the shim is asked, refused, and the next one on PATH taken.
  write(s.dir / "good/python3", "#!/bin/sh\nexec /usr/bin/python3 \"$@\"\n", true);
  const auto next = find_matplotlib_python((s.dir / "shim").string() + "::relative:" + (s.dir / "good").string(),
                                           s.dir / "absent/python3");
  ASSERT_TRUE(next.found);
  EXPECT_EQ(*next.found, s.dir / "good/python3");
  ASSERT_EQ(next.tried.size(), 2u);
  EXPECT_EQ(next.tried[0], (s.dir / "absent/python3").string() + " (not found)");
  EXPECT_EQ(next.tried[1], (s.dir / "shim/python3").string() + " (no matplotlib)");
}

TEST(Plotting, NoPythonWithMatplotlibListsWhatWasTried) {
  Scratch s;
  write(s.dir / "shim/python3", "#!/bin/sh\nexit 1\n", true);
  write(s.dir / "plain/python3", "not executable\n");
  const std::string shim = (s.dir / "shim").string();
  const auto lookup = find_matplotlib_python(shim + ":" + (s.dir / "plain").string() + ":" + shim, s.dir / "shim/python3");
  EXPECT_FALSE(lookup.found);
  ASSERT_EQ(lookup.tried.size(), 1u);  // the same interpreter is asked once
  EXPECT_EQ(lookup.tried[0], (s.dir / "shim/python3").string() + " (no matplotlib)");
}

TEST(Plotting, ShellQuotingKeepsEveryCharacter) {
  EXPECT_EQ(granite::app::shell_quoted("results/it's here"), "'results/it'\\''s here'");
  EXPECT_EQ(granite::app::shell_quoted(""), "''");
}
