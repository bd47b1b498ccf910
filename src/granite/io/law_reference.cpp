#include "granite/io/law_reference.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <string_view>
#include <vector>

#include "granite/engine/law_registry.hpp"
#include "granite/io/units.hpp"

namespace granite::io {

namespace {

std::string quoted_choices(const contact::ParameterInfo& p) {
  return fmt::format("`{}`", fmt::join(p.choices, "`, `"));
}

std::string kind_of(const contact::ParameterInfo& p) {
  switch (p.kind) {
    case contact::ParameterKind::number:
      return p.quantity == Quantity::dimensionless ? "number" : std::string(quantity_name(p.quantity));
    case contact::ParameterKind::flag:
      return "boolean";
    case contact::ParameterKind::choice:
      return "string";
  }
  return "";
}

std::string default_of(const engine::LawEntry& law, std::size_t index) {
  const contact::ParameterInfo& p = law.parameters[index];
  if (p.required) return "required";
  if (!p.alternative.empty()) return "—";
  const contact::ParameterValue v = law.get(law.defaults(), index);
  switch (p.kind) {
    case contact::ParameterKind::number:
      return v.number == 0.0 && !p.range.contains(0.0) ? "— (unset)" : fmt::format("{}", v.number);
    case contact::ParameterKind::flag:
      return v.flag ? "true" : "false";
    case contact::ParameterKind::choice:
      return fmt::format("`{}`", p.choices[v.choice]);
  }
  return "";
}

struct Row {
  std::string key, kind, fallback, range;
  std::vector<std::string> laws, docs;
};

}  // namespace

std::string law_reference_table(const std::vector<const engine::LawEntry*>& laws) {
  std::vector<Row> rows;
  std::vector<std::string> names;
  for (const engine::LawEntry* law : laws) names.push_back(fmt::format("`{}`", law->name));
  rows.push_back({"name", "string", "required", fmt::format("{}", fmt::join(names, ", ")), {"all"}, {"the contact law"}});
  for (const engine::LawEntry* law : laws)
    for (std::size_t i = 0; i < law->parameters.size(); ++i) {
      const contact::ParameterInfo& p = law->parameters[i];
      auto row = std::find_if(rows.begin(), rows.end(), [&](const Row& r) { return r.key == p.key; });
      if (row == rows.end()) {
        const std::string range = p.kind == contact::ParameterKind::choice ? quoted_choices(p) : std::string(p.range.text);
        rows.push_back({std::string(p.key), kind_of(p), default_of(*law, i), range, {}, {}});
        row = rows.end() - 1;
      }
      row->laws.emplace_back(law->name);
      const std::string doc(p.doc);
      if (std::find(row->docs.begin(), row->docs.end(), doc) == row->docs.end()) row->docs.push_back(doc);
    }
  std::string t = "| Key | Kind | Default | Range | Laws | Meaning |\n|---|---|---|---|---|---|\n";
  for (Row& r : rows) {
    // One meaning per row; where laws read a key differently, each says its own.
    std::string meaning = r.docs.size() == 1 ? r.docs[0] : "";
    if (r.docs.size() > 1) {
      std::vector<std::string> per_law;
      for (const engine::LawEntry* law : laws)
        if (const std::size_t i = law->index_of(r.key); i != engine::LawEntry::npos)
          per_law.push_back(fmt::format("{}: {}", law->name, law->parameters[i].doc));
      meaning = fmt::format("{}", fmt::join(per_law, "; "));
    }
    const std::string readers = r.laws.size() == laws.size() ? "all" : fmt::format("{}", fmt::join(r.laws, ", "));
    t += fmt::format("| `{}` | {} | {} | {} | {} | {} |\n", r.key, r.kind, r.fallback, r.range, readers, meaning);
  }
  return t;
}

std::string resistance_reference_table() {
  std::string t = "| Key | Kind | Default | Range | Meaning |\n|---|---|---|---|---|\n";
  const contact::ResistanceParameters defaults;
  contact::for_each_parameter<contact::ResistanceSchema>([&](const auto& d) {
    const contact::ParameterInfo& p = d.info;
    std::string fallback;
    if (p.required) {
      fallback = "required";
    } else {
      const contact::ParameterValue v = contact::get_value(d, defaults);
      fallback = p.kind == contact::ParameterKind::choice ? fmt::format("`{}`", p.choices[v.choice])
                 : p.range.contains(v.number)            ? fmt::format("{}", v.number)
                                                         : std::string("the model's");
    }
    const std::string range = p.kind == contact::ParameterKind::choice ? quoted_choices(p) : std::string(p.range.text);
    t += fmt::format("| `{}` | {} | {} | {} | {} |\n", p.key, kind_of(p), fallback, range, p.doc);
  });
  return t;
}

}  // namespace granite::io
