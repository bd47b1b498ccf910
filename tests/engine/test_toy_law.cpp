// A law added from outside the library, as docs/architecture.md's recipe says: one file (this
// one: the law and its registration) and no other change. The toy is a linear law whose friction
// heals in after first contact, mu(t) = mu min(1, age / healing_time), with the contact's age a
// history field of its own. It is read from a case file, run, checkpointed and resumed (its own
// field included), and summarised, through the same code as the built-in laws.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <nlohmann/json.hpp>

#include "granite/app/commands.hpp"
#include "granite/contact/kinematics.hpp"
#include "granite/contact/law_schema.hpp"
#include "granite/engine/register_law.hpp"
#include "granite/engine/simulation.hpp"
#include "granite/io/case_file.hpp"
#include "support/granite_process.hpp"

using namespace granite;

namespace {

class HealingFrictionLaw {
 public:
  static constexpr const char* name = "toy-healing-friction";

  struct Parameters {
    double normal_stiffness = 0.0;      // N/m
    double tangential_stiffness = 0.0;  // N/m
    double healing_time = 1e-6;         // s
  };
  struct History {
    Vec3 spring;       // N
    double age = 0.0;  // s in contact
  };
  struct Energy {
    double normal = 0.0, tangential = 0.0;
  };

  static constexpr auto parameter_schema() {
    using contact::number;
    using contact::required_number;
    return std::tuple{
        required_number("normal_stiffness", &Parameters::normal_stiffness, Quantity::stiffness, positive, "k_n, N/m"),
        required_number("tangential_stiffness", &Parameters::tangential_stiffness, Quantity::stiffness, positive, "k_t, N/m"),
        number("healing_time", &Parameters::healing_time, Quantity::time, positive, "s, until friction is whole")};
  }
  static constexpr auto history_schema() {
    using contact::history_field;
    using contact::HistoryTransform;
    return std::tuple{history_field("spring", &History::spring, HistoryTransform::tangent_vector, "N"),
                      history_field("age", &History::age, HistoryTransform::scalar, "s in contact")};
  }
  static double critical_time_step(const Parameters& p, double, double mass, const contact::Material&) {
    return 2.0 * std::numbers::pi * std::sqrt(0.5 * mass / (12.0 * std::max(p.normal_stiffness, p.tangential_stiffness)));
  }

  explicit HealingFrictionLaw(const Parameters& p) : p_(p) {}
  const Parameters& parameters() const { return p_; }

  contact::ContactResult evaluate(const contact::ContactKinematics& k, const contact::PairProperties& pair, History& h) const {
    contact::ContactResult r;
    const double stored_before = stored_tangential_energy(h);
    if (k.overlap <= 0.0) {
      r.friction_work = stored_before;
      h = {};
      return r;
    }
    h.age += k.dt;
    r.normal_elastic = r.normal_force = p_.normal_stiffness * k.overlap;
    const Vec3 start = contact::carry_into_tangent_plane(h.spring, k.normal, k.twist);
    const Vec3 du = k.tangential_displacement();
    Vec3 spring = start + du * p_.tangential_stiffness;
    contact::clamp_to_coulomb(spring, pair.friction * std::min(1.0, h.age / p_.healing_time) * r.normal_force, r.sliding);
    h.spring = spring;
    r.friction_work = contact::tangential_dissipation(stored_before, start, spring, du, stored_tangential_energy(h));
    r.tangential_force = -spring;
    r.normal_stiffness = p_.normal_stiffness;
    r.tangential_stiffness = p_.tangential_stiffness;
    return r;
  }
  double stored_tangential_energy(const History& h) const { return dot(h.spring, h.spring) / (2.0 * p_.tangential_stiffness); }
  Energy elastic_energy(double overlap, const contact::PairProperties&, const History& h) const {
    if (overlap <= 0.0) return {};
    return {0.5 * p_.normal_stiffness * overlap * overlap, stored_tangential_energy(h)};
  }

 private:
  Parameters p_;
};

// The list entry.
const bool registered = (engine::register_law<HealingFrictionLaw>(), true);

// Two spheres, one spinning, meeting head on: the contact time of a linear spring is
// pi sqrt(m* / k_n), whatever the friction does.
std::string impact_case(double healing_time) {
  return fmt::format(R"(name = "toy-impact"
[[material]]
name = "rock"
young = "4.9e10Pa"
poisson = 0.2
density = "2650kg/m3"
friction = 0.5
[law]
name = "toy-healing-friction"
normal_stiffness = "1e5N/m"
tangential_stiffness = "7e4N/m"
healing_time = "{}s"
[[particle]]
position = [-1.005e-4, 0, 0]
velocity = [0.05, 0, 0]
angular_velocity = [0, 0, 200]
radius = 1e-4
track = true
[[particle]]
position = [1.005e-4, 0, 0]
velocity = [-0.05, 0, 0]
radius = 1e-4
[integration]
time_step_fraction = 0.02
[[stage]]
name = "impact"
duration = "2e-5s"
[output]
vtk = false
progress = false
)",
                     healing_time);
}

}  // namespace

