#include "granite/io/output_directory.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <span>
#include <string_view>
#include <system_error>

#include "granite/io/files.hpp"

namespace granite::io {

namespace fs = std::filesystem;

namespace {

// What each kind writes, relative to its directory: a file name or "prefix*suffix" in one folder.
struct Owned {
  std::string_view folder;  // "" = the directory itself
  std::string_view pattern;
};
constexpr Owned run_files[] = {{"", "history.csv"},
                               {"", "particles.csv"},
                               {"", "walls.csv"},
                               {"", "summary.json"},
                               {"", "summary.json.tmp"},
                               {"", "checkpoint.bin"},
                               {"", "checkpoint.bin.tmp"},
                               {"", "fault.bin"},
                               {"", "fault.bin.tmp"},
                               {"", "state.bin"},
                               {"", "state.bin.tmp"},
                               {"", "cycles.csv"},
                               {"", "cycles.csv.tmp"},
                               {"vtk", "snapshots.pvd"},
                               {"vtk", "snapshots.pvd.tmp"},
                               {"vtk", "snapshot_*.vtm"},
                               {"vtk", "snapshot_*.vtm.tmp"},
                               // a snapshot's datasets and contacts table (snapshots.hpp, snapshot_files)
                               {"vtk", "snapshot_*.vtp"},
                               {"vtk", "snapshot_*.vtp.tmp"},
                               {"vtk", "snapshot_*.pvtp"},
                               {"vtk", "snapshot_*.pvtp.tmp"},
                               {"vtk", "snapshot_*.vtu"},
                               {"vtk", "snapshot_*.vtu.tmp"},
                               {"vtk", "snapshot_*.csv"},
                               {"vtk", "snapshot_*.csv.tmp"}};
constexpr Owned study_files[] = {{"", "summary.json"},  {"", "summary.json.tmp"}, {"", "comparison.csv"},
                                 {"", "comparison.csv.tmp"}, {"", "report.md"},    {"", "report.md.tmp"},
                                 {"", "comparison.png"}, {"runs", "*.csv"},
                                 // granite study cyclic
                                 {"", "cycles.csv"},     {"", "cycles.csv.tmp"},   {"", "degradation.png"}, {"", "loops.png"},
                                 {"loops", "*.csv"},     {"loops", "*.csv.tmp"},
                                 // granite study impacts
                                 {"", "impacts.csv"},    {"", "impacts.csv.tmp"},  {"", "test*.png"},
                                 {"cases", "test*.toml"}, {"cases", "test*.toml.tmp"}};
// granite sweep: the table; the members' directories and logs are listed in its marker.
constexpr Owned sweep_files[] = {{"", "sweep.csv"}, {"", "sweep.csv.tmp"}};
constexpr std::string_view run_marker = "granite run\n", study_marker = "granite study\n", sweep_marker = "granite sweep\n";
constexpr std::string_view member_line = "member ";  // a sweep marker's line per member: "member NAME"

bool matches(std::string_view name, std::string_view pattern) {
  const auto star = pattern.find('*');
  if (star == std::string_view::npos) return name == pattern;
  const std::string_view prefix = pattern.substr(0, star), suffix = pattern.substr(star + 1);
  return name.size() >= prefix.size() + suffix.size() && name.starts_with(prefix) && name.ends_with(suffix);
}

// Whether `inner` is `outer` or lies inside it (both made absolute and free of links).
bool within(const fs::path& inner, const fs::path& outer) {
  std::error_code ec;
  const fs::path a = fs::weakly_canonical(inner, ec), b = fs::weakly_canonical(outer, ec);
  if (ec) return false;
  auto ai = a.begin(), bi = b.begin();
  for (; bi != b.end(); ++ai, ++bi) {
    if (bi->empty()) continue;  // a trailing separator
    if (ai == a.end() || *ai != *bi) return false;
  }
  return true;
}

[[noreturn]] void refuse(const fs::path& dir, std::string_view why) {
  throw OutputError(fmt::format("--out {}: {}", dir.string(), why));
}

// Removes what `owned` lists (regular files and links only; a linked folder is not entered).
void remove_owned(const fs::path& dir, std::span<const Owned> owned) {
  for (const Owned& o : owned) {
    const fs::path folder = o.folder.empty() ? dir : dir / o.folder;
    std::error_code ec;
    if (!fs::is_directory(fs::symlink_status(folder, ec))) continue;
    std::vector<fs::path> doomed;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      const auto type = entry.symlink_status(ec).type();
      if ((type == fs::file_type::regular || type == fs::file_type::symlink) && matches(entry.path().filename().string(), o.pattern))
        doomed.push_back(entry.path());
    }
    for (const fs::path& f : doomed)
      if (!fs::remove(f, ec) && ec)
        throw OutputError(fmt::format("{}: cannot remove the earlier run's file: {}", f.string(), ec.message()));
  }
  for (const Owned& o : owned) {
    std::error_code ec;
    if (!o.folder.empty() && fs::is_directory(fs::symlink_status(dir / o.folder, ec)) && fs::is_empty(dir / o.folder, ec))
      fs::remove(dir / o.folder, ec);
  }
}

// A member's name as a sweep's marker lists it: one name in the directory, nothing that leads out of it.
bool member_name(std::string_view name) {
  if (name.empty() || name == "." || name == ".." || name.find_first_of("/\\") != std::string_view::npos) return false;
  return std::none_of(name.begin(), name.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; });
}

