#pragma once
// The case-file reader: a TOML description of a run (docs/case-file.md) checked in full and
// turned into an engine::Setup. Every key is checked before anything runs: an unknown key, a
// wrong type, a value out of range or a unit that does not fit its quantity is a CaseError whose
// one-line message names the file, the line and the key ("case.toml:12: key 'law.restitution':
// expected a number in [0, 1], got 1.5"). The reader only reads: it never writes a file.
// A [packing] table generates the particles and the periodic cell once every key has been
// checked; a random packing runs the engine (seconds for a few hundred spheres), and its failure
// is a CaseError too. The caller may pass `progress`, which the random packing calls as it goes
// (packing::PackingProgress; not when the case sets [output] progress = false); the time spent
// generating the packing is Setup::packing_wall_seconds. Overrides from the command line
// (case_overrides.hpp) replace or add keys in the parsed document before any check, so they are
// checked as the file is.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "granite/engine/setup.hpp"
#include "granite/io/case_overrides.hpp"
#include "granite/packing/random.hpp"

namespace granite::io {

struct CaseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads and checks the case file; the case's name defaults to the file's stem. Throws CaseError
// ("FILE: cannot read the case file" when it cannot be read; FILE is the path as given).
engine::Setup read_case_file(const std::filesystem::path& file, const packing::PackingProgress& progress = {});
// The same with `overrides`, which replace or add keys first; an error about an overridden value
// names the override ("--set KEY=VALUE: key '...': ...") instead of a line.
engine::Setup read_case_file(const std::filesystem::path& file, const CaseOverrides& overrides, bool generate_packings = true,
                             const packing::PackingProgress& progress = {});

// A case file's text, read with the reader's limits and messages (CaseError).
std::string read_case_file_text(const std::filesystem::path& file);

// The same for text already in memory; source_name stands for the file in messages, and its stem
// is the default name.
// `generate_packings = false` checks everything but does not build the [packing] (the fuzzer's
// mode: a generator runs the engine, which is tested on its own).
engine::Setup read_case_text(std::string_view text, const std::string& source_name, bool generate_packings = true,
                             const packing::PackingProgress& progress = {});
engine::Setup read_case_text(std::string_view text, const std::string& source_name, const CaseOverrides& overrides,
                             bool generate_packings = true, const packing::PackingProgress& progress = {});

}  // namespace granite::io
