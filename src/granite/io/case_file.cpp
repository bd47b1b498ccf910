// The case-file reader (case_file.hpp says what it does): its entry points, the order in which
// the Reader reads a case, and the sections name, materials, law, integration and output. The
// keys are declared in case_schema.cpp, which gives the reader its unknown-key and other-kind
// checks and each value's unit and bounds; the Reader (case_reader.hpp, its other sections in
// case_reader_*.cpp) holds what a declaration cannot say: the messages, and the checks that need
// more than one key (alternatives such as friction or friction_angle, the time step against the
// particles, strain targets against the loading, the initial-overlap check, a saved state against
// the case, the walls against the cell and the particles, a wall servo against the walls).
#include "granite/io/case_file.hpp"
#include "granite/io/case_reader.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "granite/core/clip.hpp"
#include "granite/engine/law_registry.hpp"
#include "granite/io/case_document.hpp"
#include "granite/io/case_overrides_toml.hpp"
#include "granite/io/checkpoint.hpp"

namespace granite::io::case_reader {

engine::Setup Reader::read(bool generate_packings, const packing::PackingProgress& progress) {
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

void Reader::read_name() {
  if (root_.has("name")) {
    s_.name = root_.name("name", NameUse::directory);
  } else {
    // The case file's stem, where it makes a good directory name.
    s_.name = default_name_.empty() || !name_problem(default_name_, NameUse::directory).empty() ? "case" : default_name_;
  }
}

void Reader::read_materials() {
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

std::uint32_t Reader::material_of(Table& t) {
  const std::optional<std::string> name = t.string("material");
  if (!name) return 0;
  for (std::size_t i = 0; i < s_.materials.size(); ++i)
    if (s_.materials[i].name == *name) return static_cast<std::uint32_t>(i);
  std::vector<std::string> names;
  for (const auto& m : s_.materials) names.push_back(m.name);
  t.fail("material", fmt::format("unknown material \"{}\"{}", clipped(*name), hint(*name, names, "materials")));
}

void Reader::read_law() {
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

bool Reader::read_parameter(Table& t, const contact::ParameterInfo& p, contact::ParameterValue& v) {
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

contact::ResistanceParameters Reader::read_resistance(Table& law, std::string_view key) {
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

void Reader::check_alternatives(const Table& law, const engine::LawEntry& entry, const contact::ParameterInfo& p) const {
  if (law.has(p.key) && law.has(p.alternative))
    law.fail(law.line(p.key) >= law.line(p.alternative) ? p.key : p.alternative,
             fmt::format("give {} or {}, not both", p.key, p.alternative));
  if (!law.has(p.key) && !law.has(p.alternative))
    law.fail_missing(p.key, fmt::format("the {} law needs {} or {}", entry.name, p.key, p.alternative));
}

void Reader::reject_other_laws_keys(const Table& law, const engine::LawEntry& entry) const {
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
  for (std::size_t i = 1; i < owners.size(); ++i) list += fmt::format("{}{}", i + 1 == owners.size() ? " and " : ", ", owners[i]);
  cx_.fail(law.line(misplaced), fmt::format("key '{}' applies to the {} law{} only; this case uses '{}'", law.key_path(misplaced),
                                            list, owners.size() > 1 ? "s" : "", entry.name));
}

std::string Reader::read_kind(Table& t) const {
  const SectionSchema& schema = t.schema();
  const std::optional<std::string> kind = t.string("kind");
  if (!kind) t.fail_missing("kind", fmt::format("one of {}", fmt::join(schema.kinds, ", ")));
  if (std::find(schema.kinds.begin(), schema.kinds.end(), *kind) == schema.kinds.end())
    t.fail("kind",
           fmt::format("unknown {} kind \"{}\"{}", schema.what, clipped(*kind), hint(*kind, schema.kinds, "expected one of")));
  const KeySchema* misplaced = nullptr;
  for (const KeySchema& k : schema.keys) {
    if (!t.has(k.key) || SectionSchema::reads(k, *kind)) continue;
    if (misplaced == nullptr || t.line(k.key) < t.line(misplaced->key)) misplaced = &k;
  }
  if (misplaced != nullptr) {
    // "the fcc packing", "the random and gas packings", "the fcc, random and gas packings".
    const std::span<const std::string_view> kinds = misplaced->kinds;
    const std::string named = kinds.size() < 3
                                  ? fmt::format("{}", fmt::join(kinds, " and "))
                                  : fmt::format("{} and {}", fmt::join(kinds.first(kinds.size() - 1), ", "), kinds.back());
    cx_.fail(t.line(misplaced->key),
             fmt::format("key '{}' applies to the {} {}{} only; this {} is '{}'", t.key_path(misplaced->key), named, schema.what,
                         kinds.size() > 1 ? "s" : "", schema.what, *kind));
  }
  return *kind;
}

void Reader::fail_together(Line a_line, std::string_view a, Line b_line, std::string_view b, std::string_view why) const {
  if (a_line > b_line) {
    std::swap(a_line, b_line);
    std::swap(a, b);
  }
  cx_.fail(b_line, fmt::format("{} ({}) and {} ({}) cannot be used together: {}", a, cx_.at(a_line), b, cx_.at(b_line), why));
}

void Reader::read_integration() {
  std::optional<Table> integration = root_.table("integration");
  if (!integration) return;
  engine::IntegrationSetup& i = s_.integration;
  i.time_step = integration->number_or("time_step", i.time_step);
  i.time_step_fraction = integration->number_or("time_step_fraction", i.time_step_fraction);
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

void Reader::read_output() {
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

}  // namespace granite::io::case_reader

namespace granite::io {

using case_reader::check_keys;
using case_reader::Context;
using case_reader::max_case_file_bytes;
using case_reader::one_line;
using case_reader::Reader;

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
    throw CaseError(
        one_line(fmt::format("{}: the case file holds {} bytes, more than the {} read (list particles through "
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
