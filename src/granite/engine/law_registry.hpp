#pragma once
// The contact laws a run may use, found by name. Each entry is made from a law's own description
// (contact/law_schema.hpp) by describe_law<Law>: its parameters and history fields without their
// types, the functions that read and write its parameters, its critical time step, and the maker
// of its contact pass. The built-in laws are contact/laws.hpp's list; a programme may register more
// (register_law.hpp; the tests add a toy law that way).
#include <any>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <typeinfo>
#include <vector>

#include "granite/contact/law_schema.hpp"
#include "granite/contact/material.hpp"
#include "granite/contact/rolling_resistance.hpp"

namespace granite::engine {

class ContactPassInterface;

struct LawEntry {
  std::string_view name;
  std::vector<contact::ParameterInfo> parameters;
  std::vector<contact::HistoryFieldInfo> history;
  std::any (*defaults)() = nullptr;
  contact::ParameterValue (*get)(const std::any& parameters, std::size_t index) = nullptr;
  void (*set)(std::any& parameters, std::size_t index, const contact::ParameterValue& value) = nullptr;
  // The parameters the law runs with: its constructor's checks applied, derived values filled
  // in (the linear law's k_t from kt_over_kn). Throws std::invalid_argument when they are not valid.
  std::any (*resolved)(const std::any& parameters) = nullptr;
  double (*critical_time_step)(const std::any& parameters, double radius, double mass, const contact::Material& m) = nullptr;
  // The law's part of the engine's step (contact_pass.hpp), with the run's rolling and twisting resistance.
  std::unique_ptr<ContactPassInterface> (*make_pass)(const std::any& parameters, const contact::Resistance& resistance) = nullptr;

  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::size_t index_of(std::string_view key) const;
};

// Every registered law, the built-in ones first in the list's order.
const std::vector<const LawEntry*>& laws();
// contact/laws.hpp's list alone (what a programme registers comes after).
std::vector<const LawEntry*> builtin_laws();
std::vector<std::string_view> law_names();
const LawEntry* find_law(std::string_view name);
// Adds a law; throws std::invalid_argument when its name is taken.
void add_law(LawEntry entry);

// What a run's contact histories follow: its law, and its resistance if any (a saved state's
// contacts can be taken only by a run whose histories are the same).
std::string contact_history_kind(std::string_view law, const contact::Resistance& resistance);

// A run's contact law and its parameters (SI), with its rolling and twisting resistance.
class LawSetup {
 public:
  LawSetup();  // hertz-mindlin with its defaults
  // The named law with its defaults; throws std::invalid_argument for a name no law has.
  explicit LawSetup(std::string_view name);
  explicit LawSetup(const LawEntry& entry);
  template <class Law>
  static LawSetup of(const typename Law::Parameters& p) {
    LawSetup s{std::string_view(Law::name)};
    if (!s.values_.has_value() || s.values_.type() != typeid(typename Law::Parameters))
      throw std::invalid_argument(std::string("law '") + Law::name + "' is registered with other parameters");
    s.values_ = p;
    return s;
  }

  const LawEntry& entry() const { return *entry_; }
  std::string_view name() const { return entry_->name; }
  bool has(std::string_view key) const { return entry_->index_of(key) != LawEntry::npos; }
  contact::ParameterValue get(std::string_view key) const;
  // Each throws std::invalid_argument for a key the law does not have or of another kind.
  void set_number(std::string_view key, double value);
  void set_flag(std::string_view key, bool value);
  void set_choice(std::string_view key, std::string_view choice);
  void set(std::size_t index, const contact::ParameterValue& value) { entry_->set(values_, index, value); }

  // The law's own parameters; null when the run uses another law.
  template <class Law>
  const typename Law::Parameters* parameters() const {
    return name() == Law::name ? std::any_cast<typename Law::Parameters>(&values_) : nullptr;
  }
  const std::any& values() const { return values_; }

  // [law.rolling] and [law.twisting]: a sub-model any law can take (contact/rolling_resistance.hpp).
  const contact::Resistance& resistance() const { return resistance_; }
  void set_resistance(const contact::Resistance& r) { resistance_ = r; }
  std::string history_kind() const { return contact_history_kind(name(), resistance_); }

 private:
  std::size_t index(std::string_view key, contact::ParameterKind kind) const;
  const LawEntry* entry_;
  std::any values_;
  contact::Resistance resistance_;
};

}  // namespace granite::engine
