// The resistance's vectorised loop (resistance_lanes.hpp), one instantiation per pair of kinds.
#include "granite/engine/resistance_lanes.hpp"

namespace granite::engine {

namespace {

using H = contact::ResistanceHistory;

template <int Rolling, int Twisting, class Flag>
void lanes_of_kinds(const contact::Resistance& given, const ResistanceLanes& lanes,
                    const ResistanceColumns::Pointers& given_columns, Flag* redo, std::size_t count, double dt) {
  const contact::Resistance model = given;  // local copies: the loop's stores cannot alias them
  const ResistanceLanes s = lanes;
  const ResistanceColumns::Pointers columns = given_columns;
  const auto lane = [&](std::size_t l) __attribute__((always_inline)) {
    H h = ResistanceColumns::load(columns, l);
    const H before = h;
    const contact::ResistanceInput in = resistance_input(s, l, dt);
    const bool large_twist = !is_small_rotation(in.twist);
    const auto turn = [&](const Vec3& v) __attribute__((always_inline)) { return rotate_about_small(v, in.normal, in.twist); };
    const contact::ResistanceResult r = contact::resist_as<Rolling, Twisting>(model, in, h, turn);
    const bool touching = s.touching[l] != 0.0, applies = touching & !large_twist;
    const Vec3 m = r.moment_on_i * (applies ? 1.0 : 0.0);  // adding -0 changes no sum
    s.torque_i_x[l] += m.x, s.torque_i_y[l] += m.y, s.torque_i_z[l] += m.z;
    s.torque_j_x[l] -= m.x, s.torque_j_y[l] -= m.y, s.torque_j_z[l] -= m.z;
    const double released = contact::stored_energy(before), booked = touching ? r.friction_work : released;
    s.friction_work[l] += large_twist ? 0.0 : booked;
    s.damping_work[l] += applies ? r.damping_work : 0.0;
    redo[l] = static_cast<Flag>(large_twist ? 1.0 : 0.0);
    contact::forget_if(h, !touching);
    ResistanceColumns::store(columns, l, large_twist, before, h);
  };
#pragma GCC ivdep
  for (std::size_t l = 0; l < count; ++l) lane(l);
}

}  // namespace

template <class Flag>
void resist_lanes(const contact::Resistance& model, const ResistanceLanes& lanes, const ResistanceColumns::Pointers& columns,
                  Flag* redo, std::size_t count, double dt) {
  contact::with_kinds(
      model, [&]<int Rolling, int Twisting>() { lanes_of_kinds<Rolling, Twisting>(model, lanes, columns, redo, count, dt); });
}

template void resist_lanes<float>(const contact::Resistance&, const ResistanceLanes&, const ResistanceColumns::Pointers&, float*,
                                  std::size_t, double);
template void resist_lanes<double>(const contact::Resistance&, const ResistanceLanes&, const ResistanceColumns::Pointers&,
                                   double*, std::size_t, double);

}  // namespace granite::engine
