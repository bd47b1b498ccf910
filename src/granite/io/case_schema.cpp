// The declared keys of every case-file section but [law] (case_schema.hpp). A key's order is the
// order messages list the known keys in and the reference tables show them.
#include "granite/io/case_schema.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "granite/io/units.hpp"

namespace granite::io {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

// A radius whose cube neither underflows nor overflows, with every mass and time step derived
// from it: a picometre to a billion kilometres.
constexpr Range radius_bounds{1e-12, 1e12, false, false, "in [1e-12, 1e12] m"};
constexpr Range unit_interval_open_closed{0.0, 1.0, true, false, "in (0, 1]"};
constexpr Range unit_interval_open{0.0, 1.0, true, true, "in (0, 1)"};
constexpr Range poisson_bounds{-1.0, 0.5, true, true, "in (-1, 0.5)"};
constexpr Range at_least_one{1.0, inf, false, false, ">= 1"};
constexpr Range lode_bounds{-1.0, 1.0, false, false, "in [-1, 1]"};
// The densest packing of equal spheres is pi / (3 sqrt 2) = 0.7405; a random one stays well below.
constexpr Range solid_fraction_bounds{0.0, 0.74, true, true, "in (0, 0.74)"};
// 90 degrees excluded whatever the rounding of "90deg" to radians.
constexpr Range friction_angle_bounds{0.0, std::numbers::pi / 2 * (1.0 - 1e-12), false, true, "in [0, 90) deg"};
// Integers' bounds, as their messages say them.
constexpr Range positive_integer{1.0, inf, false, false, "> 0"};
constexpr Range at_least_two{2.0, inf, false, false, ">= 2"};

constexpr std::array<std::string_view, 4> packing_kinds{"fcc", "random", "gas", "file"};
constexpr std::array<std::string_view, 1> fcc_only{"fcc"};
constexpr std::array<std::string_view, 1> random_only{"random"};
constexpr std::array<std::string_view, 2> drawn_sizes{"random", "gas"};
constexpr std::array<std::string_view, 3> generated_only{"fcc", "random", "gas"};
constexpr std::array<std::string_view, 1> file_only{"file"};
constexpr std::array<std::string_view, 4> control_kinds{"isotropic", "lode-shear", "mixed", "cyclic"};
constexpr std::array<std::string_view, 1> lode_shear_only{"lode-shear"};
constexpr std::array<std::string_view, 2> mixed_or_cyclic{"mixed", "cyclic"};
constexpr std::array<std::string_view, 1> cyclic_only{"cyclic"};
constexpr std::array<std::string_view, 2> cyclic_holds{"lateral", "mean"};

using K = KeySchema;

// The declarations, each kind with what it needs; `only` and `checked` add to any of them.
constexpr K key_of(std::string_view key, KeyKind kind, Quantity q, Range range, std::string_view fallback, std::string_view doc) {
  K k;
  k.key = key;
  k.kind = kind;
  k.quantity = q;
  k.range = range;
  k.fallback = fallback;
  k.doc = doc;
  return k;
}
constexpr K number(std::string_view key, Quantity q, Range range, std::string_view fallback, std::string_view doc = "") {
  return key_of(key, KeyKind::number, q, range, fallback, doc);
}
constexpr K vector(std::string_view key, Quantity q, Range range, std::string_view fallback, std::string_view doc = "") {
  return key_of(key, KeyKind::vector, q, range, fallback, doc);
}
constexpr K matrix(std::string_view key, Quantity q, std::string_view fallback, std::string_view doc = "") {
  return key_of(key, KeyKind::matrix, q, any_value, fallback, doc);
}
constexpr K list(std::string_view key, Quantity q, Range range, std::string_view fallback, std::string_view doc = "") {
  return key_of(key, KeyKind::list, q, range, fallback, doc);
}
constexpr K integer(std::string_view key, Range range, std::string_view fallback, std::string_view doc = "") {
  return key_of(key, KeyKind::integer, Quantity::dimensionless, range, fallback, doc);
}
constexpr K integers(std::string_view key, Range range, std::string_view fallback, std::string_view doc = "") {
  return key_of(key, KeyKind::integers, Quantity::dimensionless, range, fallback, doc);
}
constexpr K boolean(std::string_view key, std::string_view fallback, std::string_view doc = "") {
  return key_of(key, KeyKind::boolean, Quantity::dimensionless, any_value, fallback, doc);
}
constexpr K string(std::string_view key, std::string_view fallback, std::string_view doc = "") {
  return key_of(key, KeyKind::string, Quantity::dimensionless, any_value, fallback, doc);
}
constexpr K choice(std::string_view key, std::span<const std::string_view> choices, std::string_view fallback,
                   std::string_view doc = "") {
  K k = string(key, fallback, doc);
  k.choices = choices;
  return k;
}
constexpr K table(std::string_view key, const SectionSchema* section, std::string_view fallback, std::string_view doc) {
  K k = key_of(key, KeyKind::table, Quantity::dimensionless, any_value, fallback, doc);
  k.section = section;
  return k;
}
constexpr K tables(std::string_view key, const SectionSchema* section, std::string_view fallback, std::string_view doc) {
  K k = key_of(key, KeyKind::tables, Quantity::dimensionless, any_value, fallback, doc);
  k.section = section;
  return k;
}
// Read by these kinds of its section only.
constexpr K only(std::span<const std::string_view> kinds, K k) {
  k.kinds = kinds;
  return k;
}
// The reader checks more than the key's range (against another key, a name's characters): the
// reference shows `bounds`.
constexpr K checked(std::string_view bounds, K k) {
  k.bounds = bounds;
  return k;
}

constexpr std::array material_keys{
    checked("non-empty, no control characters", string("name", "required", "unique among materials")),
    number("young", Quantity::pressure, positive, "required", "Young's modulus E"),
    number("poisson", Quantity::dimensionless, poisson_bounds, "required", "Poisson's ratio"),
    number("density", Quantity::density, positive, "required"),
    number("friction", Quantity::dimensionless, non_negative, "0", "interparticle friction coefficient mu"),
    number("friction_angle", Quantity::angle, friction_angle_bounds, "—", "instead of `friction`: mu = tan(angle); not both"),
};

constexpr std::array particle_keys{
    vector("position", Quantity::length, any_value, "required"),
    vector("velocity", Quantity::velocity, any_value, "[0, 0, 0]"),
    vector("angular_velocity", Quantity::rate, any_value, "[0, 0, 0]", "rad/s"),
    number("radius", Quantity::length, radius_bounds, "required"),
    checked("a material's name", string("material", "the first material")),
    boolean("track", "false", "written to particles.csv"),
    boolean("fixed", "false", "infinite mass: moves at its `velocity` and `angular_velocity` whatever the forces"),
};

constexpr std::array packing_keys{
    choice("kind", packing_kinds, "required"),
    only(generated_only, checked("a material's name", string("material", "the first material", "the spheres' material"))),
    only(fcc_only, integers("cubes", at_least_one, "required", "`[nx, ny, nz]`; at most 1e8 spheres")),
    only(fcc_only, number("radius", Quantity::length, radius_bounds, "required")),
    only(fcc_only, checked("[0, radius)", number("overlap", Quantity::length, non_negative, "0",
                                                 "between nearest neighbours; 0 = just touching"))),
    only(drawn_sizes, integer("count", at_least_two, "required", "number of spheres")),
    only(drawn_sizes, number("min_radius", Quantity::length, radius_bounds, "—", "uniform radii in [min_radius, max_radius]")),
    only(drawn_sizes, checked(">= min_radius, <= 1e12 m", number("max_radius", Quantity::length, radius_bounds, "—"))),
    only(drawn_sizes, list("radii", Quantity::length, radius_bounds, "—", "instead: listed radii...")),
    only(drawn_sizes, checked(">= 0 each, sum 1 (1e-9)", list("fractions", Quantity::dimensionless, non_negative, "—",
                                                              "...with their number fractions, one per radius"))),
    only(drawn_sizes, integer("seed", non_negative, "1", "the same seed gives the same packing")),
    only(random_only, number("solid_fraction", Quantity::dimensionless, solid_fraction_bounds, "—",
                             "target; exactly one of solid_fraction and pressure")),
    only(random_only, number("pressure", Quantity::pressure, positive, "—", "target mean stress")),
    only(random_only,
         number("packing_friction", Quantity::dimensionless, non_negative, "0", "friction coefficient while packing")),
    only(random_only, number("unbalanced_force", Quantity::dimensionless, unit_interval_open, "1e-3",
                             "relaxation tolerance at the end of packing")),
    only(file_only, string("from", "required",
                           "a run's output directory (its `state.bin`), or a `state.bin`, `checkpoint.bin` or `fault.bin`; "
                           "relative to the case file's folder")),
    only(file_only, boolean("contacts", "true",
                            "keep the saved contacts and their histories (the saved run's law and walls); false: every "
                            "contact starts afresh")),
};

constexpr std::array wall_keys{
    checked("non-empty, no `,` `\"` or control characters", string("name", "required", "unique among walls; stages refer to it; a field of walls.csv")),
    vector("point", Quantity::length, any_value, "required", "a point of the plane"),
    checked("non-zero", vector("normal", Quantity::dimensionless, any_value, "required",
                               "into the domain; normalised on reading (any magnitude: scaled by its largest component first)")),
    vector("velocity", Quantity::velocity, any_value, "[0, 0, 0]"),
    checked("a material's name", string("material", "the first material")),
    boolean("rigid", "true", "a rigid wall adds no compliance"),
    checked("in [1e-12, 1e12] m; the cell periodic along the wall's plane",
            number("glued_radius", Quantity::length, radius_bounds, "— (smooth)",
                   "a rough wall: fixed spheres of this radius glued to the plane in a square lattice")),
};

constexpr std::array cell_keys{
    boolean("periodic", "true", "false: no periodicity, `size` only bounds a `gas` packing"),
    checked("some of `x` `y` `z`, each once", string("periodic_axes", "`xyz`", "periodic along these axes only (a box: give `size`)")),
    vector("size", Quantity::length, positive, "—", "an orthogonal box"),
    checked("right-handed, non-degenerate",
            matrix("edges", Quantity::length, "—", "the three edge vectors, i.e. the columns of H")),
    matrix("velocity_gradient", Quantity::rate, "all zero", "L, row-major `L[i][j]`; dH/dt = L H; needs `periodic = true`"),
};

constexpr std::array integration_keys{
    number("time_step", Quantity::time, positive, "chosen", "absent: `time_step_fraction` x the critical estimate"),
    number("time_step_fraction", Quantity::dimensionless, unit_interval_open_closed, "0.2"),
    number("local_damping", Quantity::dimensionless, unit_interval_closed_open, "0", "Cundall's non-viscous damping"),
    number("mass_scaling", Quantity::dimensionless, at_least_one, "1", "density multiplier"),
    vector("gravity", Quantity::acceleration, any_value, "[0, 0, 0]", "m/s2"),
    checked("(0, 10 x the largest diameter]",
            number("skin", Quantity::length, positive, "chosen", "Verlet skin; absent: 0.1 x the mean diameter")),
    boolean("affine", "false", "particles follow the cell's deformation"),
    boolean("allow_initial_overlap", "false", "skip the overlap checks above"),
    number("max_overlap", Quantity::dimensionless, unit_interval_open_closed, "0.05",
           "a contact overlapping more than this x the smaller radius stops the run (exit 3)"),
    boolean("allow_unstable_time_step", "false", "accept a `time_step` above 2 x the critical estimate"),
    number("energy_error_limit", Quantity::dimensionless, positive, "0.2",
           "the run stops (exit 3) once the energy balance shows more than this fraction of its scale created from nothing"),
};

constexpr std::array strain_keys{
    choice("component", strain_components, "required", "engineering strain, compression positive"),
    checked("non-zero, within +-100; below 1 for `xx` `yy` `zz`",
            number("value", Quantity::dimensionless, any_value, "required (or change)",
                   "the strain from the run's start that ends the stage (`\"1%\"` is accepted)")),
    checked("non-zero, within +-100; the target below 1 for `xx` `yy` `zz`",
            number("change", Quantity::dimensionless, any_value, "—",
                   "instead of value: the strain change from the stage's start that ends the stage")),
};

constexpr std::array control_component_keys{
    number("stress", Quantity::pressure, any_value, "—", "the stress the component is servoed to; not with `strain_rate`"),
    number("strain_rate", Quantity::rate, any_value, "—", "the strain rate the component follows"),
};

}  // namespace

