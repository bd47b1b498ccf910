#pragma once
// Drawing a study's figures with its Python script: finding the script beside the running
// executable (an installation or a build tree, never the source tree it was built from) and a
// Python interpreter that has matplotlib. The figures are optional: when either is missing the
// study warns, naming what was tried, and its data stay written.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace granite::app {

// The directory of the running executable (/proc/self/exe); empty where it cannot be read.
std::filesystem::path executable_directory();

struct Lookup {
  std::optional<std::filesystem::path> found;
  std::vector<std::string> tried;  // each candidate, with why it was passed over
};

// <dir>/share/granite/<name> (the build tree: the executable sits in the build directory, and the
// build copies the scripts there), then <dir>/../share/granite/<name> (installed as <prefix>/bin).
Lookup find_plotting_script(std::string_view name, const std::filesystem::path& executable_dir);

// `first`, then each absolute `python3` on the search path `path_variable` (PATH's format), that
// runs `-c 'import matplotlib'`: a pyenv shim or a virtual environment may come first on PATH
// without Debian's python3-matplotlib.
Lookup find_matplotlib_python(std::string_view path_variable, const std::filesystem::path& first = "/usr/bin/python3");

// Quoted for a POSIX shell: 'text', with each ' written '\''.
std::string shell_quoted(std::string_view text);

// Runs scripts/<script_name> (installed to share/granite) with the interpreter found above and
// `arguments` (each quoted here); `what` names the figures in the warnings. Never throws for a
// missing script, interpreter or a failing script: it warns on stderr.
void plot(std::string_view script_name, const std::vector<std::string>& arguments, std::string_view what);

}  // namespace granite::app
