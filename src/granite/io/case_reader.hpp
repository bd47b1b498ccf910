#pragma once
// The case-file reader's shared pieces (case_file.hpp says what the reader does): the words of its
// messages, the Context that names the file and the line, the Table that reads a section through
// its schema (case_schema.hpp: each value's unit and bounds, the unknown-key check), and the
// Reader. The Reader's member functions are defined by section: case_file.cpp (the order of
// reading; name, materials, law, integration, output), case_reader_packing.cpp (a [packing]:
// lattice, random packing, gas, saved state), case_reader_geometry.cpp (cell, walls, listed
// particles and the checks across them), case_reader_stages.cpp (stages, their controls and
// servos). Internal to the reader: only those files include it.
#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <numbers>
#include <optional>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "granite/control/stress_path.hpp"
#include "granite/core/clip.hpp"
#include "granite/core/vec3.hpp"
#include "granite/engine/law_registry.hpp"
#include "granite/engine/setup.hpp"
#include "granite/engine/start_state.hpp"
#include "granite/io/case_document.hpp"
#include "granite/io/case_file.hpp"
#include "granite/io/case_overrides.hpp"
#include "granite/io/case_schema.hpp"
#include "granite/io/units.hpp"
#include "granite/packing/fcc.hpp"
#include "granite/packing/random.hpp"

namespace granite::io::case_reader {

using Line = std::uint32_t;
using Keys = std::span<const std::string_view>;

inline constexpr double pi = std::numbers::pi;

// The keys of [law.rolling] and [law.twisting] (contact/rolling_resistance.hpp).
std::vector<std::string_view> resistance_keys();
inline constexpr std::array<std::string_view, 2> resistance_tables{"rolling", "twisting"};

// The [law] table's keys: "name", the resistance's tables and every registered law's parameters
// (law_registry.hpp).
std::vector<std::string_view> law_keys();

// ---------------------------------------------------------------------------------------------
// Words for messages.

std::size_t edit_distance(std::string_view a, std::string_view b);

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
std::string one_line(std::string_view text);

std::string format_double(double x);

// What a node is, for "got ...".
std::string describe(const toml::node& n);

// A value set by an override (case_overrides.hpp) is at first_override_line + the override's index:
// past every line of a case file, so it counts as given after the file, and messages name the
// override instead of a line.
inline constexpr Line first_override_line = 0xF0000000u;
Line line_at(const toml::source_region& source);
Line line_of(const toml::node& n);

// Where a name ends up: a label in messages and summaries, a CSV field (stage names in
// history.csv), or a directory name (the case's, results/<name>).
enum class NameUse { label, csv_field, directory };
inline constexpr std::size_t max_name_length = 128;

// What is wrong with a name for its use ("" when nothing): no control characters anywhere; no
// ',' or '"' in a CSV field; no separators, and not "." or "..", in a directory name (which
// would put the outputs, and what --force replaces, somewhere else).
std::string name_problem(std::string_view name, NameUse use);

// ---------------------------------------------------------------------------------------------
// Units and bounds.

std::string expectation(const Unit& u);

// The widest Verlet skin, in largest diameters.
inline constexpr double max_skin_diameters = 10.0;
// A strain target's largest magnitude (a shear strain of 100 is far past any element test).
inline constexpr double max_strain = 100.0;
// Bounds on the tables a case may list, so that no case can ask for unbounded time or memory.
inline constexpr std::size_t max_materials = 256, max_walls = engine::max_walls, max_listed_particles = 1'000'000,
                             max_stages = 10'000;
// Largest case file read (a listed particle takes about 100 bytes).
inline constexpr std::uintmax_t max_case_file_bytes = 256ull << 20;
// Largest sphere count a generator may be asked for (a guard against a typo's allocation).
inline constexpr std::int64_t max_generated = 100'000'000;
// How far the fractions of a size distribution may sum away from 1.
inline constexpr double fraction_sum_tolerance = 1e-9;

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
    if (line >= first_override_line && line - first_override_line < overrides_.size())
      return overrides_[line - first_override_line];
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

// ---------------------------------------------------------------------------------------------
// Values from nodes.

double value_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u, const Range& bounds);

Vec3 vector_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u, const Range& bounds);

// A 3x3 array of arrays, row by row: m[i][j] = node[i][j].
Mat3 matrix_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u);

// A non-empty array of values.
std::vector<double> list_of(const Context& cx, const toml::node& n, const std::string& path, const Unit& u, const Range& bounds);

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
  std::string key_path(std::string_view key) const { return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key); }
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
    if (const std::string why = name_problem(*s, use); !why.empty())
      fail(key, fmt::format("{}, got {}", why, describe(*get(key))));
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
      if (t == nullptr) cx_->fail_key(line_of(element), element_path, fmt::format("expected a table, got {}", describe(element)));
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

void check_keys(const Context& cx, const toml::table& root);

// ---------------------------------------------------------------------------------------------
// The reader.

class Reader {
 public:
  Reader(const Context& cx, const toml::table& doc, std::string default_name)
      : cx_(cx), root_(cx, doc, "", &schema::root), default_name_(std::move(default_name)) {}
  engine::Setup read(bool generate_packings, const packing::PackingProgress& progress);

