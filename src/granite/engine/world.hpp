#pragma once
// Everything a run's state is made of, apart from the contact list: particles, materials,
// cell, walls, integration settings, the clock and the energy ledger. Built from a Setup.
#include <optional>
#include <string>
#include <vector>

#include "granite/boundary/periodic_cell.hpp"
#include "granite/boundary/wall.hpp"
#include "granite/contact/pair.hpp"
#include "granite/core/binary.hpp"
#include "granite/engine/domain.hpp"
#include "granite/engine/particles.hpp"
#include "granite/engine/setup.hpp"

namespace granite::engine {

// Work and dissipation accumulated since the start of the run, J.
struct EnergyLedger {
  double friction = 0.0;         // dissipated by sliding contacts
  double contact_damping = 0.0;  // dissipated by the contact laws' dashpots
  double local_damping = 0.0;    // dissipated by Cundall's local damping
  double boundary_work = 0.0;    // done on the particles by the cell's deformation, the walls and fixed particles
  double body_work = 0.0;        // done by gravity
};

struct World {
  std::string name;
  std::vector<contact::Material> materials;
  ParticleStore particles;
  std::vector<std::uint32_t> tracked;  // ids of the particles written to particles.csv (ParticleStore::index_of)
  std::vector<Vec3> initial_positions;  // m, to measure departures from the cell's affine motion
  std::optional<boundary::PeriodicCell> cell;
  std::vector<boundary::Wall> walls;
  // The fixed spheres glued to each rough wall: particle ids [first, first + count), the last ones
  // of the store (build_world); they move with their wall.
  struct GluedLayer {
    std::uint32_t first = 0, count = 0;
  };
  std::vector<GluedLayer> glued;  // one per wall
  DomainBounds bounds;            // what bounds each axis (domain.hpp)
  std::array<double, 3> initial_extent{};  // m, each bounded axis's extent at the run's start

  double time_step = 0.0;         // s
  double critical_time_step = 0.0;  // s, the estimate the step was chosen from
  double local_damping = 0.0;
  double mass_scaling = 1.0;
  double skin = 0.0;              // m
  bool affine = false;
  double overlap_limit = 0.05;    // fault above this overlap / smaller radius
  double energy_error_limit = 0.2;  // fault above this energy created / the balance's scale
  Vec3 gravity;                   // m/s2

  double time = 0.0;              // s
  std::int64_t step = 0;
  EnergyLedger energy;
  double initial_energy = 0.0;    // kinetic + elastic at the start, J

  // E*, G*, mu per pair of materials (row-major, materials x materials) and per material-wall.
  std::vector<contact::ElasticPair> material_pairs;
  std::vector<contact::ElasticPair> wall_pairs;  // materials x walls

  const contact::ElasticPair& elastic(std::uint32_t a, std::uint32_t b) const {
    return material_pairs[a * materials.size() + b];
  }
  const contact::ElasticPair& elastic_wall(std::uint32_t a, std::size_t wall) const {
    return wall_pairs[a * walls.size() + wall];
  }
};

// The domain's extent along axis k: the cell's width across it or the gap between its two walls,
// m; NaN where nothing bounds it.
double extent(const World& world, int k);
// The domain's volume: the cell's, or the product of the three extents, m3; 0 unless every
// axis is bounded. And the same at the run's start.
double domain_volume(const World& world);
double initial_domain_volume(const World& world);
// The deformation gradient from the run's start: the cell's along its periodic axes, the ratio of
// a walled axis's gap to its first one along it.
Mat3 deformation(const World& world);
// The force the particles exert on a wall at the last step (on its plane and its glued spheres), N.
Vec3 wall_load(const World& world, std::size_t wall);
// The area a wall's stress is taken over, m2: the product of the domain's extents along the two
// axes in its plane (an axis-aligned wall); NaN where they are not known.
double wall_area(const World& world, std::size_t wall);
// A wall's normal stress, compression positive, Pa (NaN without an area); from its load when the
// caller has it.
double wall_stress(const World& world, std::size_t wall);
double wall_stress(const World& world, std::size_t wall, const Vec3& load);

// The state that changes during a run, for checkpoints (the rest comes from the case).
void save_state(const World& world, BinaryWriter& out);
void load_state(World& world, BinaryReader& in);

// What save_state wrote, read as it is: the particles into `particles`, the rest returned. A
// checkpoint's load_state checks it against the case; a case that starts from a saved run's state
// (engine/start_state.hpp) takes the particles, the cell and the clock from it.
struct SavedWorld {
  std::vector<Vec3> initial_positions;
  std::vector<std::uint32_t> tracked;
  std::optional<boundary::PeriodicCell> cell;
  std::vector<std::pair<Vec3, Vec3>> walls;  // each wall's point and velocity
  double time_step = 0.0;
  Vec3 gravity;
  double time = 0.0;
  std::int64_t step = 0;
  EnergyLedger energy;
  double initial_energy = 0.0;
};
SavedWorld read_saved_world(BinaryReader& in, ParticleStore& particles);

// Builds the world; chooses the time step (warning through `warn` when a given one exceeds the
// critical estimate). Throws std::invalid_argument for an inconsistent setup.
World build_world(const Setup& setup, void (*warn)(const std::string&));

// The critical time step estimate for this law over every particle: the Rayleigh time
// t_R = pi r sqrt(rho/G) / (0.1631 nu + 0.8766) for Hertz-based laws, the period of the stiffest
// linear spring on a sphere with 12 contacts, 2 pi sqrt(m*/(12 k)), for the linear law
// (docs/theory.md, "Engine"). The Setup form estimates it before the
// world is built, from the masses build_world would give (the case file's time-step check).
double critical_time_step(const World& world, const LawSetup& law);
double critical_time_step(const Setup& setup);

// A given time step above this multiple of the critical estimate is refused (unless the case
// allows it): the leapfrog is unstable there.
inline constexpr double unstable_time_step_factor = 2.0;

}  // namespace granite::engine