namespace schema {
const SectionSchema strain{"stage.strain", "", {}, strain_keys};
const SectionSchema control_component{"stage.control.component", "", {}, control_component_keys};
}  // namespace schema

namespace {

// The six components, alike but for their key and default (control::StressPath: the shear ones
// held at zero stress).
constexpr K control_component_key(std::string_view key, std::string_view fallback) {
  return only(mixed_or_cyclic, table(key, &schema::control_component, fallback, "`{ stress = ... }` or `{ strain_rate = ... }`"));
}

constexpr std::array control_keys{
    choice("kind", control_kinds, "required"),
    number("mean_stress", Quantity::pressure, positive, "required (mixed, cyclic: none)",
           "p; for mixed only the reference for `stress_tolerance`; cyclic with `hold = \"mean\"`: the p held (absent: "
           "p at the stage's start)"),
    only(lode_shear_only, number("lode", Quantity::dimensionless, lode_bounds, "required", "Lode parameter mu_sigma")),
    only(lode_shear_only,
         checked("!= 0", number("axial_strain_rate", Quantity::rate, any_value, "required", "compression rate of x"))),
    only(cyclic_only, choice("component", strain_components, "xx",
                             "the strain driven in cycles: a normal one (cyclic triaxial) or a shear one (cyclic simple shear)")),
    only(cyclic_only, number("amplitude", Quantity::dimensionless, positive, "required",
                             "A: the strain swings between -A and +A about its value at the stage's start; a shear "
                             "component's is the engineering shear strain gamma = 2 eps_ij (`\"0.01%\"` is accepted)")),
    only(cyclic_only, integer("cycles", positive_integer, "required", "full cycles after the first loading to +A")),
    only(cyclic_only, number("strain_rate", Quantity::rate, positive, "required (or period)", "the rate of the driven strain")),
    only(cyclic_only, number("period", Quantity::time, positive, "—", "instead of strain_rate: one cycle's time, 4 A / rate")),
    only(cyclic_only, choice("hold", cyclic_holds, "lateral",
                             "normal component: `lateral` holds the two other normal stresses, `mean` servos them "
                             "together to keep p")),
    only(cyclic_only, integer("rows_per_cycle", positive_integer, "200",
                              "history rows per cycle at least: the stage's output interval is cut to fit")),
    number("max_strain_rate", Quantity::rate, non_negative, "0", "cap on servo-driven rates; 0 = none"),
    number("relaxation_steps", Quantity::dimensionless, at_least_one, "100", "servo time constant, in steps"),
    number("stress_tolerance", Quantity::dimensionless, unit_interval_open, "1e-4",
           "\\|sigma - target\\| / p that counts as reached"),
    control_component_key("xx", "strain_rate 0; cyclic: stress held"),
    control_component_key("yy", "strain_rate 0; cyclic: stress held"),
    control_component_key("zz", "strain_rate 0; cyclic: stress held"),
    control_component_key("xy", "stress 0"),
    control_component_key("yz", "stress 0"),
    control_component_key("xz", "stress 0"),
};

}  // namespace

