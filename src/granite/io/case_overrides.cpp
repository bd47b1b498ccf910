// Overrides of a case file's keys (case_overrides.hpp, case_overrides_toml.hpp): parsing the
// command line's KEY=VALUE, splitting a sweep's value lists, and applying them to a parsed document.
#include "granite/io/case_overrides.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <string>
#include <utility>
#include <vector>

#include "granite/core/clip.hpp"
#include "granite/io/case_file.hpp"
#include "granite/io/case_overrides_toml.hpp"

namespace granite::io {

namespace {

// The source path of the nodes override k puts in a document: a name no case file has (it starts
// with a control character), ending in k.
constexpr std::string_view source_prefix = "\x01--set #";

// One step of a key path: a key of a table, or an index into an array.
struct Step {
  bool is_index = false;
  std::string key;
  std::size_t index = 0;
  bool operator==(const Step&) const = default;
};

std::string_view trimmed(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t") - first + 1);
}

// Control characters written as escapes, so that a message stays one line.
std::string printable(std::string_view text) {
  std::string out;
  for (const char c : text) {
    if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += "\\r";
    else if (c == '\t')
      out += "\\t";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      out += ' ';
    else
      out += c;
  }
  return out;
}

bool key_character(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

// `material[0].friction_angle` as steps; nullopt when it is not a key path.
std::optional<std::vector<Step>> parse_path(std::string_view path) {
  std::vector<Step> steps;
  std::size_t i = 0;
  const auto key = [&]() -> bool {
    const std::size_t start = i;
    while (i < path.size() && key_character(path[i])) ++i;
    if (i == start) return false;
    steps.push_back({.key = std::string(path.substr(start, i - start))});
    return true;
  };
  if (!key()) return std::nullopt;
  while (i < path.size()) {
    if (path[i] == '.') {
      ++i;
      if (!key()) return std::nullopt;
    } else if (path[i] == '[') {
      const std::size_t start = ++i;
      while (i < path.size() && path[i] >= '0' && path[i] <= '9') ++i;
      if (i == start || i - start > 9 || i >= path.size() || path[i] != ']') return std::nullopt;
      std::size_t index = 0;
      std::from_chars(path.data() + start, path.data() + i, index);
      steps.push_back({.is_index = true, .key = {}, .index = index});
      ++i;
    } else {
      return std::nullopt;
    }
  }
  return steps;
}

// The path of the first `count` steps, as messages write it.
std::string path_text(const std::vector<Step>& steps, std::size_t count) {
  std::string out;
  for (std::size_t s = 0; s < count; ++s) {
    if (steps[s].is_index)
      out += fmt::format("[{}]", steps[s].index);
    else
      out += (out.empty() ? "" : ".") + steps[s].key;
  }
  return out;
}

std::vector<Step> steps_of(const CaseOverride& o) {
  std::optional<std::vector<Step>> steps = parse_path(o.key);
  if (!steps)
    throw CaseError(
        fmt::format("{}: '{}' is not a key path: write it as the case file's messages name keys, e.g. "
                    "material[0].friction_angle, law.kt_over_kn, stage[1].strain.change, cell.size[2]",
                    o.label(), clipped(printable(o.key))));
  return *steps;
}

[[noreturn]] void fail(const CaseOverride& o, std::string_view path, std::string_view message) {
  throw CaseError(clipped(fmt::format("{}: key '{}': {}", o.label(), clipped(path), message), 2000));
}

std::string describe(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return fmt::format("an array of {} value{}", n.as_array()->size(), n.as_array()->size() == 1 ? "" : "s");
    case toml::node_type::string:
      return fmt::format("a string (\"{}\")", clipped(printable(n.as_string()->get()), 40));
    case toml::node_type::integer:
      return fmt::format("an integer ({})", n.as_integer()->get());
    case toml::node_type::floating_point:
      return fmt::format("a number ({})", n.as_floating_point()->get());
    case toml::node_type::boolean:
      return fmt::format("a boolean ({})", n.as_boolean()->get());
    default:
      return "a date or time";
  }
}

// A TOML basic string holding `text` exactly.
std::string toml_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\')
      out += '\\', out += c;
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      out += fmt::format("\\u{:04X}", static_cast<unsigned char>(c));
    else
      out += c;
  }
  return out + "\"";
}

