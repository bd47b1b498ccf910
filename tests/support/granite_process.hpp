#pragma once
// Runs the real `granite` binary in a child process, as a user would: in a given working
// directory, under a file-size limit (RLIMIT_FSIZE, so writes past it fail with EFBIG as on a full
// disk, without root), killed with a signal after a delay; returns its exit and what it printed.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

namespace granite_test {

namespace fs = std::filesystem;

struct ProcessOptions {
  fs::path cwd{};                // empty: the test's
  long long file_size_limit = 0;  // bytes; 0: none
  int kill_signal = 0;
  double kill_after = 0.0;       // s, counted from when wait_for exists if that is given (60 s at most)
  fs::path wait_for{};
};

struct Exit {
  int code = -1, signal = 0;
  std::string stderr_text;
};

inline std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline Exit run_granite(const std::vector<std::string>& args, const ProcessOptions& o = {}) {
  static int serial = 0;
  const fs::path err = fs::temp_directory_path() / fmt::format("granite-stderr-{}-{}", getpid(), serial++);
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv{const_cast<char*>(GRANITE_BINARY)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (!o.cwd.empty() && chdir(o.cwd.c_str()) != 0) _exit(126);
    if (o.file_size_limit > 0) {
      const rlimit limit{static_cast<rlim_t>(o.file_size_limit), static_cast<rlim_t>(o.file_size_limit)};
      setrlimit(RLIMIT_FSIZE, &limit);
      signal(SIGXFSZ, SIG_IGN);  // a write past the limit then fails with EFBIG instead of killing
    }
    if (!freopen("/dev/null", "w", stdout) || !freopen(err.c_str(), "w", stderr)) _exit(125);
    execv(GRANITE_BINARY, argv.data());
    _exit(127);
  }
  if (o.kill_signal) {
    for (int waited = 0; !o.wait_for.empty() && !fs::exists(o.wait_for) && waited < 6000; ++waited)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::duration<double>(o.kill_after));
    kill(pid, o.kill_signal);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  Exit e;
  if (WIFEXITED(status)) e.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) e.signal = WTERMSIG(status);
  e.stderr_text = slurp(err);
  fs::remove(err);
  return e;
}

// A fresh scratch directory of this process (ctest runs tests in parallel processes).
inline fs::path scratch(const std::string& suite, const std::string& name) {
  const fs::path d = fs::temp_directory_path() / fmt::format("granite-{}-{}-{}", suite, getpid(), name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace granite_test
