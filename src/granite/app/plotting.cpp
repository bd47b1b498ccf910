#include "granite/app/plotting.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <system_error>

namespace granite::app {

namespace fs = std::filesystem;

fs::path executable_directory() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  return error ? fs::path{} : self.parent_path();
}

Lookup find_plotting_script(std::string_view name, const fs::path& executable_dir) {
  Lookup result;
  if (executable_dir.empty()) {
    result.tried.push_back("beside the executable (/proc/self/exe could not be read)");
    return result;
  }
  for (const fs::path& dir : {executable_dir / "share" / "granite", executable_dir / ".." / "share" / "granite"}) {
    const fs::path candidate = (dir / name).lexically_normal();
    std::error_code error;
    if (fs::is_regular_file(candidate, error)) {
      result.found = candidate;
      return result;
    }
    result.tried.push_back(candidate.string());
  }
  return result;
}

std::string shell_quoted(std::string_view text) {
  std::string quoted = "'";
  for (const char c : text) {
    if (c == '\'')
      quoted += "'\\''";
    else
      quoted += c;
  }
  quoted += '\'';
  return quoted;
}

Lookup find_matplotlib_python(std::string_view path_variable, const fs::path& first) {
  std::vector<fs::path> candidates{first};
  for (std::size_t start = 0; start <= path_variable.size();) {
    const std::size_t end = std::min(path_variable.find(':', start), path_variable.size());
    const fs::path dir(path_variable.substr(start, end - start));
    // An empty or relative entry names the working directory: no interpreter is taken from there.
    if (dir.is_absolute()) candidates.push_back(dir / "python3");
    start = end + 1;
  }
  Lookup result;
  std::vector<fs::path> run;  // those already asked, so that /bin/python3 after /usr/bin/python3 is not asked again
  for (const fs::path& candidate : candidates) {
    std::error_code error;
    if (!fs::is_regular_file(candidate, error) || access(candidate.c_str(), X_OK) != 0) {
      if (candidate == first) result.tried.push_back(fmt::format("{} (not found)", candidate.string()));
      continue;
    }
    bool seen = false;
    for (const fs::path& earlier : run) seen = seen || fs::equivalent(earlier, candidate, error);
    if (seen) continue;
    run.push_back(candidate);
    const std::string probe = fmt::format("{} -c 'import matplotlib' >/dev/null 2>&1", shell_quoted(candidate.string()));
    if (std::system(probe.c_str()) == 0) {
      result.found = candidate;
      return result;
    }
    result.tried.push_back(fmt::format("{} (no matplotlib)", candidate.string()));
  }
  return result;
}

void plot(std::string_view script_name, const std::vector<std::string>& arguments, std::string_view what) {
  const Lookup script = find_plotting_script(script_name, executable_directory());
  if (!script.found) {
    fmt::print(stderr, "granite: warning: {} not drawn: the plotting script {} was not found (looked for {})\n", what,
               script_name, fmt::join(script.tried, ", "));
    return;
  }
  const char* path = std::getenv("PATH");
  const Lookup python = find_matplotlib_python(path ? path : "");
  if (!python.found) {
    fmt::print(stderr,
               "granite: warning: {} not drawn: no Python interpreter with matplotlib (tried {}); Debian's "
               "python3-matplotlib provides one as /usr/bin/python3\n",
               what, fmt::join(python.tried, ", "));
    return;
  }
  std::string command = fmt::format("{} {}", shell_quoted(python.found->string()), shell_quoted(script.found->string()));
  for (const std::string& argument : arguments) command += fmt::format(" {}", shell_quoted(argument));
  if (std::system(command.c_str()) != 0) fmt::print(stderr, "granite: warning: {} not drawn ({} failed)\n", what, command);
}

}  // namespace granite::app
