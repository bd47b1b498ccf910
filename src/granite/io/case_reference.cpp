#include "granite/io/case_reference.hpp"

#include <fmt/format.h>

#include <string_view>

#include "granite/io/case_schema.hpp"
#include "granite/io/law_reference.hpp"
#include "granite/io/units.hpp"

namespace granite::io {

namespace {

std::string kind_text(const KeySchema& k) {
  switch (k.kind) {
    case KeyKind::number:
      return k.quantity == Quantity::dimensionless ? "number" : std::string(quantity_name(k.quantity));
    case KeyKind::vector:
      return fmt::format("vector of {}", unit_of(k.quantity).many);
    case KeyKind::matrix:
      return fmt::format("3x3 of {}", unit_of(k.quantity).many);
    case KeyKind::list:
      return fmt::format("array of {}", unit_of(k.quantity).many);
    case KeyKind::integer:
      return "integer";
    case KeyKind::integers:
      return "array of 3 integers";
    case KeyKind::boolean:
      return "boolean";
    case KeyKind::string:
      return "string";
    case KeyKind::table:
      return "table";
    case KeyKind::tables:
      return "array of tables";
  }
  return "";
}

// The bounds as the tables write them: "(0, 1]" (a Range says "in (0, 1]" in messages), each value's
// for an array.
std::string range_text(const KeySchema& k) {
  if (!k.bounds.empty()) return std::string(k.bounds);
  if (!k.choices.empty()) return fmt::format("`{}`", fmt::join(k.choices, "`, `"));
  std::string_view text = k.range.text;
  if (text.starts_with("in ")) text.remove_prefix(3);
  if (text.empty()) return "";
  const bool each = k.kind == KeyKind::vector || k.kind == KeyKind::list || k.kind == KeyKind::integers;
  return fmt::format("{}{}", text, each ? " each" : "");
}

// A table of the keys `keep` selects; a Kinds column for a section whose kinds share a table.
template <class Keep>
std::string key_table(const SectionSchema& s, Keep keep) {
  const bool kinds_column = !s.kinds.empty() && !s.table_per_kind;
  std::string t = kinds_column ? "| Key | Kind | Default | Range | Kinds | Notes |\n|---|---|---|---|---|---|\n"
                               : "| Key | Kind | Default | Range | Notes |\n|---|---|---|---|---|\n";
  std::string keys, previous;
  const auto flush = [&] {
    if (!keys.empty()) t += fmt::format("| {} {}", keys, previous);
  };
  for (const KeySchema& k : s.keys) {
    if (!keep(k)) continue;
    std::string rest = fmt::format("| {} | {} | {} |", kind_text(k), k.fallback, range_text(k));
    if (kinds_column) rest += fmt::format(" {} |", k.kinds.empty() ? std::string("all") : fmt::format("{}", fmt::join(k.kinds, ", ")));
    rest += fmt::format(" {} |\n", k.doc);
    // Keys alike but for their names share a row (a control's six components).
    if (rest == previous) {
      keys += fmt::format(" `{}`", k.key);
      continue;
    }
    flush();
    keys = fmt::format("`{}`", k.key);
    previous = rest;
  }
  flush();
  return t;
}

void add_section(std::vector<ReferenceTable>& out, const SectionSchema& s) {
  const std::string_view id = s.name.empty() ? "top-level" : s.name;
  if (!s.table_per_kind) {
    out.push_back({std::string(id), key_table(s, [](const KeySchema&) { return true; })});
    return;
  }
  out.push_back({std::string(id), key_table(s, [](const KeySchema& k) { return k.kinds.empty(); })});
  for (std::string_view kind : s.kinds)
    out.push_back({fmt::format("{}.{}", id, kind),
                   key_table(s, [&](const KeySchema& k) { return !k.kinds.empty() && SectionSchema::reads(k, kind); })});
}

}  // namespace

std::string ReferenceTable::begin_marker() const { return fmt::format("<!-- keys:{}:begin -->", id); }
std::string ReferenceTable::end_marker() const { return fmt::format("<!-- keys:{}:end -->", id); }

std::vector<ReferenceTable> case_reference_tables(const std::vector<const engine::LawEntry*>& laws) {
  std::vector<ReferenceTable> out;
  add_section(out, schema::root);
  add_section(out, schema::material);
  out.push_back({"law", law_reference_table(laws)});
  out.push_back({"law-resistance", resistance_reference_table()});
  add_section(out, schema::particle);
  add_section(out, schema::packing);
  add_section(out, schema::wall);
  add_section(out, schema::cell);
  add_section(out, schema::integration);
  add_section(out, schema::stage);
  add_section(out, schema::strain);
  add_section(out, schema::control);
  add_section(out, schema::control_component);
  add_section(out, schema::wall_servo);
  add_section(out, schema::output);
  return out;
}

std::string case_reference(const std::vector<const engine::LawEntry*>& laws) {
  std::string out;
  for (const ReferenceTable& t : case_reference_tables(laws))
    out += fmt::format("{}{}\n{}{}\n", out.empty() ? "" : "\n", t.begin_marker(), t.markdown, t.end_marker());
  return out;
}

}  // namespace granite::io
