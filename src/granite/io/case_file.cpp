// The case-file reader (case_file.hpp says what it does). The keys are declared in case_schema.cpp,
// which gives this reader its unknown-key and other-kind checks and each value's unit and bounds;
// what stays here is what a declaration cannot say: the messages, the per-section readers with
// the checks that need more than one key (alternatives such as friction or friction_angle, the
// time step against the particles, strain targets against the loading, the initial-overlap check,
// a saved state against the case, the walls against the cell and the particles, a wall servo
// against the walls).
// Past 500 lines (about 1,830): the section readers share one Table, one Context and one set of
// messages, which live here too, and each section's cross-key checks use them. The split that
// would pay is those shared pieces into an internal header and the readers by section beside it
// (cell and walls, packings, stages and controls); it moves code without changing any, so it is
// left to a change of its own rather than mixed into a feature's.
#include "granite/io/case_file.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <numbers>
#include <optional>
#include <set>
#include <span>
#include <unordered_map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "granite/boundary/periodic_cell.hpp"
#include "granite/engine/law_registry.hpp"
#include "granite/control/stress_path.hpp"
#include "granite/core/clip.hpp"
#include "granite/core/memory.hpp"
#include "granite/engine/runner.hpp"
#include "granite/engine/world.hpp"
#include "granite/io/case_document.hpp"
#include "granite/io/case_overrides_toml.hpp"
#include "granite/io/case_schema.hpp"
#include "granite/io/units.hpp"
#include "granite/engine/start_state.hpp"
#include "granite/io/checkpoint.hpp"
#include "granite/packing/fcc.hpp"
#include "granite/packing/random.hpp"

namespace granite::io {

namespace {

using Line = std::uint32_t;
using Keys = std::span<const std::string_view>;

constexpr double pi = std::numbers::pi;

// The keys of [law.rolling] and [law.twisting] (contact/rolling_resistance.hpp).
std::vector<std::string_view> resistance_keys() {
  std::vector<std::string_view> keys;
  contact::for_each_parameter<contact::ResistanceSchema>([&](const auto& d) { keys.push_back(d.info.key); });
  return keys;
}
constexpr std::array<std::string_view, 2> resistance_tables{"rolling", "twisting"};

// The [law] table's keys: "name", the resistance's tables and every registered law's parameters
// (law_registry.hpp).
std::vector<std::string_view> law_keys() {
  std::vector<std::string_view> keys{"name", resistance_tables[0], resistance_tables[1]};
  for (const engine::LawEntry* law : engine::laws())
    for (const contact::ParameterInfo& p : law->parameters)
      if (std::find(keys.begin(), keys.end(), p.key) == keys.end()) keys.push_back(p.key);
  return keys;
}

// ---------------------------------------------------------------------------------------------
// Words for messages.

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

// The closest candidate within edit distance 2 (and closer than replacing the whole word), or "".
template <class Range>
std::string closest(std::string_view word, const Range& candidates) {
  std::string best;
  std::size_t best_distance = 3;
  for (const auto& candidate : candidates) {
    const std::string_view c(candidate);
    if (word.size() > c.size() + 2 || c.size() > word.size() + 2) continue;  // more than 2 edits apart
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance && d < std::max(word.size(), c.size())) {
      best_distance = d;
      best = std::string(c);
    }
  }
  return best;
}

// "; did you mean 'x'?" when a candidate is close, else "; <what>: a, b, c" (the listed ones).
template <class Range, class Listed = Range>
std::string hint(std::string_view word, const Range& candidates, std::string_view what, const Listed& listed) {
  const std::string best = closest(word, candidates);
  if (!best.empty()) return fmt::format("; did you mean '{}'?", best);
  return fmt::format("; {}: {}", what, fmt::join(listed, ", "));
}
template <class Range>
std::string hint(std::string_view word, const Range& candidates, std::string_view what) {
  return hint(word, candidates, what, candidates);
}

// Messages are one line whatever the user wrote in a string.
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

// What a node is, for "got ...".
std::string describe(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return fmt::format("\"{}\"", clipped(n.as_string()->get()));
    case toml::node_type::integer: return fmt::format("{}", n.as_integer()->get());
    case toml::node_type::floating_point: return format_double(n.as_floating_point()->get());
    case toml::node_type::boolean: return n.as_boolean()->get() ? "true" : "false";
    case toml::node_type::array: {
      const std::size_t size = n.as_array()->size();
      if (size == 0) return "an empty array";
      return fmt::format("an array of {} value{}", size, size == 1 ? "" : "s");
    }
    case toml::node_type::table: return "a table";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "nothing";
  }
}

// A value set by an override (case_overrides.hpp) is at first_override_line + the override's index:
// past every line of a case file, so it counts as given after the file, and messages name the
// override instead of a line.
constexpr Line first_override_line = 0xF0000000u;
Line line_at(const toml::source_region& source) {
  if (const std::optional<std::size_t> k = override_index(source)) return first_override_line + static_cast<Line>(*k);
  return source.begin.line;
}
Line line_of(const toml::node& n) { return line_at(n.source()); }

// Where a name ends up: a label in messages and summaries, a CSV field (stage names in
// history.csv), or a directory name (the case's, results/<name>).
enum class NameUse { label, csv_field, directory };
constexpr std::size_t max_name_length = 128;

// What is wrong with a name for its use ("" when nothing): no control characters anywhere; no
// ',' or '"' in a CSV field; no separators, and not "." or "..", in a directory name (which
// would put the outputs, and what --force replaces, somewhere else).
std::string name_problem(std::string_view name, NameUse use) {
  if (name.size() > max_name_length)
    return fmt::format("expected a name of at most {} characters (it may name a file)", max_name_length);
  for (const char c : name)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return "expected a name without control characters (tab, newline, NUL, ...)";
  if (use == NameUse::csv_field && name.find_first_of(",\"") != std::string_view::npos)
    return "expected a name without ',' or '\"' (it is written in CSV rows)";
  if (use == NameUse::directory) {
    if (name.find_first_of("/\\") != std::string_view::npos) return "expected a name without '/' or '\\' (it names the output directory)";
    if (name == "." || name == "..") return "expected a name other than '.' or '..' (it names the output directory)";
  }
  return "";
}

// ---------------------------------------------------------------------------------------------
// Units and bounds.

std::string expectation(const Unit& u) {
  switch (u.mode) {
    case Unit::degrees:
      return fmt::format("{} (a number in degrees, or a string with a unit: {})", u.one, accepted_units(u.quantity));
    case Unit::normal: break;
  }
  if (u.si.empty()) return fmt::format("{} (or a string such as \"10%\")", u.one);
  return fmt::format("{} (a number in {}, or a string with a unit: {})", u.one, u.si, accepted_units(u.quantity));
}

// The widest Verlet skin, in largest diameters.
constexpr double max_skin_diameters = 10.0;
// A strain target's largest magnitude (a shear strain of 100 is far past any element test).
constexpr double max_strain = 100.0;
// Bounds on the tables a case may list, so that no case can ask for unbounded time or memory.
constexpr std::size_t max_materials = 256, max_walls = engine::max_walls, max_listed_particles = 1'000'000, max_stages = 10'000;
// Largest case file read (a listed particle takes about 100 bytes).
constexpr std::uintmax_t max_case_file_bytes = 256ull << 20;
// Largest sphere count a generator may be asked for (a guard against a typo's allocation).
constexpr std::int64_t max_generated = 100'000'000;
// How far the fractions of a size distribution may sum away from 1.
constexpr double fraction_sum_tolerance = 1e-9;

// ---------------------------------------------------------------------------------------------
// Errors.

class Context {
 public:
  explicit Context(std::string file, const CaseOverrides& overrides = {})
      : file_(std::move(file)), folder_(std::filesystem::path(file_).parent_path()) {
    for (const CaseOverride& o : overrides) overrides_.push_back(o.label());
  }
  // A document built in memory (case_document.hpp): a value without a line is named by its key only.
  Context(const CaseSource& source) : file_(source.name), folder_(source.folder), lines_optional_(true) {}
  const std::string& file() const { return file_; }
  const std::filesystem::path& folder() const { return folder_; }  // relative paths are from here

  // "FILE:LINE", or the override that set the value.
  std::string where(Line line) const {
    if (line >= first_override_line && line - first_override_line < overrides_.size()) return overrides_[line - first_override_line];
    if (line == 0 && lines_optional_) return file_;
    return fmt::format("{}:{}", file_, std::max<Line>(line, 1));
  }
  // "line LINE", or the override, inside a message.
  std::string at(Line line) const { return line >= first_override_line ? where(line) : fmt::format("line {}", line); }

  [[noreturn]] void fail(Line line, std::string_view message) const {
    throw CaseError(one_line(clipped(fmt::format("{}: {}", where(line), message), 2000)));
  }
  [[noreturn]] void fail_key(Line line, std::string_view path, std::string_view message) const {
    fail(line, fmt::format("key '{}': {}", path, message));
  }
  // Reading goes on; the warnings end up in the Setup.
  void warn_key(Line line, std::string_view path, std::string_view message) const {
    warnings_.push_back(one_line(clipped(fmt::format("{}: key '{}': {}", where(line), path, message), 2000)));
  }
  std::vector<std::string> take_warnings() const { return std::move(warnings_); }

 private:
  std::string file_;
  std::filesystem::path folder_;
  bool lines_optional_ = false;
  std::vector<std::string> overrides_;  // their labels, "--set KEY=VALUE"
  mutable std::vector<std::string> warnings_;
};

// A stress below this given as a bare number is most likely meant in kPa or MPa (a bare number is
// in Pa): 100 Pa is the weight of a centimetre of sand.
constexpr double smallest_unwarned_bare_stress = 1e3;  // Pa

void warn_if_bare_small_stress(const Context& cx, const toml::node& n, const std::string& path, const Unit& u, double x) {
  if (u.quantity != Quantity::pressure || x == 0.0 || !(std::abs(x) < smallest_unwarned_bare_stress)) return;
  cx.warn_key(line_of(n), path,
              fmt::format("a bare number is in pascals: {0:.6g} Pa; write \"{0:.6g}kPa\" or \"{0:.6g}MPa\" if that was meant", x));
}

// ---------------------------------------------------------------------------------------------
// Values from nodes.

