#pragma once
// Overrides of a case file's keys from the command line (`granite run CASE --set KEY=VALUE`, and
// `granite sweep`; docs/case-file.md, "Overrides"). KEY is a key path as the case reader's
// messages name keys (`material[0].friction_angle`, `stage[1].strain.change`, `cell.size[2]`);
// VALUE is a TOML value (`35`, `"35 deg"`, `[2, 2, 2]`, `{ component = "xx", change = 0.002 }`),
// or, when it is not one, the string as given (`70GPa`, `hertz-mindlin`). The reader applies them
// to the parsed document before it checks anything (case_overrides_toml.hpp), so an overridden
// value meets every check a value in the file meets, and an error about it names the override
// ("--set material[0].friction_angle=95: key 'material[0].friction_angle': ...").
// This header needs no TOML library: the run and sweep commands use it.
#include <string>
#include <string_view>
#include <vector>

namespace granite::io {

struct CaseOverride {
  std::string key;    // the key path, as given (without the spaces around it)
  std::string value;  // the value, as given (without the spaces around it)

  // "--set KEY=VALUE", as messages name it: one line, the value clipped.
  std::string label() const;
};
using CaseOverrides = std::vector<CaseOverride>;

// Parses one `KEY=VALUE`. Throws CaseError naming it: no '=', or a key that is not a key path.
CaseOverride parse_override(std::string_view assignment);

// Parses every `KEY=VALUE` and checks them together: a key given twice, or a key given together
// with a key inside it (`stage[0].strain` and `stage[0].strain.change`), is a CaseError.
CaseOverrides parse_overrides(const std::vector<std::string>& assignments);

// Splits a sweep's list of values at its top-level commas: not inside a quoted string, [...] or
// {...}. `35,40` gives 35 and 40; `{ component = "xx", change = 0.002 },{ component = "yy", change =
// 0.001 }` gives the two tables. Each value loses the spaces around it. Throws CaseError for an
// empty value (`35,,40`), an unclosed quote or bracket, or a closing bracket without its opening one.
std::vector<std::string> split_values(std::string_view list);

// What the overrides add to the case's fingerprint (a checkpoint's, app/run.cpp): "" without
// overrides, so a case run without them keeps the fingerprint it had; else each KEY=VALUE, sorted
// by key, so the order of the --set options does not matter.
std::string fingerprint_text(const CaseOverrides& overrides);

}  // namespace granite::io
