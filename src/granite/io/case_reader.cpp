// The case reader's shared pieces (case_reader.hpp): the words of messages, the values read from
// nodes, the check for unknown keys.
#include "granite/io/case_reader.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "granite/core/clip.hpp"
#include "granite/engine/law_registry.hpp"
#include "granite/io/case_overrides_toml.hpp"
#include "granite/io/case_schema.hpp"
#include "granite/io/units.hpp"

namespace granite::io::case_reader {

namespace {

// A stress below this given as a bare number is most likely meant in kPa or MPa (a bare number is
// in Pa): 100 Pa is the weight of a centimetre of sand.
constexpr double smallest_unwarned_bare_stress = 1e3;  // Pa

void warn_if_bare_small_stress(const Context& cx, const toml::node& n, const std::string& path, const Unit& u, double x) {
  if (u.quantity != Quantity::pressure || x == 0.0 || !(std::abs(x) < smallest_unwarned_bare_stress)) return;
  cx.warn_key(
      line_of(n), path,
      fmt::format("a bare number is in pascals: {0:.6g} Pa; write \"{0:.6g}kPa\" or \"{0:.6g}MPa\" if that was meant", x));
}

struct Unknown {
  Line line = 0;
  std::uint32_t column = 0;
  std::string message;
};

// `listed`: the keys a message names when no known key is close (by default every known key).
void collect_unknown(const toml::table& t, const std::string& path, Keys known, std::vector<Unknown>& out, Keys listed = {},
                     std::string_view listed_what = "known keys") {
  if (listed.empty()) listed = known;
  for (auto&& [k, v] : t) {
    const std::string_view key = k.str();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    const std::string full = path.empty() ? std::string(key) : fmt::format("{}.{}", path, key);
    Line line = line_at(k.source());
    std::uint32_t column = k.source().begin.column;
    if (line == 0) {
      line = line_of(v);
      column = v.source().begin.column;
    }
    out.push_back({line, column, fmt::format("unknown key '{}'{}", clipped(full), hint(key, known, listed_what, listed))});
  }
}

// The keys of a table and of the tables under it that its schema declares the keys of.
void collect_in_section(const toml::table& t, const std::string& path, const SectionSchema& schema, std::vector<Unknown>& out) {
  collect_unknown(t, path, schema.names(), out);
  for (const KeySchema& k : schema.keys) {
    if (k.section == nullptr) continue;
    const std::string sub = path.empty() ? std::string(k.key) : fmt::format("{}.{}", path, k.key);
    if (k.kind == KeyKind::table) {
      if (const auto* child = t.get_as<toml::table>(k.key)) collect_in_section(*child, sub, *k.section, out);
    } else if (const auto* a = t.get_as<toml::array>(k.key)) {
      for (std::size_t i = 0; i < a->size(); ++i)
        if (const auto* child = a->get(i)->as_table())  // not a table: a type error when read
          collect_in_section(*child, fmt::format("{}[{}]", sub, i), *k.section, out);
    }
  }
}

}  // namespace

std::vector<std::string_view> resistance_keys() {
  std::vector<std::string_view> keys;
  contact::for_each_parameter<contact::ResistanceSchema>([&](const auto& d) { keys.push_back(d.info.key); });
  return keys;
}

std::vector<std::string_view> law_keys() {
  std::vector<std::string_view> keys{"name", resistance_tables[0], resistance_tables[1]};
  for (const engine::LawEntry* law : engine::laws())
    for (const contact::ParameterInfo& p : law->parameters)
      if (std::find(keys.begin(), keys.end(), p.key) == keys.end()) keys.push_back(p.key);
  return keys;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string one_line(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

std::string format_double(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::string s = fmt::format("{}", x);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string describe(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return fmt::format("\"{}\"", clipped(n.as_string()->get()));
    case toml::node_type::integer:
      return fmt::format("{}", n.as_integer()->get());
    case toml::node_type::floating_point:
      return format_double(n.as_floating_point()->get());
    case toml::node_type::boolean:
      return n.as_boolean()->get() ? "true" : "false";
    case toml::node_type::array: {
      const std::size_t size = n.as_array()->size();
      if (size == 0) return "an empty array";
      return fmt::format("an array of {} value{}", size, size == 1 ? "" : "s");
    }
    case toml::node_type::table:
      return "a table";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

Line line_at(const toml::source_region& source) {
  if (const std::optional<std::size_t> k = override_index(source)) return first_override_line + static_cast<Line>(*k);
  return source.begin.line;
}

Line line_of(const toml::node& n) { return line_at(n.source()); }

std::string name_problem(std::string_view name, NameUse use) {
  if (name.size() > max_name_length)
    return fmt::format("expected a name of at most {} characters (it may name a file)", max_name_length);
  for (const char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      return "expected a name without control characters (tab, newline, NUL, ...)";
  if (use == NameUse::csv_field && name.find_first_of(",\"") != std::string_view::npos)
    return "expected a name without ',' or '\"' (it is written in CSV rows)";
  if (use == NameUse::directory) {
    if (name.find_first_of("/\\") != std::string_view::npos)
      return "expected a name without '/' or '\\' (it names the output directory)";
    if (name == "." || name == "..") return "expected a name other than '.' or '..' (it names the output directory)";
  }
  return "";
}

std::string expectation(const Unit& u) {
  switch (u.mode) {
    case Unit::degrees:
      return fmt::format("{} (a number in degrees, or a string with a unit: {})", u.one, accepted_units(u.quantity));
    case Unit::normal:
      break;
  }
  if (u.si.empty()) return fmt::format("{} (or a string such as \"10%\")", u.one);
  return fmt::format("{} (a number in {}, or a string with a unit: {})", u.one, u.si, accepted_units(u.quantity));
}

double value_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u, const Range& bounds) {
  double x = 0.0;
  if (const auto* f = n.as_floating_point()) {
    x = f->get();
    if (!std::isfinite(x)) cx.fail_key(line_of(n), path, fmt::format("expected a finite number, got {}", describe(n)));
    if (u.mode == Unit::degrees) x *= pi / 180.0;
    warn_if_bare_small_stress(cx, n, path, u, x);
  } else if (const auto* i = n.as_integer()) {
    x = static_cast<double>(i->get());
    if (u.mode == Unit::degrees) x *= pi / 180.0;
    warn_if_bare_small_stress(cx, n, path, u, x);
  } else if (const auto* s = n.as_string(); s != nullptr) {
    try {
      if (u.mode == Unit::degrees && !has_unit(s->get())) {
        x = parse_quantity(s->get(), Quantity::dimensionless) * (pi / 180.0);
      } else {
        x = parse_quantity(s->get(), u.quantity);
      }
    } catch (const UnitError& e) {
      cx.fail_key(line_of(n), path, e.what());
    }
  } else {
    cx.fail_key(line_of(n), path, fmt::format("expected {}, got {}", expectation(u), describe(n)));
  }
  if (!bounds.contains(x)) {
    cx.fail_key(line_of(n), path, fmt::format("expected {} {}, got {}", u.one, bounds.text, describe(n)));
  }
  return x;
}

Vec3 vector_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u, const Range& bounds) {
  const auto* a = n.as_array();
  if (a == nullptr || a->size() != 3)
    cx.fail_key(line_of(n), path, fmt::format("expected an array of 3 {}, got {}", u.many, describe(n)));
  std::array<double, 3> v{};
  for (std::size_t i = 0; i < 3; ++i) v[i] = value_of(cx, *a->get(i), fmt::format("{}[{}]", path, i), u, bounds);
  return {v[0], v[1], v[2]};
}

Mat3 matrix_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u) {
  const auto* a = n.as_array();
  if (a == nullptr || a->size() != 3)
    cx.fail_key(line_of(n), path, fmt::format("expected 3 arrays of 3 {}, got {}", u.many, describe(n)));
  Mat3 m;
  for (std::size_t i = 0; i < 3; ++i) {
    const Vec3 row = vector_of(cx, *a->get(i), fmt::format("{}[{}]", path, i), u, any_value);
    m.m[i] = {row.x, row.y, row.z};
  }
  return m;
}

std::vector<double> list_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u, const Range& bounds) {
  const auto* a = n.as_array();
  if (a == nullptr || a->empty())
    cx.fail_key(line_of(n), path, fmt::format("expected a non-empty array of {}, got {}", u.many, describe(n)));
  std::vector<double> out;
  for (std::size_t i = 0; i < a->size(); ++i) out.push_back(value_of(cx, *a->get(i), fmt::format("{}[{}]", path, i), u, bounds));
  return out;
}

void check_keys(const Context& cx, const toml::table& root) {
  std::vector<Unknown> found;
  collect_in_section(root, "", schema::root, found);
  if (const auto* law = root.get_as<toml::table>("law")) {
    // Any law's key is known here (read_law says which law it belongs to); a message lists the
    // keys of the law the case names.
    const std::vector<std::string_view> known = law_keys();
    const engine::LawEntry* entry = nullptr;
    if (const auto* name = law->get_as<std::string>("name")) entry = engine::find_law(name->get());
    std::vector<std::string_view> listed{"name"};
    if (entry != nullptr)
      for (const contact::ParameterInfo& p : entry->parameters) listed.push_back(p.key);
    listed.insert(listed.end(), resistance_tables.begin(), resistance_tables.end());
    const std::string what = entry != nullptr ? fmt::format("the {} law's keys", entry->name) : "known keys";
    collect_unknown(*law, "law", known, found, entry != nullptr ? Keys(listed) : Keys(known), what);
    const std::vector<std::string_view> resistance = resistance_keys();
    for (const std::string_view table : resistance_tables)
      if (const auto* t = law->get_as<toml::table>(table)) collect_unknown(*t, fmt::format("law.{}", table), resistance, found);
  }
  if (found.empty()) return;
  const auto first = std::min_element(found.begin(), found.end(), [](const Unknown& a, const Unknown& b) {
    return std::pair(a.line, a.column) < std::pair(b.line, b.column);
  });
  cx.fail(first->line, first->message);
}

}  // namespace granite::io::case_reader