double value_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u,
                const Range& bounds) {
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

Vec3 vector_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u,
               const Range& bounds) {
  const auto* a = n.as_array();
  if (a == nullptr || a->size() != 3)
    cx.fail_key(line_of(n), path, fmt::format("expected an array of 3 {}, got {}", u.many, describe(n)));
  std::array<double, 3> v{};
  for (std::size_t i = 0; i < 3; ++i) v[i] = value_of(cx, *a->get(i), fmt::format("{}[{}]", path, i), u, bounds);
  return {v[0], v[1], v[2]};
}

// A 3x3 array of arrays, row by row: m[i][j] = node[i][j].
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

// A non-empty array of values.
std::vector<double> list_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u,
                            const Range& bounds) {
  const auto* a = n.as_array();
  if (a == nullptr || a->empty())
    cx.fail_key(line_of(n), path, fmt::format("expected a non-empty array of {}, got {}", u.many, describe(n)));
  std::vector<double> out;
  for (std::size_t i = 0; i < a->size(); ++i)
    out.push_back(value_of(cx, *a->get(i), fmt::format("{}[{}]", path, i), u, bounds));
  return out;
}

// ---------------------------------------------------------------------------------------------
// A table of the case, read through its section's schema (case_schema.hpp): each value with its
// key's unit and bounds. It records the keys read, so that finish() reports any key nothing asked
// for.

class Table {
 public:
  // `schema` null: a table whose keys the reader checks itself ([law], a stage's wall_velocity).
  Table(const Context& cx, const toml::table& t, std::string path, const SectionSchema* schema)
      : cx_(&cx), t_(&t), path_(std::move(path)), schema_(schema) {}

  const std::string& path() const { return path_; }
  const toml::table& raw() const { return *t_; }
  std::string key_path(std::string_view key) const {
    return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key);
  }
  Line line() const { return std::max<Line>(line_of(*t_), 1); }
  Line line(std::string_view key) const {
    const toml::node* n = t_->get(key);
    return n != nullptr ? line_of(*n) : line();
  }
  bool has(std::string_view key) const { return t_->contains(key); }
  const SectionSchema& schema() const {
    if (schema_ == nullptr) throw std::logic_error(fmt::format("the case reader reads '{}' without a schema", path_));
    return *schema_;
  }
  // The declaration of a key the reader reads as `kind` (a bug, std::logic_error, when it is not so declared).
  const KeySchema& declared(std::string_view key, KeyKind kind) const {
    const KeySchema& k = schema().at(key);
    if (k.kind != kind) throw std::logic_error(fmt::format("the case reader reads '{}' as another kind than declared", key));
    return k;
  }

  const toml::node* get(std::string_view key) {
    if (schema_ != nullptr) schema_->at(key);  // throws for an undeclared key
    read_.insert(std::string(key));
    return t_->get(key);
  }

  [[noreturn]] void fail(std::string_view key, std::string_view message) const {
    cx_->fail_key(line(key), key_path(key), message);
  }
  [[noreturn]] void fail_missing(std::string_view key, std::string_view why = "required") const {
    cx_->fail_key(line(), key_path(key), fmt::format("missing ({})", why));
  }

  std::optional<double> number(std::string_view key) {
    const KeySchema& k = declared(key, KeyKind::number);
    return number(key, unit_of(k.quantity), k.range);
  }
  // A law's parameter, read from the law's own schema (contact/law_schema.hpp).
  std::optional<double> number(const contact::ParameterInfo& p) { return number(p.key, unit_of(p.quantity), p.range); }
  double number_or(std::string_view key, double fallback) { return number(key).value_or(fallback); }
  double required_number(std::string_view key) {
    const std::optional<double> x = number(key);
    if (!x) fail_missing(key);
    return *x;
  }

  std::optional<std::int64_t> integer(std::string_view key) {
    const Range& bounds = declared(key, KeyKind::integer).range;
    const toml::node* n = get(key);
    if (n == nullptr) return std::nullopt;
    const auto* i = n->as_integer();
    if (i == nullptr || !bounds.contains(static_cast<double>(i->get())))
      fail(key, fmt::format("expected an integer {}, got {}", bounds.text, describe(*n)));
    return i->get();
  }

  std::optional<bool> boolean(std::string_view key) {
    if (schema_ != nullptr) declared(key, KeyKind::boolean);
    const toml::node* n = get(key);
    if (n == nullptr) return std::nullopt;
    const auto* b = n->as_boolean();
    if (b == nullptr) fail(key, fmt::format("expected true or false, got {}", describe(*n)));
    return b->get();
  }

  std::optional<std::string> string(std::string_view key) {
    if (schema_ != nullptr) declared(key, KeyKind::string);
    const toml::node* n = get(key);
    if (n == nullptr) return std::nullopt;
    const auto* s = n->as_string();
    if (s == nullptr) fail(key, fmt::format("expected a string, got {}", describe(*n)));
    return s->get();
  }
  // A required, non-empty name, checked for where it is used (name_problem).
  std::string name(std::string_view key, NameUse use = NameUse::label) {
    const std::optional<std::string> s = string(key);
    if (!s) fail_missing(key);
    if (s->empty()) fail(key, "expected a non-empty name, got \"\"");
    if (const std::string why = name_problem(*s, use); !why.empty()) fail(key, fmt::format("{}, got {}", why, describe(*get(key))));
    return *s;
  }

  std::optional<Vec3> vector(std::string_view key) {
    const KeySchema& k = declared(key, KeyKind::vector);
    const toml::node* n = get(key);
    if (n == nullptr) return std::nullopt;
    return vector_of(*cx_, *n, key_path(key), unit_of(k.quantity), k.range);
  }
  std::optional<Mat3> matrix(std::string_view key) {
    const KeySchema& k = declared(key, KeyKind::matrix);
    const toml::node* n = get(key);
    if (n == nullptr) return std::nullopt;
    return matrix_of(*cx_, *n, key_path(key), unit_of(k.quantity));
  }

  std::optional<std::vector<double>> list(std::string_view key) {
    const KeySchema& k = declared(key, KeyKind::list);
    const toml::node* n = get(key);
    if (n == nullptr) return std::nullopt;
    return list_of(*cx_, *n, key_path(key), unit_of(k.quantity), k.range);
  }

  std::optional<Table> table(std::string_view key) {
    const SectionSchema* section = declared(key, KeyKind::table).section;
    const toml::node* n = get(key);
    if (n == nullptr) return std::nullopt;
    const auto* t = n->as_table();
    if (t == nullptr) fail(key, fmt::format("expected a table, got {}", describe(*n)));
    return Table(*cx_, *t, key_path(key), section);
  }

  // An array of tables ([[key]] or key = [{...}, ...]); empty when absent.
  // The array of tables at key; at most `most` of them (`why` says what the bound protects).
  std::vector<Table> tables(std::string_view key, std::size_t most, std::string_view why) {
    const SectionSchema* section = declared(key, KeyKind::tables).section;
    const toml::node* n = get(key);
    std::vector<Table> out;
    if (n == nullptr) return out;
    if (n->is_table()) fail(key, fmt::format("expected an array of tables: write [[{0}]], not [{0}]", key));
    const auto* a = n->as_array();
    if (a == nullptr) fail(key, fmt::format("expected an array of tables ([[{}]]), got {}", key, describe(*n)));
    if (a->size() > most)
      cx_->fail_key(line_of(*a->get(most)), fmt::format("{}[{}]", key_path(key), most),
                    fmt::format("expected at most {} [[{}]] tables ({}), got {}", most, key, why, a->size()));
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& element = *a->get(i);
      const std::string element_path = fmt::format("{}[{}]", key_path(key), i);
      const auto* t = element.as_table();
      if (t == nullptr)
        cx_->fail_key(line_of(element), element_path, fmt::format("expected a table, got {}", describe(element)));
      out.emplace_back(*cx_, *t, element_path, section);
    }
    return out;
  }

  // Reports a key that is in the table but that nothing read.
  void finish() const {
    const std::pair<Line, std::string>* first = nullptr;
    std::vector<std::pair<Line, std::string>> unread;
    for (auto&& [k, v] : *t_)
      if (!read_.contains(std::string(k.str()))) unread.emplace_back(line_of(v), std::string(k.str()));
    for (const auto& u : unread)
      if (first == nullptr || u.first < first->first) first = &u;
    if (first != nullptr) cx_->fail_key(first->first, key_path(first->second), "is not allowed here");
  }

 private:
  std::optional<double> number(std::string_view key, const Unit& u, const Range& bounds) {
    const toml::node* n = get(key);
    if (n == nullptr) return std::nullopt;
    return value_of(*cx_, *n, key_path(key), u, bounds);
  }

  const Context* cx_;
  const toml::table* t_;
  std::string path_;
  std::set<std::string, std::less<>> read_;
  const SectionSchema* schema_;
};

