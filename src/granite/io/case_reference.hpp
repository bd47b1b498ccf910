#pragma once
// The reference tables of docs/case-file.md, made from the declared schemas: every section's keys
// (io/case_schema.hpp) and the [law] keys (io/law_reference.hpp). The docs hold each table between
// its markers verbatim (a test compares), and `granite keys` prints them all with their markers.
#include <string>
#include <vector>

#include "granite/engine/law_registry.hpp"

namespace granite::io {

struct ReferenceTable {
  std::string id;                    // "material", "packing.fcc", "law"
  std::string markdown;              // the table, one line a row
  std::string begin_marker() const;  // "<!-- keys:material:begin -->"
  std::string end_marker() const;
};

// In the docs' order; `laws` are those of the [law] table.
std::vector<ReferenceTable> case_reference_tables(const std::vector<const engine::LawEntry*>& laws = engine::laws());

// Every table between its markers, as docs/case-file.md holds them.
std::string case_reference(const std::vector<const engine::LawEntry*>& laws = engine::laws());

}  // namespace granite::io
