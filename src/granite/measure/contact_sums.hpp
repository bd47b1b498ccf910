#pragma once
// What the force pass accumulates over the contacts on a measuring step, so measurements cost
// one pass the run makes anyway and no per-contact storage.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "granite/core/mat3.hpp"

namespace granite::measure {

struct ContactRecord {  // for VTK snapshots and their contact tables
  std::uint32_t i = 0, j = 0;  // store indices; j = UINT32_MAX for a wall contact
  Vec3 point;                  // contact point, m
  Vec3 force_on_j;             // N
  Vec3 branch;                 // from i's centre to j's (image) centre, or to the contact point on a wall, m
  std::uint32_t wall = 0;      // the wall's index, for a wall contact
  bool sliding = false;        // at the Coulomb limit (the law's own flag, which a force ratio cannot tell)
};

// Which contacts' records a measuring step keeps: none; in an MPI run, this rank's own (the
// contacts of its blocks, and on the last rank the wall contacts, which every rank evaluates), so
// that the ranks' parts in rank order are one process's records: a snapshot's pieces; or every
// contact's, on every rank (the Python module's contacts). One process keeps all it is asked for.
enum class Records { none, this_rank, all };

// What a measuring step sums over the particles, after their motion: a block's part (summed in
// its particles' order), and the blocks' parts added in block order, as the contact sums are.
struct ParticleSums {
  double kinetic_translational = 0.0, kinetic_rotational = 0.0;  // J, of the free particles
  Mat3 mass_velocity_velocity;                                   // sum of m v (x) v over the free particles, kg m2/s2
  double resultant = 0.0;                                        // sum of |F + m g| over the free particles, N
  double fluctuation = 0.0;                                      // the largest |x - F x0|, m
  double max_spin = 0.0;                                         // rad/s
  // The first wall (by index) a particle's centre went through, and the lowest id among the
  // particles that did; UINT32_MAX where none did.
  std::uint32_t outside_wall = UINT32_MAX, outside_particle = UINT32_MAX;
  // The particles without a contact and those with one (walls included): the rattlers the
  // mechanical coordination number leaves out.
  std::int64_t without_contact = 0, with_one_contact = 0;
  void add(const ParticleSums& part) {
    kinetic_translational += part.kinetic_translational, kinetic_rotational += part.kinetic_rotational;
    without_contact += part.without_contact, with_one_contact += part.with_one_contact;
    mass_velocity_velocity += part.mass_velocity_velocity, resultant += part.resultant;
    fluctuation = std::max(fluctuation, part.fluctuation), max_spin = std::max(max_spin, part.max_spin);
    if (part.outside_wall < outside_wall || (part.outside_wall == outside_wall && part.outside_particle < outside_particle))
      outside_wall = part.outside_wall, outside_particle = part.outside_particle;
  }
};

struct ContactSums {
  bool full = true;       // false: only what a stress servo needs (force_branch, stiffness)
  // Sum over sphere-sphere contacts of f_j (x) l, N m (compression positive), and over sphere-wall
  // ones of the force on the wall (x) the branch from the centre to the contact point.
  Mat3 force_branch;
  // The response of sum f (x) l to a homogeneous strain, per component kl, from the contacts'
  // tangent stiffnesses: sum l^2 [k_n (n_k n_l)^2 + k_t ((n_k^2 + n_l^2)/2 - (n_k n_l)^2)], N m.
  Mat3 stiffness;
  Mat3 fabric;            // sum of n (x) n
  std::int64_t contacts = 0;         // sphere-sphere contacts with overlap > 0
  std::int64_t wall_contacts = 0;
  std::int64_t sliding = 0;          // of all contacts, at the Coulomb limit
  double normal_force = 0.0;         // sum of the total normal forces, N
  double elastic_normal = 0.0;       // J
  double elastic_tangential = 0.0;   // J
  double elastic_rolling = 0.0;      // J, in the rolling and twisting springs
  // Contacts of each particle (walls included); in an MPI run, complete for the particles of this
  // rank's blocks only (engine/measuring.cpp).
  std::vector<std::uint16_t> per_particle;
  ParticleSums particles;                   // the engine's, after the step's motion
  bool keep_records = false;
  bool records_local = false;  // Records::this_rank in an MPI run: records of this rank's contacts only
  // With records_local: the particles this rank moves, store indices [first_own_particle, end_own_particle).
  std::size_t first_own_particle = 0, end_own_particle = 0;
  std::vector<ContactRecord> records;
  // With the records: each record's contact history as the law declares it (law_registry.hpp,
  // LawEntry::history), its fields' doubles one after the other, history_width per record.
  std::vector<double> record_histories;
  std::size_t history_width = 0;

  void reset(std::size_t particles, Records wanted) {
    const bool records_wanted = wanted != Records::none;
    std::vector<ContactRecord> kept_records = std::move(records);  // their capacity, not their contents
    std::vector<double> kept_histories = std::move(record_histories);
    *this = ContactSums{};
    if (records_wanted) {
      records = std::move(kept_records), records.clear();
      record_histories = std::move(kept_histories), record_histories.clear();
    }
    per_particle.assign(particles, 0);
    keep_records = records_wanted;
    records_local = wanted == Records::this_rank;
  }
  void reset_stress_only() {
    force_branch = stiffness = Mat3{};
    full = false;
  }
  // A part of the sums (a block's, summed on its own thread), added in the blocks' order (its
  // records are written into this list in place: engine.cpp).
  void add_part(const ContactSums& part) {
    fabric += part.fabric;
    contacts += part.contacts;
    sliding += part.sliding;
    normal_force += part.normal_force;
    elastic_normal += part.elastic_normal;
    elastic_tangential += part.elastic_tangential;
    elastic_rolling += part.elastic_rolling;
  }
  // What every contact adds, sphere-sphere or wall.
  void add_state(bool at_coulomb_limit, double total_normal_force, double energy_normal, double energy_tangential) {
    sliding += at_coulomb_limit;
    normal_force += total_normal_force;
    elastic_normal += energy_normal;
    elastic_tangential += energy_tangential;
  }
};

// One contact's share of ContactSums::stiffness: normal n, branch length, k_n, k_t.
inline void add_contact_stiffness(Mat3& stiffness, const Vec3& n, double length, double kn, double kt) {
  const double c[3] = {n.x, n.y, n.z};
  for (int k = 0; k < 3; ++k)
    for (int l = 0; l < 3; ++l) {
      const double nn = c[k] * c[l];
      stiffness(k, l) += length * length * (kn * nn * nn + kt * (0.5 * (c[k] * c[k] + c[l] * c[l]) - nn * nn));
    }
}

}  // namespace granite::measure
