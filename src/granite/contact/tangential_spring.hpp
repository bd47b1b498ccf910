#pragma once
// The tangential role of the spring laws (linear, hertz-mindlin): a tangential spring S of
// stiffness k_t beside an optional dashpot D = c_t v_t (v_t = du_t / dt), behind a Coulomb slider
// |S + D| <= mu F_n, with the energy ledger of the step (tangential_dissipation). What varies
// between the laws are two sub-models, chosen here rather than written into each law:
// - the stiffness: constant (linear), Mindlin's 8 G* a, or a ratio of the tangent normal
//   stiffness (hertz-mindlin; the paper's section 4) -- the spring remembers the previous step's
//   k_t only when it varies;
// - the update of a varying spring (TangentialUpdate): `incremental`, S <- carry(S) + k_t du, S
//   scaled by k_t,new / k_t,old when k_t falls (Thornton, Cummins & Cleary, Powder Technol. 210,
//   2011: no loading path creates energy), or `total-displacement`, the history holds U and
//   S = k_t U (LIGGGHTS/LAMMPS).
// With a constant k_t the two updates agree: a constant spring has the incremental form alone.
// The step is branch-free (selects), so that the engine's contact pass vectorises it.
#include <array>
#include <string_view>

#include "granite/contact/hertz.hpp"
#include "granite/contact/kinematics.hpp"
#include "granite/contact/pair.hpp"

namespace granite::contact {

enum class TangentialUpdate { incremental, total_displacement };
inline constexpr std::array<std::string_view, 2> tangential_update_names{"incremental", "total-displacement"};

// Stiffness models: k_t for the step.
struct MindlinTangentialStiffness {
  double ratio = 0.0;  // 0: Mindlin's k_t = 8 G* a; > 0: k_t = ratio x the tangent k_n = ratio 2 E* a
  [[gnu::always_inline]] double operator()(const PairProperties& pair, double contact_radius) const {
    return ratio > 0.0 ? ratio * hertz::normal_stiffness(pair.young, contact_radius) : hertz::tangential_stiffness(pair.shear, contact_radius);
  }
};

// What a spring knows of its stiffness before the step: constant, or the previous step's.
struct ConstantStiffness {
  static constexpr bool varies = false;
  double value;  // N/m
  double inverse() const { return value > 0.0 ? 1.0 / value : 0.0; }
};
struct PreviousStiffness {
  static constexpr bool varies = true;
  double value;  // N/m, 0 before the first contact step
  double inverse() const { return value > 0.0 ? 1.0 / value : 0.0; }
};

struct TangentialStep {
  Vec3 force;                   // S + D after the slider, on the branch (the force on i is -force), N
  Vec3 history;                 // the stored spring after the step: S, or U with total-displacement
  double stored_before = 0.0;   // J, what the spring stored before the step
  double friction_work = 0.0;   // J, the step's work not stored in the spring (slip, release)
  double dashpot_work = 0.0;    // J, the tangential dashpot's (none while sliding)
  bool sliding = false;
};

// One step of the spring: `restored` is the stored spring carried into this step's tangent plane
// (restore_in_tangent_plane; `length2` its squared length before), `kt` the step's stiffness, `du`
// the tangential displacement, `dashpot` c_t (N s/m; used with with_dashpot only), `limit` mu F_n.
template <bool with_dashpot, class Before>
[[gnu::always_inline]] inline TangentialStep tangential_spring_step(const Vec3& restored, double length2, const Before& before, double kt,
                                                                    const Vec3& du, double dashpot, double dt, double limit,
                                                                    TangentialUpdate update) {
  TangentialStep t;
  const bool incremental = !Before::varies || update == TangentialUpdate::incremental;
  const double inverse_old = before.inverse();
  t.stored_before = incremental ? 0.5 * length2 * inverse_old : 0.5 * before.value * length2;
  Vec3 carried = restored;
  if constexpr (Before::varies) carried = restored * (kt < before.value ? kt * inverse_old : 1.0);  // the contact shrinks
  const Vec3 previous = select(incremental, restored, restored * before.value);  // the last step's force, carried
  const Vec3 stored = select(incremental, carried + du * kt, restored + du);
  const Vec3 spring = select(incremental, stored, stored * kt);
  Vec3 damper;
  if constexpr (with_dashpot) damper = du * (dashpot / dt);
  t.force = spring + damper;
  const double scale = clamp_to_coulomb(t.force, limit, t.sliding);
  // Sliding: the slider carries the whole branch and the spring takes its force; else the dashpot
  // adds its own part.
  const Vec3 spring_after = select(t.sliding, t.force, spring);
  double stored_after;
  if constexpr (Before::varies)
    stored_after = kt > 0.0 ? 0.5 * dot(spring_after, spring_after) / kt : 0.0;
  else
    stored_after = 0.5 * dot(spring_after, spring_after) * inverse_old;
  if constexpr (Before::varies) {
    // total-displacement: U = S / k_t, the stored U x the clamp's scale (no division) when the
    // spring alone was clamped
    const Vec3 slid = with_dashpot ? t.force * (kt > 0.0 ? 1.0 / kt : 0.0) : stored * scale;
    t.history = select(incremental, spring_after, select(t.sliding, slid, stored));
  } else {
    t.history = {spring_after.x, spring_after.y, spring_after.z};  // by components: GCC vectorises no aggregate copy
  }
  t.friction_work = tangential_dissipation(t.stored_before, previous, spring_after, du, stored_after);
  if constexpr (with_dashpot) t.dashpot_work = t.sliding ? 0.0 : dot(damper, du);
  return t;
}

}  // namespace granite::contact