// What an earlier sweep wrote, from its marker: each member's log, the run files of each member's
// directory that a run marked as its own (then the directory, once empty), and the table.
void remove_sweep(const fs::path& dir, std::string_view marker) {
  std::size_t at = sweep_marker.size();
  while (at < marker.size()) {
    const std::size_t end = std::min(marker.find('\n', at), marker.size());
    const std::string_view line = marker.substr(at, end - at);
    at = end + 1;
    if (!line.starts_with(member_line) || !member_name(line.substr(member_line.size()))) continue;
    const std::string name(line.substr(member_line.size()));
    std::error_code ec;
    const fs::path log = dir / (name + ".log"), member = dir / name;
    const auto log_type = fs::symlink_status(log, ec).type();
    if ((log_type == fs::file_type::regular || log_type == fs::file_type::symlink) && !fs::remove(log, ec) && ec)
      throw OutputError(fmt::format("{}: cannot remove the earlier sweep's file: {}", log.string(), ec.message()));
    if (!fs::is_directory(fs::symlink_status(member, ec))) continue;
    std::ifstream in(member / output_marker);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text == run_marker) {
      remove_owned(member, run_files);
      fs::remove(member / output_marker, ec);
    }
    if (fs::is_empty(member, ec)) fs::remove(member, ec);
  }
  remove_owned(dir, sweep_files);
}

std::vector<std::string> entries_of(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::recursive_directory_iterator(dir, ec))
    if (!entry.is_directory(ec)) names.push_back(fs::relative(entry.path(), dir, ec).string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

std::string why_not_replace(const fs::path& dir, const std::vector<fs::path>& protect) {
  std::error_code ec;
  if (within("/", dir)) return "is the root directory: refusing to replace anything there";
  if (within(fs::current_path(ec), dir)) return "is or contains the working directory: refusing to replace anything there";
  for (const fs::path& p : protect)
    if (within(p, dir)) return fmt::format("contains {}: refusing to replace anything there", p.string());
  return "";
}

std::vector<std::string> prepare_output_directory(const fs::path& dir, OutputKind kind, bool force,
                                                  const std::vector<fs::path>& protect, const std::vector<std::string>& members) {
  std::error_code ec;
  const fs::file_status status = fs::status(dir, ec);
  std::vector<std::string> kept;
  if (fs::exists(status)) {
    if (!fs::is_directory(status)) refuse(dir, "exists and is not a directory");
    if (!fs::is_empty(dir, ec)) {
      if (!force) refuse(dir, "exists and is not empty; pass --force to replace an earlier Granite run's outputs there");
      if (const std::string why = why_not_replace(dir, protect); !why.empty()) refuse(dir, why);
      std::ifstream marker(dir / output_marker);
      const std::string text((std::istreambuf_iterator<char>(marker)), std::istreambuf_iterator<char>());
      const bool sweep = text.starts_with(sweep_marker);
      if (text != run_marker && text != study_marker && !sweep)
        refuse(dir, fmt::format("is not a Granite output directory (it has no {} marker), so --force replaces nothing "
                                "there: choose another --out, or empty it yourself",
                                output_marker));
      if (text == run_marker) remove_owned(dir, run_files);
      else if (sweep) remove_sweep(dir, text);
      else remove_owned(dir, study_files);
      fs::remove(dir / output_marker, ec);
      kept = entries_of(dir);
    }
  }
  create_output_directories(dir);
  std::string marker(kind == OutputKind::run ? run_marker : kind == OutputKind::study ? study_marker : sweep_marker);
  if (kind == OutputKind::sweep)
    for (const std::string& name : members) {
      if (!member_name(name)) throw OutputError(fmt::format("{}: a sweep member's name must be one name in it, got '{}'", dir.string(), name));
      marker += fmt::format("{}{}\n", member_line, name);
    }
  write_file_atomically(dir / output_marker, marker, "mark the output directory");
  return kept;
}

}  // namespace granite::io
