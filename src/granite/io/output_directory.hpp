#pragma once
// The output directory of a run or a study, and the rule that keeps a user's files safe: Granite
// writes into an empty or new directory, and replaces (with --force) only what a Granite output
// directory's marker file (`.granite-output`) says it wrote there, only the files it writes, and
// never in a directory that is or contains `/`, the working directory or the case file. Files
// that are not Granite's are kept and listed. A sweep's directory (granite sweep) holds its table and
// one run's directory and log per member, and its marker lists the members, so that a later
// --force removes those members' run files and logs and nothing else.
#include <filesystem>
#include <string>
#include <vector>

namespace granite::io {

enum class OutputKind { run, study, sweep };

inline constexpr const char* output_marker = ".granite-output";

// Why `dir` must not be cleared ("" when it may be): it is or contains `/`, the working directory
// or one of `protect`. A pure check, so tests can ask it about `/` without any risk.
std::string why_not_replace(const std::filesystem::path& dir, const std::vector<std::filesystem::path>& protect = {});

// Makes `dir` ready for a new run's outputs and writes the marker; returns the entries of a
// --force'd directory that were not Granite's and were kept (relative paths). Throws OutputError
// (a refusal or a failure to create, with the directory and the reason). `protect` lists paths
// (the case file) that must not lie inside a directory that is cleared. A sweep gives its members'
// names (each a directory DIR/NAME and a log DIR/NAME.log), which its marker records.
std::vector<std::string> prepare_output_directory(const std::filesystem::path& dir, OutputKind kind, bool force,
                                                  const std::vector<std::filesystem::path>& protect = {},
                                                  const std::vector<std::string>& members = {});

}  // namespace granite::io