// ---------------------------------------------------------------------------------------------
// The key check, before any value is read.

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
void collect_in_section(const toml::table& t, const std::string& path, const SectionSchema& schema,
                        std::vector<Unknown>& out) {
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

// ---------------------------------------------------------------------------------------------
// The periodic image of a separation, for the overlap check (the cell's geometry, when there is one).

class Images {
 public:
  explicit Images(const engine::CellSetup& cell) {
    if (cell.periodic) geometry_.emplace(cell.edges, cell.axes);
  }
  Vec3 shortest(const Vec3& d) const { return geometry_ ? geometry_->minimum_image(d) : d; }

 private:
  std::optional<boundary::CellGeometry> geometry_;
};

// Round-off allowance for particles that are meant to touch exactly.
constexpr double touch_tolerance = 1e-9;

// Particles binned on a grid at least one largest diameter wide (in the cell's fractional
// coordinates when it is periodic, on the bounding box otherwise), so that every particle within
// a diameter of another lies in its bin or one of the 26 around it.
class ParticleBins {
 public:
  ParticleBins(const engine::CellSetup& cell, const std::vector<engine::ParticleSetup>& ps)
      : periodic_(cell.periodic), wraps_(cell.periodic ? cell.axes : std::array<bool, 3>{}), ps_(ps) {
    double diameter = 0.0;
    for (const auto& p : ps) diameter = std::max(diameter, 2.0 * p.radius);
    if (periodic_) {
      inverse_ = inverse(cell.edges);
      const double volume = std::abs(determinant(cell.edges));
      for (int a = 0; a < 3; ++a) {
        const Vec3 u = cell.edges.column((a + 1) % 3), v = cell.edges.column((a + 2) % 3);
        count_[a] = bins_along(volume / norm(cross(u, v)), diameter);
      }
    } else {
      for (int a = 0; a < 3; ++a) low_[a] = high_[a] = ps.empty() ? 0.0 : at(ps[0].position, a);
      for (const auto& p : ps)
        for (int a = 0; a < 3; ++a) low_[a] = std::min(low_[a], at(p.position, a)), high_[a] = std::max(high_[a], at(p.position, a));
      for (int a = 0; a < 3; ++a) count_[a] = bins_along(high_[a] - low_[a], diameter);
    }
  }

  void add(std::size_t p) { bins_[key(bin_of(p))].push_back(p); }

  // Calls visit(i) for each added particle in p's bin and those around it (each bin once).
  template <class Visit>
  void for_neighbours(std::size_t p, Visit visit) const {
    const std::array<std::int64_t, 3> b = bin_of(p);
    std::array<std::int64_t, 27> seen{};
    std::size_t count = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          std::array<std::int64_t, 3> n{b[0] + dx, b[1] + dy, b[2] + dz};
          bool inside = true;
          for (int a = 0; a < 3; ++a) {
            if (wraps_[a]) n[a] = ((n[a] % count_[a]) + count_[a]) % count_[a];
            inside = inside && n[a] >= 0 && n[a] < count_[a];
          }
          if (!inside) continue;
          const std::int64_t k = key(n);
          if (std::find(seen.begin(), seen.begin() + count, k) != seen.begin() + count) continue;  // wrapped onto one seen
          seen[count++] = k;
          if (const auto it = bins_.find(k); it != bins_.end())
            for (const std::size_t i : it->second) visit(i);
        }
  }

 private:
  static std::int64_t bins_along(double length, double diameter) {
    if (!(diameter > 0.0) || !(length > 0.0)) return 1;
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::min(length / diameter, 1e6)), 1, 1000);
  }
  std::array<std::int64_t, 3> bin_of(std::size_t p) const {
    std::array<std::int64_t, 3> b{};
    const Vec3& x = ps_[p].position;
    const Vec3 s = periodic_ ? inverse_ * x : x;
    for (int a = 0; a < 3; ++a) {
      // Along a box's non-periodic axis, a fraction outside [0, 1) falls in an end bin (clamped).
      const double f = periodic_ ? at(s, a) - (wraps_[a] ? std::floor(at(s, a)) : 0.0)
                                 : (high_[a] > low_[a] ? (at(x, a) - low_[a]) / (high_[a] - low_[a]) : 0.0);
      b[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(f * static_cast<double>(count_[a])), 0, count_[a] - 1);
    }
    return b;
  }
  std::int64_t key(const std::array<std::int64_t, 3>& b) const { return (b[0] * count_[1] + b[1]) * count_[2] + b[2]; }
  static double at(const Vec3& v, int a) { return a == 0 ? v.x : a == 1 ? v.y : v.z; }

  bool periodic_;
  std::array<bool, 3> wraps_;  // the periodic axes
  const std::vector<engine::ParticleSetup>& ps_;
  Mat3 inverse_;
  std::array<double, 3> low_{}, high_{};
  std::array<std::int64_t, 3> count_{1, 1, 1};
  std::unordered_map<std::int64_t, std::vector<std::size_t>> bins_;
};

// ---------------------------------------------------------------------------------------------
// The reader.

class Reader {
 public:
  Reader(const Context& cx, const toml::table& doc, std::string default_name)
      : cx_(cx), root_(cx, doc, "", &schema::root), default_name_(std::move(default_name)) {}

  engine::Setup read(bool generate_packings, const packing::PackingProgress& progress) {
    read_name();
    read_materials();
    read_law();
    read_packing();
    read_cell();
    read_walls();
    read_particles();
    read_integration();
    read_stages();
    read_output();
    root_.finish();
    check_start();
    check_particles();
    if (generate_packings) {  // last: a random packing runs the engine, so every key is checked before it
      const auto started = std::chrono::steady_clock::now();
      generate(s_.output.progress ? progress : packing::PackingProgress{});
      s_.packing_wall_seconds =
          reading_seconds_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    }
    check_gas_clear_of_walls();
    check_derived();
    return std::move(s_);
  }

 private:
  void read_name() {
    if (root_.has("name")) {
      s_.name = root_.name("name", NameUse::directory);
    } else {
      // The case file's stem, where it makes a good directory name.
      s_.name = default_name_.empty() || !name_problem(default_name_, NameUse::directory).empty() ? "case" : default_name_;
    }
  }

  void read_materials() {
    std::vector<Table> tables = root_.tables("material", max_materials, "the material pair table grows as their square");
    if (tables.empty()) {
      if (root_.has("material")) root_.fail("material", "expected at least one material");
      cx_.fail(1, "key 'material': missing: add at least one [[material]] table");
    }
    for (Table& m : tables) {
      contact::Material mat;
      mat.name = m.name("name");
      for (std::size_t i = 0; i < s_.materials.size(); ++i)
        if (s_.materials[i].name == mat.name)
          m.fail("name", fmt::format("duplicate material name \"{}\" (material[{}] has it)", mat.name, i));
      mat.young = m.required_number("young");
      mat.poisson = m.required_number("poisson");
      mat.density = m.required_number("density");
      if (m.has("friction") && m.has("friction_angle"))
        m.fail(m.line("friction") >= m.line("friction_angle") ? "friction" : "friction_angle",
               "give friction or friction_angle, not both");
      if (const auto mu = m.number("friction")) mat.friction = *mu;
      if (const auto phi = m.number("friction_angle")) mat.friction = std::tan(*phi);
      m.finish();
      s_.materials.push_back(std::move(mat));
    }
  }

  // The index of the material named by key, the first material when it is absent.
  std::uint32_t material_of(Table& t) {
    const std::optional<std::string> name = t.string("material");
    if (!name) return 0;
    for (std::size_t i = 0; i < s_.materials.size(); ++i)
      if (s_.materials[i].name == *name) return static_cast<std::uint32_t>(i);
    std::vector<std::string> names;
    for (const auto& m : s_.materials) names.push_back(m.name);
    t.fail("material", fmt::format("unknown material \"{}\"{}", clipped(*name), hint(*name, names, "materials")));
  }

  // The [law] table, read from the chosen law's schema (contact/law_schema.hpp).
  void read_law() {
    std::optional<Table> law = root_.table("law");
    if (!law) cx_.fail(1, "key 'law': missing: add a [law] table");
    const std::vector<std::string_view> names = engine::law_names();
    const std::optional<std::string> name = law->string("name");
    if (!name) law->fail_missing("name", fmt::format("one of {}", fmt::join(names, ", ")));
    const engine::LawEntry* entry = engine::find_law(*name);
    if (entry == nullptr)
      law->fail("name", fmt::format("unknown law \"{}\"{}", clipped(*name), hint(*name, names, "the laws are")));
    reject_other_laws_keys(*law, *entry);
    s_.law = engine::LawSetup(*entry);
    for (std::size_t i = 0; i < entry->parameters.size(); ++i) {
      const contact::ParameterInfo& p = entry->parameters[i];
      if (p.kind == contact::ParameterKind::number && !p.alternative.empty() && entry->index_of(p.alternative) > i)
        check_alternatives(*law, *entry, p);
      contact::ParameterValue v{p.kind};
      if (read_parameter(*law, p, v)) s_.law.set(i, v);
    }
    s_.law.set_resistance({read_resistance(*law, resistance_tables[0]), read_resistance(*law, resistance_tables[1])});
    law->finish();
    try {
      entry->resolved(s_.law.values());
    } catch (const std::invalid_argument& e) {
      cx_.fail(law->line(), fmt::format("key 'law': {}", e.what()));
    }
  }

  // A parameter of a schema (contact/law_schema.hpp) into v; false when the table does not give it.
  static bool read_parameter(Table& t, const contact::ParameterInfo& p, contact::ParameterValue& v) {
    switch (p.kind) {
      case contact::ParameterKind::number: {
        const std::optional<double> x = t.number(p);
        if (!x && p.required) t.fail_missing(p.key);
        if (!x) return false;
        v.number = *x;
        return true;
      }
      case contact::ParameterKind::flag: {
        const std::optional<bool> b = t.boolean(p.key);
        if (!b) return false;
        v.flag = *b;
        return true;
      }
      case contact::ParameterKind::choice: {
        const std::optional<std::string> c = t.string(p.key);
        if (!c) return false;
        const auto at = std::find(p.choices.begin(), p.choices.end(), *c);
        if (at == p.choices.end()) {
          std::string words(p.key);
          std::replace(words.begin(), words.end(), '_', ' ');
          t.fail(p.key, fmt::format("unknown {} \"{}\"{}", words, clipped(*c), hint(*c, p.choices, "expected one of")));
        }
        v.choice = static_cast<std::size_t>(at - p.choices.begin());
        return true;
      }
    }
    return false;
  }

  // [law.rolling] or [law.twisting] (contact/rolling_resistance.hpp): off when absent.
  contact::ResistanceParameters read_resistance(Table& law, std::string_view key) {
    contact::ResistanceParameters r;
    const toml::node* n = law.get(key);
    if (n == nullptr) return r;
    const auto* raw = n->as_table();
    if (raw == nullptr) law.fail(key, fmt::format("expected a table ([{}]), got {}", law.key_path(key), describe(*n)));
    Table t(cx_, *raw, law.key_path(key), nullptr);
    r.enabled = true;
    contact::for_each_parameter<contact::ResistanceSchema>([&](const auto& d) {
      contact::ParameterValue v{d.info.kind};
      if (read_parameter(t, d.info, v)) contact::set_value(d, r, v);
    });
    if (r.model == contact::ResistanceModel::constant_torque)
      for (const std::string_view spring_key : {"stiffness", "damping"})
        if (t.has(spring_key))
          t.fail(spring_key, "applies to model \"epsd\" only: the constant-torque model has no spring and no dashpot");
    t.finish();
    return r;
  }

  // Two numbers of which exactly one is given (the linear law's tangential_stiffness and kt_over_kn).
  void check_alternatives(const Table& law, const engine::LawEntry& entry, const contact::ParameterInfo& p) const {
    if (law.has(p.key) && law.has(p.alternative))
      law.fail(law.line(p.key) >= law.line(p.alternative) ? p.key : p.alternative,
               fmt::format("give {} or {}, not both", p.key, p.alternative));
    if (!law.has(p.key) && !law.has(p.alternative))
      law.fail_missing(p.key, fmt::format("the {} law needs {} or {}", entry.name, p.key, p.alternative));
  }

