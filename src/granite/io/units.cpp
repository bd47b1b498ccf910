#include "granite/io/units.hpp"

#include <fmt/format.h>

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <numbers>
#include <optional>

#include "granite/core/clip.hpp"

namespace granite::io {

namespace {

// Exponents of mass, length and time; angle is kept as a dimension of its own (although SI calls
// it dimensionless) so that "deg" is accepted for an angle and nowhere else.
struct Dimension {
  int mass = 0, length = 0, time = 0, angle = 0;
  Dimension operator+(const Dimension& o) const { return {mass + o.mass, length + o.length, time + o.time, angle + o.angle}; }
  Dimension operator*(int e) const { return {mass * e, length * e, time * e, angle * e}; }
  bool operator==(const Dimension&) const = default;
};

// factor = mantissa * 10^pow10: decimal prefixes stay exact powers of ten, so "49GPa" is 4.9e10
// to the last bit (see scale()).
struct Symbol {
  std::string_view name;
  double mantissa;
  int pow10;
  Dimension dim;
  bool kgf_cm;  // part of the paper's kgf-cm system
};

constexpr Dimension mass_dim{1, 0, 0, 0}, length_dim{0, 1, 0, 0}, time_dim{0, 0, 1, 0};
constexpr Dimension force_dim{1, 1, -2, 0}, pressure_dim{1, -1, -2, 0}, energy_dim{1, 2, -2, 0};
constexpr Dimension angle_dim{0, 0, 0, 1};

constexpr double kgf_in_newton = 9.80665;  // standard gravity, exact by definition

constexpr std::array symbols{
    Symbol{"m", 1, 0, length_dim, false},       Symbol{"cm", 1, -2, length_dim, true},
    Symbol{"mm", 1, -3, length_dim, false},     Symbol{"um", 1, -6, length_dim, false},
    Symbol{"km", 1, 3, length_dim, false},      Symbol{"g", 1, -3, mass_dim, false},
    Symbol{"kg", 1, 0, mass_dim, false},        Symbol{"s", 1, 0, time_dim, false},
    Symbol{"ms", 1, -3, time_dim, false},       Symbol{"us", 1, -6, time_dim, false},
    Symbol{"min", 60, 0, time_dim, false},      Symbol{"h", 3600, 0, time_dim, false},
    Symbol{"N", 1, 0, force_dim, false},        Symbol{"kN", 1, 3, force_dim, false},
    Symbol{"MN", 1, 6, force_dim, false},       Symbol{"mN", 1, -3, force_dim, false},
    Symbol{"kgf", kgf_in_newton, 0, force_dim, true},
    Symbol{"gf", kgf_in_newton, -3, force_dim, true},
    Symbol{"Pa", 1, 0, pressure_dim, false},    Symbol{"kPa", 1, 3, pressure_dim, false},
    Symbol{"MPa", 1, 6, pressure_dim, false},   Symbol{"GPa", 1, 9, pressure_dim, false},
    Symbol{"bar", 1, 5, pressure_dim, false},   Symbol{"atm", 101325, 0, pressure_dim, false},
    Symbol{"J", 1, 0, energy_dim, false},       Symbol{"deg", std::numbers::pi / 180, 0, angle_dim, false},
    Symbol{"rad", 1, 0, angle_dim, false},      Symbol{"%", 1, -2, {}, false},
};

constexpr Dimension dimension_of(Quantity q) {
  switch (q) {
    case Quantity::dimensionless: return {};
    case Quantity::length: return length_dim;
    case Quantity::force: return force_dim;
    case Quantity::pressure: return pressure_dim;
    case Quantity::stiffness: return {1, 0, -2, 0};
    case Quantity::density: return {1, -3, 0, 0};
    case Quantity::time: return time_dim;
    case Quantity::velocity: return {0, 1, -1, 0};
    case Quantity::rate: return {0, 0, -1, 0};
    case Quantity::angle: return angle_dim;
    case Quantity::mass: return mass_dim;
    case Quantity::energy: return energy_dim;
    case Quantity::acceleration: return {0, 1, -2, 0};
    case Quantity::rotational_stiffness: return {1, 2, -2, -1};
  }
  return {};
}

constexpr std::array all_quantities{Quantity::dimensionless, Quantity::length,   Quantity::force, Quantity::pressure,
                                    Quantity::stiffness,     Quantity::density,  Quantity::time,  Quantity::velocity,
                                    Quantity::rate,          Quantity::angle,    Quantity::mass,  Quantity::energy,
                                    Quantity::acceleration,  Quantity::rotational_stiffness};

std::string with_article(Quantity q) {
  if (q == Quantity::dimensionless) return "a dimensionless number";
  const std::string_view name = quantity_name(q);
  return fmt::format("{} {}", name.front() == 'a' || name.front() == 'e' ? "an" : "a", name);
}

// "unit 'kgf' is a force"; a dimension no Quantity names is spelled out in base units.
std::string describe(const Dimension& d) {
  for (Quantity q : all_quantities)
    if (dimension_of(q) == d) return fmt::format("is {}", with_article(q));
  std::string out;
  const auto part = [&out](std::string_view base, int e) {
    if (e == 0) return;
    if (!out.empty()) out += '*';
    out += e == 1 ? std::string(base) : fmt::format("{}^{}", base, e);
  };
  part("kg", d.mass);
  part("m", d.length);
  part("s", d.time);
  part("rad", d.angle);
  return fmt::format("has dimension {}", out);
}

bool is_space(char c) { return c == ' ' || c == '\t'; }

constexpr std::string_view middle_dot = "\u00B7";

// The first character of s, whole when it is a multi-byte UTF-8 one (not its lead byte alone).
std::string_view first_character(std::string_view s) {
  const auto lead = static_cast<unsigned char>(s.front());
  const std::size_t length = lead < 0x80 ? 1 : lead >= 0xF0 ? 4 : lead >= 0xE0 ? 3 : lead >= 0xC0 ? 2 : 1;
  return s.substr(0, std::min(length, s.size()));
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

struct Unit {
  double mantissa = 1.0;
  int pow10 = 0;
  Dimension dim;
  bool kgf_cm = false;
};

// One parse of "number [unit]"; errors are reported against the quantity the caller expects.
class Parser {
 public:
  Parser(std::string_view text, Quantity expected) : text_(text), rest_(trim(text)), expected_(expected) {}

  // The leading number, or nullopt when there is none; range and finiteness are checked by
  // check_number(), so has_unit() can ask about "inf" or "1e999" without an exception.
  std::optional<double> number() {
    std::string_view s = rest_;
    if (s.size() > 1 && s.front() == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);  // from_chars refuses '+'
    double value = 0.0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (ec == std::errc::invalid_argument) return std::nullopt;
    out_of_range_ = ec == std::errc::result_out_of_range;
    rest_ = trim(std::string_view(end, static_cast<std::size_t>(s.data() + s.size() - end)));
    return value;
  }

  void check_number(double value) const {
    if (out_of_range_) fail("number out of range");
    if (!std::isfinite(value)) fail("not a finite number");
  }

  bool at_end() const { return rest_.empty(); }

  Unit unit() {
    unit_text_ = rest_;
    Unit u;
    bool denominator = false;
    if (rest_.starts_with('1') && trim(rest_.substr(1)).starts_with('/')) rest_ = trim(rest_.substr(1));  // "1/s"
    if (rest_.starts_with('/')) {
      denominator = true;
      rest_ = trim(rest_.substr(1));
    }
    for (;;) {
      term(u, denominator);
      rest_ = trim(rest_);
      if (rest_.empty()) return u;
      if (rest_.starts_with(middle_dot)) {  // kgf·cm, a product as typeset
        rest_ = trim(rest_.substr(middle_dot.size()));
        continue;
      }
      const char op = rest_.front();
      if (op == '/') {
        if (denominator) fail("only one '/' is allowed in a unit");
        denominator = true;
      } else if (op != '*' && op != '.') {
        fail(fmt::format("unexpected '{}' in unit", first_character(rest_)));
      }
      rest_ = trim(rest_.substr(1));
    }
  }

  [[noreturn]] void fail(std::string_view reason) const {
    throw UnitError(fmt::format("'{}': {}, expected {}; accepted: {}", clipped(text_), reason, with_article(expected_),
                                accepted_units(expected_)));
  }

  void check_dimension(const Unit& u) const {
    if (!(u.dim == dimension_of(expected_))) fail(fmt::format("unit '{}' {}", clipped(unit_text_, 40), describe(u.dim)));
  }

 private:
  void term(Unit& u, bool denominator) {
    std::size_t n = 0;
    if (rest_.starts_with('%')) {
      n = 1;
    } else {
      while (n < rest_.size() && std::isalpha(static_cast<unsigned char>(rest_[n]))) ++n;
    }
    if (n == 0) fail(rest_.empty() ? "unit ends after an operator" : fmt::format("expected a unit symbol at '{}'", clipped(rest_, 40)));
    const std::string_view name = rest_.substr(0, n);
    rest_.remove_prefix(n);
    const Symbol* symbol = nullptr;
    for (const Symbol& s : symbols)
      if (s.name == name) symbol = &s;
    if (symbol == nullptr) fail(fmt::format("unknown unit '{}'", clipped(name, 40)));

    int exponent = 1;
    const bool caret = rest_.starts_with('^');
    if (caret) rest_.remove_prefix(1);
    const bool digits_follow = !rest_.empty() && (std::isdigit(static_cast<unsigned char>(rest_.front())) ||
                                                  (rest_.size() > 1 && rest_.front() == '-' &&
                                                   std::isdigit(static_cast<unsigned char>(rest_[1]))));
    if (digits_follow) {
      const auto [end, ec] = std::from_chars(rest_.data(), rest_.data() + rest_.size(), exponent);
      // A bound keeps the dimension arithmetic far from int overflow; no real unit needs more.
      if (ec != std::errc{} || exponent == 0 || exponent < -9 || exponent > 9)
        fail(fmt::format("bad exponent on '{}' (a nonzero integer from -9 to 9)", name));
      rest_.remove_prefix(static_cast<std::size_t>(end - rest_.data()));
    } else if (caret) {
      fail(fmt::format("'^' after '{}' needs an integer exponent", name));
    } else if (const std::optional<int> e = superscript_exponent()) {
      exponent = *e;
    }

    const int e = denominator ? -exponent : exponent;
    for (int i = 0; i < std::abs(e); ++i) u.mantissa = e > 0 ? u.mantissa * symbol->mantissa : u.mantissa / symbol->mantissa;
    u.pow10 += symbol->pow10 * e;
    u.dim = u.dim + symbol->dim * e;
    u.kgf_cm = u.kgf_cm || symbol->kgf_cm;
  }

  // A typeset exponent after a symbol: cm², m³, s⁻¹ (one superscript digit, 1-9, after an optional
  // superscript minus); consumed when present.
  std::optional<int> superscript_exponent() {
    static constexpr std::string_view minus = "\u207B";
    const bool negative = rest_.starts_with(minus);
    std::string_view r = negative ? rest_.substr(minus.size()) : rest_;
    static constexpr std::array<std::string_view, 10> digits{"\u2070", "\u00B9", "\u00B2", "\u00B3", "\u2074",
                                                             "\u2075", "\u2076", "\u2077", "\u2078", "\u2079"};
    for (int d = 1; d < 10; ++d)
      if (r.starts_with(digits[d])) {
        rest_ = r.substr(digits[d].size());
        return negative ? -d : d;
      }
    if (negative || r.starts_with(digits[0])) fail("bad superscript exponent (one of \u00B9 \u00B2 \u00B3 ... \u2079, after an optional \u207B)");
    return std::nullopt;
  }

  std::string_view text_;
  std::string_view rest_;
  std::string_view unit_text_;
  Quantity expected_;
  bool out_of_range_ = false;
};

// number * mantissa * 10^k. Powers of ten up to 1e22 are exact doubles; a positive one is folded
// into the mantissa first, so that 5 kgf/cm2 is 5 x 98066.5 = 490332.5 exactly.
double scale(double number, double mantissa, int k) {
  constexpr std::array<double, 23> exact{1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                         1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const auto n = static_cast<std::size_t>(std::abs(k));
  if (n >= exact.size()) return number * mantissa * std::pow(10.0, k);
  return k >= 0 ? number * (mantissa * exact[n]) : number * mantissa / exact[n];
}

}  // namespace

double parse_quantity(std::string_view text, Quantity expected) {
  Parser parser(text, expected);
  const std::optional<double> number = parser.number();
  if (!number) parser.fail("no number");
  parser.check_number(*number);
  if (parser.at_end()) return *number;
  const Unit unit = parser.unit();
  parser.check_dimension(unit);
  const double value = scale(*number, unit.mantissa, unit.pow10);
  if (!std::isfinite(value)) parser.fail("value out of range");
  return value;
}

bool has_unit(std::string_view text) {
  Parser parser(text, Quantity::dimensionless);
  return !parser.number() || !parser.at_end();
}

bool uses_kgf_cm(std::string_view text) {
  Parser parser(text, Quantity::dimensionless);
  if (!parser.number()) parser.fail("no number");
  return !parser.at_end() && parser.unit().kgf_cm;
}

std::string_view quantity_name(Quantity q) {
  switch (q) {
    case Quantity::dimensionless: return "dimensionless";
    case Quantity::length: return "length";
    case Quantity::force: return "force";
    case Quantity::pressure: return "pressure";
    case Quantity::stiffness: return "stiffness";
    case Quantity::density: return "density";
    case Quantity::time: return "time";
    case Quantity::velocity: return "velocity";
    case Quantity::rate: return "rate";
    case Quantity::angle: return "angle";
    case Quantity::mass: return "mass";
    case Quantity::energy: return "energy";
    case Quantity::acceleration: return "acceleration";
    case Quantity::rotational_stiffness: return "rotational stiffness";
  }
  return "unknown";
}

std::string accepted_units(Quantity q) {
  switch (q) {
    case Quantity::dimensionless: return "a bare number, %";
    case Quantity::length: return "m, cm, mm, um, km";
    case Quantity::force: return "N, kN, MN, mN, kgf, gf";
    case Quantity::pressure: return "Pa, kPa, MPa, GPa, kgf/cm2, N/m2, bar, atm";
    case Quantity::stiffness: return "N/m, kN/m, N/mm, kgf/cm";
    case Quantity::density: return "kg/m3, g/cm3";
    case Quantity::time: return "s, ms, us, min, h";
    case Quantity::velocity: return "m/s, cm/s, mm/s, km/h";
    case Quantity::rate: return "1/s, s-1, 1/min, 1/h";
    case Quantity::angle: return "rad, deg";
    case Quantity::mass: return "kg, g";
    case Quantity::energy: return "J, N*m, kgf*cm";
    case Quantity::acceleration: return "m/s2, cm/s2";
    case Quantity::rotational_stiffness: return "N*m/rad, kN*m/rad, kgf*cm/rad";
  }
  return "";
}

double to_kgf_cm(double value, Quantity q) {
  switch (q) {
    case Quantity::force: return value / kgf_in_newton;
    case Quantity::length: return value * 100.0;
    case Quantity::pressure: return value / (kgf_in_newton * 1e4);  // 98066.5 is exact in binary
    case Quantity::stiffness: return value / (kgf_in_newton * 100.0);
    default: break;
  }
  throw std::invalid_argument(fmt::format("no kgf-cm unit for a {}", quantity_name(q)));
}

std::string_view kgf_cm_unit(Quantity q) {
  switch (q) {
    case Quantity::force: return "kgf";
    case Quantity::length: return "cm";
    case Quantity::pressure: return "kgf/cm2";
    case Quantity::stiffness: return "kgf/cm";
    default: return "";
  }
}

}  // namespace granite::io
