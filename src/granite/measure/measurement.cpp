#include "granite/measure/measurement.hpp"

#include <algorithm>
#include <cmath>

namespace granite::measure {

Invariants invariants(const Mat3& stress) {
  Invariants r;
  r.principal = symmetric_eigen(stress).values;
  const auto [s1, s2, s3] = r.principal;
  r.p = (s1 + s2 + s3) / 3.0;
  r.q = std::sqrt(0.5 * ((s1 - s2) * (s1 - s2) + (s2 - s3) * (s2 - s3) + (s3 - s1) * (s3 - s1)));
  r.lode = s1 - s3 > 1e-12 * std::abs(r.p) ? (2.0 * s2 - s1 - s3) / (s1 - s3) : 0.0;
  return r;
}

namespace {
Mat3 hencky(const Mat3& F) {
  const SymmetricEigen e = symmetric_eigen(transpose(F) * F);
  Mat3 log_c;
  for (int k = 0; k < 3; ++k) log_c += outer(e.vectors.column(k), e.vectors.column(k)) * std::log(e.values[k]);
  return log_c * -0.5;
}
}  // namespace

Measurement measure(const engine::World& w, const ContactSums& sums) {
  const engine::ParticleStore& ps = w.particles;
  Measurement m;
  // The contacts were measured at the step's force evaluation, before the world advanced.
  m.step = w.step - 1;
  m.time = w.time - w.time_step;
  m.contacts = sums.contacts;
  m.wall_contacts = sums.wall_contacts;

  // The periodic cell, or a box bounded by walls (and the cell along its periodic axes): the
  // contacts' stress over it, the strains from its shape; the walls' own stresses below.
  if (const double volume = engine::domain_volume(w); volume > 0.0) {
    m.volume = volume;
    const Mat3 F = engine::deformation(w);
    m.strain = Mat3::identity() - symmetric_part(F);
    m.log_strain = hencky(F);
    m.volumetric_strain = 1.0 - m.volume / engine::initial_domain_volume(w);
    m.stress = sums.force_branch * (1.0 / m.volume);
  }
  for (std::size_t k = 0; k < w.walls.size(); ++k) {
    const Vec3 load = engine::wall_load(w, k);
    m.walls.push_back({w.walls[k].point, load, engine::wall_stress(w, k, load)});
  }
  const ParticleSums& moving = sums.particles;
  m.fluctuation = moving.fluctuation, m.max_spin = moving.max_spin;
  m.energy.kinetic_translational = moving.kinetic_translational, m.energy.kinetic_rotational = moving.kinetic_rotational;
  if (m.volume > 0.0) m.kinetic_stress = moving.mass_velocity_velocity * (1.0 / m.volume);
  const double resultant = moving.resultant;
  const Invariants inv = invariants(m.stress);
  m.principal = inv.principal;
  m.p = inv.p, m.q = inv.q, m.lode = inv.lode;

  const double n = static_cast<double>(ps.size());
  m.coordination = 2.0 * static_cast<double>(sums.contacts) / n;
  const double n0 = static_cast<double>(moving.without_contact), n1 = static_cast<double>(moving.with_one_contact);
  m.mechanical_coordination = n - n0 - n1 > 0.0 ? (2.0 * static_cast<double>(sums.contacts) - n1) / (n - n0 - n1) : 0.0;
  const std::int64_t all = sums.contacts + sums.wall_contacts;
  m.sliding_fraction = all > 0 ? static_cast<double>(sums.sliding) / static_cast<double>(all) : 0.0;
  m.mean_normal_force = all > 0 ? sums.normal_force / static_cast<double>(all) : 0.0;
  m.unbalanced_force = m.mean_normal_force > 0.0 ? resultant / n / m.mean_normal_force : 0.0;
  if (sums.contacts > 0) m.fabric = sums.fabric * (1.0 / static_cast<double>(sums.contacts));

  Energies& e = m.energy;
  e.elastic_normal = sums.elastic_normal;
  e.elastic_tangential = sums.elastic_tangential;
  e.elastic_rolling = sums.elastic_rolling;
  e.friction = w.energy.friction;
  e.contact_damping = w.energy.contact_damping;
  e.local_damping = w.energy.local_damping;
  e.boundary_work = w.energy.boundary_work;
  e.body_work = w.energy.body_work;
  const double balance = e.kinetic() + e.elastic() + e.friction + e.dissipated_damping() - e.boundary_work - e.body_work -
                         w.initial_energy;
  const double scale = std::max({w.initial_energy, std::abs(e.boundary_work) + std::abs(e.body_work), e.kinetic() + e.elastic(), 1e-300});
  e.balance_error = balance / scale;
  return m;
}

}  // namespace granite::measure
