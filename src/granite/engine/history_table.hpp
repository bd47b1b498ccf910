#pragma once
// The contacts' histories, one entry per listed pair, in list order, laid out from the law's
// declared history fields (contact/law_schema.hpp). A history whose fields are all vectors and
// numbers (or fixed arrays of numbers) gets one array per component: the vectorised contact pass
// loads and stores them as whole vectors, with no scalar copy in and out of its batches. Any
// other history (an array of springs) is kept as an array of structs. A checkpoint holds
// the rows field by field under the law's name and each field's tag, and refuses rows whose
// fields are not the ones this law declares.
#include <fmt/format.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "granite/contact/kinematics.hpp"
#include "granite/contact/law_schema.hpp"
#include "granite/contact/pair.hpp"
#include "granite/core/binary.hpp"
#include "granite/core/vec3.hpp"

namespace granite::engine {

// A type with a History and its history_schema(): a contact law.
template <class D>
concept HistoryDescription = requires {
  typename D::History;
  D::history_schema();
};

template <HistoryDescription D>
using SchemaOf = decltype(D::history_schema());
template <HistoryDescription D, std::size_t I>
using FieldTypeOf = typename std::tuple_element_t<I, SchemaOf<D>>::type;

// How many doubles a field of type T takes in columns: a Vec3 three, a double one, an array of
// doubles (a fixed-depth turning-point memory) its length; 0 for any other type.
template <class T>
constexpr std::size_t column_width = 0;
template <>
inline constexpr std::size_t column_width<Vec3> = 3;
template <>
inline constexpr std::size_t column_width<double> = 1;
template <std::size_t N>
inline constexpr std::size_t column_width<std::array<double, N>> = N;

// Whether every field is a Vec3, a double or an array of doubles (the history can be kept in columns).
template <HistoryDescription D>
constexpr bool columnar_history() {
  return []<std::size_t... I>(std::index_sequence<I...>) { return ((column_width<FieldTypeOf<D, I>> > 0) && ...); }
  (std::make_index_sequence<std::tuple_size_v<SchemaOf<D>>>{});
}

// The history fields that are tangent vectors (the spring, a loading axis), in schema order: the
// vectorised pass turns them with the pair before the law sees them.
template <class Law>
consteval auto tangent_field_indices() {
  constexpr std::size_t n = [] {
    std::size_t count = 0;
    contact::for_each_history_field<Law>(
        [&](const auto& d) { count += d.info.transform == contact::HistoryTransform::tangent_vector; });
    return count;
  }();
  std::array<std::size_t, n> found{};
  std::size_t k = 0, c = 0;
  contact::for_each_history_field<Law>([&](const auto& d) {
    if (d.info.transform == contact::HistoryTransform::tangent_vector) found[c++] = k;
    ++k;
  });
  return found;
}
// Their squared lengths before the turn, handed to the law: one number, or one per vector.
template <class Law>
using TangentLengths =
    std::conditional_t<tangent_field_indices<Law>().size() == 1, double, std::array<double, tangent_field_indices<Law>().size()>>;

// A law whose per-contact work after the twist turn is branch-free (evaluate_turned), so the
// contact pass vectorises it; other laws are called one contact at a time. Its history is kept in
// columns (HistoryTable below), with at least one tangent vector, which the pass turns with the
// pair before the law sees it. A law whose branch-free step covers the common lanes only flags the
// others (LaneFlaggingLaw), which the pass evaluates again with the law's scalar `evaluate`.
template <class Law>
concept LaneFlaggingLaw = requires(const Law& law, const contact::ContactKinematics& k, const contact::PairProperties& p,
                                   typename Law::History& h, const TangentLengths<Law>& lengths, double& redo) {
  { law.evaluate_turned(k, p, h, lengths, redo) } -> std::same_as<contact::ContactResult>;
};
template <class Law>
concept VectorisableLaw = HistoryDescription<Law> && columnar_history<Law>() &&(tangent_field_indices<Law>().size() > 0) &&
                          (LaneFlaggingLaw<Law> ||
                           requires(const Law& law, const contact::ContactKinematics& k, const contact::PairProperties& p,
                                    typename Law::History& h, const TangentLengths<Law>& lengths) {
                             { law.evaluate_turned(k, p, h, lengths) } -> std::same_as<contact::ContactResult>;
                           });

// A history the engine keeps in columns: a vectorisable law's, or one whose description asks for
// it (kept_in_columns: the rolling resistance's, which the contact pass evaluates in vector lanes).
template <class D>
concept KeptInColumns = VectorisableLaw<D> || (HistoryDescription<D> && columnar_history<D>() && requires {
                                                 requires D::kept_in_columns;
                                               });

// The columns of a columnar history: field I starts at column offset<I> and takes width<I>.
template <HistoryDescription D>
requires(columnar_history<D>()) struct HistoryColumns {
  using History = typename D::History;
  static constexpr SchemaOf<D> schema = D::history_schema();
  static constexpr std::size_t fields = std::tuple_size_v<SchemaOf<D>>;
  template <std::size_t I>
  static constexpr std::size_t width = column_width<FieldTypeOf<D, I>>;
  template <std::size_t I>
  static constexpr std::size_t offset = [] {
    std::size_t o = 0;
    [&]<std::size_t... K>(std::index_sequence<K...>) { ((o += K < I ? width<K> : 0), ...); }
    (std::make_index_sequence<fields>{});
    return o;
  }();
  static constexpr std::size_t count = offset<fields - 1> + width<fields - 1>;
  using Pointers = std::array<double*, count>;
  using ConstPointers = std::array<const double*, count>;

  template <class P>  // Pointers or ConstPointers
  [[gnu::always_inline]] static History load(const P& c, std::size_t l) {
    History h;
    each([&]<std::size_t I>() __attribute__((always_inline)) {
      auto& f = h.*std::get<I>(schema).member;
      if constexpr (std::is_same_v<FieldTypeOf<D, I>, Vec3>)
        f = {c[offset<I>][l], c[offset<I> + 1][l], c[offset<I> + 2][l]};
      else if constexpr (std::is_same_v<FieldTypeOf<D, I>, double>)
        f = c[offset<I>][l];
      else
        each_element<I>([&](std::size_t e) __attribute__((always_inline)) { f[e] = c[offset<I> + e][l]; });
    });
    return h;
  }
  // Writes `keep ? kept : h` (branch-free: the vectorised pass keeps a lane's history this way).
  [[gnu::always_inline]] static void store(const Pointers& c, std::size_t l, bool keep, const History& kept, const History& h) {
    each([&]<std::size_t I>() __attribute__((always_inline)) {
      const auto& a = kept.*std::get<I>(schema).member;
      const auto& b = h.*std::get<I>(schema).member;
      if constexpr (std::is_same_v<FieldTypeOf<D, I>, Vec3>) {
        c[offset<I>][l] = keep ? a.x : b.x;
        c[offset<I> + 1][l] = keep ? a.y : b.y;
        c[offset<I> + 2][l] = keep ? a.z : b.z;
      } else if constexpr (std::is_same_v<FieldTypeOf<D, I>, double>) {
        c[offset<I>][l] = keep ? a : b;
      } else {
        each_element<I>([&](std::size_t e) __attribute__((always_inline)) { c[offset<I> + e][l] = keep ? a[e] : b[e]; });
      }
    });
  }

 private:
  template <class F>
  [[gnu::always_inline]] static void each(F&& f) {
    [&]<std::size_t... I>(std::index_sequence<I...>) __attribute__((always_inline)) { (f.template operator()<I>(), ...); }
    (std::make_index_sequence<fields>{});
  }
  // Unrolled: the vectorised loop must see one load or store per column.
  template <std::size_t I, class F>
  [[gnu::always_inline]] static void each_element(F&& f) {
    [&]<std::size_t... E>(std::index_sequence<E...>) __attribute__((always_inline)) { (f(E), ...); }
    (std::make_index_sequence<width<I>>{});
  }
};

// Resizes to n rows, new ones value-initialised; a growing vector takes exactly n (std::vector
// would take up to twice its size), a shrinking one keeps its memory for the next rebuild.
template <class T>
void exact_resize(std::vector<T>& rows, std::size_t n) {
  if (n > rows.capacity()) rows.reserve(n);
  rows.resize(n);
}

template <HistoryDescription D>
class HistoryTable {
 public:
  using History = typename D::History;
  std::size_t size() const { return rows_.size(); }
  void resize(std::size_t n) { exact_resize(rows_, n); }
  History get(std::size_t c) const { return rows_[c]; }
  void set(std::size_t c, const History& h) { rows_[c] = h; }
  History& operator[](std::size_t c) { return rows_[c]; }

