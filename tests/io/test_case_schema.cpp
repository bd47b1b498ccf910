// The declared case schema (io/case_schema.hpp) against itself and the code: each section's keys
// unique, a key's kinds among its section's, and the defaults the reference shows are the ones a
// case left blank gets.
#include "granite/io/case_schema.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "granite/control/stress_path.hpp"
#include "granite/engine/setup.hpp"
#include "granite/io/case_file.hpp"
#include "granite/packing/random.hpp"

namespace {

namespace schema = granite::io::schema;
using granite::io::KeyKind;
using granite::io::KeySchema;
using granite::io::SectionSchema;

const SectionSchema* const sections[] = {&schema::root,   &schema::material, &schema::particle,          &schema::packing,
                                         &schema::wall,   &schema::cell,     &schema::integration,       &schema::stage,
                                         &schema::strain, &schema::control,  &schema::control_component, &schema::output};

TEST(CaseSchema, KeysAreUniqueAndTheirKindsTheSections) {
  for (const SectionSchema* s : sections) {
    SCOPED_TRACE(std::string(s->name));
    std::set<std::string_view> seen;
    for (const KeySchema& k : s->keys) {
      EXPECT_TRUE(seen.insert(k.key).second) << k.key << " is declared twice";
      EXPECT_FALSE(k.fallback.empty()) << k.key << " shows no default";
      for (std::string_view kind : k.kinds)
        EXPECT_NE(std::find(s->kinds.begin(), s->kinds.end(), kind), s->kinds.end()) << k.key << ": " << kind;
      if (k.kind == KeyKind::table || k.kind == KeyKind::tables) {
        EXPECT_TRUE(k.range.text.empty()) << k.key;
      }
    }
    // A section with kinds names them in its `kind` key, which every kind reads.
    if (!s->kinds.empty()) {
      const KeySchema& kind = s->at("kind");
      EXPECT_TRUE(std::equal(kind.choices.begin(), kind.choices.end(), s->kinds.begin(), s->kinds.end()));
      EXPECT_TRUE(kind.kinds.empty());
      EXPECT_FALSE(s->what.empty());
    }
  }
}

TEST(CaseSchema, AnUndeclaredKeyIsABug) { EXPECT_THROW(schema::material.at("youngs"), std::logic_error); }

// The default a key's row shows, as a number.
double shown(const SectionSchema& s, std::string_view key) { return std::stod(std::string(s.at(key).fallback)); }
bool shown_flag(const SectionSchema& s, std::string_view key) {
  const std::string_view f = s.at(key).fallback;
  EXPECT_TRUE(f == "true" || f == "false") << key << ": " << f;
  return f == "true";
}

TEST(CaseSchema, ShownDefaultsAreTheReadersOwn) {
  const granite::engine::Setup s = granite::io::read_case_text(R"([[material]]
name = "rock"
young = 4.9e10
poisson = 0.2
density = 2650

[law]
name = "mindlin"

[[particle]]
position = [0, 0, 0]
radius = 1e-4

[integration]

[output]

[[stage]]
steps = 10
)",
                                                               "t.toml");
  EXPECT_EQ(shown(schema::material, "friction"), s.materials[0].friction);
  EXPECT_EQ(shown_flag(schema::particle, "track"), s.particles[0].tracked);
  EXPECT_EQ(shown_flag(schema::particle, "fixed"), s.particles[0].fixed);
  EXPECT_EQ(shown(schema::integration, "time_step_fraction"), s.integration.time_step_fraction);
  EXPECT_EQ(shown(schema::integration, "local_damping"), s.integration.local_damping);
  EXPECT_EQ(shown(schema::integration, "mass_scaling"), s.integration.mass_scaling);
  EXPECT_EQ(shown(schema::integration, "max_overlap"), s.integration.max_overlap);
  EXPECT_EQ(shown(schema::integration, "energy_error_limit"), s.integration.energy_error_limit);
  EXPECT_EQ(shown_flag(schema::integration, "affine"), s.integration.affine);
  EXPECT_EQ(shown_flag(schema::integration, "allow_initial_overlap"), s.integration.allow_initial_overlap);
  EXPECT_EQ(shown_flag(schema::integration, "allow_unstable_time_step"), s.integration.allow_unstable_time_step);
  EXPECT_EQ(shown(schema::output, "interval"), static_cast<double>(s.output.interval));
  EXPECT_EQ(shown(schema::output, "vtk_interval"), static_cast<double>(s.output.vtk_interval));
  EXPECT_EQ(shown(schema::output, "checkpoint_interval"), static_cast<double>(s.output.checkpoint_interval));
  EXPECT_EQ(shown_flag(schema::output, "vtk"), s.output.vtk);
  EXPECT_EQ(shown_flag(schema::output, "progress"), s.output.progress);
  EXPECT_EQ(shown_flag(schema::stage, "stress_reached"), s.stages[0].end.stress_reached);
  // The control's and the random packing's defaults are their structs' (the reader keeps them).
  const granite::control::StressPath path;
  EXPECT_EQ(shown(schema::control, "max_strain_rate"), path.max_strain_rate);
  EXPECT_EQ(shown(schema::control, "relaxation_steps"), path.relaxation_steps);
  EXPECT_EQ(shown(schema::control, "stress_tolerance"), path.stress_tolerance);
  const granite::packing::RandomPackingSpec random;
  EXPECT_EQ(shown(schema::packing, "seed"), static_cast<double>(random.seed));
  EXPECT_EQ(shown(schema::packing, "unbalanced_force"), random.unbalanced_force);
  EXPECT_EQ(shown(schema::packing, "packing_friction"), random.packing_friction);
}

}  // namespace