 private:
  // case_file.cpp: name, materials, law, integration, output.
  void read_name();
  void read_materials();
  // The index of the material named by key, the first material when it is absent.
  std::uint32_t material_of(Table& t);
  // The [law] table, read from the chosen law's schema (contact/law_schema.hpp).
  void read_law();
  // A parameter of a schema (contact/law_schema.hpp) into v; false when the table does not give it.
  static bool read_parameter(Table& t, const contact::ParameterInfo& p, contact::ParameterValue& v);
  // [law.rolling] or [law.twisting] (contact/rolling_resistance.hpp): off when absent.
  contact::ResistanceParameters read_resistance(Table& law, std::string_view key);
  // Two numbers of which exactly one is given (the linear law's tangential_stiffness and kt_over_kn).
  void check_alternatives(const Table& law, const engine::LawEntry& entry, const contact::ParameterInfo& p) const;
  // A key of another law: the first in the file, with the laws it applies to.
  void reject_other_laws_keys(const Table& law, const engine::LawEntry& entry) const;
  // The kind of a section that has kinds (a packing, a control), and no key of another kind: the
  // first such key in the file is reported, with the kinds that read it.
  std::string read_kind(Table& t) const;
  // Two parts of the case that exclude each other: reported at the later one, naming both.
  [[noreturn]] void fail_together(Line a_line, std::string_view a, Line b_line, std::string_view b, std::string_view why) const;
  void read_integration();
  void read_output();

  // case_reader_packing.cpp: the [packing].
  void read_packing();
  // A saved run's state, read whole here (a file read, no engine run): the particles and the cell
  // are known to every later check. What must agree with the rest of the case is checked once the
  // rest is read (check_start).
  void read_saved_state(Table& t);
  // The saved state and the case: materials for every particle, and for the contacts to carry
  // over, the saved run's law and walls.
  void check_start() const;
  // A generator asked for more spheres than this machine's memory holds fails here, at its key,
  // rather than in an allocation halfway through.
  static void check_memory(Table& t, std::string_view key, std::int64_t spheres, std::string_view what);
  void read_fcc(Table& t);
  void read_random(Table& t);
  // The number, sizes and seed of a random packing or a gas.
  void read_drawn(Table& t, std::size_t& spheres, packing::SizeDistribution& d, std::uint64_t& seed);
  void read_gas(Table& t);
  // The packing's particles and cell, once every key has been checked.
  void generate(const packing::PackingProgress& progress);

  // case_reader_geometry.cpp: cell, walls, listed particles.
  void read_cell();
  bool fully_periodic() const { return s_.cell.periodic && s_.cell.axes[0] && s_.cell.axes[1] && s_.cell.axes[2]; }
  std::string periodic_axes() const { return s_.cell.periodic ? engine::axis_letters(s_.cell.axes) : std::string(); }
  // A cell periodic along some axes only: L may not stretch or shear a direction the walls bound.
  void check_gradient(Table& t, std::string_view key, const Mat3& L) const;
  void read_walls();
  // What bounds each axis, from the cell and the walls (engine/domain.hpp).
  engine::DomainBounds bounds() const;
  void read_particles();
  // Explicit particles may not overlap each other or a wall, unless the case allows it.
  void check_particles() const;
  // How close to a wall's plane a sphere's centre may come: its radius, and a rough wall's glued
  // layer, a glued diameter thick.
  static double wall_reach(const engine::WallSetup& w, double radius) { return radius + 2.0 * w.glued_radius; }
  // A wall inside the gas at the start: a sphere's centre closer to the plane than its radius (and
  // the glued layer's thickness), on either side.
  void check_gas_clear_of_walls() const;
  // What follows from the particles once they exist: a critical time step that double precision
  // can step; a skin of at most 10 diameters (a wider one lists nearly every pair: memory and
  // time as N^2); a given time step far above the critical estimate makes the leapfrog unstable,
  // refused unless the case says it knows.
  void check_derived();

  // case_reader_stages.cpp: the stages.
  void read_stages();
  // Whether a strain component is measured: the cell's along periodic axes, the walls' gap across a
  // walled one.
  bool strain_measured(int component) const;
  engine::WallServoSetup read_wall_servo(Table& servo);
  // The servo sets a servoed wall's velocity along its normal: the stage's wall_velocity may only
  // give the rest (a shearing wall's).
  void check_servoed_velocities(Table& t, const engine::StageSetup& stage) const;
  // A stress target to reach: the named paths' stresses, or a mixed control's normal stress (its
  // shear components are held at zero stress throughout unless given a rate).
  static bool servos_normal_stress(const control::StressPath& path);
  // A choice key's index among its declared choices, `fallback` when absent.
  static int choice_index(Table& t, std::string_view key, int fallback, std::string_view what);
  // A cyclic control: its driven component and waveform; the path of the other components (its
  // `xx` ... `xz` tables as in mixed, a component without one held where the stage starts).
  control::CyclicLoading read_cyclic(Table& c, control::StressPath& path);
  control::StressPath read_control(Table& c, std::optional<control::CyclicLoading>& cyclic);
  void read_wall_velocities(Table& walls, engine::StageSetup& stage);

  const Context& cx_;
  Table root_;
  std::string default_name_;
  engine::Setup s_;
  std::vector<Line> position_lines_;
  Line packing_line_ = 0;                            // the [packing] table's line; 0 without one
  bool packing_fills_cell_ = true;                   // false for a saved state without a periodic cell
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

}  // namespace granite::io::case_reader
