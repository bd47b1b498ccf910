#pragma once
// The complete, validated description of a run: what a case file (io/case_file.hpp) or a
// programme (the study, the benchmarks) hands to the engine. SI units throughout.
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "granite/contact/material.hpp"
#include "granite/control/cyclic.hpp"
#include "granite/control/stress_path.hpp"
#include "granite/core/mat3.hpp"
#include "granite/engine/law_registry.hpp"

namespace granite::engine {

struct StartState;  // start_state.hpp

struct ParticleSetup {
  Vec3 position;          // m
  Vec3 velocity;          // m/s
  Vec3 angular_velocity;  // rad/s
  double radius = 0.0;    // m
  std::uint32_t material = 0;
  bool tracked = false;   // written to particles.csv
  bool fixed = false;     // infinite mass: moves at its given velocity and spin whatever the forces
};

// The most walls a case may have: every wall is checked against every particle at each output.
inline constexpr std::size_t max_walls = 1000;
// The most glued spheres one rough wall may carry.
inline constexpr std::size_t max_glued_spheres = 10'000'000;

struct WallSetup {
  std::string name;
  Vec3 point;     // a point of the plane, m
  Vec3 normal;    // unit, pointing into the domain
  Vec3 velocity;  // m/s, constant unless a stage changes it
  std::uint32_t material = 0;
  bool rigid = true;  // a rigid wall adds no compliance of its own
  // A rough wall: the plane carries a square lattice of fixed spheres of this radius (m), of the
  // wall's material, touching it on the domain side, across the periodic cell (world.hpp); 0: smooth.
  double glued_radius = 0.0;
};

struct CellSetup {
  bool periodic = false;                  // a cell, periodic along `axes`
  std::array<bool, 3> axes{true, true, true};
  Mat3 edges = Mat3::identity();  // H: columns are the cell's edge vectors, m
  Mat3 velocity_gradient;         // L, 1/s: dH/dt = L H
  // The L that brought the cell to `edges` (a saved state's); absent: L, as if it had been moving so.
  std::optional<Mat3> last_velocity_gradient;
};

// A stage that sets neither steps nor duration stops with a fault after this many steps when its
// condition (strain, unbalanced force, stress) is still not met: no run goes on for ever.
inline constexpr std::int64_t default_stage_step_cap = 10'000'000;
// The most steps a stage may be given or take from its duration (far from int64 overflow).
inline constexpr std::int64_t max_stage_steps = 1'000'000'000'000'000;

// How a stage ends; the first condition met ends it. At least one is set.
struct StageEnd {
  std::optional<double> duration;       // s of simulated time
  std::optional<std::int64_t> steps;    // time steps
  std::optional<double> unbalanced_force;  // mean |resultant| / mean |contact force| below this
  struct Strain {
    int component = 0;    // 0..5 = xx, yy, zz, xy, yz, xz (engineering, compression positive)
    double value = 0.0;   // the strain from the run's start, or with `change` from the stage's start
    bool change = false;
    // The strain from the run's start that ends the stage, for a stage that starts at `start`.
    double target(double start) const { return change ? start + value : value; }
  };
  std::optional<Strain> strain;
  // With a stress-path control: the stage may end once every servoed stress is within the
  // path's tolerance (and, if unbalanced_force is set, the packing is also in equilibrium).
  bool stress_reached = false;
  // Without steps or duration: the steps after which an unmet condition is a fault.
  std::int64_t step_cap = default_stage_step_cap;
};

// A wall servoed to a normal stress: its velocity along its normal is set after every step, the
// rest of its velocity stays the stage's (engine/wall_control.hpp).
struct WallStress {
  std::size_t wall = 0;
  double stress = 0.0;  // Pa, compression positive
};
struct WallServoSetup {
  std::vector<WallStress> walls;
  double relaxation_steps = 100.0;  // a stress gap is closed in about this many steps
  double max_strain_rate = 0.0;     // 1/s, cap on the strain rate a wall imposes; 0: one of 1e-5 per step
  double stress_tolerance = 1e-3;   // |sigma - target| / target that counts as on target
};

struct StageSetup {
  std::string name = "run";
  StageEnd end;
  std::optional<Mat3> velocity_gradient;  // replaces the cell's L for this stage
  std::vector<std::pair<std::size_t, Vec3>> wall_velocities;  // wall index, velocity
  std::optional<Vec3> gravity;            // m/s2
  std::optional<control::StressPath> control;  // servo the periodic cell along a stress path
  std::optional<WallServoSetup> wall_servo;     // servo walls to normal stresses (not with `control`)
  // Strain-controlled cycles of one component (control/cyclic.hpp); `control` then holds the
  // servo of the other components. The stage ends after its cycles (or its steps or duration).
  std::optional<control::CyclicLoading> cyclic;
};

struct IntegrationSetup {
  double time_step = 0.0;        // s; 0 = choose time_step_fraction x the critical estimate
  double time_step_fraction = 0.2;
  double local_damping = 0.0;    // Cundall's non-viscous coefficient, [0, 1)
  double mass_scaling = 1.0;     // density multiplier for quasi-static runs, >= 1
  Vec3 gravity;                  // m/s2
  double skin = 0.0;             // Verlet skin, m; 0 = 0.1 x the mean diameter
  bool affine = false;           // particles follow the cell's homogeneous deformation, no rotation
  double max_overlap = 0.05;     // a contact overlapping more than this x the smaller radius is a fault
  bool allow_initial_overlap = false;  // explicit particles may start overlapping each other or a wall
  bool allow_unstable_time_step = false;  // a given time_step may exceed 2 x the critical estimate
  // The run stops (fault) once the energy balance shows more than this fraction of its scale
  // created from nothing (measure/measurement.cpp): the mark of an unstable integration.
  double energy_error_limit = 0.2;
};

struct OutputSetup {
  std::int64_t interval = 100;      // steps between history rows
  std::int64_t vtk_interval = 0;    // steps between VTK snapshots; 0 = first and last only
  bool vtk = true;
  bool progress = true;             // a progress line on a terminal
  std::int64_t checkpoint_interval = 100000;  // steps between checkpoints; 0 = only on SIGINT/SIGTERM
};

// A case that starts from a saved run's state ([packing] kind = "file"): `particles` then lists
// that state's particles by id and `cell` holds its cell; the simulation puts them in the saved
// order and, with `contacts`, takes the saved lists and contact histories (start_state.hpp).
struct StartSetup {
  std::shared_ptr<const StartState> state;
  bool contacts = true;
  std::filesystem::path source;  // the file it was read from
};

struct Setup {
  std::string name = "case";
  std::vector<contact::Material> materials;
  LawSetup law;
  std::vector<ParticleSetup> particles;
  std::vector<WallSetup> walls;
  CellSetup cell;
  IntegrationSetup integration;
  std::vector<StageSetup> stages;
  OutputSetup output;
  std::optional<StartSetup> start;
  // What the case reader noticed but accepted, each "FILE:LINE: key '...': ..." (a stress given
  // as a bare number of pascals far below any geotechnical stress).
  std::vector<std::string> warnings;
  double packing_wall_seconds = 0.0;  // s the case reader spent generating the [packing] or reading its saved state
};

}  // namespace granite::engine