namespace schema {
const SectionSchema control{"stage.control", "control", control_kinds, control_keys};
}  // namespace schema

namespace {
constexpr std::array wall_servo_keys{
    // Its keys are the walls' names, which the reader checks.
    table("stress", nullptr, "required", "wall name = normal stress (compression positive): `{ top = \"100 kPa\" }`"),
    number("relaxation_steps", Quantity::dimensionless, at_least_one, "100", "a stress gap is closed in about this many steps"),
    number("max_strain_rate", Quantity::rate, positive, "1e-5 per step",
           "cap on the strain rate a wall imposes on the sample (compression positive)"),
    number("stress_tolerance", Quantity::dimensionless, unit_interval_open, "1e-3",
           "\\|sigma - target\\| / target that counts as on target, for `stress_reached`"),
};
}  // namespace

namespace schema {
const SectionSchema wall_servo{"stage.wall_servo", "", {}, wall_servo_keys};
}  // namespace schema

namespace {

constexpr std::array stage_keys{
    checked("non-empty, no `,` `\"` or control characters",
            string("name", "`stage-N`", "unique; N counts from 1; written in history.csv's `stage` column")),
    number("duration", Quantity::time, positive, "—", "end condition: simulated time"),
    checked("(0, 10^15]", integer("steps", positive_integer, "—", "end condition: time steps")),
    number("unbalanced_force", Quantity::dimensionless, unit_interval_open, "—",
           "end condition: mean resultant / mean contact force"),
    table("strain", &schema::strain, "—", "end condition: `{ component = \"zz\", value = 0.01 }` (or `change`), below"),
    boolean("stress_reached", "false", "end condition: the control's stresses are on target; needs `control`"),
    matrix("velocity_gradient", Quantity::rate, "the cell's", "replaces L for this stage; needs a periodic cell"),
    vector("gravity", Quantity::acceleration, any_value, "integration's", "m/s2"),
    // Its keys are the walls' names, which the reader checks.
    table("wall_velocity", nullptr, "—", "wall name = velocity vector: `{ floor = [0, 0, 0.1] }`"),
    table("control", &schema::control, "—", "a stress-path control, below; needs a cell periodic along x, y and z"),
    table("wall_servo", &schema::wall_servo, "—", "walls servoed to normal stresses, below"),
};

constexpr std::array output_keys{
    integer("interval", positive_integer, "100", "steps between history rows"),
    integer("vtk_interval", non_negative, "0", "steps between VTK snapshots; 0 = first and last only"),
    boolean("vtk", "true", "VTK snapshots in `vtk/`, each with its contacts table (docs/output.md)"),
    boolean("progress", "true",
            "progress of a random packing and each stage on stderr: a line rewritten on a terminal; else a line per tenth, or "
            "per minute (docs/output.md)"),
    integer("checkpoint_interval", non_negative, "100000",
            "steps between checkpoints (`checkpoint.bin`); 0 = only on SIGINT/SIGTERM"),
};

}  // namespace

