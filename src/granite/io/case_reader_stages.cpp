// The case reader's stages, with their controls and servos (case_reader.hpp).
#include "granite/io/case_reader.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "granite/control/stress_path.hpp"
#include "granite/core/clip.hpp"
#include "granite/engine/runner.hpp"
#include "granite/io/checkpoint.hpp"
#include "granite/io/units.hpp"

namespace granite::io::case_reader {

void Reader::read_stages() {
  std::vector<Table> tables = root_.tables("stage", max_stages, "a checkpoint records each");
  if (tables.empty()) {
    if (root_.has("stage")) root_.fail("stage", "expected at least one stage");
    cx_.fail(1, "key 'stage': missing: add at least one [[stage]] table");
  }
  for (std::size_t index = 0; index < tables.size(); ++index) {
    Table& t = tables[index];
    engine::StageSetup stage;
    stage.name = t.has("name") ? t.name("name", NameUse::csv_field) : fmt::format("stage-{}", index + 1);
    for (std::size_t i = 0; i < s_.stages.size(); ++i)
      if (s_.stages[i].name == stage.name) {
        const std::string message = fmt::format("duplicate stage name \"{}\" (stage[{}] has it)", stage.name, i);
        if (t.has("name")) t.fail("name", message);
        cx_.fail(t.line(), fmt::format("key '{}': {}", t.path(), message));
      }

    engine::StageEnd& end = stage.end;
    Line strain_value_line = 0;
    end.duration = t.number("duration");
    end.steps = t.integer("steps");
    end.unbalanced_force = t.number("unbalanced_force");
    end.stress_reached = t.boolean("stress_reached").value_or(false);
    if (std::optional<Table> strain = t.table("strain")) {
      engine::StageEnd::Strain st;
      const std::optional<std::string> component = strain->string("component");
      if (!component) strain->fail_missing("component", "one of xx yy zz xy yz xz");
      const std::span<const std::string_view> components = strain->declared("component", KeyKind::string).choices;
      const auto it = std::find(components.begin(), components.end(), *component);
      if (it == components.end())
        strain->fail("component", fmt::format("unknown strain component \"{}\"{}", clipped(*component),
                                              hint(*component, components, "expected one of")));
      st.component = static_cast<int>(it - components.begin());
      if (strain->has("value") && strain->has("change"))
        strain->fail(strain->line("value") >= strain->line("change") ? "value" : "change",
                     "give value (the strain from the run's start) or change (from the stage's start), not both");
      st.change = strain->has("change");
      const char* const key = st.change ? "change" : "value";
      st.value = st.change ? *strain->number("change") : strain->required_number("value");
      if (st.value == 0.0) strain->fail(key, "expected a non-zero strain, got 0");
      if (std::abs(st.value) > max_strain)
        strain->fail(key, fmt::format("expected a strain within +-{}, got {}", max_strain, format_double(st.value)));
      if (st.component < 3 && st.value >= 1.0)
        strain->fail(key, fmt::format("expected a normal strain below 1 (compression positive: 1 shrinks the cell's "
                                      "edge to nothing, so it is never reached), got {}",
                                      format_double(st.value)));
      if (!strain_measured(st.component))
        t.fail("strain", fmt::format("{} needs a cell periodic along {} or, for a normal strain, two walls across the axis: "
                                     "the strain is the cell's deformation or the change of the walls' gap",
                                     strain_components[st.component], st.component < 3 ? "that axis" : "both its axes"));
      strain_value_line = strain->line(key);
      strain->finish();
      end.strain = st;
    }
    if (end.steps && *end.steps > engine::max_stage_steps)
      t.fail("steps", fmt::format("expected at most {} steps, got {}", engine::max_stage_steps, *end.steps));
    if (end.duration && s_.integration.time_step > 0.0 &&
        !(*end.duration / s_.integration.time_step <= static_cast<double>(engine::max_stage_steps)))
      t.fail("duration",
             fmt::format("{:.6g} s is {:.3g} time steps of {:.6g} s, more than the {} a stage may take", *end.duration,
                         *end.duration / s_.integration.time_step, s_.integration.time_step, engine::max_stage_steps));

    if (const auto gradient = t.matrix("velocity_gradient")) {
      if (!s_.cell.periodic) t.fail("velocity_gradient", "needs a periodic cell: add [cell] with periodic = true");
      check_gradient(t, "velocity_gradient", *gradient);
      stage.velocity_gradient = *gradient;
    }
    if (std::optional<Table> control = t.table("control")) {
      if (t.has("velocity_gradient"))
        t.fail(t.line("velocity_gradient") >= t.line("control") ? "velocity_gradient" : "control",
               "give control or velocity_gradient, not both: the control sets the cell's velocity gradient");
      if (!s_.cell.periodic)
        cx_.fail(control->line(), fmt::format("key '{}': a stress-path control needs a periodic cell: add [cell] "
                                              "with periodic = true, or a [packing]",
                                              control->path()));
      if (!fully_periodic())
        cx_.fail(control->line(), fmt::format("key '{}': a stress-path control servoes the cell, which is periodic along {} "
                                              "only: servo the walls with the stage's wall_servo instead",
                                              control->path(), periodic_axes()));
      stage.control = read_control(*control, stage.cyclic);
    }
    if (stage.cyclic) {
      if (end.stress_reached) t.fail("stress_reached", "a cyclic control ends after its cycles: remove stress_reached");
      if (end.strain) t.fail("strain", "a cyclic control ends after its cycles: remove the strain end condition");
      if (end.unbalanced_force) t.fail("unbalanced_force", "a cyclic control ends after its cycles: remove unbalanced_force");
    }
    // A control needs a cell periodic along x, y and z, which takes no walls: a stage has one or
    // the other.
    if (std::optional<Table> servo = t.table("wall_servo")) stage.wall_servo = read_wall_servo(*servo);
    if (end.stress_reached) {
      if (!stage.control && !stage.wall_servo)
        t.fail("stress_reached", "needs a stress-path control or a wall_servo: add one to the stage");
      if (stage.control && !servos_normal_stress(*stage.control))
        t.fail("stress_reached", "the mixed control servos no normal stress: give xx, yy or zz a stress");
    }
    if ((stage.control || stage.wall_servo) && end.unbalanced_force && !end.stress_reached)
      t.fail("unbalanced_force",
             "under a control, unbalanced_force only adds an equilibrium condition to "
             "stress_reached: set stress_reached = true, or remove it");
    if (!end.duration && !end.steps && !end.unbalanced_force && !end.strain && !end.stress_reached && !stage.cyclic)
      cx_.fail(t.line(), fmt::format("key '{}': no end condition: give at least one of duration, steps, "
                                     "unbalanced_force, strain, stress_reached",
                                     t.path()));
    // The first stage starts from the undeformed cell, so a target behind its loading is known now
    // (later stages are checked as they start, engine/runner.cpp).
    if (index == 0 && end.strain && !(end.strain->component < 3 && bounds()[end.strain->component].walled())) {
      const Mat3 gradient = stage.velocity_gradient.value_or(s_.cell.velocity_gradient);
      const double rate = engine::driven_strain_rate(stage, gradient, Mat3::identity());
      if (!engine::strain_target_reachable(rate, 0.0, end.strain->value))
        cx_.fail_key(strain_value_line, t.key_path("strain") + (end.strain->change ? ".change" : ".value"),
                     fmt::format("{} can never be reached: the stage drives strain {} at {:.3g} /s (compression "
                                 "positive) from 0{}",
                                 format_double(end.strain->value), strain_components[end.strain->component], rate,
                                 rate == 0.0 ? "" : ", away from the target: flip the sign of the target or of the rate"));
    }
    stage.gravity = t.vector("gravity");
    if (std::optional<Table> walls = t.table("wall_velocity")) read_wall_velocities(*walls, stage);
    if (stage.wall_servo) check_servoed_velocities(t, stage);
    t.finish();
    s_.stages.push_back(std::move(stage));
  }
}

bool Reader::strain_measured(int component) const {
  static constexpr int row[6] = {0, 1, 2, 0, 1, 0}, column[6] = {0, 1, 2, 1, 2, 2};
  const int i = row[component], j = column[component];
  if (s_.cell.periodic && s_.cell.axes[i] && s_.cell.axes[j]) return true;
  return i == j && bounds()[i].walled();
}

engine::WallServoSetup Reader::read_wall_servo(Table& servo) {
  engine::WallServoSetup w;
  std::optional<Table> stress = servo.table("stress");
  if (!stress) servo.fail_missing("stress", "wall name = normal stress, such as { top = \"100 kPa\" }");
  std::vector<std::string> names;
  for (const auto& wall : s_.walls) names.push_back(wall.name);
  const engine::DomainBounds b = bounds();
  for (auto&& [k, v] : stress->raw()) {
    const std::string name(k.str());
    stress->get(name);
    const auto it = std::find(names.begin(), names.end(), name);
    const std::string path = stress->key_path(name);
    if (it == names.end())
      cx_.fail_key(line_of(v), path,
                   fmt::format("unknown wall \"{}\"{}", clipped(name),
                               names.empty() ? std::string("; there are no walls") : hint(name, names, "walls")));
    const std::size_t index = static_cast<std::size_t>(it - names.begin());
    const int axis = engine::normal_axis(s_.walls[index].normal);
    if (axis < 0 || !b[axis].walled() || !b[(axis + 1) % 3].bounded() || !b[(axis + 2) % 3].bounded())
      cx_.fail_key(line_of(v), path,
                   fmt::format("wall '{}' cannot be servoed: a servoed wall is normal to x, y or z, faces another wall across "
                               "that axis (the sample's length), and its plane's two axes are periodic or walled too (its "
                               "area)",
                               name));
    const double target = value_of(cx_, v, path, unit_of(Quantity::pressure), positive);
    w.walls.push_back({index, target});
  }
  if (w.walls.empty()) cx_.fail(stress->line(), fmt::format("key '{}': expected at least one wall = stress", stress->path()));
  stress->finish();
  w.relaxation_steps = servo.number_or("relaxation_steps", w.relaxation_steps);
  w.max_strain_rate = servo.number_or("max_strain_rate", w.max_strain_rate);
  w.stress_tolerance = servo.number_or("stress_tolerance", w.stress_tolerance);
  servo.finish();
  return w;
}

void Reader::check_servoed_velocities(Table& t, const engine::StageSetup& stage) const {
  for (const auto& [wall, velocity] : stage.wall_velocities)
    for (const engine::WallStress& servoed : stage.wall_servo->walls)
      if (servoed.wall == wall && dot(velocity, s_.walls[wall].normal) != 0.0)
        t.fail("wall_velocity", fmt::format("wall '{}' is servoed in this stage, so its velocity along its normal is the "
                                            "servo's: give wall_velocity.{} only the components in its plane",
                                            s_.walls[wall].name, s_.walls[wall].name));
}

bool Reader::servos_normal_stress(const control::StressPath& path) {
  if (path.kind != control::StressPath::Kind::mixed) return true;
  return std::any_of(path.components.begin(), path.components.begin() + 3,
                     [](const control::ComponentTarget& c) { return c.kind == control::ComponentTarget::stress; });
}

int Reader::choice_index(Table& t, std::string_view key, int fallback, std::string_view what) {
  const std::optional<std::string> given = t.string(key);
  if (!given) return fallback;
  const std::span<const std::string_view> choices = t.declared(key, KeyKind::string).choices;
  const auto it = std::find(choices.begin(), choices.end(), *given);
  if (it == choices.end())
    t.fail(key, fmt::format("unknown {} \"{}\"{}", what, clipped(*given), hint(*given, choices, "expected one of")));
  return static_cast<int>(it - choices.begin());
}

control::CyclicLoading Reader::read_cyclic(Table& c, control::StressPath& path) {
  control::CyclicLoading cyc;
  cyc.component = choice_index(c, "component", 0, "strain component");
  cyc.amplitude = c.required_number("amplitude");
  if (cyc.component < 3 && cyc.amplitude >= 0.5)
    c.fail("amplitude", fmt::format("expected a normal strain amplitude below 0.5, got {}", format_double(cyc.amplitude)));
  cyc.cycles = c.integer("cycles").value_or(0);
  if (!c.has("cycles")) c.fail_missing("cycles", "the number of full cycles, >= 1");
  if (c.has("strain_rate") && c.has("period"))
    c.fail(c.line("strain_rate") >= c.line("period") ? "strain_rate" : "period", "give strain_rate or period, not both");
  if (const auto period = c.number("period"))
    cyc.strain_rate = 4.0 * cyc.amplitude / *period;
  else if (const auto rate = c.number("strain_rate"))
    cyc.strain_rate = *rate;
  else
    c.fail_missing("strain_rate", "give strain_rate or period");
  cyc.constant_mean = choice_index(c, "hold", 0, "hold") == 1;
  if (cyc.constant_mean && cyc.shear())
    c.fail("hold", fmt::format("hold = \"mean\" needs a normal component (xx, yy, zz); {} is a shear strain: its normal "
                               "stresses are held",
                               strain_components[cyc.component]));
  cyc.rows_per_cycle = c.integer("rows_per_cycle").value_or(cyc.rows_per_cycle);
  if (cyc.constant_mean) {
    path.kind = control::StressPath::Kind::constant_mean;
    path.driven = cyc.component;
    path.mean_stress = c.number_or("mean_stress", 0.0);  // 0: p at the stage's start
  } else {
    path.kind = control::StressPath::Kind::mixed;
    path.mean_stress = 0.0;
    for (int k = 0; k < 3; ++k) cyc.hold_start[k] = k != cyc.component;  // unless the case gives a stress below
    if (c.has("mean_stress"))
      c.fail("mean_stress",
             "a cyclic control holds p only with hold = \"mean\"; with the default hold = \"lateral\" the "
             "other normal stresses keep their values (give them as yy = { stress = ... } to set them)");
  }
  return cyc;
}

control::StressPath Reader::read_control(Table& c, std::optional<control::CyclicLoading>& cyclic) {
  control::StressPath path;
  const std::string kind = read_kind(c);
  if (kind == "cyclic") {
    cyclic = read_cyclic(c, path);
  } else if (kind == "mixed") {
    path.kind = control::StressPath::Kind::mixed;
    path.mean_stress = c.number_or("mean_stress", 0.0);  // a reference only
  } else {
    path.kind = kind == "isotropic" ? control::StressPath::Kind::isotropic : control::StressPath::Kind::lode_shear;
    path.mean_stress = c.required_number("mean_stress");
  }
  if (path.kind == control::StressPath::Kind::lode_shear) {
    path.lode = c.required_number("lode");
    path.axial_strain_rate = c.required_number("axial_strain_rate");
    if (path.axial_strain_rate == 0.0) c.fail("axial_strain_rate", "expected a non-zero rate, got 0");
  }
  path.max_strain_rate = c.number_or("max_strain_rate", path.max_strain_rate);
  path.relaxation_steps = c.number_or("relaxation_steps", path.relaxation_steps);
  path.stress_tolerance = c.number_or("stress_tolerance", path.stress_tolerance);
  if (path.kind == control::StressPath::Kind::mixed || cyclic)
    for (std::size_t k = 0; k < strain_components.size(); ++k) {
      const std::string_view name = strain_components[k];
      const toml::node* n = c.get(name);
      if (n == nullptr) continue;  // StressPath's default: strain rate 0 (normal), stress 0 (shear)
      if (cyclic && static_cast<int>(k) == cyclic->component)
        c.fail(name, fmt::format("{} is the cyclic component, driven between -amplitude and +amplitude: it cannot also "
                                 "follow a stress or a rate of its own",
                                 name));
      if (cyclic && cyclic->constant_mean && k < 3)
        c.fail(name, fmt::format("with hold = \"mean\" the normal components other than the cyclic one are servoed to keep "
                                 "p: {} cannot follow a stress or a rate of its own",
                                 name));
      const auto* table = n->as_table();
      if (table == nullptr)
        c.fail(name, fmt::format("expected a table such as {{ stress = \"5kgf/cm2\" }} or {{ strain_rate = 0 }}, got {}",
                                 describe(*n)));
      Table component(cx_, *table, c.key_path(name), c.declared(name, KeyKind::table).section);
      if (component.has("stress") && component.has("strain_rate"))
        component.fail(component.line("stress") >= component.line("strain_rate") ? "stress" : "strain_rate",
                       "give stress or strain_rate, not both");
      control::ComponentTarget& target = path.components[k];
      if (cyclic) cyclic->hold_start[k] = false;
      if (const auto stress = component.number("stress")) {
        target = {control::ComponentTarget::stress, *stress};
      } else if (const auto rate = component.number("strain_rate")) {
        target = {control::ComponentTarget::strain_rate, *rate};
      } else {
        component.fail_missing("stress", "give stress or strain_rate");
      }
      component.finish();
    }
  c.finish();
  return path;
}

void Reader::read_wall_velocities(Table& walls, engine::StageSetup& stage) {
  std::vector<std::string> names;
  for (const auto& w : s_.walls) names.push_back(w.name);
  for (auto&& [k, v] : walls.raw()) {
    const std::string_view name = k.str();
    walls.get(name);
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      const std::string known = names.empty() ? std::string("; there are no walls") : hint(name, names, "walls");
      cx_.fail(line_at(k.source()) != 0 ? line_at(k.source()) : line_of(v),
               fmt::format("key '{}': unknown wall \"{}\"{}", clipped(walls.key_path(name)), clipped(name), known));
    }
    const Vec3 velocity = vector_of(cx_, v, walls.key_path(name), unit_of(Quantity::velocity), any_value);
    stage.wall_velocities.emplace_back(static_cast<std::size_t>(it - names.begin()), velocity);
  }
  walls.finish();
}

}  // namespace granite::io::case_reader
