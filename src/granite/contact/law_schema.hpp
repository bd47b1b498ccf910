#pragma once
// How a contact law describes itself, once, in its own header: its parameters (key, quantity,
// bounds, default, one line of documentation) and the fields of its per-contact history (name,
// how the field transforms). Everything around the laws is generic code over these lists: the
// `[law]` reader of case files, the run summary, the reference table of docs/case-file.md (a test
// holds it to the schema), the history table, the checkpoint and the objectivity tests.
//
// A law provides
//   static constexpr auto parameter_schema()   a tuple of number / flag / choice descriptors
//   static constexpr auto history_schema()     a tuple of history_field descriptors
// each descriptor naming a member of the law's Parameters or History by member pointer, so the
// default of a parameter is the value its Parameters struct starts with.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <vector>

#include "granite/core/quantity.hpp"
#include "granite/core/vec3.hpp"

namespace granite::contact {

// ---- parameters ---------------------------------------------------------------------------------

enum class ParameterKind : std::uint8_t { number, flag, choice };

// One parameter, without its type: what the case reader, the summary and the docs table use.
struct ParameterInfo {
  std::string_view key;
  ParameterKind kind = ParameterKind::number;
  Quantity quantity = Quantity::dimensionless;  // number: what it measures (SI inside)
  Range range;                                  // number: the values allowed
  std::span<const std::string_view> choices;    // choice: the names, in the order of the enum
  bool required = false;
  // Another number given instead of this one: exactly one of the two must be set.
  std::string_view alternative;
  std::string_view doc;
};

template <class P>
struct NumberParameter {
  ParameterInfo info;
  double P::*member;
};
template <class P>
struct FlagParameter {
  ParameterInfo info;
  bool P::*member;
};
template <class P, class Enum>
struct ChoiceParameter {
  ParameterInfo info;
  Enum P::*member;
};

template <class P>
constexpr NumberParameter<P> number(std::string_view key, double P::*member, Quantity q, Range range, std::string_view doc) {
  return {{key, ParameterKind::number, q, range, {}, false, {}, doc}, member};
}
template <class P>
constexpr NumberParameter<P> required_number(std::string_view key, double P::*member, Quantity q, Range range,
                                             std::string_view doc) {
  return {{key, ParameterKind::number, q, range, {}, true, {}, doc}, member};
}
// A number that may be given instead of `alternative` (one of the two is required).
template <class P>
constexpr NumberParameter<P> number_or(std::string_view key, double P::*member, std::string_view alternative, Quantity q,
                                       Range range, std::string_view doc) {
  return {{key, ParameterKind::number, q, range, {}, false, alternative, doc}, member};
}
template <class P>
constexpr FlagParameter<P> flag(std::string_view key, bool P::*member, std::string_view doc) {
  return {{key, ParameterKind::flag, Quantity::dimensionless, any_value, {}, false, {}, doc}, member};
}
// `names` must outlive the schema (a namespace-scope constexpr array), in the enum's order.
template <class P, class Enum, std::size_t N>
constexpr ChoiceParameter<P, Enum> choice(std::string_view key, Enum P::*member, const std::array<std::string_view, N>& names,
                                          std::string_view doc) {
  return {
      {key, ParameterKind::choice, Quantity::dimensionless, any_value, std::span<const std::string_view>(names), false, {}, doc},
      member};
}

// A parameter's value without its type: a number, a flag, or the index of a choice.
struct ParameterValue {
  ParameterKind kind = ParameterKind::number;
  double number = 0.0;
  bool flag = false;
  std::size_t choice = 0;
};

template <class P>
ParameterValue get_value(const NumberParameter<P>& d, const P& p) {
  return {ParameterKind::number, p.*d.member, false, 0};
}
template <class P>
ParameterValue get_value(const FlagParameter<P>& d, const P& p) {
  return {ParameterKind::flag, 0.0, p.*d.member, 0};
}
template <class P, class Enum>
ParameterValue get_value(const ChoiceParameter<P, Enum>& d, const P& p) {
  return {ParameterKind::choice, 0.0, false, static_cast<std::size_t>(p.*d.member)};
}
template <class P>
void set_value(const NumberParameter<P>& d, P& p, const ParameterValue& v) {
  p.*d.member = v.number;
}
template <class P>
void set_value(const FlagParameter<P>& d, P& p, const ParameterValue& v) {
  p.*d.member = v.flag;
}
template <class P, class Enum>
void set_value(const ChoiceParameter<P, Enum>& d, P& p, const ParameterValue& v) {
  p.*d.member = static_cast<Enum>(v.choice);
}

// ---- histories ----------------------------------------------------------------------------------

// How a history field follows the contact's frame. A tangent vector lies in the tangent plane:
// it turns with the pair and is carried into the new tangent plane as the normal turns (a rigid
// rotation of the whole pair rotates it). A scalar and a turning-point stack (signed positions
// on a 1-D curve) are invariant.
enum class HistoryTransform : std::uint8_t { tangent_vector, tangent_vectors, scalar, turning_points };

struct HistoryFieldInfo {
  std::string_view name;
  HistoryTransform transform;
  std::uint32_t bytes;  // its size: part of the checkpoint's tag, so a changed field is refused
  std::string_view doc;
};

template <class H, class T>
struct HistoryField {
  HistoryFieldInfo info;
  T H::*member;
  using type = T;
};

template <class H, class T>
constexpr HistoryField<H, T> history_field(std::string_view name, T H::*member, HistoryTransform transform,
                                           std::string_view doc) {
  return {{name, transform, static_cast<std::uint32_t>(sizeof(T)), doc}, member};
}

// ---- the description of a law -------------------------------------------------------------------

template <class Law>
concept DescribedLaw = requires {
  { Law::name } -> std::convertible_to<std::string_view>;
  typename Law::Parameters;
  typename Law::History;
  Law::parameter_schema();
  Law::history_schema();
}
&&std::is_trivially_copyable_v<typename Law::History>;

template <class Law, class F>
constexpr void for_each_parameter(F&& f) {
  std::apply([&](const auto&... d) { (f(d), ...); }, Law::parameter_schema());
}
template <class Law, class F>
constexpr void for_each_history_field(F&& f) {
  std::apply([&](const auto&... d) { (f(d), ...); }, Law::history_schema());
}

// Every field of a history is declared: their sizes add up to the struct's (no padding either),
// so a history is what its schema says and nothing else.
template <class Law>
constexpr bool history_fully_declared() {
  std::size_t bytes = 0;
  for_each_history_field<Law>([&](const auto& d) { bytes += d.info.bytes; });
  return bytes == sizeof(typename Law::History);
}

// How many doubles a history's declared fields hold (a history holds doubles only): what a
// contact record carries of its law's state.
template <class Law>
constexpr std::size_t history_width() {
  static_assert(sizeof(typename Law::History) % sizeof(double) == 0);
  return sizeof(typename Law::History) / sizeof(double);
}

// Writes a history's values from `to` on, its declared fields in their order, history_width<Law>()
// of them.
template <class Law>
void write_history(double* to, const typename Law::History& h) {
  for_each_history_field<Law>([&](const auto& d) {
    const auto& field = h.*d.member;
    static_assert(sizeof(field) % sizeof(double) == 0);
    std::memcpy(to, &field, sizeof(field));
    to += sizeof(field) / sizeof(double);
  });
}

// Appends them to `to`, and returns how many.
template <class Law>
std::size_t append_history(std::vector<double>& to, const typename Law::History& h) {
  to.resize(to.size() + history_width<Law>());
  write_history<Law>(to.data() + to.size() - history_width<Law>(), h);
  return history_width<Law>();
}

// Rotates every tangent vector of a history by `rotate` (a callable Vec3 -> Vec3): what a rigid
// rotation of the pair does to it.
template <class Law, class Rotate>
void rotate_history(typename Law::History& h, const Rotate& rotate) {
  for_each_history_field<Law>([&](const auto& d) {
    auto& field = h.*d.member;
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_same_v<T, Vec3>) {
      if (d.info.transform == HistoryTransform::tangent_vector) field = rotate(field);
    } else if constexpr (requires {
                           field[0];
                           std::size(field);
                         }) {
      if constexpr (std::is_same_v<std::decay_t<decltype(field[0])>, Vec3>)
        if (d.info.transform == HistoryTransform::tangent_vectors)
          for (Vec3& v : field) v = rotate(v);
    }
  });
}

// Shared parameters of the laws (the same key means the same thing in every law).
inline constexpr std::array<std::string_view, 2> friction_bound_names{"total", "elastic"};

}  // namespace granite::contact
