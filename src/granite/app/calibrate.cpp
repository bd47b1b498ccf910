// `granite calibrate`: the linear contact stiffness for a packing under mean stress (paper eqs 1-8).
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "granite/app/commands.hpp"
#include "granite/contact/calibration.hpp"
#include "granite/io/units.hpp"

namespace granite::app {

namespace {

using io::Quantity;

// Values stay strings until the callback so that every one goes through the unit parser and a
// bad one is reported against its flag.
struct CalibrateOptions {
  std::string young, poisson, radius, pressure;
  std::string contacts_per_cell = "24";
  std::string coordination, solid_fraction, friction_angle;
  bool json = false;
  CLI::Option* young_option = nullptr;
  CLI::Option* poisson_option = nullptr;
  CLI::Option* radius_option = nullptr;
  CLI::Option* pressure_option = nullptr;
  CLI::Option* coordination_option = nullptr;
  CLI::Option* friction_option = nullptr;
};

// What messages call a value: the flag, or for the Python module its keyword.
std::string flag_name(std::string_view flag, bool keywords) {
  if (!keywords) return std::string(flag);
  std::string name(flag.substr(2));
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

double parse_flag(const std::string& flag, const std::string& text, Quantity q) {
  try {
    return io::parse_quantity(text, q);
  } catch (const io::UnitError& e) {
    throw InputError(fmt::format("{}: {}", flag, e.what()));
  }
}

// A value that parsed but lies outside its range; the message repeats what the user typed.
[[noreturn]] void out_of_range(const std::string& flag, std::string_view range, const std::string& text, Quantity q) {
  throw InputError(fmt::format("{} must be {}, got '{}' (units: {})", flag, range, text, io::accepted_units(q)));
}

double positive_flag(const std::string& flag, const std::string& text, Quantity q) {
  const double value = parse_flag(flag, text, q);
  if (!(value > 0.0)) out_of_range(flag, "> 0", text, q);
  return value;
}

// Moduli, stresses and radii within 1e-30..1e30 in SI keep every product of the calibration
// (p r^2 up to 1e90, the contact radius up to 1e50) far inside double range, with margins no real
// material or grain needs.
constexpr double smallest_input = 1e-30, largest_input = 1e30;

double dimensional_flag(const std::string& flag, const std::string& text, Quantity q, std::string_view si_unit) {
  const double value = positive_flag(flag, text, q);
  if (value < smallest_input || value > largest_input)
    out_of_range(flag, fmt::format("in [{:g}, {:g}] {}", smallest_input, largest_input, si_unit), text, q);
  return value;
}

const std::string& require(const std::optional<std::string>& value, std::string_view flag, std::string_view type, std::string_view meaning,
                          Quantity q, bool keywords) {
  if (!value)
    throw InputError(fmt::format("missing {}{}{}: {} (units: {})", flag_name(flag, keywords), keywords ? "" : " ", keywords ? "" : type,
                                 meaning, io::accepted_units(q)));
  return *value;
}

contact::Packing parse_packing(const CalibrationRequest& o) {
  const bool k = o.keywords;
  if (o.coordination || o.solid_fraction) {
    // The command line has already checked that --solid-fraction came with it and --contacts-per-cell did not.
    if (!o.coordination || !o.solid_fraction || o.contacts_per_cell)
      throw InputError(fmt::format("{} and {} go together, without {}", flag_name("--coordination", k), flag_name("--solid-fraction", k),
                                   flag_name("--contacts-per-cell", k)));
    const double z = positive_flag(flag_name("--coordination", k), *o.coordination, Quantity::dimensionless);
    const double phi = parse_flag(flag_name("--solid-fraction", k), *o.solid_fraction, Quantity::dimensionless);
    if (!(phi > 0.0 && phi < 1.0)) out_of_range(flag_name("--solid-fraction", k), "in (0, 1)", *o.solid_fraction, Quantity::dimensionless);
    return contact::GeneralPacking{z, phi};
  }
  const std::string cells = o.contacts_per_cell.value_or("24");
  int count = 0;
  const char* end = cells.data() + cells.size();
  const auto [ptr, ec] = std::from_chars(cells.data(), end, count);
  if (ec != std::errc{} || ptr != end || (count != 12 && count != 24))
    throw InputError(fmt::format("{} must be 12 (eq (7) as printed) or 24 (the true FCC count), got '{}'",
                                 flag_name("--contacts-per-cell", k), cells));
  return contact::FccPacking{count};
}

// A bare number is in degrees here, as friction angles are quoted; "0.436rad" and "25deg" also work.
double parse_friction_angle(const std::string& text, bool keywords) {
  const std::string flag = flag_name("--friction-angle", keywords);
  const double angle = io::has_unit(text) ? parse_flag(flag, text, Quantity::angle)
                                          : parse_flag(flag, text, Quantity::dimensionless) * std::numbers::pi / 180.0;
  if (!(angle >= 0.0 && angle < std::numbers::pi / 2.0))
    throw InputError(fmt::format("{} must be in [0, 90) deg, got '{}' (a bare number is in degrees; "
                                 "units: deg, rad)",
                                 flag, text));
  return angle;
}

struct Row {
  std::string_view name;
  double value;
  std::string_view si_unit;
  Quantity quantity;
};

void print_table(const std::vector<Row>& inputs, const std::vector<Row>& results, std::string_view packing, bool kgf_cm) {
  fmt::print("Linear contact stiffness, {}\n", packing);
  const auto print_row = [kgf_cm](const Row& r) {
    if (kgf_cm && !io::kgf_cm_unit(r.quantity).empty())
      fmt::print("  {:<36}{:>14.6g}  {:<7}{:>14.6g}  {}\n", r.name, r.value, r.si_unit, io::to_kgf_cm(r.value, r.quantity),
                 io::kgf_cm_unit(r.quantity));
    else
      fmt::print("  {:<36}{:>14.6g}  {}\n", r.name, r.value, r.si_unit);
  };
  if (kgf_cm)
    fmt::print("  {:<36}{:>14}  {:<7}{:>14}  {}\n", "quantity", "value", "SI unit", "kgf-cm", "unit");
  else
    fmt::print("  {:<36}{:>14}  {}\n", "quantity", "value", "SI unit");
  for (const Row& r : inputs) print_row(r);
  fmt::print("\n");
  for (const Row& r : results) print_row(r);
}

// The request read and calibrated: its inputs in SI, the packing, the friction angle (when given)
// and the results.
struct Calibrated {
  contact::CalibrationInput in;
  std::optional<double> friction_angle;
  contact::Calibration cal;
};

Calibrated calibrate_request(const CalibrationRequest& o) {
  const bool k = o.keywords;
  const std::string& young = require(o.young, "--young", "E", "Young's modulus of the particles, > 0", Quantity::pressure, k);
  const std::string& poisson = require(o.poisson, "--poisson", "NU", "Poisson's ratio, in (-1, 0.5)", Quantity::dimensionless, k);
  const std::string& radius = require(o.radius, "--radius", "R", "sphere radius, > 0", Quantity::length, k);
  const std::string& pressure = require(o.pressure, "--pressure", "P", "mean stress, > 0", Quantity::pressure, k);

  Calibrated c;
  contact::CalibrationInput& in = c.in;
  in.young = dimensional_flag(flag_name("--young", k), young, Quantity::pressure, "Pa");
  in.poisson = parse_flag(flag_name("--poisson", k), poisson, Quantity::dimensionless);
  if (!(in.poisson > -1.0 && in.poisson < 0.5)) out_of_range(flag_name("--poisson", k), "in (-1, 0.5)", poisson, Quantity::dimensionless);
  in.radius = dimensional_flag(flag_name("--radius", k), radius, Quantity::length, "m");
  in.pressure = dimensional_flag(flag_name("--pressure", k), pressure, Quantity::pressure, "Pa");
  in.packing = parse_packing(o);
  if (o.friction_angle) c.friction_angle = parse_friction_angle(*o.friction_angle, k);

  try {
    c.cal = contact::calibrate(in);
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("calibrate: {} ({} / {} = {:.3g})", e.what(), flag_name("--pressure", k), flag_name("--young", k),
                                 in.pressure / in.young));
  }
  const contact::Calibration& cal = c.cal;
  for (const double x : {cal.normal_force, cal.overlap, cal.hertz_overlap, cal.branch_length, cal.contact_radius,
                         cal.normal_stiffness, cal.tangential_stiffness, cal.kt_over_kn})
    if (!std::isfinite(x) || !(x > 0.0))
      throw InputError(fmt::format("calibrate: no finite result for {} {} {} {} {} {} ({} / {} = {:.3g}): bring them nearer to real grains",
                                   flag_name("--young", k), young, flag_name("--radius", k), radius, flag_name("--pressure", k),
                                   pressure, flag_name("--pressure", k), flag_name("--young", k), in.pressure / in.young));
  return c;
}

nlohmann::ordered_json calibration_json(const Calibrated& c) {
  const contact::CalibrationInput& in = c.in;
  const contact::Calibration& cal = c.cal;
  nlohmann::ordered_json j;
  j["units"] = "SI";
  j["young"] = in.young;
  j["poisson"] = in.poisson;
  j["radius"] = in.radius;
  j["pressure"] = in.pressure;
  if (const auto* fcc = std::get_if<contact::FccPacking>(&in.packing)) {
    j["packing"] = "fcc";
    j["contacts_per_cell"] = fcc->contacts_per_cell;
  } else {
    const auto& general = std::get<contact::GeneralPacking>(in.packing);
    j["packing"] = "general";
    j["coordination"] = general.coordination;
    j["solid_fraction"] = general.solid_fraction;
  }
  const double mu = std::tan(c.friction_angle.value_or(0.0));
  if (c.friction_angle) {
    j["friction_angle"] = *c.friction_angle;
    j["friction_coefficient"] = mu;
  }
  j["normal_force"] = cal.normal_force;
  j["overlap"] = cal.overlap;
  j["hertz_overlap"] = cal.hertz_overlap;
  j["branch_length"] = cal.branch_length;
  j["contact_radius"] = cal.contact_radius;
  j["normal_stiffness"] = cal.normal_stiffness;
  j["tangential_stiffness"] = cal.tangential_stiffness;
  j["kt_over_kn"] = cal.kt_over_kn;
  if (c.friction_angle) j["coulomb_limit"] = mu * cal.normal_force;
  return j;
}

std::optional<std::string> given(const CLI::Option* option, const std::string& value) {
  return option->count() > 0 ? std::optional(value) : std::nullopt;
}

void run_calibrate(const CalibrateOptions& o) {
  CalibrationRequest request;
  request.young = given(o.young_option, o.young);
  request.poisson = given(o.poisson_option, o.poisson);
  request.radius = given(o.radius_option, o.radius);
  request.pressure = given(o.pressure_option, o.pressure);
  if (given(o.coordination_option, o.coordination)) {
    request.coordination = o.coordination;
    request.solid_fraction = o.solid_fraction;
  } else {
    request.contacts_per_cell = o.contacts_per_cell;
  }
  if (o.friction_option->count() > 0) request.friction_angle = o.friction_angle;
  const Calibrated c = calibrate_request(request);
  if (o.json) {
    fmt::print("{}\n", calibration_json(c).dump(2));
    return;
  }
  const contact::CalibrationInput& in = c.in;
  const contact::Calibration& cal = c.cal;
  const bool friction = c.friction_angle.has_value();
  const double friction_angle = c.friction_angle.value_or(0.0);
  const double mu = std::tan(friction_angle);
  const auto* fcc = std::get_if<contact::FccPacking>(&in.packing);

  std::vector<Row> inputs{{"Young's modulus E", in.young, "Pa", Quantity::pressure},
                          {"Poisson's ratio nu", in.poisson, "-", Quantity::dimensionless},
                          {"sphere radius r", in.radius, "m", Quantity::length},
                          {"mean stress p", in.pressure, "Pa", Quantity::pressure}};
  if (friction) inputs.push_back({"friction angle phi_mu", friction_angle, "rad", Quantity::angle});
  std::vector<Row> results{{"normal contact force p_n", cal.normal_force, "N", Quantity::force},
                           {"contact radius a (eq 1)", cal.contact_radius, "m", Quantity::length},
                           {"linear overlap p_n/k_n (eq 8)", cal.overlap, "m", Quantity::length},
                           {"Hertz overlap (eq 3)", cal.hertz_overlap, "m", Quantity::length},
                           {"normal stiffness k_n (eq 4)", cal.normal_stiffness, "N/m", Quantity::stiffness},
                           {"tangential stiffness k_t (eq 5)", cal.tangential_stiffness, "N/m", Quantity::stiffness},
                           {"k_t/k_n", cal.kt_over_kn, "-", Quantity::dimensionless}};
  if (friction) {
    results.push_back({"friction coefficient mu = tan phi_mu", mu, "-", Quantity::dimensionless});
    results.push_back({"Coulomb limit mu p_n", mu * cal.normal_force, "N", Quantity::force});
  }

  std::string packing;
  if (fcc) {
    packing = fcc->contacts_per_cell == 12 ? "FCC array, 12 contacts per cell (eq (7) as printed)"
                                           : "FCC array, 24 contacts per cell (the true count)";
  } else {
    const auto& general = std::get<contact::GeneralPacking>(in.packing);
    packing = fmt::format("packing with coordination Z = {:g}, solid fraction phi = {:g}", general.coordination,
                          general.solid_fraction);
  }
  const bool kgf_cm = io::uses_kgf_cm(o.young) || io::uses_kgf_cm(o.radius) || io::uses_kgf_cm(o.pressure);
  print_table(inputs, results, packing, kgf_cm);
}

}  // namespace

nlohmann::ordered_json calibrate(const CalibrationRequest& request) { return calibration_json(calibrate_request(request)); }

void add_calibrate_command(CLI::App& app) {
  auto o = std::make_shared<CalibrateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Linear contact stiffness for equal spheres under mean stress p (paper eqs 1-8): the mean normal contact force "
      "p_n of the packing, the Hertz tangent stiffness k_n and the no-slip Mindlin k_t at that force. Values take "
      "units (4.9e10Pa, 5kgf/cm2, 1e-2cm, 0.1mm); a bare number is SI. All flags but the packing and friction are required.");
  o->young_option = cmd->add_option("--young", o->young, "Young's modulus of the particles, > 0 (e.g. 4.9e10Pa, 5e5kgf/cm2)")
                        ->type_name("E");
  o->poisson_option = cmd->add_option("--poisson", o->poisson, "Poisson's ratio, in (-1, 0.5)")->type_name("NU");
  o->radius_option = cmd->add_option("--radius", o->radius, "sphere radius, > 0 (e.g. 1e-2cm, 0.1mm)")->type_name("R");
  o->pressure_option =
      cmd->add_option("--pressure", o->pressure, "mean stress, > 0 (e.g. 490kPa, 5kgf/cm2)")->type_name("P");
  CLI::Option* cells = cmd->add_option("--contacts-per-cell", o->contacts_per_cell,
                                       "FCC array: contacts counted in the cell of eq (7). 12 is eq (7) as printed and "
                                       "reproduces the paper's numbers; 24 (default) is the cell's true count, the one "
                                       "consistent with a DEM run of the same packing (its p_n is about half)")
                           ->type_name("12|24")
                           ->capture_default_str();
  o->coordination_option =
      cmd->add_option("--coordination", o->coordination, "general packing: mean contacts per sphere Z, > 0")->type_name("Z");
  CLI::Option* phi = cmd->add_option("--solid-fraction", o->solid_fraction,
                                     "general packing: solid fraction phi in (0, 1), as a DEM code measures it")
                         ->type_name("PHI");
  o->coordination_option->needs(phi)->excludes(cells);
  phi->needs(o->coordination_option)->excludes(cells);
  o->friction_option = cmd->add_option("--friction-angle", o->friction_angle,
                                       "interparticle friction angle in [0, 90) deg, a bare number in degrees (25, 25deg, "
                                       "0.436rad); reports mu = tan(phi_mu) and the Coulomb limit mu p_n")
                           ->type_name("DEG");
  cmd->add_flag("--json", o->json, "print one JSON object, all values SI");
  cmd->callback([o] { run_calibrate(*o); });
}

}  // namespace granite::app