namespace schema {
const SectionSchema material{"material", "", {}, material_keys};
const SectionSchema particle{"particle", "", {}, particle_keys};
const SectionSchema packing{"packing", "packing", packing_kinds, packing_keys, true};
const SectionSchema wall{"wall", "", {}, wall_keys};
const SectionSchema cell{"cell", "", {}, cell_keys};
const SectionSchema integration{"integration", "", {}, integration_keys};
const SectionSchema stage{"stage", "", {}, stage_keys};
const SectionSchema output{"output", "", {}, output_keys};
}  // namespace schema

namespace {

constexpr std::array root_keys{
    checked("non-empty, at most 128 characters; no `/`, `\\` or control characters; not `.` or `..`",
            string("name", "the file's stem (or `case`)", "the default output directory, `results/<name>`")),
    tables("material", &schema::material, "required", "the materials, at least one"),
    // Its keys are the laws' parameters (contact/law_schema.hpp), which the reader checks.
    table("law", nullptr, "required", "the contact law and its parameters"),
    tables("particle", &schema::particle, "—", "explicit particles; or a `[packing]`"),
    table("packing", &schema::packing, "—", "a particle generator, instead of `[[particle]]`"),
    tables("wall", &schema::wall, "—", "rigid planes"),
    table("cell", &schema::cell, "—", "the periodic cell; without it the domain is not periodic"),
    table("integration", &schema::integration, "—", "time step, damping, gravity, Verlet skin"),
    tables("stage", &schema::stage, "required", "the stages, at least one, run in order"),
    table("output", &schema::output, "—", "what is written, and how often"),
};

}  // namespace

