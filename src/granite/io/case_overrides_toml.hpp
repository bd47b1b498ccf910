#pragma once
// The overrides (case_overrides.hpp) on a parsed case document: the case reader's part, apart so
// that the commands that only pass overrides on do not compile the TOML library.
#include <cstddef>
#include <optional>

#include <toml++/toml.h>

#include "granite/io/case_overrides.hpp"

namespace granite::io {

// Replaces, or adds, each override's key in `doc`, in the given order. A table on the way that is
// not there is added (`output.interval` in a case without [output]); an array index that is not
// there, or a step through a value that is not a table or not an array, is a CaseError naming the
// override ("--set material[3].young=1GPa: key 'material[3]': ..."). Every node an override puts in
// the document carries a source that override_index() recognises.
void apply_overrides(toml::table& doc, const CaseOverrides& overrides);

// The index in the list given to apply_overrides of the override a node (or key) came from, from
// its source; nullopt for one of the case file's own.
std::optional<std::size_t> override_index(const toml::source_region& source);

}  // namespace granite::io
