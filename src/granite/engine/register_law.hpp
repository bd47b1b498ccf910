#pragma once
// describe_law<Law>: a law's registry entry, made from its own description (law_schema.hpp), with
// the maker of its engine. The built-in laws get theirs in law_registry.cpp; a programme with a
// law of its own calls register_law<Law>() once before reading a case that names it.
#include <any>
#include <memory>

#include "granite/contact/law_schema.hpp"
#include "granite/engine/engine.hpp"
#include "granite/engine/law_registry.hpp"

namespace granite::engine {

template <contact::DescribedLaw Law>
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
  e.make_engine = [](const std::any& values, World& world) -> std::unique_ptr<EngineInterface> {
    return std::make_unique<Engine<Law>>(Law(std::any_cast<const P&>(values)), world);
  };
  return e;
}

template <contact::DescribedLaw Law>
void register_law() {
  if (find_law(Law::name) == nullptr) add_law(describe_law<Law>());
}

}  // namespace granite::engine
