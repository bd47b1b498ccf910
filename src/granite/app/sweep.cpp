// `granite sweep CASE --set KEY=v1,v2,... [--set KEY2=w1,w2 ...] --out DIR [--jobs N] [--force]`:
// runs the case once for each combination of the listed values (their Cartesian product; a --set
// with one value applies to every member). Each member is a child process of this executable,
// `granite run CASE --set KEY=v --set KEY2=w --out DIR/<member> --threads T`, its stdout and
// stderr in DIR/<member>.log; at most N run at once, and N x T stays within the threads the sweep
// may use. Every member's case is read and checked before the first one starts. DIR/sweep.csv
// gets a row per member: its values, how it ended and the final state from its summary.json
// (docs/output.md, "Sweeps"). SIGINT/SIGTERM stop the members (each writes its checkpoint) and the
// sweep, which exits 130 once the table is written.
#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <omp.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "granite/app/commands.hpp"
#include "granite/core/clip.hpp"
#include "granite/engine/runner.hpp"
#include "granite/io/case_file.hpp"
#include "granite/io/case_overrides.hpp"
#include "granite/io/files.hpp"
#include "granite/io/output_directory.hpp"

namespace granite::app {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t sweep_interrupted = 0;
extern "C" void request_sweep_interrupt(int) { sweep_interrupted = 1; }

// Most members a sweep runs (each is a process, a directory and a row).
constexpr std::size_t max_members = 10000;
// Longest member directory name, and longest value in it (the number in front keeps names apart).
constexpr std::size_t max_name = 200, max_name_value = 40;

struct SweepOptions {
  std::string case_file;
  std::vector<std::string> sets;  // KEY=v1,v2,...
  std::string out;
  int jobs = 0;  // 0: as many as the threads allow
  bool force = false;
};

// One --set: a key and its values.
struct Axis {
  std::string key;
  std::vector<std::string> values;
};

struct Member {
  std::string name;
  std::vector<std::size_t> choice;  // its value's index on each axis
  io::CaseOverrides overrides;
  pid_t pid = -1;
  Clock::time_point started;
  double wall_seconds = 0.0;
  std::string status = "not_run";  // ok, fault, bad_input, interrupted, error, not_run
  int exit_code = -1;              // the exit status (128 + the signal for one killed); -1: not run
};

void warn(const std::string& message) { fmt::print(stderr, "granite: warning: {}\n", message); }

std::vector<Axis> axes_of(const std::vector<std::string>& sets) {
  std::vector<Axis> axes;
  for (const std::string& set : sets) {
    const auto equals = set.find('=');
    if (equals == std::string::npos) throw InputError(fmt::format("--set {}: expected KEY=VALUE or KEY=v1,v2,...", clipped(set)));
    try {
      Axis axis;
      axis.values = io::split_values(std::string_view(set).substr(equals + 1));
      axis.key = io::parse_override(set.substr(0, equals) + "=" + axis.values.front()).key;  // checks the key path
      for (std::size_t i = 0; i < axis.values.size(); ++i)
        for (std::size_t j = 0; j < i; ++j)
          if (axis.values[i] == axis.values[j])
            throw InputError(fmt::format("--set {}: the value {} is listed twice", clipped(set), clipped(axis.values[i])));
      axes.push_back(std::move(axis));
    } catch (const io::CaseError& e) {
      throw InputError(e.what());
    }
  }
  return axes;
}

// The part of a name that stands for a key: its last key, without brackets (`cell.size[2]`: size2).
std::string short_key(const std::string& key) {
  std::string out;
  for (const char c : key.substr(key.find_last_of('.') == std::string::npos ? 0 : key.find_last_of('.') + 1))
    if (c != '[' && c != ']') out += c;
  return out;
}

// Text safe in a file name: letters, digits and . + - _ kept, quotes dropped, any other run of
// characters one '-'; at most `most` bytes.
std::string safe(std::string_view text, std::size_t most) {
  std::string out;
  bool gap = false;
  for (const char c : text) {
    const bool keep = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '+' ||
                      c == '-' || c == '_';
    if (c == '"' || c == '\'') continue;
    if (!keep) {
      gap = true;
      continue;
    }
    if (gap && !out.empty()) out += '-';
    gap = false;
    out += c;
  }
  if (out.size() > most) out.resize(most);
  return out.empty() ? std::string("none") : out;
}

// The members, first axis slowest: names `01_friction_angle=30_kt_over_kn=0.7`, with the keys of
// the axes that have more than one value (every axis when none has), each by its last key unless
// two axes share it (then the whole path).
std::vector<Member> members_of(const std::vector<Axis>& axes) {
  std::size_t count = 1;
  for (const Axis& a : axes) {
    if (count * a.values.size() > max_members)
      throw InputError(fmt::format("the sweep has more than {} members; split it", max_members));
    count *= a.values.size();
  }
  std::vector<std::size_t> named;
  for (std::size_t k = 0; k < axes.size(); ++k)
    if (axes[k].values.size() > 1) named.push_back(k);
  if (named.empty())
    for (std::size_t k = 0; k < axes.size(); ++k) named.push_back(k);
  std::vector<std::string> labels;
  for (const std::size_t k : named) {
    const bool shared = std::count_if(named.begin(), named.end(),
                                      [&](std::size_t j) { return short_key(axes[j].key) == short_key(axes[k].key); }) > 1;
    labels.push_back(safe(shared ? axes[k].key : short_key(axes[k].key), max_name_value));
  }
  const std::size_t width = std::max<std::size_t>(2, fmt::format("{}", count).size());
  std::vector<Member> members(count);
  for (std::size_t m = 0; m < count; ++m) {
    Member& member = members[m];
    std::size_t rest = m;
    member.choice.assign(axes.size(), 0);
    for (std::size_t k = axes.size(); k-- > 0;) {
      member.choice[k] = rest % axes[k].values.size();
      rest /= axes[k].values.size();
    }
    for (std::size_t k = 0; k < axes.size(); ++k) member.overrides.push_back({axes[k].key, axes[k].values[member.choice[k]]});
    member.name = fmt::format("{:0{}}", m + 1, width);
    for (std::size_t i = 0; i < named.size(); ++i)
      member.name += fmt::format("_{}={}", labels[i], safe(axes[named[i]].values[member.choice[named[i]]], max_name_value));
    if (member.name.size() > max_name) member.name.resize(max_name);
  }
  return members;
}

// Starts `granite run` for a member, its stdout and stderr to `log` (which first gets the command).
pid_t start(const std::vector<std::string>& args, const fs::path& log) {
  std::string command = "granite";
  for (std::size_t i = 1; i < args.size(); ++i) command += " " + shell_word(args[i]);
  const std::string header = fmt::format("granite sweep: {}\n", command);
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) io::throw_output_error(log, "create the member's log", errno);
  if (::write(fd, header.data(), header.size()) != static_cast<ssize_t>(header.size())) {
    const int error = errno;
    ::close(fd);
    io::throw_output_error(log, "write the member's log", error);
  }
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // a member does not outlive a killed sweep
    if (::getppid() != parent) ::_exit(127);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    ::execv("/proc/self/exe", argv.data());
    ::_exit(127);
  }
  const int error = errno;
  ::close(fd);
  if (null_fd >= 0) ::close(null_fd);
  if (pid < 0) throw InputError(fmt::format("cannot start a member's process: {}", std::strerror(error)));
  return pid;
}

