#pragma once
// Reordering in place: position c receives what was at from[c], by following the permutation's
// cycles, so a reorder of a large table needs no second copy of it (a re-sort, an inner-list
// update). `get(c)` reads position c, `set(c, value)` writes it; `from` is used up (it marks the
// positions done).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace granite {

template <class Get, class Set>
void permute_by_cycles(std::vector<std::uint32_t>& from, Get get, Set set) {
  for (std::size_t c = 0; c < from.size(); ++c) {
    if (from[c] == c) continue;
    const auto first = get(c);
    std::size_t at = c;
    while (from[at] != c) {
      const std::size_t next = from[at];
      set(at, get(next));
      from[at] = static_cast<std::uint32_t>(at);
      at = next;
    }
    set(at, first);
    from[at] = static_cast<std::uint32_t>(at);
  }
}

}  // namespace granite