  // A key of another law: the first in the file, with the laws it applies to.
  void reject_other_laws_keys(const Table& law, const engine::LawEntry& entry) const {
    std::string_view misplaced;
    for (const engine::LawEntry* other : engine::laws())
      for (const contact::ParameterInfo& p : other->parameters)
        if (law.has(p.key) && entry.index_of(p.key) == engine::LawEntry::npos &&
            (misplaced.empty() || law.line(p.key) < law.line(misplaced)))
          misplaced = p.key;
    if (misplaced.empty()) return;
    std::vector<std::string_view> owners;
    for (const engine::LawEntry* other : engine::laws())
      if (other->index_of(misplaced) != engine::LawEntry::npos) owners.push_back(other->name);
    std::string list(owners.front());
    for (std::size_t i = 1; i < owners.size(); ++i)
      list += fmt::format("{}{}", i + 1 == owners.size() ? " and " : ", ", owners[i]);
    cx_.fail(law.line(misplaced), fmt::format("key '{}' applies to the {} law{} only; this case uses '{}'",
                                              law.key_path(misplaced), list, owners.size() > 1 ? "s" : "", entry.name));
  }

  // The kind of a section that has kinds (a packing, a control), and no key of another kind: the
  // first such key in the file is reported, with the kinds that read it.
  std::string read_kind(Table& t) const {
    const SectionSchema& schema = t.schema();
    const std::optional<std::string> kind = t.string("kind");
    if (!kind) t.fail_missing("kind", fmt::format("one of {}", fmt::join(schema.kinds, ", ")));
    if (std::find(schema.kinds.begin(), schema.kinds.end(), *kind) == schema.kinds.end())
      t.fail("kind", fmt::format("unknown {} kind \"{}\"{}", schema.what, clipped(*kind), hint(*kind, schema.kinds, "expected one of")));
    const KeySchema* misplaced = nullptr;
    for (const KeySchema& k : schema.keys) {
      if (!t.has(k.key) || SectionSchema::reads(k, *kind)) continue;
      if (misplaced == nullptr || t.line(k.key) < t.line(misplaced->key)) misplaced = &k;
    }
    if (misplaced != nullptr) {
      // "the fcc packing", "the random and gas packings", "the fcc, random and gas packings".
      const std::span<const std::string_view> kinds = misplaced->kinds;
      const std::string named = kinds.size() < 3 ? fmt::format("{}", fmt::join(kinds, " and "))
                                                 : fmt::format("{} and {}", fmt::join(kinds.first(kinds.size() - 1), ", "), kinds.back());
      cx_.fail(t.line(misplaced->key), fmt::format("key '{}' applies to the {} {}{} only; this {} is '{}'", t.key_path(misplaced->key),
                                                   named, schema.what, kinds.size() > 1 ? "s" : "", schema.what, *kind));
    }
    return *kind;
  }

  // Two parts of the case that exclude each other: reported at the later one, naming both.
  [[noreturn]] void fail_together(Line a_line, std::string_view a, Line b_line, std::string_view b,
                                  std::string_view why) const {
    if (a_line > b_line) {
      std::swap(a_line, b_line);
      std::swap(a, b);
    }
    cx_.fail(b_line, fmt::format("{} ({}) and {} ({}) cannot be used together: {}", a, cx_.at(a_line), b, cx_.at(b_line), why));
  }

  void read_packing() {
    std::optional<Table> packing = root_.table("packing");
    if (!packing) return;
    packing_line_ = packing->line();
    const std::string kind = read_kind(*packing);
    if (kind == "fcc") {
      read_fcc(*packing);
    } else if (kind == "random") {
      read_random(*packing);
    } else if (kind == "gas") {
      read_gas(*packing);
    } else {
      read_saved_state(*packing);
    }
    packing->finish();
  }

  // A saved run's state, read whole here (a file read, no engine run): the particles and the cell
  // are known to every later check. What must agree with the rest of the case is checked once the
  // rest is read (check_start).
  void read_saved_state(Table& t) {
    const std::optional<std::string> from = t.string("from");
    if (!from) t.fail_missing("from", "a run's output directory (its state.bin), or a state.bin, checkpoint.bin or fault.bin");
    std::filesystem::path file = cx_.folder() / *from;
    std::error_code ec;
    if (std::filesystem::is_directory(file, ec)) file /= "state.bin";
    if (!std::filesystem::exists(file, ec))
      t.fail("from", fmt::format("{}: no such file (a run writes state.bin to its output directory when it ends; a "
                                 "relative path is from the case file's folder)",
                                 file.string()));
    const auto started = std::chrono::steady_clock::now();
    try {
      const std::string payload = read_checkpoint_of_any_case(file);
      BinaryReader in(payload);
      start_ = std::make_shared<engine::StartState>(engine::read_start_state(in));
    } catch (const CheckpointError& e) {
      t.fail("from", e.what());
    }
    reading_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    start_line_ = t.has("contacts") ? t.line("contacts") : t.line("from");
    s_.start = engine::StartSetup{start_, t.boolean("contacts").value_or(true), file};
    s_.particles = engine::particles_by_id(*start_);
    packing_fills_cell_ = start_->world.cell.has_value();
    if (packing_fills_cell_) s_.cell = engine::cell_of(*start_);
  }

  // The saved state and the case: materials for every particle, and for the contacts to carry
  // over, the saved run's law and walls.
  void check_start() const {
    if (!start_) return;
    std::uint32_t used = 0;
    for (const engine::ParticleSetup& p : s_.particles) used = std::max(used, p.material + 1);
    if (used > s_.materials.size())
      cx_.fail_key(start_line_, "packing.from",
                   fmt::format("the saved particles use {} materials (by their order in the saved case); this case has {}", used,
                               s_.materials.size()));
    if (!s_.start->contacts) return;
    const std::string law = s_.law.history_kind();
    if (start_->header.law != law)
      cx_.fail_key(start_line_, "packing.contacts",
                   fmt::format("the saved contacts follow the '{}' law and this case's law is '{}', so their histories do "
                               "not carry over: set packing.contacts = false to start every contact afresh",
                               start_->header.law, law));
    std::vector<std::string> walls;
    for (const engine::WallSetup& w : s_.walls) walls.push_back(w.name);
    if (walls != start_->header.walls)
      cx_.fail_key(start_line_, "packing.contacts",
                   fmt::format("the saved run's walls are [{}] and this case's are [{}], so the wall contacts do not carry "
                               "over: give the same walls in the same order, or set packing.contacts = false",
                               fmt::join(start_->header.walls, ", "), fmt::join(walls, ", ")));
  }

  // A generator asked for more spheres than this machine's memory holds fails here, at its key,
  // rather than in an allocation halfway through.
  static void check_memory(Table& t, std::string_view key, std::int64_t spheres, std::string_view what) {
    const double needed = static_cast<double>(spheres) * static_cast<double>(peak_bytes_per_sphere);
    const double available = static_cast<double>(physical_memory_bytes());
    if (needed > available)
      t.fail(key, fmt::format("{} of {} spheres needs about {:.3g} GB ({} bytes a sphere), more than this machine's {:.3g} GB "
                              "of memory",
                              what, spheres, needed / 1e9, peak_bytes_per_sphere, available / 1e9));
  }

  void read_fcc(Table& t) {
    packing::FccLattice f;
    const Range& each = t.declared("cubes", KeyKind::integers).range;
    const toml::node* n = t.get("cubes");
    if (n == nullptr) t.fail_missing("cubes", fmt::format("an array of 3 integers {}, such as [2, 2, 2]", each.text));
    const auto* a = n->as_array();
    if (a == nullptr || a->size() != 3)
      t.fail("cubes", fmt::format("expected an array of 3 integers {}, got {}", each.text, describe(*n)));
    std::int64_t spheres = 4;
    for (std::size_t i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      const auto* v = e.as_integer();
      if (v == nullptr || !each.contains(static_cast<double>(v->get())))
        cx_.fail_key(line_of(e), fmt::format("{}[{}]", t.key_path("cubes"), i),
                     fmt::format("expected an integer {}, got {}", each.text, describe(e)));
      if (v->get() > max_generated / spheres)
        t.fail("cubes", fmt::format("the lattice would hold more than {} spheres", max_generated));
      spheres *= v->get();
      f.cubes[i] = static_cast<int>(v->get());
    }
    check_memory(t, "cubes", spheres, "the lattice");
    f.radius = t.required_number("radius");
    f.overlap = t.number_or("overlap", 0.0);
    if (!(f.overlap < f.radius))
      t.fail("overlap", fmt::format("expected a length in [0, radius) = [0, {}) m, got {}", format_double(f.radius),
                                    describe(*t.get("overlap"))));
    f.material = material_of(t);
    fcc_ = f;
  }

  void read_random(Table& t) {
    packing::RandomPackingSpec r;
    read_drawn(t, r.count, r.sizes, r.seed);
    if (t.has("solid_fraction") && t.has("pressure"))
      t.fail(t.line("solid_fraction") >= t.line("pressure") ? "solid_fraction" : "pressure",
             "give solid_fraction or pressure, not both");
    if (const auto phi = t.number("solid_fraction")) {
      r.solid_fraction = *phi;
    } else if (const auto p = t.number("pressure")) {
      r.pressure = *p;
    } else {
      t.fail_missing("pressure", "give the target pressure or solid_fraction");
    }
    r.packing_friction = t.number_or("packing_friction", r.packing_friction);
    r.unbalanced_force = t.number_or("unbalanced_force", r.unbalanced_force);
    random_material_ = material_of(t);
    r.material = s_.materials[random_material_];
    random_ = r;
  }