TEST(ToyLaw, IsReadFromACaseFileAndObeysItsOwnPhysics) {
  ASSERT_TRUE(registered);
  const engine::Setup setup = io::read_case_text(impact_case(2e-6), "toy.toml");
  ASSERT_EQ(setup.law.name(), "toy-healing-friction");
  EXPECT_EQ(setup.law.get("healing_time").number, 2e-6);
  engine::Simulation sim(setup);
  const engine::ParticleStore& ps = sim.world().particles;
  const double mass = ps.mass(0), k_n = 1e5;
  const double contact_time = std::numbers::pi * std::sqrt(0.5 * mass / k_n);
  double first = -1.0, last = -1.0;
  for (int s = 0; s < 20000 && !(last > 0.0 && sim.world().time > last + contact_time); ++s) {
    sim.advance(1);
    const double gap = ps.position(1).x - ps.position(0).x - 2e-4;
    if (gap < 0.0 && first < 0.0) first = sim.world().time;
    if (gap < 0.0) last = sim.world().time;
  }
  EXPECT_NEAR((last - first) / contact_time, 1.0, 0.02);
  // The spin drags the contact tangentially: friction acts, though it heals in over 2 us and the
  // contact lasts 0.74 us.
  EXPECT_GT(std::abs(ps.velocity(0).y), 1e-5);
  EXPECT_NEAR(std::abs(ps.velocity(0).x), 0.05, 0.05 * 1e-3);  // no normal damping: elastic rebound
}

// Resumed from a checkpoint made mid-contact (the age matters: friction is still healing), the
// run is the uninterrupted one, bit for bit; another law's case refuses the checkpoint.
TEST(ToyLaw, CheckpointKeepsItsOwnHistoryField) {
  const engine::Setup setup = io::read_case_text(impact_case(1e-6), "toy.toml");
  engine::Simulation whole(setup);
  int steps_to_contact = 0;
  while (whole.world().particles.position(1).x - whole.world().particles.position(0).x > 2e-4 && steps_to_contact < 20000)
    whole.advance(1), ++steps_to_contact;
  whole.advance(40);  // mid-contact (about 90 steps), friction partly healed
  ASSERT_EQ(whole.step_and_measure().contacts, 1);
  BinaryWriter saved;
  whole.save(saved);
  whole.advance(300);

  // Resumed: the age must come back (with the age dropped the friction would start over).
  engine::Simulation resumed(setup);
  BinaryReader in(saved.bytes());
  resumed.load(in);
  resumed.advance(300);
  const engine::ParticleStore &a = whole.world().particles, &b = resumed.world().particles;
  for (std::size_t p = 0; p < a.size(); ++p) {
    EXPECT_EQ(a.position(p), b.position(p));
    EXPECT_EQ(a.velocity(p), b.velocity(p));
    EXPECT_EQ(a.spin(p), b.spin(p));
  }
  BinaryWriter end_whole, end_resumed;
  whole.save(end_whole), resumed.save(end_resumed);
  EXPECT_EQ(end_whole.bytes(), end_resumed.bytes());

  std::string linear = impact_case(1e-6);
  linear.replace(linear.find("name = \"toy-healing-friction\""), 29, "name = \"linear\"");
  linear.replace(linear.find("healing_time"), linear.find('\n', linear.find("healing_time")) - linear.find("healing_time"), "");
  engine::Simulation other(io::read_case_text(linear, "linear.toml"));
  BinaryReader again(saved.bytes());
  try {
    other.load(again);
    FAIL() << "a linear-law case read the toy's checkpoint";
  } catch (const CheckpointError& e) {
    EXPECT_STREQ(e.what(), "the checkpoint's contacts follow the toy-healing-friction law; this case uses linear");
  }
}

// Through the command line in this process (the law is registered here): the run's summary names
// the law and every parameter it ran with.
TEST(ToyLaw, RunsThroughTheCommandLineAndItsSummary) {
  const std::filesystem::path dir = granite_test::scratch("toy-law", "run");
  std::ofstream(dir / "toy.toml") << impact_case(2e-6);
  const std::string case_file = (dir / "toy.toml").string(), out = (dir / "out").string();
  const char* const argv[] = {"granite", "run", case_file.c_str(), "--out", out.c_str()};
  ASSERT_EQ(app::run_cli(5, argv), 0);
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(dir / "out" / "summary.json"));
  EXPECT_EQ(
      summary["law"],
      (nlohmann::json{
          {"name", "toy-healing-friction"}, {"normal_stiffness", 1e5}, {"tangential_stiffness", 7e4}, {"healing_time", 2e-6}}));
  // The ledger closes as the built-in linear law's does on this impact (1.4e-4: the leapfrog's
  // first-order error where the force starts and stops between steps), friction booked.
  EXPECT_LT(std::abs(summary["final"]["energy"]["balance_error"].get<double>()), 3e-4);
  EXPECT_GT(summary["final"]["energy"]["dissipated_friction"].get<double>(), 0.0);
}