// A document `v = VALUE` whose nodes carry the override's source: VALUE as TOML when it is one
// value on one line, else VALUE as a string.
toml::table value_document(const CaseOverride& o, const std::string& source) {
  if (o.value.find_first_of("\r\n") == std::string::npos) {
    try {
      toml::table t = toml::parse("v = " + o.value, std::string_view(source));
      if (t.size() == 1 && t.contains("v")) return t;
    } catch (const toml::parse_error&) {
      // not a TOML value: the string as given
    }
  }
  try {
    return toml::parse("v = " + toml_string(o.value), std::string_view(source));
  } catch (const toml::parse_error& e) {
    throw CaseError(fmt::format("{}: the value cannot be read: {}", o.label(), e.description()));
  }
}

void apply(toml::table& doc, const CaseOverride& o, std::size_t k) {
  const std::vector<Step> steps = steps_of(o);
  const std::string source = fmt::format("{}{}", source_prefix, k);
  toml::table value = value_document(o, source);
  toml::node* at = &doc;
  for (std::size_t s = 0; s < steps.size(); ++s) {
    const Step& step = steps[s];
    const bool last = s + 1 == steps.size();
    const std::string parent = path_text(steps, s), here = path_text(steps, s + 1);
    if (!step.is_index) {
      toml::table* t = at->as_table();
      if (t == nullptr && at->is_array())
        fail(
            o, parent,
            fmt::format("is an array ({} entr{}): give an index, as in {}[0]{}", at->as_array()->size(),
                        at->as_array()->size() == 1 ? "y" : "ies", parent, path_text(steps, steps.size()).substr(parent.size())));
      if (t == nullptr) fail(o, parent, fmt::format("is {}, not a table, so it has no key '{}'", describe(*at), step.key));
      if (last) {
        t->insert_or_assign(step.key, std::move(*value.get("v")));
        return;
      }
      if (!t->contains(step.key)) {
        if (steps[s + 1].is_index) fail(o, here, fmt::format("is not in the case, so it has no entry [{}]", steps[s + 1].index));
        toml::table empty = toml::parse("v = {}", std::string_view(source));  // a table added on the way
        t->insert_or_assign(step.key, std::move(*empty.get("v")));
      }
      at = t->get(step.key);
    } else {
      toml::array* a = at->as_array();
      if (a == nullptr) fail(o, parent, fmt::format("is {}, not an array, so it has no entry [{}]", describe(*at), step.index));
      if (step.index >= a->size())
        fail(o, here,
             a->empty()
                 ? fmt::format("no such entry: '{}' is empty", parent)
                 : fmt::format("no such entry: '{}' has {} entr{} ({}[0]{})", parent, a->size(), a->size() == 1 ? "y" : "ies",
                               parent, a->size() == 1 ? std::string() : fmt::format(" to {}[{}]", parent, a->size() - 1)));
      if (last) {
        a->replace(a->cbegin() + static_cast<std::ptrdiff_t>(step.index), std::move(*value.get("v")));
        return;
      }
      at = a->get(step.index);
    }
  }
}

}  // namespace

std::string CaseOverride::label() const { return fmt::format("--set {}={}", clipped(printable(key)), clipped(printable(value))); }

CaseOverride parse_override(std::string_view assignment) {
  const auto equals = assignment.find('=');
  if (equals == std::string_view::npos)
    throw CaseError(
        fmt::format("--set {}: expected KEY=VALUE, e.g. --set material[0].friction_angle=30", clipped(printable(assignment))));
  CaseOverride o{std::string(trimmed(assignment.substr(0, equals))), std::string(trimmed(assignment.substr(equals + 1)))};
  steps_of(o);  // a key path, or the error
  return o;
}