namespace schema {
const SectionSchema root{"", "", {}, root_keys};
}  // namespace schema

const KeySchema* SectionSchema::find(std::string_view key) const {
  const auto it = std::find_if(keys.begin(), keys.end(), [&](const KeySchema& k) { return k.key == key; });
  return it == keys.end() ? nullptr : &*it;
}

const KeySchema& SectionSchema::at(std::string_view key) const {
  if (const KeySchema* k = find(key)) return *k;
  throw std::logic_error(fmt::format("the case reader reads '{}', which section '{}' does not declare", key, name));
}

std::vector<std::string_view> SectionSchema::names() const {
  std::vector<std::string_view> out;
  for (const KeySchema& k : keys) out.push_back(k.key);
  return out;
}

bool SectionSchema::reads(const KeySchema& k, std::string_view kind) {
  return k.kinds.empty() || std::find(k.kinds.begin(), k.kinds.end(), kind) != k.kinds.end();
}

namespace {
constexpr std::array units{
    Unit{Quantity::dimensionless, Unit::normal, "a number", "numbers", ""},
    Unit{Quantity::length, Unit::normal, "a length", "lengths", "m"},
    Unit{Quantity::pressure, Unit::normal, "a pressure", "pressures", "Pa"},
    Unit{Quantity::density, Unit::normal, "a density", "densities", "kg/m3"},
    Unit{Quantity::stiffness, Unit::normal, "a stiffness", "stiffnesses", "N/m"},
    Unit{Quantity::time, Unit::normal, "a time", "times", "s"},
    Unit{Quantity::velocity, Unit::normal, "a velocity", "velocities", "m/s"},
    Unit{Quantity::rate, Unit::normal, "a rate", "rates", "1/s"},
    Unit{Quantity::angle, Unit::degrees, "an angle", "angles", "deg"},
    Unit{Quantity::acceleration, Unit::normal, "an acceleration", "accelerations", "m/s2"},
    Unit{Quantity::rotational_stiffness, Unit::normal, "a rotational stiffness", "rotational stiffnesses", "N*m/rad"},
};
}  // namespace

const Unit& unit_of(Quantity q) {
  for (const Unit& u : units)
    if (u.quantity == q) return u;
  throw std::logic_error(fmt::format("no case-file value is read as {}", quantity_name(q)));
}

}  // namespace granite::io