  // The number, sizes and seed of a random packing or a gas.
  void read_drawn(Table& t, std::size_t& spheres, packing::SizeDistribution& d, std::uint64_t& seed) {
    const std::optional<std::int64_t> count = t.integer("count");
    if (!count) t.fail_missing("count", "the number of spheres, >= 2");
    if (*count > max_generated) t.fail("count", fmt::format("expected at most {} spheres, got {}", max_generated, *count));
    spheres = static_cast<std::size_t>(*count);
    check_memory(t, "count", *count, "the packing");

    const bool uniform = t.has("min_radius") || t.has("max_radius");
    const bool listed = t.has("radii") || t.has("fractions");
    if (uniform && listed) {
      // Reported at the first key of whichever form comes second.
      const auto first_of = [&t](std::string_view a, std::string_view b) {
        if (!t.has(a)) return b;
        if (!t.has(b)) return a;
        return t.line(a) <= t.line(b) ? a : b;
      };
      const std::string_view u = first_of("min_radius", "max_radius"), l = first_of("radii", "fractions");
      t.fail(t.line(l) >= t.line(u) ? l : u, "give min_radius and max_radius, or radii and fractions, not both");
    }
    if (listed) {
      const auto radii = t.list("radii");
      if (!radii) t.fail_missing("radii", "the listed radii go with their fractions");
      const auto fractions = t.list("fractions");
      if (!fractions) t.fail_missing("fractions", "one number fraction per listed radius, summing to 1");
      if (fractions->size() != radii->size())
        t.fail("fractions", fmt::format("expected {} fraction{}, one per radius, got {}", radii->size(),
                                        radii->size() == 1 ? "" : "s", fractions->size()));
      double sum = 0.0;
      for (double x : *fractions) sum += x;
      if (!(std::abs(sum - 1.0) <= fraction_sum_tolerance))
        t.fail("fractions", fmt::format("expected fractions summing to 1, got a sum of {}", format_double(sum)));
      d.radii = *radii;
      d.fractions = *fractions;
    } else {
      if (!uniform) t.fail_missing("min_radius", "give min_radius and max_radius, or radii and fractions");
      d.min_radius = t.required_number("min_radius");
      d.max_radius = t.required_number("max_radius");
      if (d.max_radius < d.min_radius)
        t.fail("max_radius", fmt::format("expected a length >= min_radius ({} m), got {}", format_double(d.min_radius),
                                         describe(*t.get("max_radius"))));
    }
    seed = static_cast<std::uint64_t>(t.integer("seed").value_or(static_cast<std::int64_t>(seed)));
  }

  void read_gas(Table& t) {
    packing::GasSpec g;
    read_drawn(t, g.count, g.sizes, g.seed);
    random_material_ = material_of(t);
    gas_ = g;
  }

  void read_cell() {
    std::optional<Table> cell = root_.table("cell");
    if (packing_line_ != 0 && !gas_ && !packing_fills_cell_) {
      if (cell) fail_together(packing_line_, "[packing]", cell->line(), "[cell]", "the saved state has no periodic cell");
      return;
    }
    if (!cell) {
      if (gas_)
        cx_.fail(packing_line_, "key 'packing': a gas fills the box that [cell] gives: add [cell] with size = [x, y, z] (and "
                                "periodic_axes, or periodic = false, for the walls to bound the rest)");
      if (packing_line_ != 0) s_.cell.periodic = true;  // the packing's cell, set by generate() or the saved state
      return;
    }
    engine::CellSetup& c = s_.cell;
    c.periodic = cell->boolean("periodic").value_or(true);
    if (packing_line_ != 0 && !gas_) {
      // The packing sets the cell; [cell] may only add a velocity gradient.
      for (std::string_view key : {"size", "edges", "periodic_axes"})
        if (cell->has(key))
          fail_together(packing_line_, "[packing]", cell->line(key), fmt::format("cell.{}", key),
                        "the packing sets the periodic cell; with [packing], [cell] may only give velocity_gradient");
      if (!c.periodic)
        cell->fail("periodic", "a [packing] fills a periodic cell: remove periodic = false");
      if (const auto gradient = cell->matrix("velocity_gradient")) c.velocity_gradient = *gradient;
      cell->finish();
      return;
    }
    if (const auto axes = cell->string("periodic_axes")) {
      if (!c.periodic) cell->fail("periodic_axes", "with periodic = false the cell repeats along no axis: remove one of the two");
      c.axes = {false, false, false};
      for (const char a : *axes) {
        const std::size_t k = std::string_view("xyz").find(a);
        if (k == std::string_view::npos || c.axes[k])
          cell->fail("periodic_axes", fmt::format("expected some of the letters x, y, z, each once (\"xy\": periodic along x "
                                                  "and y, walls across z), got \"{}\"",
                                                  clipped(*axes)));
        c.axes[k] = true;
      }
      if (axes->empty()) cell->fail("periodic_axes", "expected some of the letters x, y, z; for none, set periodic = false");
    }
    const bool box = !fully_periodic();
    if (cell->has("size") && cell->has("edges"))
      cell->fail(cell->line("size") >= cell->line("edges") ? "size" : "edges", "give size or edges, not both");
    if (const auto size = cell->vector("size")) {
      c.edges = Mat3::diagonal(size->x, size->y, size->z);
    } else if (cell->has("edges") && ((c.periodic && box) || gas_)) {
      cell->fail("edges", gas_ && !c.periodic ? "a gas fills an orthogonal box: give size = [x, y, z]"
                                              : "a cell periodic along some axes only is an orthogonal box, its other "
                                                "directions bounded by walls: give size = [x, y, z]");
    } else if (const auto rows = cell->matrix("edges")) {
      c.edges = transpose(*rows);  // edges[k] is the k-th column of H
      const double volume = determinant(c.edges);
      const double scale = norm(c.edges.column(0)) * norm(c.edges.column(1)) * norm(c.edges.column(2));
      if (!(std::abs(volume) > 1e-9 * scale))
        cell->fail("edges", "the three edge vectors are degenerate (coplanar or zero): the cell has no volume");
      if (volume < 0.0)
        cell->fail("edges", "the three edge vectors are left-handed (det H < 0): swap two of them");
    } else {
      cell->fail_missing("size", "give size = [x, y, z] or edges = [[...], [...], [...]]");
    }
    if (const auto gradient = cell->matrix("velocity_gradient")) {
      if (!c.periodic) cell->fail("velocity_gradient", "needs a periodic cell (cell.periodic is false)");
      check_gradient(*cell, "velocity_gradient", *gradient);
      c.velocity_gradient = *gradient;
    }
    if (gas_) {
      gas_->box = {c.edges(0, 0), c.edges(1, 1), c.edges(2, 2)};
      gas_->periodic = c.periodic ? c.axes : std::array<bool, 3>{};
    }
    cell->finish();
  }

  bool fully_periodic() const { return s_.cell.periodic && s_.cell.axes[0] && s_.cell.axes[1] && s_.cell.axes[2]; }
  std::string periodic_axes() const { return s_.cell.periodic ? engine::axis_letters(s_.cell.axes) : std::string(); }

  // A cell periodic along some axes only: L may not stretch or shear a direction the walls bound.
  void check_gradient(Table& t, std::string_view key, const Mat3& L) const {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (L(i, j) != 0.0 && (!s_.cell.axes[i] || !s_.cell.axes[j]))
          t.fail(key, fmt::format("L[{}][{}] = {} moves the cell along {}, which is not periodic (cell.periodic_axes = "
                                  "\"{}\"): walls bound that direction; move them with the stage's wall_velocity",
                                  i, j, format_double(L(i, j)), "xyz"[s_.cell.axes[i] ? j : i], periodic_axes()));
  }

  void read_walls() {
    std::vector<Table> tables = root_.tables("wall", max_walls, "every wall is checked against every particle");
    if (!tables.empty() && fully_periodic()) {
      if (packing_line_ != 0 && !gas_)
        fail_together(packing_line_, "[packing]", tables.front().line(), "[[wall]]",
                      "the packing fills the whole periodic cell, so a wall would cut through it");
      cx_.fail(tables.front().line(),
               fmt::format("key '{}': the cell is periodic along x, y and z, so a wall would be walled and periodic in the "
                           "same direction: make the walled axes non-periodic (cell.periodic_axes = \"xy\" for walls across z)",
                           tables.front().path()));
    }
    for (Table& w : tables) {
      engine::WallSetup wall;
      wall.name = w.name("name", NameUse::csv_field);  // a field of walls.csv
      for (std::size_t i = 0; i < s_.walls.size(); ++i)
        if (s_.walls[i].name == wall.name)
          w.fail("name", fmt::format("duplicate wall name \"{}\" (wall[{}] has it)", wall.name, i));
      const auto point = w.vector("point");
      if (!point) w.fail_missing("point");
      wall.point = *point;
      wall_lines_.push_back(w.line("point"));
      const auto normal = w.vector("normal");
      if (!normal) w.fail_missing("normal");
      // Scaled by its largest component first: a normal of 1e200s has no representable length.
      const double largest = std::max({std::abs(normal->x), std::abs(normal->y), std::abs(normal->z)});
      if (!(largest > 0.0)) w.fail("normal", "expected a non-zero vector, got [0, 0, 0]");
      const Vec3 scaled = *normal / largest;
      wall.normal = scaled / norm(scaled);
      const int axis = engine::normal_axis(wall.normal);
      if (s_.cell.periodic) {
        std::string walled;
        for (int k = 0; k < 3; ++k)
          if (!s_.cell.axes[k]) walled += fmt::format("{}{}", walled.empty() ? "" : " or ", "xyz"[k]);
        if (axis < 0)
          w.fail("normal", fmt::format("the cell is periodic along {}: a wall must be normal to a non-periodic axis ({}), so "
                                       "that no periodic image reaches through it; got [{}, {}, {}]",
                                       periodic_axes(), walled, format_double(normal->x), format_double(normal->y),
                                       format_double(normal->z)));
        if (s_.cell.axes[axis])
          w.fail("normal", fmt::format("the cell is periodic along {}, so a wall normal to it would be walled and periodic in "
                                       "the same direction: walls go across {} (cell.periodic_axes)",
                                       "xyz"[axis], walled));
      }
      wall.velocity = w.vector("velocity").value_or(Vec3{});
      wall.material = material_of(w);
      wall.rigid = w.boolean("rigid").value_or(true);
      if (const auto glued = w.number("glued_radius")) {
        if (start_)
          w.fail("glued_radius", "a case that starts from a saved state takes its particles from it, and a rough wall's glued "
                                 "spheres are particles the wall makes: prepare and test with rough walls in one case, or "
                                 "use smooth walls here");
        if (!s_.cell.periodic || axis < 0 || !s_.cell.axes[(axis + 1) % 3] || !s_.cell.axes[(axis + 2) % 3])
          w.fail("glued_radius", "a rough wall fills its plane with glued spheres across the periodic cell: it needs the "
                                 "cell periodic along both axes in the wall's plane (cell.periodic_axes)");
        wall.glued_radius = *glued;
      }
      w.finish();
      s_.walls.push_back(std::move(wall));
    }
  }

