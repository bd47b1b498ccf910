#pragma once
// The reference table of the `[law]` keys, made from the laws' own schemas (contact/law_schema.hpp):
// docs/case-file.md holds it verbatim (a test compares), and `granite laws` prints it.
#include <string>
#include <vector>

#include "granite/engine/law_registry.hpp"

namespace granite::io {

// A Markdown table: one row per key, with its kind, default, range, the laws that read it and
// what it means (for each law where they read it differently).
std::string law_reference_table(const std::vector<const engine::LawEntry*>& laws = engine::laws());
// The keys of [law.rolling] and [law.twisting] (contact/rolling_resistance.hpp), any law's.
std::string resistance_reference_table();

}  // namespace granite::io
