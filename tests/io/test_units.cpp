#include "granite/io/units.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <numbers>
#include <string>

namespace {

using granite::io::parse_quantity;
using granite::io::Quantity;
using granite::io::UnitError;

constexpr double kgf = 9.80665;

// The UnitError message for text, or "" when it parses.
std::string error_of(std::string_view text, Quantity q) {
  try {
    parse_quantity(text, q);
  } catch (const UnitError& e) {
    return e.what();
  }
  return "";
}

TEST(UnitParser, BareNumbersAreSi) {
  EXPECT_EQ(parse_quantity("4.9e10", Quantity::pressure), 4.9e10);
  EXPECT_EQ(parse_quantity("-1.5", Quantity::force), -1.5);
  EXPECT_EQ(parse_quantity(".5", Quantity::length), 0.5);
  EXPECT_EQ(parse_quantity("+2", Quantity::time), 2.0);
  EXPECT_EQ(parse_quantity("  3  ", Quantity::dimensionless), 3.0);
  EXPECT_EQ(parse_quantity("0.436", Quantity::angle), 0.436);  // radians
}

// Exponents as typeset (cm², s⁻¹, kgf·cm) read like their ASCII forms; a character the grammar
// does not know is quoted whole, not as its first byte ('\xc2').
TEST(UnitParser, TypesetExponentsAndProducts) {
  EXPECT_EQ(parse_quantity("5kgf/cm\u00B2", Quantity::pressure), parse_quantity("5kgf/cm2", Quantity::pressure));
  EXPECT_EQ(parse_quantity("2650 kg/m\u00B3", Quantity::density), 2650.0);
  EXPECT_EQ(parse_quantity("10 s\u207B\u00B9", Quantity::rate), 10.0);
  EXPECT_EQ(parse_quantity("1 kgf\u00B7cm\u207B\u00B2", Quantity::pressure), 98066.5);
  EXPECT_EQ(parse_quantity("3 m\u00B7s\u207B\u00B2", Quantity::acceleration), 3.0);
  EXPECT_THAT(error_of("5 kgf/cm\u00D72", Quantity::pressure), testing::HasSubstr("unexpected '\u00D7' in unit"));
  EXPECT_THAT(error_of("5 kgf/cm\u207B", Quantity::pressure), testing::HasSubstr("bad superscript exponent"));
  EXPECT_THAT(error_of("1 cm\u00B2", Quantity::length), testing::HasSubstr("unit 'cm\u00B2' has dimension"));
}

TEST(UnitParser, LongTextIsQuotedClipped) {
  const std::string junk = "5 " + std::string(10'000'000, 'q');
  const std::string message = error_of(junk, Quantity::pressure);
  EXPECT_THAT(message, testing::HasSubstr("unknown unit"));
  EXPECT_LT(message.size(), 1000u);
}

TEST(UnitParser, KgfIsStandardGravityExactly) {
  EXPECT_EQ(parse_quantity("1kgf", Quantity::force), 9.80665);
  EXPECT_EQ(parse_quantity("1000gf", Quantity::force), 9.80665);
  EXPECT_EQ(parse_quantity("1 gf", Quantity::force), 9.80665e-3);
  // 9.80665e4 Pa is an exact double, so the paper's inputs convert without rounding.
  EXPECT_EQ(parse_quantity("1kgf/cm2", Quantity::pressure), 98066.5);
  EXPECT_EQ(parse_quantity("5kgf/cm2", Quantity::pressure), 490332.5);
  EXPECT_EQ(parse_quantity("5e5kgf/cm2", Quantity::pressure), 4.903325e10);
  EXPECT_DOUBLE_EQ(parse_quantity("142.2kgf/cm", Quantity::stiffness), 142.2 * 980.665);
}

TEST(UnitParser, EveryLength) {
  EXPECT_EQ(parse_quantity("2m", Quantity::length), 2.0);
  EXPECT_EQ(parse_quantity("1e-2cm", Quantity::length), 1e-4);
  EXPECT_EQ(parse_quantity("0.1mm", Quantity::length), 1e-4);
  EXPECT_EQ(parse_quantity("100um", Quantity::length), 1e-4);
  EXPECT_EQ(parse_quantity("3km", Quantity::length), 3000.0);
}

TEST(UnitParser, EveryMassTimeAndForce) {
  EXPECT_EQ(parse_quantity("2500g", Quantity::mass), 2.5);
  EXPECT_EQ(parse_quantity("2.5kg", Quantity::mass), 2.5);
  EXPECT_EQ(parse_quantity("2s", Quantity::time), 2.0);
  EXPECT_EQ(parse_quantity("5ms", Quantity::time), 5e-3);
  EXPECT_EQ(parse_quantity("5us", Quantity::time), 5e-6);
  EXPECT_EQ(parse_quantity("2min", Quantity::time), 120.0);
  EXPECT_EQ(parse_quantity("1.5h", Quantity::time), 5400.0);
  EXPECT_EQ(parse_quantity("3N", Quantity::force), 3.0);
  EXPECT_EQ(parse_quantity("3kN", Quantity::force), 3e3);
  EXPECT_EQ(parse_quantity("3MN", Quantity::force), 3e6);
  EXPECT_EQ(parse_quantity("3mN", Quantity::force), 3e-3);
}

TEST(UnitParser, EveryPressure) {
  EXPECT_EQ(parse_quantity("4.9e10Pa", Quantity::pressure), 4.9e10);
  EXPECT_EQ(parse_quantity("490kPa", Quantity::pressure), 4.9e5);
  EXPECT_EQ(parse_quantity("2MPa", Quantity::pressure), 2e6);
  EXPECT_EQ(parse_quantity("49GPa", Quantity::pressure), 4.9e10);
  EXPECT_EQ(parse_quantity("2bar", Quantity::pressure), 2e5);
  EXPECT_EQ(parse_quantity("1atm", Quantity::pressure), 101325.0);
  EXPECT_EQ(parse_quantity("3N/m2", Quantity::pressure), 3.0);
}

TEST(UnitParser, EnergyAngleAndPercent) {
  EXPECT_EQ(parse_quantity("2J", Quantity::energy), 2.0);
  EXPECT_EQ(parse_quantity("2N*m", Quantity::energy), 2.0);
  EXPECT_DOUBLE_EQ(parse_quantity("1kgf*cm", Quantity::energy), 0.0980665);
  EXPECT_DOUBLE_EQ(parse_quantity("25deg", Quantity::angle), 25.0 * std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(parse_quantity("180 deg", Quantity::angle), std::numbers::pi);
  EXPECT_EQ(parse_quantity("0.436rad", Quantity::angle), 0.436);
  EXPECT_DOUBLE_EQ(parse_quantity("20%", Quantity::dimensionless), 0.2);
}

TEST(UnitParser, CompoundUnitsAndExponents) {
  EXPECT_DOUBLE_EQ(parse_quantity("2.65g/cm3", Quantity::density), 2650.0);
  EXPECT_EQ(parse_quantity("2650kg/m3", Quantity::density), 2650.0);
  EXPECT_EQ(parse_quantity("2650 kg*m^-3", Quantity::density), 2650.0);
  EXPECT_EQ(parse_quantity("2650 kg.m-3", Quantity::density), 2650.0);
  EXPECT_EQ(parse_quantity("2 kg / m^3", Quantity::density), 2.0);
  EXPECT_EQ(parse_quantity("5N/m", Quantity::stiffness), 5.0);
  EXPECT_EQ(parse_quantity("5kN/m", Quantity::stiffness), 5e3);
  EXPECT_EQ(parse_quantity("5N/mm", Quantity::stiffness), 5e3);
  EXPECT_EQ(parse_quantity("5 kg*s-2", Quantity::stiffness), 5.0);
  EXPECT_EQ(parse_quantity("3cm/s", Quantity::velocity), 0.03);
  EXPECT_DOUBLE_EQ(parse_quantity("36km/h", Quantity::velocity), 10.0);
  EXPECT_EQ(parse_quantity("2 m.s^-1", Quantity::velocity), 2.0);
  EXPECT_EQ(parse_quantity("4s-1", Quantity::rate), 4.0);
  EXPECT_EQ(parse_quantity("4/s", Quantity::rate), 4.0);
  EXPECT_EQ(parse_quantity("4 1/s", Quantity::rate), 4.0);
  EXPECT_DOUBLE_EQ(parse_quantity("60 1/min", Quantity::rate), 1.0);
  // Everything after the one '/' is in the denominator: kg/(m s^2) is a pressure.
  EXPECT_EQ(parse_quantity("7 kg/m*s2", Quantity::pressure), 7.0);
  EXPECT_EQ(parse_quantity("7 N*m^-2", Quantity::pressure), 7.0);
}

TEST(UnitParser, DimensionMismatchNamesBothQuantities) {
  const std::string e = error_of("5kgf", Quantity::pressure);
  EXPECT_THAT(e, testing::HasSubstr("'5kgf'"));
  EXPECT_THAT(e, testing::HasSubstr("unit 'kgf' is a force, expected a pressure"));
  EXPECT_THAT(e, testing::HasSubstr("accepted: Pa, kPa, MPa, GPa, kgf/cm2, N/m2, bar"));
  EXPECT_THAT(error_of("5kgf/cm2", Quantity::force), testing::HasSubstr("is a pressure, expected a force"));
  EXPECT_THAT(error_of("1cm", Quantity::time), testing::HasSubstr("is a length, expected a time"));
  EXPECT_THAT(error_of("25deg", Quantity::dimensionless), testing::HasSubstr("is an angle"));
  EXPECT_THAT(error_of("20%", Quantity::angle), testing::HasSubstr("expected an angle"));
  EXPECT_THAT(error_of("1rad", Quantity::dimensionless), testing::HasSubstr("is an angle"));
  EXPECT_THAT(error_of("1 kg*m", Quantity::force), testing::HasSubstr("has dimension kg*m"));
  EXPECT_THAT(error_of("1 N/m", Quantity::pressure), testing::HasSubstr("is a stiffness, expected a pressure"));
  EXPECT_THAT(error_of("1 J", Quantity::force), testing::HasSubstr("is an energy"));
}

TEST(UnitParser, RejectsGarbage) {
  for (const char* text : {"", "   ", "kgf", "abc", "5 furlong", "5kgg", "5 N)", "5 N/", "5 kg/m/s", "5 m^", "5 m^x",
                           "5 m0", "5 m^12", "5 N**m", "1e", "5 * N", "nan", "inf", "-inf", "1e999", "1e999 Pa",
                           "1.2.3", "5 Pa extra", "--5", "0x10"}) {
    EXPECT_THROW(parse_quantity(text, Quantity::pressure), UnitError) << "'" << text << "'";
  }
  EXPECT_THAT(error_of("5 furlong", Quantity::length), testing::HasSubstr("unknown unit 'furlong'"));
  EXPECT_THAT(error_of("kgf", Quantity::force), testing::HasSubstr("no number"));
  EXPECT_THAT(error_of("inf", Quantity::force), testing::HasSubstr("not a finite number"));
  EXPECT_THAT(error_of("5 kg/m/s", Quantity::pressure), testing::HasSubstr("only one '/'"));
  // The number itself overflowing after scaling is an error too, not an infinity.
  EXPECT_THROW(parse_quantity("1e300 GPa", Quantity::pressure), UnitError);
  // A UnitError is an std::invalid_argument, so generic input handling catches it.
  EXPECT_THROW(parse_quantity("x", Quantity::force), std::invalid_argument);
}

TEST(UnitParser, HasUnit) {
  EXPECT_FALSE(granite::io::has_unit("25"));
  EXPECT_FALSE(granite::io::has_unit(" -2.5e3 "));
  EXPECT_FALSE(granite::io::has_unit("inf"));  // bare, though parse_quantity refuses it
  EXPECT_TRUE(granite::io::has_unit("25deg"));
  EXPECT_TRUE(granite::io::has_unit("25 rad"));
  EXPECT_TRUE(granite::io::has_unit("abc"));
  EXPECT_TRUE(granite::io::has_unit("1e999 Pa"));
}

TEST(UnitParser, UsesKgfCm) {
  EXPECT_TRUE(granite::io::uses_kgf_cm("5kgf/cm2"));
  EXPECT_TRUE(granite::io::uses_kgf_cm("1e-2cm"));
  EXPECT_TRUE(granite::io::uses_kgf_cm("3 gf"));
  EXPECT_FALSE(granite::io::uses_kgf_cm("0.1mm"));
  EXPECT_FALSE(granite::io::uses_kgf_cm("4.9e10Pa"));
  EXPECT_FALSE(granite::io::uses_kgf_cm("4.9e10"));
}

TEST(UnitParser, KgfCmOutputInvertsTheParser) {
  using granite::io::to_kgf_cm;
  EXPECT_DOUBLE_EQ(to_kgf_cm(parse_quantity("1.413e-3kgf", Quantity::force), Quantity::force), 1.413e-3);
  EXPECT_DOUBLE_EQ(to_kgf_cm(parse_quantity("1e-2cm", Quantity::length), Quantity::length), 1e-2);
  EXPECT_DOUBLE_EQ(to_kgf_cm(parse_quantity("5e5kgf/cm2", Quantity::pressure), Quantity::pressure), 5e5);
  EXPECT_DOUBLE_EQ(to_kgf_cm(parse_quantity("142.2kgf/cm", Quantity::stiffness), Quantity::stiffness), 142.2);
  EXPECT_DOUBLE_EQ(to_kgf_cm(kgf, Quantity::force), 1.0);
  EXPECT_EQ(granite::io::kgf_cm_unit(Quantity::pressure), "kgf/cm2");
  EXPECT_EQ(granite::io::kgf_cm_unit(Quantity::stiffness), "kgf/cm");
  EXPECT_TRUE(granite::io::kgf_cm_unit(Quantity::time).empty());
  EXPECT_THROW(to_kgf_cm(1.0, Quantity::time), std::invalid_argument);
}

TEST(UnitParser, NamesAndAcceptedLists) {
  EXPECT_EQ(granite::io::quantity_name(Quantity::stiffness), "stiffness");
  EXPECT_EQ(granite::io::quantity_name(Quantity::rate), "rate");
  EXPECT_THAT(granite::io::accepted_units(Quantity::stiffness), testing::HasSubstr("kgf/cm"));
  // Every unit an accepted list advertises must parse as that quantity.
  for (Quantity q : {Quantity::length, Quantity::force, Quantity::pressure, Quantity::stiffness, Quantity::density,
                     Quantity::time, Quantity::velocity, Quantity::rate, Quantity::angle, Quantity::mass,
                     Quantity::energy}) {
    const std::string list = granite::io::accepted_units(q);
    std::size_t begin = 0;
    while (begin < list.size()) {
      const std::size_t end = std::min(list.find(", ", begin), list.size());
      const std::string unit = list.substr(begin, end - begin);
      EXPECT_NO_THROW(parse_quantity("1 " + unit, q)) << unit << " for " << granite::io::quantity_name(q);
      begin = end + 2;
    }
  }
}

}  // namespace

TEST(UnitParser, AccelerationsForGravity) {
  EXPECT_DOUBLE_EQ(granite::io::parse_quantity("-981cm/s2", granite::io::Quantity::acceleration), -9.81);
  EXPECT_DOUBLE_EQ(granite::io::parse_quantity("9.81", granite::io::Quantity::acceleration), 9.81);
  EXPECT_THROW(granite::io::parse_quantity("9.81m/s", granite::io::Quantity::acceleration), granite::io::UnitError);
}
