#pragma once
// The case file's keys, declared once per section: what each key holds (its quantity and bounds),
// its default as users see it, which kinds of its section read it (packing and control kinds), and
// one line of documentation. The case reader (case_reader.hpp) takes from here its unknown-key
// check, its other-kind check, and the unit and bounds of every value it reads; the reference
// tables of docs/case-file.md are printed from here (case_reference.hpp; a test compares). The
// [law] section is the laws' own schemas (contact/law_schema.hpp).
#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "granite/core/quantity.hpp"

namespace granite::io {

// What a key holds.
enum class KeyKind : std::uint8_t {
  number,    // a value of its quantity
  vector,    // an array of 3 values
  matrix,    // 3 rows of 3 values
  list,      // a non-empty array of values
  integer,   // a TOML integer
  integers,  // an array of 3 integers
  boolean,
  string,
  table,
  tables,  // an array of tables
};

struct SectionSchema;

struct KeySchema {
  std::string_view key;
  KeyKind kind = KeyKind::number;
  Quantity quantity = Quantity::dimensionless;  // number, vector, matrix, list: what each value measures
  Range range;                                  // number, vector, list, integer(s): each value's bounds
  std::string_view fallback;                    // the default as users read it: "required", "0", "—"
  std::span<const std::string_view> kinds;      // the section's kinds that read it; empty: every kind
  std::string_view doc;
  std::span<const std::string_view> choices;  // a string that names one of these
  // The reference's range where the reader checks more than `range` (against other keys, a name's
  // characters); empty: from range or choices.
  std::string_view bounds;
  const SectionSchema* section = nullptr;  // table(s): their keys; null where the reader checks them (law, wall names)
};

struct SectionSchema {
  std::string_view name;  // "material", "stage.control"; "" at the top level
  std::string_view what;  // "packing", "control": what its kinds are kinds of; "" without kinds
  std::span<const std::string_view> kinds;
  std::span<const KeySchema> keys;
  bool table_per_kind = false;  // the reference gives each kind's keys a table of their own

  const KeySchema* find(std::string_view key) const;
  // Throws std::logic_error: a reader asking for a key its section does not declare is a bug.
  const KeySchema& at(std::string_view key) const;
  std::vector<std::string_view> names() const;
  static bool reads(const KeySchema& k, std::string_view kind);
};

inline constexpr std::array<std::string_view, 6> strain_components{"xx", "yy", "zz", "xy", "yz", "xz"};

namespace schema {
extern const SectionSchema root, material, particle, packing, wall, cell, integration, stage, strain, control, control_component,
    wall_servo, output;
}  // namespace schema

// How a number of a quantity is read: through parse_quantity, or as an angle whose bare numbers are
// degrees; and how messages name it.
struct Unit {
  enum Mode { normal, degrees };
  Quantity quantity;
  Mode mode;
  std::string_view one;   // "a length"
  std::string_view many;  // "lengths"
  std::string_view si;    // "m"; empty for dimensionless
};

// Throws std::logic_error for a quantity no key is read in (force, mass, energy).
const Unit& unit_of(Quantity q);

}  // namespace granite::io
