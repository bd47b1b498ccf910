// The engine's part of a measuring step: the sums over the particles, each rank its own blocks',
// and, in an MPI run, the contact counts of the particles other ranks' pairs touch, and the
// records rank 0 writes (the tracked particles') and a snapshot's wall contacts read, where
// every record is not shared.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "granite/engine/engine.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::engine {

// A measuring step's sums over the particles, after their motion (and the cell's): each block
// sums its own in order, and the blocks' parts are added in block order on every rank.
void Engine::sum_particles(measure::ContactSums& contact_sums) {
  const std::vector<std::uint16_t>& contacts = contact_sums.per_particle;
  const ParticleStore& ps = w_.particles;
  const Mat3 F = w_.cell ? w_.cell->deformation() : Mat3::identity();
  const std::ptrdiff_t b0 = static_cast<std::ptrdiff_t>(first_own_block_), b1 = static_cast<std::ptrdiff_t>(end_own_block_);
  particle_totals_.resize(blocks_.size());
#pragma omp parallel for schedule(static) if (b1 - b0 > 1)
  for (std::ptrdiff_t b = b0; b < b1; ++b) {
    measure::ParticleSums part;
    for (std::uint32_t p = blocks_[b].first; p < blocks_[b].end; ++p) {
      part.fluctuation = std::max(part.fluctuation, norm(ps.position(p) - F * w_.initial_positions[p]));
      part.max_spin = std::max(part.max_spin, norm(ps.spin(p)));
      part.without_contact += contacts[p] == 0, part.with_one_contact += contacts[p] == 1;
      if (ps.fixed(p)) continue;  // infinite mass: outside the ledger and the balance of forces
      const Vec3 v = ps.velocity(p), s = ps.spin(p);
      part.kinetic_translational += 0.5 * ps.mass(p) * dot(v, v);
      part.kinetic_rotational += 0.5 * ps.inertia(p) * dot(s, s);
      part.mass_velocity_velocity += outer(v, v) * ps.mass(p);
      part.resultant += norm(ps.force(p) + w_.gravity * ps.mass(p));
    }
    for (std::uint32_t k = 0; k < w_.walls.size() && part.outside_wall == UINT32_MAX; ++k)
      for (std::uint32_t p = blocks_[b].first; p < blocks_[b].end; ++p)
        if (w_.walls[k].distance(ps.position(p)) < 0.0)
          part.outside_wall = k, part.outside_particle = std::min(part.outside_particle, ps.id(p));
    particle_totals_[static_cast<std::size_t>(b)] = part;
  }
  if (distributed_) share_ranges(particle_totals_, &Engine::rank_first_block);
  measure::ParticleSums& sums = contact_sums.particles;
  sums = {};
  for (const measure::ParticleSums& part : particle_totals_) sums.add(part);
}

// A measuring step's contact counts of this rank's ghosts (the particles its pairs touch that
// other ranks move), to their ranks, which add them to their own particles' counts: a particle's
// count is then every rank's pairs' on it, as in one process. Before the wall contacts, which
// every rank counts alike.
void Engine::send_contact_counts(std::vector<std::uint16_t>& contacts) {
  peer_round(
      share_.peers, &Peer::count_buffer, &Peer::receive_bodies, &Peer::send_bodies,
      [&contacts](std::uint32_t i) { return contacts[i]; },
      [&contacts](std::uint32_t i, std::uint16_t count) { contacts[i] += count; });
}

void Engine::share_tracked(bool wall_listed) {
  if (!distributed_ || shared_ >= Shared::particles) return;
  ParticleStore& ps = w_.particles;
  // The same list on every rank: the tracked ids and the wall contacts are every rank's.
  std::vector<std::uint32_t> wanted;
  for (const std::uint32_t id : w_.tracked) wanted.push_back(ps.index_of(id));
  if (wall_listed)
    for (const WallPair& p : wall_pairs_.keys()) wanted.push_back(p.particle);
  if (wanted.empty()) return;
  std::sort(wanted.begin(), wanted.end());
  wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());
  const std::size_t me = static_cast<std::size_t>(parallel::ranks().rank());
  const std::uint32_t first = static_cast<std::uint32_t>(rank_first_particle(me)),
                      end = static_cast<std::uint32_t>(rank_first_particle(me + 1));
  struct Record {
    Body body;
    Load load;
  };
  std::vector<Record> mine;
  for (const std::uint32_t p : wanted)
    if (p >= first && p < end) mine.push_back({ps.body[p], ps.load[p]});
  for (const Record& r : parallel::ranks().gather_all(mine)) {
    const std::uint32_t p = ps.index_of(r.body.id);
    ps.body[p] = r.body, ps.load[p] = r.load;
  }
}

}  // namespace granite::engine
