#pragma once
// The case reader on a document already parsed, for callers that build or edit a case in memory
// (the Python module): the same checks and messages as a case file (case_file.hpp), with the line
// of every value the document's parse gave it. A value put in the document afterwards has no line:
// a message about it names the source and the key only ("case: key 'law.kt_over_kn': ...").
#include <filesystem>
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "granite/engine/setup.hpp"
#include "granite/packing/random.hpp"

namespace granite::io {

struct CaseSource {
  std::string name;              // stands for the file in messages
  std::string default_name;      // the case's name where it gives none
  std::filesystem::path folder;  // relative paths in the case (packing.from) are from here
};

// Parses case text as the reader does: a syntax error is the CaseError `granite run` reports.
toml::table parse_case_text(std::string_view text, const std::string& source_name);

engine::Setup read_case_document(const toml::table& doc, const CaseSource& source, bool generate_packings = true,
                                 const packing::PackingProgress& progress = {});

}  // namespace granite::io
