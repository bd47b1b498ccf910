#pragma once
// describe_law<Law>: a law's registry entry, made from its own description (law_schema.hpp), with
// the maker of its contact pass. The built-in laws get theirs in law_registry.cpp; a programme
// with a law of its own calls register_law<Law>() once before reading a case that names it.
#include <any>
#include <concepts>
#include <memory>

#include "granite/contact/law_schema.hpp"
#include "granite/engine/contact_pass.hpp"
#include "granite/engine/law_registry.hpp"

namespace granite::engine {

// What the engine asks of a law (docs/architecture.md, "Adding a contact law"): its description,
// construction from its parameters, the force (the law may turn and update its history), and what
// a contact's springs store, for the energy ledger and the measurements.
template <class Law>
concept ContactLaw = contact::DescribedLaw<Law> && std::constructible_from<Law, const typename Law::Parameters&> &&
    requires(const Law& law, const contact::ContactKinematics& k, const contact::PairProperties& pair, typename Law::History& h,
             const typename Law::Parameters& p, const contact::Material& m) {
  { law.parameters() } -> std::convertible_to<typename Law::Parameters>;
  { law.evaluate(k, pair, h) } -> std::same_as<contact::ContactResult>;
  { law.stored_tangential_energy(h) } -> std::convertible_to<double>;
  { law.elastic_energy(0.0, pair, h).normal } -> std::convertible_to<double>;
  { law.elastic_energy(0.0, pair, h).tangential } -> std::convertible_to<double>;
  { Law::critical_time_step(p, 0.0, 0.0, m) } -> std::convertible_to<double>;
};

template <ContactLaw Law>
LawEntry describe_law() {
  using P = typename Law::Parameters;
  static_assert(contact::history_fully_declared<Law>(), "every byte of the history must be a declared field");
  LawEntry e;
  e.name = Law::name;
  contact::for_each_parameter<Law>([&](const auto& d) { e.parameters.push_back(d.info); });
  contact::for_each_history_field<Law>([&](const auto& d) { e.history.push_back(d.info); });
  e.defaults = [] { return std::any(P{}); };
  e.get = [](const std::any& values, std::size_t index) {
    const P& p = std::any_cast<const P&>(values);
    contact::ParameterValue v;
    std::size_t k = 0;
    contact::for_each_parameter<Law>([&](const auto& d) {
      if (k++ == index) v = contact::get_value(d, p);
    });
    return v;
  };
  e.set = [](std::any& values, std::size_t index, const contact::ParameterValue& v) {
    P& p = std::any_cast<P&>(values);
    std::size_t k = 0;
    contact::for_each_parameter<Law>([&](const auto& d) {
      if (k++ == index) contact::set_value(d, p, v);
    });
  };
  e.resolved = [](const std::any& values) { return std::any(Law(std::any_cast<const P&>(values)).parameters()); };
  e.critical_time_step = [](const std::any& values, double radius, double mass, const contact::Material& m) {
    return Law::critical_time_step(std::any_cast<const P&>(values), radius, mass, m);
  };
  e.make_pass = [](const std::any& values, const contact::Resistance& resistance) -> std::unique_ptr<ContactPassInterface> {
    return std::make_unique<ContactPass<Law>>(Law(std::any_cast<const P&>(values)), resistance);
  };
  return e;
}

template <ContactLaw Law>
void register_law() {
  if (find_law(Law::name) == nullptr) add_law(describe_law<Law>());
}

}  // namespace granite::engine