void finish(Member& m, int status) {
  m.wall_seconds = std::chrono::duration<double>(Clock::now() - m.started).count();
  m.pid = -1;
  if (WIFEXITED(status)) {
    m.exit_code = WEXITSTATUS(status);
    m.status = m.exit_code == exit_ok                ? "ok"
               : m.exit_code == exit_bad_input       ? "bad_input"
               : m.exit_code == exit_numerical_fault ? "fault"
               : m.exit_code == exit_interrupted     ? "interrupted"
                                                     : "error";
  } else {
    const int signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    m.exit_code = 128 + signal;
    m.status = signal == SIGINT || signal == SIGTERM ? "interrupted" : "error";
  }
}

// The last line of a member's log that says something (its error, for a failed member).
std::string last_line(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return clipped(last, 300);
}

// A CSV field: quoted when it holds a comma, a quote, a line break or spaces at its ends.
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos && (text.empty() || (text.front() != ' ' && text.back() != ' ')))
    return text;
  std::string out = "\"";
  for (const char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// A number of summary.json as written there (integers as integers, doubles in full), or "".
std::string number_text(const nlohmann::json& j, const char* pointer) {
  const nlohmann::json::json_pointer at(pointer);
  if (!j.contains(at)) return "";
  const nlohmann::json& v = j.at(at);
  if (v.is_number_unsigned()) return fmt::format("{}", v.get<std::uint64_t>());
  if (v.is_number_integer()) return fmt::format("{}", v.get<std::int64_t>());
  if (v.is_number()) return fmt::format("{}", v.get<double>());
  return "";
}

// sweep.csv's columns from a member's summary.json (docs/output.md, "Sweeps"), SI.
struct Column {
  const char* name;
  const char* pointer;  // into summary.json; null: computed
};
constexpr Column summary_columns[] = {
    {"steps", "/steps"},
    {"simulated_time_s", "/simulated_time"},
    {"p_Pa", "/final/p"},
    {"q_Pa", "/final/q"},
    {"q_over_p", nullptr},
    {"lode", "/final/lode"},
    {"sigma_1_Pa", "/final/principal_stress/0"},
    {"sigma_2_Pa", "/final/principal_stress/1"},
    {"sigma_3_Pa", "/final/principal_stress/2"},
    {"strain_xx", "/final/strain/0/0"},
    {"strain_yy", "/final/strain/1/1"},
    {"strain_zz", "/final/strain/2/2"},
    {"volumetric_strain", "/final/volumetric_strain"},
    {"solid_fraction", "/final/solid_fraction"},
    {"coordination", "/final/coordination"},
    {"mechanical_coordination", "/final/mechanical_coordination"},
    {"sliding_fraction", "/final/sliding_fraction"},
    {"contacts", "/final/contacts"},
    {"unbalanced_force", "/final/unbalanced_force"},
    {"energy_error", "/final/energy/balance_error"},
};

std::string table(const fs::path& dir, const std::vector<Axis>& axes, const std::vector<Member>& members) {
  std::string text = "member";
  for (const Axis& a : axes) text += fmt::format(",{}", csv_field(a.key));
  text += ",status,exit_code,wall_time_s";
  for (const Column& c : summary_columns) text += fmt::format(",{}", c.name);
  text += "\n";
  for (const Member& m : members) {
    text += csv_field(m.name);
    for (std::size_t k = 0; k < axes.size(); ++k) text += fmt::format(",{}", csv_field(axes[k].values[m.choice[k]]));
    text += fmt::format(",{},{},{}", m.status, m.exit_code >= 0 ? fmt::format("{}", m.exit_code) : std::string(),
                        m.exit_code >= 0 ? fmt::format("{:.3f}", m.wall_seconds) : std::string());
    nlohmann::json summary;
    if (m.status == "ok") {
      try {
        std::ifstream in(dir / m.name / "summary.json");
        summary = nlohmann::json::parse(in);
      } catch (const std::exception&) {
        warn(fmt::format("{}: cannot read it; the member's row has no results", (dir / m.name / "summary.json").string()));
      }
    }
    for (const Column& c : summary_columns) {
      std::string cell;
      if (c.pointer != nullptr) {
        cell = number_text(summary, c.pointer);
      } else if (summary.is_object()) {
        const std::string p = number_text(summary, "/final/p"), q = number_text(summary, "/final/q");
        if (!p.empty() && !q.empty() && std::stod(p) != 0.0) cell = fmt::format("{}", std::stod(q) / std::stod(p));
      }
      text += fmt::format(",{}", cell);
    }
    text += "\n";
  }
  return text;
}

void sweep_case(const SweepOptions& o) {
  struct sigaction action {};
  action.sa_handler = request_sweep_interrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);

  const std::vector<Axis> axes = axes_of(o.sets);
  std::vector<Member> members = members_of(axes);
  try {
    io::parse_overrides([&] {  // a key given twice, or inside another
      std::vector<std::string> sets;
      for (const io::CaseOverride& v : members.front().overrides) sets.push_back(v.key + "=" + v.value);
      return sets;
    }());
  } catch (const io::CaseError& e) {
    throw InputError(e.what());
  }
  // Every member's case, before any runs: a bad value fails the sweep now, naming its member.
  for (const Member& m : members) {
    if (sweep_interrupted) throw engine::Interrupted("interrupted while the members' cases were checked; no member started");
    try {
      const engine::Setup setup = io::read_case_file(o.case_file, m.overrides, false);
    } catch (const io::CaseError& e) {
      throw InputError(fmt::format("sweep member {}: {}", m.name, e.what()));
    }
  }
  const fs::path dir(o.out);
  std::vector<std::string> names;
  for (const Member& m : members) names.push_back(m.name);
  const std::vector<std::string> kept = io::prepare_output_directory(dir, io::OutputKind::sweep, o.force, {o.case_file}, names);
  if (!kept.empty())
    warn(fmt::format("{}: kept {} entr{} that an earlier sweep did not write: {}", dir.string(), kept.size(),
                     kept.size() == 1 ? "y" : "ies",
                     fmt::join(kept.begin(), kept.begin() + std::min<std::size_t>(kept.size(), 5), ", ")));

  const std::size_t budget = static_cast<std::size_t>(std::max(1, omp_get_max_threads()));
  const std::size_t jobs = std::min(o.jobs > 0 ? static_cast<std::size_t>(o.jobs) : budget, members.size());
  const std::size_t threads = std::max<std::size_t>(1, budget / jobs);
  fmt::print("granite sweep: {} member{} of {}, {} at a time with {} thread{} each; outputs in {}\n", members.size(),
             members.size() == 1 ? "" : "s", o.case_file, jobs, threads, threads == 1 ? "" : "s", dir.string());
  std::fflush(stdout);

  std::size_t next = 0, running = 0, finished = 0;
  bool stopping = false;
  while (running > 0 || (next < members.size() && !stopping)) {
    if (sweep_interrupted && !stopping) {
      stopping = true;
      for (const Member& m : members)
        if (m.pid > 0) ::kill(m.pid, SIGTERM);  // each writes its checkpoint and exits 130
    }
    while (!stopping && running < jobs && next < members.size()) {
      Member& m = members[next++];
      std::vector<std::string> args{"granite", "run", o.case_file};
      for (const io::CaseOverride& v : m.overrides) args.insert(args.end(), {"--set", v.key + "=" + v.value});
      args.insert(args.end(), {"--out", (dir / m.name).string(), "--threads", fmt::format("{}", threads)});
      m.started = Clock::now();
      m.pid = start(args, dir / (m.name + ".log"));
      ++running;
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) {
      if (pid < 0 && errno == ECHILD) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    const auto m = std::find_if(members.begin(), members.end(), [&](const Member& x) { return x.pid == pid; });
    if (m == members.end()) continue;
    finish(*m, status);
    --running;
    ++finished;
    const fs::path log = dir / (m->name + ".log");
    fmt::print("granite sweep: [{}/{}] {}: {}, {:.2f} s{}\n", finished, members.size(), m->name, m->status, m->wall_seconds,
               m->status == "ok" ? std::string() : fmt::format(" ({}: {})", log.string(), last_line(log)));
    std::fflush(stdout);
  }

  io::write_file_atomically(dir / "sweep.csv", table(dir, axes, members), "write the sweep table");
  std::vector<std::string> failed, interrupted;
  bool only_faults = true;
  for (const Member& m : members) {
    if (m.status == "interrupted" || m.status == "not_run")
      interrupted.push_back(m.name);
    else if (m.status != "ok")
      failed.push_back(fmt::format("{} ({})", m.name, m.status)), only_faults &= m.status == "fault";
  }
  fmt::print("granite sweep: {} of {} members ok; table in {}\n", members.size() - failed.size() - interrupted.size(),
             members.size(), (dir / "sweep.csv").string());
  const auto listed = [](const std::vector<std::string>& names) {
    return fmt::format("{}{}", fmt::join(names.begin(), names.begin() + std::min<std::size_t>(names.size(), 10), ", "),
                       names.size() > 10 ? fmt::format(" and {} more", names.size() - 10) : std::string());
  };
  if (stopping)
    throw engine::Interrupted(
        fmt::format("sweep interrupted: {} member{} stopped or not started: {}; the log of each member "
                    "that was stopped ends with the command that continues it",
                    interrupted.size(), interrupted.size() == 1 ? "" : "s", listed(interrupted)));
  if (!failed.empty())
    throw CommandFailed(only_faults ? exit_numerical_fault : exit_bad_input,
                        fmt::format("{} of {} sweep members failed: {}; their logs are DIR/<member>.log in {}", failed.size(),
                                    members.size(), listed(failed), dir.string()));
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto options = std::make_shared<SweepOptions>();
  CLI::App* sweep =
      app.add_subcommand("sweep", "Run a case for every combination of values of some of its keys (docs/output.md)");
  sweep->add_option("case", options->case_file, "the case file")->required();
  sweep
      ->add_option("--set", options->sets,
                   "KEY=v1,v2,...: the values of a key, split at top-level commas (repeatable: every combination runs)")
      ->allow_extra_args(false)
      ->type_name("KEY=V1,V2")
      ->required();
  sweep
      ->add_option("--out", options->out,
                   "the sweep's directory: DIR/sweep.csv, and DIR/<member>/ and DIR/<member>.log per member")
      ->required();
  sweep->add_option("--jobs", options->jobs, "members run at once (default: the threads allowed, --threads or every core)")
      ->check(CLI::Range(1, 4096));
  sweep->add_flag("--force", options->force, "replace an earlier sweep's files in DIR (only its own; docs/output.md)");
  sweep->callback([options] { sweep_case(*options); });
}

}  // namespace granite::app
