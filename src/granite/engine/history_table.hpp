#pragma once
// The contacts' histories, one entry per listed pair, in list order. A law whose history is a
// stored spring (and possibly the tangential stiffness of the previous step) gets one array per
// component: the vectorised contact pass loads and stores them as whole vectors, with no scalar
// copy in and out of its batches. Any other history is kept as an array of structs.
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "granite/core/vec3.hpp"

namespace granite::engine {

template <class History>
concept SpringHistory = requires(History& h) {
  { h.spring } -> std::same_as<Vec3&>;
} && (sizeof(History) == sizeof(Vec3) || (sizeof(History) == sizeof(Vec3) + sizeof(double) && requires(History& h) {
                                            { h.stiffness } -> std::same_as<double&>;
                                          }));

// Resizes to n rows, new ones value-initialised; a growing vector takes exactly n (std::vector
// would take up to twice its size), a shrinking one keeps its memory for the next rebuild.
template <class T>
void exact_resize(std::vector<T>& rows, std::size_t n) {
  if (n > rows.capacity()) rows.reserve(n);
  rows.resize(n);
}

template <class History>
class HistoryTable {
 public:
  std::size_t size() const { return rows_.size(); }
  void resize(std::size_t n) { exact_resize(rows_, n); }
  History get(std::size_t c) const { return rows_[c]; }
  void set(std::size_t c, const History& h) { rows_[c] = h; }
  History& operator[](std::size_t c) { return rows_[c]; }

 private:
  std::vector<History> rows_;
};

template <SpringHistory History>
class HistoryTable<History> {
 public:
  static constexpr bool keeps_stiffness = sizeof(History) > sizeof(Vec3);

  std::size_t size() const { return x_.size(); }
  // One column at a time: a growing table holds at most one column twice.
  void resize(std::size_t n) {
    exact_resize(x_, n), exact_resize(y_, n), exact_resize(z_, n);
    if constexpr (keeps_stiffness) exact_resize(stiffness_, n);
  }
  History get(std::size_t c) const {
    History h;
    h.spring = {x_[c], y_[c], z_[c]};
    if constexpr (keeps_stiffness) h.stiffness = stiffness_[c];
    return h;
  }
  void set(std::size_t c, const History& h) {
    x_[c] = h.spring.x, y_[c] = h.spring.y, z_[c] = h.spring.z;
    if constexpr (keeps_stiffness) stiffness_[c] = h.stiffness;
  }

  // The columns, for the vectorised pass (stiffness: null when the law keeps none).
  double* x() { return x_.data(); }
  double* y() { return y_.data(); }
  double* z() { return z_.data(); }
  double* stiffness() { return keeps_stiffness ? stiffness_.data() : nullptr; }

 private:
  std::vector<double> x_, y_, z_, stiffness_;
};

// Replaces a sorted contact list by a fresh sorted one (a rebuild): a pair listed before keeps
// its history and its touching flag, a new one starts from none. The histories move within
// their own table, so a rebuild holds no second table: old row match[c] goes to row c, and
// since both lists are sorted the matches increase with c. Rows moving to a lower index go in
// increasing order, those moving to a higher index in decreasing order: neither overwrites a
// row that either still has to read (a row moving down reads above itself, beyond every row
// written before it; one moving up reads below every row written before it, and below every
// source of a row moving down).
template <class Key, class History>
void carry_histories(std::vector<Key>& keys, HistoryTable<History>& history, std::vector<Key>&& fresh) {
  constexpr std::uint32_t unmatched = UINT32_MAX;
  std::vector<std::uint32_t> match(fresh.size(), unmatched);
  for (std::size_t c = 0, old = 0; c < fresh.size(); ++c) {
    while (old < keys.size() && keys[old] < fresh[c]) ++old;
    if (old < keys.size() && same_contact(keys[old], fresh[c]))
      match[c] = static_cast<std::uint32_t>(old), fresh[c].touching = keys[old].touching;
  }
  std::vector<Key>().swap(keys);
  keys = std::move(fresh);
  const std::size_t n = keys.size();
  if (n > history.size()) history.resize(n);
  for (std::size_t c = 0; c < n; ++c)
    if (match[c] != unmatched && match[c] > c) history.set(c, history.get(match[c]));
  for (std::size_t c = n; c-- > 0;)
    if (match[c] != unmatched && match[c] < c) history.set(c, history.get(match[c]));
  for (std::size_t c = 0; c < n; ++c)
    if (match[c] == unmatched) history.set(c, History{});
  history.resize(n);
}

}  // namespace granite::engine
