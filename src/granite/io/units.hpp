#pragma once
// Numbers with units, as users type them on the command line and in case files: "4.9e10Pa",
// "5 kgf/cm2", "1e-2cm", "m^-1". The paper works in the kgf-cm system, Granite in SI; this parser
// is the one place where the two meet, so every value is checked against the quantity it is for
// (a force given where a pressure is expected is an error, not a silent factor of 1e4).
//
// Grammar: number [spaces] [unit], unit = term {('*' | '.') term} ['/' term {('*' | '.') term}],
// term = symbol [['^'] integer]. Every term after the one '/' is in the denominator. A leading
// "1/" or "/" is allowed ("10/s", "10 1/s"). A bare number is SI.
#include <stdexcept>
#include <string>
#include <string_view>

#include "granite/core/quantity.hpp"

namespace granite::io {

using granite::Quantity;

struct UnitError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// The SI value of text (radians for an angle); throws UnitError on a malformed number, an unknown
// symbol, or a unit whose dimension is not that of expected.
double parse_quantity(std::string_view text, Quantity expected);

// False when text is a bare number, which a caller may read in a unit of its own (a friction
// angle in degrees); true when anything follows the number, or there is no number.
bool has_unit(std::string_view text);

// Whether text's unit uses a kgf-cm system symbol (kgf, gf, cm), so output should echo that
// system. Throws UnitError for malformed text, like parse_quantity.
bool uses_kgf_cm(std::string_view text);

std::string_view quantity_name(Quantity q);
std::string accepted_units(Quantity q);  // a short list for messages

// The kgf-cm system value of an SI force (kgf), length (cm), pressure (kgf/cm2) or stiffness
// (kgf/cm); kgf_cm_unit names it, and is empty for the quantities to_kgf_cm rejects.
double to_kgf_cm(double value, Quantity q);
std::string_view kgf_cm_unit(Quantity q);

}  // namespace granite::io