 private:
  std::vector<History> rows_;
};

// Columns pay off in the vectorised pass, which loads whole vectors from them; a law evaluated one
// contact at a time reads its history as one struct (one or two cache lines).
template <HistoryDescription D>
requires KeptInColumns<D>
class HistoryTable<D> {
 public:
  using History = typename D::History;
  using Columns = HistoryColumns<D>;

  std::size_t size() const { return columns_[0].size(); }
  // One column at a time: a growing table holds at most one column twice.
  void resize(std::size_t n) {
    for (auto& column : columns_) exact_resize(column, n);
  }
  History get(std::size_t c) const {
    typename Columns::ConstPointers p;
    for (std::size_t k = 0; k < Columns::count; ++k) p[k] = columns_[k].data() + c;
    return Columns::load(p, 0);
  }
  void set(std::size_t c, const History& h) { Columns::store(columns(c), 0, false, h, h); }

  // The columns from row `first` on, for the vectorised pass.
  typename Columns::Pointers columns(std::size_t first) {
    typename Columns::Pointers p;
    for (std::size_t k = 0; k < Columns::count; ++k) p[k] = columns_[k].data() + first;
    return p;
  }

 private:
  std::array<std::vector<double>, Columns::count> columns_;
};

// ---- checkpoints ------------------------------------------------------------------------------

// The law's name, then each field's name, transform and size, then the rows field by field. The
// header (with the count of rows) and the rows apart too, for a table saved in parts.
template <class Law>
void save_history_header(BinaryWriter& out, std::uint64_t rows) {
  out.put(std::string(Law::name));
  out.put<std::uint32_t>(std::tuple_size_v<SchemaOf<Law>>);
  contact::for_each_history_field<Law>([&](const auto& d) {
    out.put(std::string(d.info.name));
    out.put(d.info.transform);
    out.put(d.info.bytes);
  });
  out.put<std::uint64_t>(rows);
}
template <class Law>
void save_history_row(BinaryWriter& out, const typename Law::History& h) {
  contact::for_each_history_field<Law>([&](const auto& d) { out.put(h.*d.member); });
}
template <class Law>
void save_histories(BinaryWriter& out, const std::vector<typename Law::History>& rows) {
  save_history_header<Law>(out, rows.size());
  for (const auto& h : rows) save_history_row<Law>(out, h);
}

inline std::string describe_fields(const std::vector<std::pair<std::string, std::uint32_t>>& fields) {
  std::string out;
  for (const auto& [name, bytes] : fields) out += fmt::format("{}{} ({} bytes)", out.empty() ? "" : ", ", name, bytes);
  return out.empty() ? "none" : out;
}

template <class Law>
std::vector<typename Law::History> load_histories(BinaryReader& in) {
  const std::string law = in.get_string();
  if (law != Law::name)
    throw CheckpointError(fmt::format("the checkpoint's contacts follow the {} law; this case uses {}", law, Law::name));
  const auto count = in.get<std::uint32_t>();
  if (count > 1000) throw CheckpointError("checkpoint contact histories are corrupt");
  std::vector<std::pair<std::string, std::uint32_t>> saved, declared;
  std::vector<contact::HistoryTransform> saved_transforms;
  for (std::uint32_t k = 0; k < count; ++k) {
    std::string name = in.get_string();
    saved_transforms.push_back(in.get<contact::HistoryTransform>());
    saved.emplace_back(std::move(name), in.get<std::uint32_t>());
  }
  bool same = saved.size() == std::tuple_size_v<SchemaOf<Law>>;
  std::size_t k = 0;
  contact::for_each_history_field<Law>([&](const auto& d) {
    declared.emplace_back(std::string(d.info.name), d.info.bytes);
    same = same && k < saved.size() && saved[k].first == d.info.name && saved[k].second == d.info.bytes &&
           saved_transforms[k] == d.info.transform;
    ++k;
  });
  if (!same)
    throw CheckpointError(
        fmt::format("the checkpoint's {} contact histories hold {}; this Granite's hold {}: resume with the "
                    "Granite that wrote it",
                    law, describe_fields(saved), describe_fields(declared)));
  const auto rows = in.get<std::uint64_t>();
  if (rows > (std::uint64_t(1) << 40)) throw CheckpointError("checkpoint contact histories are corrupt");
  std::vector<typename Law::History> out(rows);
  for (auto& h : out)
    contact::for_each_history_field<Law>([&](const auto& d) { h.*d.member = in.get<std::decay_t<decltype(h.*d.member)>>(); });
  return out;
}

}  // namespace granite::engine
