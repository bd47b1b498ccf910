#pragma once
// Tests that run every law set one value for all of them: each law takes the parameters it has.
#include <string_view>

#include "granite/engine/law_registry.hpp"

namespace granite::test {

inline void set_if_any(engine::LawSetup& law, std::string_view key, double value) {
  if (law.has(key)) law.set_number(key, value);
}
inline void set_flag_if_any(engine::LawSetup& law, std::string_view key, bool value) {
  if (law.has(key)) law.set_flag(key, value);
}

}  // namespace granite::test