CaseOverrides parse_overrides(const std::vector<std::string>& assignments) {
  CaseOverrides out;
  std::vector<std::vector<Step>> paths;
  for (const std::string& a : assignments) {
    CaseOverride o = parse_override(a);
    std::vector<Step> steps = steps_of(o);
    for (std::size_t j = 0; j < paths.size(); ++j) {
      const std::vector<Step>& other = paths[j];
      const std::size_t common = std::min(other.size(), steps.size());
      if (!std::equal(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(common), other.begin())) continue;
      if (steps.size() == other.size())
        throw CaseError(
            fmt::format("{}: key '{}' is set twice (also by {})", o.label(), path_text(steps, steps.size()), out[j].label()));
      const std::string whole = path_text(steps, common);
      if (steps.size() < other.size())
        throw CaseError(
            fmt::format("{}: sets '{}' whole, and {} sets a key inside it: give one of them", o.label(), whole, out[j].label()));
      throw CaseError(
          fmt::format("{}: sets a key inside '{}', which {} sets whole: give one of them", o.label(), whole, out[j].label()));
    }
    paths.push_back(std::move(steps));
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<std::string> split_values(std::string_view list) {
  std::vector<std::string> values;
  std::vector<char> open;  // the brackets open at this point
  char quote = 0;          // the quote of the string we are in, or 0
  std::size_t start = 0;
  const auto value = [&](std::size_t end) {
    const std::string_view v = trimmed(list.substr(start, end - start));
    if (v.empty())
      throw CaseError(
          fmt::format("--set ...={}: an empty value in the list (values are separated by commas)", clipped(printable(list))));
    values.emplace_back(v);
    start = end + 1;
  };
  for (std::size_t i = 0; i < list.size(); ++i) {
    const char c = list[i];
    if (quote != 0) {
      if (c == '\\' && quote == '"')
        ++i;  // an escape in a basic string
      else if (c == quote)
        quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      open.push_back(c == '[' ? ']' : '}');
    } else if (c == ']' || c == '}') {
      if (open.empty() || open.back() != c)
        throw CaseError(fmt::format("--set ...={}: '{}' without its opening bracket", clipped(printable(list)), c));
      open.pop_back();
    } else if (c == ',' && open.empty()) {
      value(i);
    }
  }
  if (quote != 0) throw CaseError(fmt::format("--set ...={}: a string without its closing {}", clipped(printable(list)), quote));
  if (!open.empty())
    throw CaseError(fmt::format("--set ...={}: a bracket without its closing '{}'", clipped(printable(list)), open.back()));
  value(list.size());
  return values;
}

std::string fingerprint_text(const CaseOverrides& overrides) {
  if (overrides.empty()) return "";
  CaseOverrides sorted = overrides;
  std::sort(sorted.begin(), sorted.end(), [](const CaseOverride& a, const CaseOverride& b) { return a.key < b.key; });
  std::string text(1, '\0');  // no case file holds a NUL (TOML refuses one)
  for (const CaseOverride& o : sorted) text += fmt::format("--set {}={}", o.key, o.value) + '\0';
  return text;
}

void apply_overrides(toml::table& doc, const CaseOverrides& overrides) {
  for (std::size_t k = 0; k < overrides.size(); ++k) apply(doc, overrides[k], k);
}

std::optional<std::size_t> override_index(const toml::source_region& source) {
  if (!source.path || !std::string_view(*source.path).starts_with(source_prefix)) return std::nullopt;
  const std::string_view digits = std::string_view(*source.path).substr(source_prefix.size());
  std::size_t k = 0;
  if (std::from_chars(digits.data(), digits.data() + digits.size(), k).ec != std::errc()) return std::nullopt;
  return k;
}

}  // namespace granite::io
