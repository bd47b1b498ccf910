#pragma once
// The state of a run at one output step: stress (Love-Weber), strain, invariants, coordination,
// fabric, energies. Conventions (docs/theory.md, "Measurements"):
//  - stress and strain are compression positive (geomechanics);
//  - sigma = (1/V) sum_c f_c (x) l_c over sphere-sphere contacts, f_c the force on j, l_c the
//    branch from i to j (Love 1927; Kishino's virtual work, the paper's eq (7)), and over
//    sphere-wall contacts with the branch from the centre to the plane; the kinetic part
//    (1/V) sum_p m v' (x) v' is reported separately and not included;
//  - engineering strain eps = -(sym(F) - I) from the cell's deformation gradient F = H H0^-1;
//    logarithmic (Hencky) strain -(1/2) ln(F^T F), both from the start of the run; in a box
//    bounded by walls (along some or all axes), V is the box's and F along a walled axis is the
//    ratio of its gap to the first one (engine::deformation);
//  - p = tr(sigma)/3, q = sqrt(3 J2), Lode mu_sigma = (2 s2 - s1 - s3)/(s1 - s3) with s1 >= s2 >= s3;
//  - coordination 2 C / N over sphere-sphere contacts; without rattlers (particles with fewer
//    than two contacts, walls included), Thornton's mechanical coordination (2 C - N1)/(N - N0 - N1).
#include <array>
#include <cstdint>
#include <vector>

#include "granite/core/mat3.hpp"
#include "granite/engine/world.hpp"
#include "granite/measure/contact_sums.hpp"

namespace granite::measure {

struct Energies {
  double kinetic_translational = 0.0, kinetic_rotational = 0.0;  // J, fluctuating motion
  double elastic_normal = 0.0, elastic_tangential = 0.0;         // J, stored in the contacts
  double elastic_rolling = 0.0;                                  // J, in their rolling and twisting springs
  double friction = 0.0, contact_damping = 0.0, local_damping = 0.0;  // J dissipated so far
  double boundary_work = 0.0, body_work = 0.0;                   // J done on the particles so far
  double balance_error = 0.0;  // (stored + dissipated - work - initial) / scale

  double kinetic() const { return kinetic_translational + kinetic_rotational; }
  double elastic() const { return elastic_normal + elastic_tangential + elastic_rolling; }
  double dissipated_damping() const { return contact_damping + local_damping; }
};

struct Measurement {
  std::int64_t step = 0;
  double time = 0.0;
  Mat3 stress;           // Pa, compression positive, contact part
  Mat3 kinetic_stress;   // Pa
  Mat3 strain;           // engineering, compression positive
  Mat3 log_strain;       // logarithmic, compression positive
  std::array<double, 3> principal{};  // s1 >= s2 >= s3, Pa
  double p = 0.0, q = 0.0, lode = 0.0;
  double volumetric_strain = 0.0;  // 1 - V/V0
  double volume = 0.0;             // m3
  double coordination = 0.0, mechanical_coordination = 0.0;
  double sliding_fraction = 0.0;
  double mean_normal_force = 0.0;  // N, over all contacts
  double unbalanced_force = 0.0;   // mean |resultant force| / mean contact normal force
  std::int64_t contacts = 0, wall_contacts = 0;
  Mat3 fabric;                     // (1/C) sum n (x) n
  double fluctuation = 0.0;        // m, max |x - F x0| over particles: departure from the affine motion
  double max_spin = 0.0;           // rad/s, max |w| over particles
  Energies energy;
  // Each wall at the step: where its plane is, the force the particles exert on it (its plane and
  // glued spheres) and its normal stress (compression positive; NaN where its area is not known).
  struct WallReading {
    Vec3 point;      // m
    Vec3 force;      // N
    double stress;   // Pa
  };
  std::vector<WallReading> walls;
};

// Called just after the measuring step: step and time are those of its force evaluation;
// velocities are the leapfrog's half-step values.
Measurement measure(const engine::World& world, const ContactSums& sums);

// The principal values and invariants of a stress tensor (used by the controllers too).
struct Invariants {
  std::array<double, 3> principal{};
  double p = 0.0, q = 0.0, lode = 0.0;
};
Invariants invariants(const Mat3& stress);

}  // namespace granite::measure
