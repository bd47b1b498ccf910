#pragma once
// The rolling and twisting resistance over a batch of pairs (contact/rolling_resistance.hpp), after
// the law's pass has filled the batch: one branch-free loop over the lanes, compiled for the
// run's two kinds, that vectorises as the law's pass does, on the resistance's history columns. A
// lane whose twist is past the rotation series' range keeps its history and is flagged; the
// contact pass does it again with the scalar step. Compiled once (resistance_lanes.cpp), not per law.
#include <cstddef>

#include "granite/contact/rolling_resistance.hpp"
#include "granite/engine/history_table.hpp"

namespace granite::engine {

using ResistanceColumns = HistoryColumns<contact::ResistanceHistories>;

// What the loop reads and adds to, as the batch holds it (one array per component, batch order).
struct ResistanceLanes {
  const double *normal_x, *normal_y, *normal_z;
  const double *spin_i_x, *spin_i_y, *spin_i_z, *spin_j_x, *spin_j_y, *spin_j_z;
  const double *radius_i, *radius_j, *mass_i, *mass_j;
  const double *normal_force, *overlap, *normal_stiffness, *tangential_stiffness, *touching;
  double *torque_i_x, *torque_i_y, *torque_i_z, *torque_j_x, *torque_j_y, *torque_j_z;
  double *friction_work, *damping_work;
};

// The input of lane l.
[[gnu::always_inline]] inline contact::ResistanceInput resistance_input(const ResistanceLanes &s, std::size_t l, double dt) {
  const Vec3 n{s.normal_x[l], s.normal_y[l], s.normal_z[l]};
  const Vec3 wi{s.spin_i_x[l], s.spin_i_y[l], s.spin_i_z[l]}, wj{s.spin_j_x[l], s.spin_j_y[l], s.spin_j_z[l]};
  const double ri = s.radius_i[l], rj = s.radius_j[l], mi = s.mass_i[l], mj = s.mass_j[l];
  const double ii = 0.4 * mi * ri * ri, ij = 0.4 * mj * rj * rj;  // ParticleStore::inertia
  return {n,
          wi - wj,
          0.5 * dot(wi + wj, n) * dt,
          dt,
          s.normal_force[l],
          ri * rj / (ri + rj),
          s.overlap[l],
          s.normal_stiffness[l],
          s.tangential_stiffness[l],
          contact::rolling_inertia(ii, mi, ri, ij, mj, rj),
          contact::twisting_inertia(ii, ij)};
}

// Lanes [0, count) of the batch whose history columns start at `columns`; redo[l] = 1 flags a
// lane left to the scalar step (its history untouched, nothing added). Flag: the batch's type.
template <class Flag>
void resist_lanes(const contact::Resistance &model, const ResistanceLanes &lanes, const ResistanceColumns::Pointers &columns,
                  Flag *redo, std::size_t count, double dt);

}  // namespace granite::engine