  // What bounds each axis, from the cell and the walls (engine/domain.hpp).
  engine::DomainBounds bounds() const {
    std::vector<Vec3> normals;
    for (const engine::WallSetup& w : s_.walls) normals.push_back(w.normal);
    return engine::domain_bounds(s_.cell.periodic ? s_.cell.axes : std::array<bool, 3>{}, normals);
  }

  void read_particles() {
    std::vector<Table> tables = root_.tables("particle", max_listed_particles, "use a [packing] for more");
    if (!tables.empty() && packing_line_ != 0)
      fail_together(packing_line_, "[packing]", tables.front().line(), "[[particle]]",
                    "the packing generates the particles; remove one of them");
    for (Table& p : tables) {
      engine::ParticleSetup particle;
      const auto position = p.vector("position");
      if (!position) p.fail_missing("position");
      particle.position = *position;
      particle.velocity = p.vector("velocity").value_or(Vec3{});
      particle.angular_velocity = p.vector("angular_velocity").value_or(Vec3{});
      particle.radius = p.required_number("radius");
      particle.material = material_of(p);
      particle.tracked = p.boolean("track").value_or(false);
      particle.fixed = p.boolean("fixed").value_or(false);
      p.finish();
      position_lines_.push_back(p.line("position"));
      s_.particles.push_back(particle);
    }
  }

  void read_integration() {
    std::optional<Table> integration = root_.table("integration");
    if (!integration) return;
    engine::IntegrationSetup& i = s_.integration;
    i.time_step = integration->number_or("time_step", i.time_step);
    i.time_step_fraction =
        integration->number_or("time_step_fraction", i.time_step_fraction);
    i.local_damping = integration->number_or("local_damping", i.local_damping);
    i.mass_scaling = integration->number_or("mass_scaling", i.mass_scaling);
    i.gravity = integration->vector("gravity").value_or(Vec3{});
    i.skin = integration->number_or("skin", i.skin);
    i.affine = integration->boolean("affine").value_or(false);
    i.allow_initial_overlap = integration->boolean("allow_initial_overlap").value_or(false);
    i.max_overlap = integration->number_or("max_overlap", i.max_overlap);
    i.allow_unstable_time_step = integration->boolean("allow_unstable_time_step").value_or(false);
    i.energy_error_limit = integration->number_or("energy_error_limit", i.energy_error_limit);
    time_step_line_ = integration->has("time_step") ? integration->line("time_step") : 0;
    skin_line_ = integration->has("skin") ? integration->line("skin") : 0;
    integration->finish();
  }

  void read_stages() {
    std::vector<Table> tables = root_.tables("stage", max_stages, "a checkpoint records each");
    if (tables.empty()) {
      if (root_.has("stage")) root_.fail("stage", "expected at least one stage");
      cx_.fail(1, "key 'stage': missing: add at least one [[stage]] table");
    }
    for (std::size_t index = 0; index < tables.size(); ++index) {
      Table& t = tables[index];
      engine::StageSetup stage;
      stage.name = t.has("name") ? t.name("name", NameUse::csv_field) : fmt::format("stage-{}", index + 1);
      for (std::size_t i = 0; i < s_.stages.size(); ++i)
        if (s_.stages[i].name == stage.name) {
          const std::string message = fmt::format("duplicate stage name \"{}\" (stage[{}] has it)", stage.name, i);
          if (t.has("name")) t.fail("name", message);
          cx_.fail(t.line(), fmt::format("key '{}': {}", t.path(), message));
        }

      engine::StageEnd& end = stage.end;
      Line strain_value_line = 0;
      end.duration = t.number("duration");
      end.steps = t.integer("steps");
      end.unbalanced_force = t.number("unbalanced_force");
      end.stress_reached = t.boolean("stress_reached").value_or(false);
      if (std::optional<Table> strain = t.table("strain")) {
        engine::StageEnd::Strain st;
        const std::optional<std::string> component = strain->string("component");
        if (!component) strain->fail_missing("component", "one of xx yy zz xy yz xz");
        const std::span<const std::string_view> components = strain->declared("component", KeyKind::string).choices;
        const auto it = std::find(components.begin(), components.end(), *component);
        if (it == components.end())
          strain->fail("component", fmt::format("unknown strain component \"{}\"{}", clipped(*component),
                                                hint(*component, components, "expected one of")));
        st.component = static_cast<int>(it - components.begin());
        if (strain->has("value") && strain->has("change"))
          strain->fail(strain->line("value") >= strain->line("change") ? "value" : "change",
                       "give value (the strain from the run's start) or change (from the stage's start), not both");
        st.change = strain->has("change");
        const char* const key = st.change ? "change" : "value";
        st.value = st.change ? *strain->number("change") : strain->required_number("value");
        if (st.value == 0.0) strain->fail(key, "expected a non-zero strain, got 0");
        if (std::abs(st.value) > max_strain)
          strain->fail(key, fmt::format("expected a strain within +-{}, got {}", max_strain, format_double(st.value)));
        if (st.component < 3 && st.value >= 1.0)
          strain->fail(key, fmt::format("expected a normal strain below 1 (compression positive: 1 shrinks the cell's "
                                        "edge to nothing, so it is never reached), got {}",
                                        format_double(st.value)));
        if (!strain_measured(st.component))
          t.fail("strain", fmt::format("{} needs a cell periodic along {} or, for a normal strain, two walls across the axis: "
                                       "the strain is the cell's deformation or the change of the walls' gap",
                                       strain_components[st.component], st.component < 3 ? "that axis" : "both its axes"));
        strain_value_line = strain->line(key);
        strain->finish();
        end.strain = st;
      }
      if (end.steps && *end.steps > engine::max_stage_steps)
        t.fail("steps", fmt::format("expected at most {} steps, got {}", engine::max_stage_steps, *end.steps));
      if (end.duration && s_.integration.time_step > 0.0 &&
          !(*end.duration / s_.integration.time_step <= static_cast<double>(engine::max_stage_steps)))
        t.fail("duration", fmt::format("{:.6g} s is {:.3g} time steps of {:.6g} s, more than the {} a stage may take",
                                       *end.duration, *end.duration / s_.integration.time_step, s_.integration.time_step,
                                       engine::max_stage_steps));

      if (const auto gradient = t.matrix("velocity_gradient")) {
        if (!s_.cell.periodic) t.fail("velocity_gradient", "needs a periodic cell: add [cell] with periodic = true");
        check_gradient(t, "velocity_gradient", *gradient);
        stage.velocity_gradient = *gradient;
      }
      if (std::optional<Table> control = t.table("control")) {
        if (t.has("velocity_gradient"))
          t.fail(t.line("velocity_gradient") >= t.line("control") ? "velocity_gradient" : "control",
                 "give control or velocity_gradient, not both: the control sets the cell's velocity gradient");
        if (!s_.cell.periodic)
          cx_.fail(control->line(), fmt::format("key '{}': a stress-path control needs a periodic cell: add [cell] "
                                                "with periodic = true, or a [packing]",
                                                control->path()));
        if (!fully_periodic())
          cx_.fail(control->line(), fmt::format("key '{}': a stress-path control servoes the cell, which is periodic along {} "
                                                "only: servo the walls with the stage's wall_servo instead",
                                                control->path(), periodic_axes()));
        stage.control = read_control(*control, stage.cyclic);
      }
      if (stage.cyclic) {
        if (end.stress_reached) t.fail("stress_reached", "a cyclic control ends after its cycles: remove stress_reached");
        if (end.strain) t.fail("strain", "a cyclic control ends after its cycles: remove the strain end condition");
        if (end.unbalanced_force) t.fail("unbalanced_force", "a cyclic control ends after its cycles: remove unbalanced_force");
      }
      // A control needs a cell periodic along x, y and z, which takes no walls: a stage has one or
      // the other.
      if (std::optional<Table> servo = t.table("wall_servo")) stage.wall_servo = read_wall_servo(*servo);
      if (end.stress_reached) {
        if (!stage.control && !stage.wall_servo)
          t.fail("stress_reached", "needs a stress-path control or a wall_servo: add one to the stage");
        if (stage.control && !servos_normal_stress(*stage.control))
          t.fail("stress_reached", "the mixed control servos no normal stress: give xx, yy or zz a stress");
      }
      if ((stage.control || stage.wall_servo) && end.unbalanced_force && !end.stress_reached)
        t.fail("unbalanced_force", "under a control, unbalanced_force only adds an equilibrium condition to "
                                   "stress_reached: set stress_reached = true, or remove it");
      if (!end.duration && !end.steps && !end.unbalanced_force && !end.strain && !end.stress_reached && !stage.cyclic)
        cx_.fail(t.line(), fmt::format("key '{}': no end condition: give at least one of duration, steps, "
                                       "unbalanced_force, strain, stress_reached",
                                       t.path()));
      // The first stage starts from the undeformed cell, so a target behind its loading is known now
      // (later stages are checked as they start, engine/runner.cpp).
      if (index == 0 && end.strain && !(end.strain->component < 3 && bounds()[end.strain->component].walled())) {
        const Mat3 gradient = stage.velocity_gradient.value_or(s_.cell.velocity_gradient);
        const double rate = engine::driven_strain_rate(stage, gradient, Mat3::identity());
        if (!engine::strain_target_reachable(rate, 0.0, end.strain->value))
          cx_.fail_key(strain_value_line, t.key_path("strain") + (end.strain->change ? ".change" : ".value"),
                       fmt::format("{} can never be reached: the stage drives strain {} at {:.3g} /s (compression "
                                   "positive) from 0{}",
                                   format_double(end.strain->value), strain_components[end.strain->component], rate,
                                   rate == 0.0 ? "" : ", away from the target: flip the sign of the target or of the rate"));
      }
      stage.gravity = t.vector("gravity");
      if (std::optional<Table> walls = t.table("wall_velocity")) read_wall_velocities(*walls, stage);
      if (stage.wall_servo) check_servoed_velocities(t, stage);
      t.finish();
      s_.stages.push_back(std::move(stage));
    }
  }

  // Whether a strain component is measured: the cell's along periodic axes, the walls' gap across a
  // walled one.
  bool strain_measured(int component) const {
    static constexpr int row[6] = {0, 1, 2, 0, 1, 0}, column[6] = {0, 1, 2, 1, 2, 2};
    const int i = row[component], j = column[component];
    if (s_.cell.periodic && s_.cell.axes[i] && s_.cell.axes[j]) return true;
    return i == j && bounds()[i].walled();
  }

