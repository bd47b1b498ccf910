// The registry's storage, the built-in laws (the contact passes of contact/laws.hpp's list are
// instantiated here), and LawSetup.
#include "granite/engine/law_registry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <tuple>

#include "granite/contact/laws.hpp"
#include "granite/engine/register_law.hpp"

namespace granite::engine {

namespace {

struct Registry {
  std::vector<std::unique_ptr<LawEntry>> entries;
  std::vector<const LawEntry*> view;
  void add(LawEntry entry) {
    entries.push_back(std::make_unique<LawEntry>(std::move(entry)));
    view.push_back(entries.back().get());
  }
};

template <class... Laws>
void add_builtin(Registry& r, std::tuple<Laws...>*) {
  (r.add(describe_law<Laws>()), ...);
}

Registry& registry() {
  static Registry r = [] {
    Registry built;
    add_builtin(built, static_cast<contact::BuiltinLaws*>(nullptr));
    return built;
  }();
  return r;
}

const char* kind_name(contact::ParameterKind k) {
  switch (k) {
    case contact::ParameterKind::number:
      return "a number";
    case contact::ParameterKind::flag:
      return "true or false";
    case contact::ParameterKind::choice:
      return "a choice";
  }
  return "";
}

}  // namespace

std::size_t LawEntry::index_of(std::string_view key) const {
  for (std::size_t i = 0; i < parameters.size(); ++i)
    if (parameters[i].key == key) return i;
  return npos;
}

const std::vector<const LawEntry*>& laws() { return registry().view; }

std::vector<const LawEntry*> builtin_laws() {
  const auto& all = laws();
  return {all.begin(), all.begin() + std::tuple_size_v<contact::BuiltinLaws>};
}

std::vector<std::string_view> law_names() {
  std::vector<std::string_view> names;
  for (const LawEntry* e : laws()) names.push_back(e->name);
  return names;
}

const LawEntry* find_law(std::string_view name) {
  for (const LawEntry* e : laws())
    if (e->name == name) return e;
  return nullptr;
}

void add_law(LawEntry entry) {
  if (find_law(entry.name) != nullptr)
    throw std::invalid_argument(std::string("a law named '") + std::string(entry.name) + "' exists");
  registry().add(std::move(entry));
}

std::string contact_history_kind(std::string_view law, const contact::Resistance& resistance) {
  // Rolling or twisting alone keep both springs: one kind.
  return resistance.on() ? fmt::format("{} with rolling and twisting resistance", law) : std::string(law);
}

LawSetup::LawSetup() : LawSetup(std::string_view(contact::HertzMindlinLaw::name)) {}

LawSetup::LawSetup(std::string_view name) : entry_(find_law(name)) {
  if (entry_ == nullptr) throw std::invalid_argument("unknown contact law '" + std::string(name) + "'");
  values_ = entry_->defaults();
}

LawSetup::LawSetup(const LawEntry& entry) : entry_(&entry), values_(entry.defaults()) {}

std::size_t LawSetup::index(std::string_view key, contact::ParameterKind kind) const {
  const std::size_t i = entry_->index_of(key);
  if (i == LawEntry::npos) throw std::invalid_argument(fmt::format("the {} law has no parameter '{}'", name(), key));
  if (entry_->parameters[i].kind != kind)
    throw std::invalid_argument(fmt::format("{} law: parameter '{}' is not {}", name(), key, kind_name(kind)));
  return i;
}

contact::ParameterValue LawSetup::get(std::string_view key) const {
  const std::size_t i = entry_->index_of(key);
  if (i == LawEntry::npos) throw std::invalid_argument(fmt::format("the {} law has no parameter '{}'", name(), key));
  return entry_->get(values_, i);
}

void LawSetup::set_number(std::string_view key, double value) {
  set(index(key, contact::ParameterKind::number), {contact::ParameterKind::number, value, false, 0});
}
void LawSetup::set_flag(std::string_view key, bool value) {
  set(index(key, contact::ParameterKind::flag), {contact::ParameterKind::flag, 0.0, value, 0});
}
void LawSetup::set_choice(std::string_view key, std::string_view choice) {
  const std::size_t i = index(key, contact::ParameterKind::choice);
  const auto& names = entry_->parameters[i].choices;
  const auto at = std::find(names.begin(), names.end(), choice);
  if (at == names.end()) throw std::invalid_argument(fmt::format("{} law: '{}' is not a value of '{}'", name(), choice, key));
  set(i, {contact::ParameterKind::choice, 0.0, false, static_cast<std::size_t>(at - names.begin())});
}

}  // namespace granite::engine