  engine::WallServoSetup read_wall_servo(Table& servo) {
    engine::WallServoSetup w;
    std::optional<Table> stress = servo.table("stress");
    if (!stress) servo.fail_missing("stress", "wall name = normal stress, such as { top = \"100 kPa\" }");
    std::vector<std::string> names;
    for (const auto& wall : s_.walls) names.push_back(wall.name);
    const engine::DomainBounds b = bounds();
    for (auto&& [k, v] : stress->raw()) {
      const std::string name(k.str());
      stress->get(name);
      const auto it = std::find(names.begin(), names.end(), name);
      const std::string path = stress->key_path(name);
      if (it == names.end())
        cx_.fail_key(line_of(v), path,
                     fmt::format("unknown wall \"{}\"{}", clipped(name),
                                 names.empty() ? std::string("; there are no walls") : hint(name, names, "walls")));
      const std::size_t index = static_cast<std::size_t>(it - names.begin());
      const int axis = engine::normal_axis(s_.walls[index].normal);
      if (axis < 0 || !b[axis].walled() || !b[(axis + 1) % 3].bounded() || !b[(axis + 2) % 3].bounded())
        cx_.fail_key(line_of(v), path,
                     fmt::format("wall '{}' cannot be servoed: a servoed wall is normal to x, y or z, faces another wall across "
                                 "that axis (the sample's length), and its plane's two axes are periodic or walled too (its "
                                 "area)",
                                 name));
      const double target = value_of(cx_, v, path, unit_of(Quantity::pressure), positive);
      w.walls.push_back({index, target});
    }
    if (w.walls.empty())
      cx_.fail(stress->line(), fmt::format("key '{}': expected at least one wall = stress", stress->path()));
    stress->finish();
    w.relaxation_steps = servo.number_or("relaxation_steps", w.relaxation_steps);
    w.max_strain_rate = servo.number_or("max_strain_rate", w.max_strain_rate);
    w.stress_tolerance = servo.number_or("stress_tolerance", w.stress_tolerance);
    servo.finish();
    return w;
  }

  // The servo sets a servoed wall's velocity along its normal: the stage's wall_velocity may only
  // give the rest (a shearing wall's).
  void check_servoed_velocities(Table& t, const engine::StageSetup& stage) const {
    for (const auto& [wall, velocity] : stage.wall_velocities)
      for (const engine::WallStress& servoed : stage.wall_servo->walls)
        if (servoed.wall == wall && dot(velocity, s_.walls[wall].normal) != 0.0)
          t.fail("wall_velocity", fmt::format("wall '{}' is servoed in this stage, so its velocity along its normal is the "
                                              "servo's: give wall_velocity.{} only the components in its plane",
                                              s_.walls[wall].name, s_.walls[wall].name));
  }

  // A stress target to reach: the named paths' stresses, or a mixed control's normal stress (its
  // shear components are held at zero stress throughout unless given a rate).
  static bool servos_normal_stress(const control::StressPath& path) {
    if (path.kind != control::StressPath::Kind::mixed) return true;
    return std::any_of(path.components.begin(), path.components.begin() + 3,
                       [](const control::ComponentTarget& c) { return c.kind == control::ComponentTarget::stress; });
  }

  // A choice key's index among its declared choices, `fallback` when absent.
  static int choice_index(Table& t, std::string_view key, int fallback, std::string_view what) {
    const std::optional<std::string> given = t.string(key);
    if (!given) return fallback;
    const std::span<const std::string_view> choices = t.declared(key, KeyKind::string).choices;
    const auto it = std::find(choices.begin(), choices.end(), *given);
    if (it == choices.end())
      t.fail(key, fmt::format("unknown {} \"{}\"{}", what, clipped(*given), hint(*given, choices, "expected one of")));
    return static_cast<int>(it - choices.begin());
  }

  // A cyclic control: its driven component and waveform; the path of the other components (its
  // `xx` ... `xz` tables as in mixed, a component without one held where the stage starts).
  control::CyclicLoading read_cyclic(Table& c, control::StressPath& path) {
    control::CyclicLoading cyc;
    cyc.component = choice_index(c, "component", 0, "strain component");
    cyc.amplitude = c.required_number("amplitude");
    if (cyc.component < 3 && cyc.amplitude >= 0.5)
      c.fail("amplitude", fmt::format("expected a normal strain amplitude below 0.5, got {}", format_double(cyc.amplitude)));
    cyc.cycles = c.integer("cycles").value_or(0);
    if (!c.has("cycles")) c.fail_missing("cycles", "the number of full cycles, >= 1");
    if (c.has("strain_rate") && c.has("period"))
      c.fail(c.line("strain_rate") >= c.line("period") ? "strain_rate" : "period", "give strain_rate or period, not both");
    if (const auto period = c.number("period"))
      cyc.strain_rate = 4.0 * cyc.amplitude / *period;
    else if (const auto rate = c.number("strain_rate"))
      cyc.strain_rate = *rate;
    else
      c.fail_missing("strain_rate", "give strain_rate or period");
    cyc.constant_mean = choice_index(c, "hold", 0, "hold") == 1;
    if (cyc.constant_mean && cyc.shear())
      c.fail("hold", fmt::format("hold = \"mean\" needs a normal component (xx, yy, zz); {} is a shear strain: its normal "
                                 "stresses are held",
                                 strain_components[cyc.component]));
    cyc.rows_per_cycle = c.integer("rows_per_cycle").value_or(cyc.rows_per_cycle);
    if (cyc.constant_mean) {
      path.kind = control::StressPath::Kind::constant_mean;
      path.driven = cyc.component;
      path.mean_stress = c.number_or("mean_stress", 0.0);  // 0: p at the stage's start
    } else {
      path.kind = control::StressPath::Kind::mixed;
      path.mean_stress = 0.0;
      for (int k = 0; k < 3; ++k) cyc.hold_start[k] = k != cyc.component;  // unless the case gives a stress below
      if (c.has("mean_stress"))
        c.fail("mean_stress", "a cyclic control holds p only with hold = \"mean\"; with the default hold = \"lateral\" the "
                              "other normal stresses keep their values (give them as yy = { stress = ... } to set them)");
    }
    return cyc;
  }

  control::StressPath read_control(Table& c, std::optional<control::CyclicLoading>& cyclic) {
    control::StressPath path;
    const std::string kind = read_kind(c);
    if (kind == "cyclic") {
      cyclic = read_cyclic(c, path);
    } else if (kind == "mixed") {
      path.kind = control::StressPath::Kind::mixed;
      path.mean_stress = c.number_or("mean_stress", 0.0);  // a reference only
    } else {
      path.kind = kind == "isotropic" ? control::StressPath::Kind::isotropic : control::StressPath::Kind::lode_shear;
      path.mean_stress = c.required_number("mean_stress");
    }
    if (path.kind == control::StressPath::Kind::lode_shear) {
      path.lode = c.required_number("lode");
      path.axial_strain_rate = c.required_number("axial_strain_rate");
      if (path.axial_strain_rate == 0.0) c.fail("axial_strain_rate", "expected a non-zero rate, got 0");
    }
    path.max_strain_rate = c.number_or("max_strain_rate", path.max_strain_rate);
    path.relaxation_steps = c.number_or("relaxation_steps", path.relaxation_steps);
    path.stress_tolerance = c.number_or("stress_tolerance", path.stress_tolerance);
    if (path.kind == control::StressPath::Kind::mixed || cyclic)
      for (std::size_t k = 0; k < strain_components.size(); ++k) {
        const std::string_view name = strain_components[k];
        const toml::node* n = c.get(name);
        if (n == nullptr) continue;  // StressPath's default: strain rate 0 (normal), stress 0 (shear)
        if (cyclic && static_cast<int>(k) == cyclic->component)
          c.fail(name, fmt::format("{} is the cyclic component, driven between -amplitude and +amplitude: it cannot also "
                                   "follow a stress or a rate of its own",
                                   name));
        if (cyclic && cyclic->constant_mean && k < 3)
          c.fail(name, fmt::format("with hold = \"mean\" the normal components other than the cyclic one are servoed to keep "
                                   "p: {} cannot follow a stress or a rate of its own",
                                   name));
        const auto* table = n->as_table();
        if (table == nullptr)
          c.fail(name, fmt::format("expected a table such as {{ stress = \"5kgf/cm2\" }} or {{ strain_rate = 0 }}, got {}",
                                   describe(*n)));
        Table component(cx_, *table, c.key_path(name), c.declared(name, KeyKind::table).section);
        if (component.has("stress") && component.has("strain_rate"))
          component.fail(component.line("stress") >= component.line("strain_rate") ? "stress" : "strain_rate",
                         "give stress or strain_rate, not both");
        control::ComponentTarget& target = path.components[k];
        if (cyclic) cyclic->hold_start[k] = false;
        if (const auto stress = component.number("stress")) {
          target = {control::ComponentTarget::stress, *stress};
        } else if (const auto rate = component.number("strain_rate")) {
          target = {control::ComponentTarget::strain_rate, *rate};
        } else {
          component.fail_missing("stress", "give stress or strain_rate");
        }
        component.finish();
      }
    c.finish();
    return path;
  }

  void read_wall_velocities(Table& walls, engine::StageSetup& stage) {
    std::vector<std::string> names;
    for (const auto& w : s_.walls) names.push_back(w.name);
    for (auto&& [k, v] : walls.raw()) {
      const std::string_view name = k.str();
      walls.get(name);
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end()) {
        const std::string known = names.empty() ? std::string("; there are no walls")
                                                : hint(name, names, "walls");
        cx_.fail(line_at(k.source()) != 0 ? line_at(k.source()) : line_of(v),
                 fmt::format("key '{}': unknown wall \"{}\"{}", clipped(walls.key_path(name)), clipped(name), known));
      }
      const Vec3 velocity = vector_of(cx_, v, walls.key_path(name), unit_of(Quantity::velocity), any_value);
      stage.wall_velocities.emplace_back(static_cast<std::size_t>(it - names.begin()), velocity);
    }
    walls.finish();
  }

  void read_output() {
    std::optional<Table> output = root_.table("output");
    if (!output) return;
    engine::OutputSetup& o = s_.output;
    o.interval = output->integer("interval").value_or(o.interval);
    o.vtk_interval = output->integer("vtk_interval").value_or(o.vtk_interval);
    o.checkpoint_interval = output->integer("checkpoint_interval").value_or(o.checkpoint_interval);
    o.vtk = output->boolean("vtk").value_or(o.vtk);
    o.progress = output->boolean("progress").value_or(o.progress);
    output->finish();
  }

  // Explicit particles may not overlap each other or a wall, unless the case allows it.
  void check_particles() const {
    if (packing_line_ != 0) return;  // generated; touching and overlapping by design
    const auto& ps = s_.particles;
    if (ps.empty()) cx_.fail(1, "no particles: add [[particle]] entries or a [packing] table");
    if (s_.integration.allow_initial_overlap) return;
    const char* allow = "set integration.allow_initial_overlap = true to allow it";
    for (std::size_t i = 0; i < ps.size(); ++i)
      for (const engine::WallSetup& w : s_.walls) {
        const double distance = dot(ps[i].position - w.point, w.normal);
        if (distance < wall_reach(w, ps[i].radius) * (1.0 - touch_tolerance))
          cx_.fail(position_lines_[i],
                   fmt::format("particle[{}] overlaps or lies behind wall '{}': its centre is {:.6g} m from the plane, "
                               "less than its radius {:.6g} m{} ({})",
                               i, w.name, distance, ps[i].radius,
                               w.glued_radius > 0.0 ? fmt::format(" plus the glued layer's {:.6g} m", 2.0 * w.glued_radius) : "",
                               allow));
      }
    const Images images(s_.cell);
    const auto overlap = [&](std::size_t i, std::size_t j) {
      const Vec3 d = images.shortest(ps[j].position - ps[i].position);
      const double contact = (ps[i].radius + ps[j].radius) * (1.0 - touch_tolerance);
      return dot(d, d) < contact * contact;
    };
    // The first overlapping pair in (j, then i) order, as the all-pairs loop would find it, but
    // through bins one largest diameter wide: O(N), where that loop took minutes at 10^5 particles.
    ParticleBins bins(s_.cell, ps);
    for (std::size_t j = 0; j < ps.size(); ++j) {
      std::size_t first = j;
      bins.for_neighbours(j, [&](std::size_t i) {
        if (i < first && overlap(i, j)) first = i;
      });
      if (first < j) {
        const Vec3 d = images.shortest(ps[j].position - ps[first].position);
        cx_.fail(position_lines_[j], fmt::format("particle[{}] and particle[{}] overlap: their centres are {:.6g} m apart, less "
                                                 "than the sum of their radii {:.6g} m ({})",
                                                 first, j, norm(d), ps[first].radius + ps[j].radius, allow));
      }
      bins.add(j);
    }
  }

  // How close to a wall's plane a sphere's centre may come: its radius, and a rough wall's glued
  // layer, a glued diameter thick.
  static double wall_reach(const engine::WallSetup& w, double radius) { return radius + 2.0 * w.glued_radius; }

  // A wall inside the gas at the start: a sphere's centre closer to the plane than its radius (and
  // the glued layer's thickness), on either side.
  void check_gas_clear_of_walls() const {
    if (!gas_) return;
    for (std::size_t k = 0; k < s_.walls.size(); ++k) {
      const engine::WallSetup& w = s_.walls[k];
      for (std::size_t i = 0; i < s_.particles.size(); ++i) {
        const engine::ParticleSetup& p = s_.particles[i];
        const double distance = dot(p.position - w.point, w.normal), reach = wall_reach(w, p.radius);
        if (distance < reach)
          cx_.fail(wall_lines_[k],
                   fmt::format("key 'wall[{}].point': wall '{}' cuts into the gas: sphere {}'s centre is {:.6g} m from its "
                               "plane, less than {:.6g} m (its radius{}); the gas keeps a radius from every face of the box "
                               "that is not periodic: put the wall on the face{}",
                               k, w.name, i, distance, reach, w.glued_radius > 0.0 ? " and the glued layer" : "",
                               w.glued_radius > 0.0 ? fmt::format(", moved out by the glued layer's {:.6g} m", 2.0 * w.glued_radius)
                                                    : ""));
      }
    }
  }

  // What follows from the particles once they exist: a critical time step that double precision
  // can step; a skin of at most 10 diameters (a wider one lists nearly every pair: memory and
  // time as N^2); a given time step far above the critical estimate makes the leapfrog unstable,
  // refused unless the case says it knows.
  void check_derived() {
    const engine::IntegrationSetup& i = s_.integration;
    if (s_.particles.empty()) return;
    const double critical = engine::critical_time_step(s_);
    if (!std::isnormal(critical) || critical >= 1e300)
      cx_.fail(packing_line_ != 0 ? packing_line_ : position_lines_.front(),
               fmt::format("the critical time step estimate comes out as {:.4g} s: the particles' masses or their "
                           "materials' moduli are beyond what double precision can step",
                           critical));
    double largest = 0.0;
    for (const auto& p : s_.particles) largest = std::max(largest, 2.0 * p.radius);
    if (i.skin > max_skin_diameters * largest)
      cx_.fail_key(skin_line_, "integration.skin",
                   fmt::format("expected a skin of at most {} x the largest diameter ({:.4g} m): a wider one lists nearly "
                               "every pair, got {:.4g} m",
                               max_skin_diameters, max_skin_diameters * largest, i.skin));
    if (i.time_step <= 0.0 || i.allow_unstable_time_step) return;
    if (i.time_step > engine::unstable_time_step_factor * critical)
      cx_.fail_key(time_step_line_, "integration.time_step",
                   fmt::format("{} s is {:.3g} x the critical estimate {:.4g} s (more than {} x: the integration would be "
                               "unstable); use time_step_fraction, a smaller time_step, or set "
                               "integration.allow_unstable_time_step = true",
                               format_double(i.time_step), i.time_step / critical, critical, engine::unstable_time_step_factor));
  }

  // The packing's particles and cell, once every key has been checked.
  void generate(const packing::PackingProgress& progress) {
    const Mat3 gradient = s_.cell.velocity_gradient;  // from [cell], if any
    if (fcc_) {
      s_.particles = packing::fcc_particles(*fcc_);
      s_.cell = packing::fcc_cell(*fcc_);
    } else if (random_) {
      packing::RandomPacking pk;
      try {
        pk = packing::random_packing(*random_, progress);
      } catch (const engine::Interrupted&) {
        throw;
      } catch (const std::exception& e) {
        cx_.fail(packing_line_, fmt::format("key 'packing': the random packing failed: {}", e.what()));
      }
      for (engine::ParticleSetup& p : pk.particles) p.material = random_material_;
      s_.particles = std::move(pk.particles);
      s_.cell = pk.cell;
    } else if (gas_) {
      try {
        s_.particles = packing::gas_packing(*gas_);
      } catch (const std::exception& e) {
        cx_.fail(packing_line_, fmt::format("key 'packing': the gas could not be placed: {}", e.what()));
      }
      for (engine::ParticleSetup& p : s_.particles) p.material = random_material_;
      return;
    } else {
      return;
    }
    s_.cell.velocity_gradient = gradient;
  }

  const Context& cx_;
  Table root_;
  std::string default_name_;
  engine::Setup s_;
  std::vector<Line> position_lines_;
  Line packing_line_ = 0;  // the [packing] table's line; 0 without one
  bool packing_fills_cell_ = true;  // false for a saved state without a periodic cell
  std::shared_ptr<const engine::StartState> start_;  // a file packing's saved state
  Line start_line_ = 0;
  double reading_seconds_ = 0.0;  // s spent reading the saved state
  Line time_step_line_ = 0, skin_line_ = 0;
  std::optional<packing::FccLattice> fcc_;
  std::optional<packing::RandomPackingSpec> random_;
  std::optional<packing::GasSpec> gas_;
  std::uint32_t random_material_ = 0;  // a random packing's or a gas's
  std::vector<Line> wall_lines_;       // each wall's `point`
};

}  // namespace

engine::Setup read_case_text(std::string_view text, const std::string& source_name, bool generate_packings,
                             const packing::PackingProgress& progress) {
  return read_case_text(text, source_name, CaseOverrides{}, generate_packings, progress);
}

engine::Setup read_case_text(std::string_view text, const std::string& source_name, const CaseOverrides& overrides,
                             bool generate_packings, const packing::PackingProgress& progress) {
  const Context cx(source_name, overrides);
  toml::table doc = parse_case_text(text, source_name);
  apply_overrides(doc, overrides);
  check_keys(cx, doc);
  Reader reader(cx, doc, std::filesystem::path(source_name).stem().string());
  engine::Setup setup = reader.read(generate_packings, progress);
  setup.warnings = cx.take_warnings();
  return setup;
}

toml::table parse_case_text(std::string_view text, const std::string& source_name) {
  const Context cx(source_name);
  try {
    return toml::parse(text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    cx.fail(e.source().begin.line, fmt::format("syntax error: {}", e.description()));
  }
}

engine::Setup read_case_document(const toml::table& doc, const CaseSource& source, bool generate_packings,
                                 const packing::PackingProgress& progress) {
  const Context cx(source);
  check_keys(cx, doc);
  Reader reader(cx, doc, source.default_name);
  engine::Setup setup = reader.read(generate_packings, progress);
  setup.warnings = cx.take_warnings();
  return setup;
}

engine::Setup read_case_file(const std::filesystem::path& file, const packing::PackingProgress& progress) {
  return read_case_file(file, CaseOverrides{}, true, progress);
}

std::string read_case_file_text(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  std::ifstream in;
  if (std::filesystem::is_regular_file(file, ec)) in.open(file, std::ios::binary);
  if (!in.is_open() || !in) throw CaseError(one_line(fmt::format("{}: cannot read the case file", name)));
  if (const std::uintmax_t size = std::filesystem::file_size(file, ec); !ec && size > max_case_file_bytes)
    throw CaseError(one_line(fmt::format("{}: the case file holds {} bytes, more than the {} read (list particles through "
                                         "a [packing], or fewer)",
                                         name, size, max_case_file_bytes)));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw CaseError(one_line(fmt::format("{}: cannot read the case file", name)));
  return text.str();
}

engine::Setup read_case_file(const std::filesystem::path& file, const CaseOverrides& overrides, bool generate_packings,
                             const packing::PackingProgress& progress) {
  return read_case_text(read_case_file_text(file), file.string(), overrides, generate_packings, progress);
}

}  // namespace granite::io
