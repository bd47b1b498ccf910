#pragma once
// Rolling and twisting resistance: a moment at the contact that opposes the relative rotation of
// the two bodies, added to whichever contact law the run uses ([law.rolling], [law.twisting]).
// Spheres roll far more easily than angular grains; this moment stands for the contact's width
// and the grains' interlocking (docs/theory.md, "Rolling and twisting resistance").
//
// Kinematics. The relative spin w = w_i - w_j (a wall does not spin) splits at the contact into
// its rolling part w_r = w - (w.n) n, in the tangent plane, and its twisting part w_t = w.n. A
// rigid rotation of the pair adds the same spin to both bodies, which cancels: the measure is
// objective. R* = R_i R_j / (R_i + R_j) (R_i for a wall), F_n the total normal force (>= 0).
//
// epsd, the elastic-plastic spring-dashpot model ("model C" of Ai, Chen, Rotter & Ooi, Powder
// Technol. 206, 2011, after Iwashita & Oda, J. Eng. Mech. 124, 1998):
//   M_k <- M_k - k_r w_r dt          the spring's moment on i (j takes -M), carried into the new
//                                    tangent plane as the normal turns, its length kept
//   |M_k| <= M_m = mu_r R* F_n        full mobilisation: the spring's moment is held at M_m
//   M_d = -eta_r C_crit w_r           only while |M_k| < M_m (Ai et al.'s f = 0 at full mobilisation)
//   C_crit = 2 sqrt(I_r k_r),  I_r = [1/(I_i + m_i R_i^2) + 1/(I_j + m_j R_j^2)]^-1
//   k_r given, or by default 2.25 k_n mu_r^2 R*^2 (Ai et al., from the contact width of Iwashita &
//   Oda; k_n the law's tangent normal stiffness, so a Hertz contact stiffens in rolling too).
// constant-torque, "model A": M = -M_m w_r / |w_r|. It has no spring, so it cannot hold a sphere
// at rest: once the sphere stops, the moment reverses its spin every step, a chatter of amplitude
// M_m dt / I about zero (Ai et al. section 3.1). It suits flows, not packings at rest.
// Twisting: the same two models on the scalar w_t, with the limit mu_t R* F_n, the default
// stiffness k_t a^2 / 2 (a disc of contact of radius a = sqrt(R* delta) with a uniform tangential
// compliance, k_t the law's tangential stiffness) and I_t = [1/I_i + 1/I_j]^-1.
//
// Energy. The springs store |M_k|^2 / (2 k) (k of the step they were loaded at, kept in the
// history). Each part of the moment does the trapezoid of work -(M_before + M_now) . w dt / 2 over
// a step (M_before the previous step's, carried into this step's plane): with the leapfrog's spins
// between two evaluations, these sum to exactly the rotational energy the moment takes from the
// bodies. What a spring does not store, its plastic slip, is booked as friction; the dashpot's
// work as contact damping, the constant torque's as friction. So the history keeps the previous
// moment of the dashpot (or of the constant torque) too, and the ledger closes.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string_view>
#include <tuple>

#include "granite/contact/kinematics.hpp"
#include "granite/contact/law_schema.hpp"
#include "granite/core/vec3.hpp"

namespace granite::contact {

enum class ResistanceModel : std::uint8_t { epsd, constant_torque };
inline constexpr std::array<std::string_view, 2> resistance_model_names{"epsd", "constant-torque"};

// One of the two resistances, rolling or twisting, as [law.rolling] or [law.twisting] gives it.
struct ResistanceParameters {
  bool enabled = false;  // the case has the table
  ResistanceModel model = ResistanceModel::epsd;
  double friction = 0.0;   // mu_r (or mu_t), dimensionless: the limiting moment is mu R* F_n
  double stiffness = 0.0;  // N m/rad; 0: the model's default
  double damping = 0.0;    // eta, the viscous damping's ratio to critical (epsd only)
  bool on() const { return enabled; }
};

// The keys of [law.rolling] and [law.twisting], as a law declares its own (law_schema.hpp).
struct ResistanceSchema {
  static constexpr auto parameter_schema() {
    using P = ResistanceParameters;
    return std::tuple{choice("model", &P::model, resistance_model_names, "epsd (spring, limit, dashpot) or constant-torque"),
                      required_number("friction", &P::friction, Quantity::dimensionless, unit_interval,
                                      "mu: the limiting moment is mu R* F_n, R* = R_i R_j / (R_i + R_j)"),
                      number("stiffness", &P::stiffness, Quantity::rotational_stiffness, positive,
                             "N m/rad; default 2.25 k_n mu^2 R*^2 (rolling), k_t a^2 / 2 (twisting); epsd only"),
                      number("damping", &P::damping, Quantity::dimensionless, non_negative,
                             "ratio of the viscous damping to its critical value; 0 = none; epsd only")};
  }
};

struct Resistance {
  ResistanceParameters rolling, twisting;
  bool on() const { return rolling.on() || twisting.on(); }
};
// The time step a given stiffness allows a sphere of this radius and mass, in the linear law's
// terms (linear.hpp): 12 contacts' springs on the sphere's rotation, each seeing half its inertia.
// Infinite for the default stiffnesses, which are softer than the law's normal spring for
// mu <= 1 (docs/theory.md, "Rolling and twisting resistance").
inline double critical_time_step(const Resistance& r, double radius, double mass) {
  double k = 0.0;
  for (const ResistanceParameters* p : {&r.rolling, &r.twisting})
    if (p->on() && p->model == ResistanceModel::epsd) k = std::max(k, p->stiffness);
  if (k <= 0.0) return std::numeric_limits<double>::infinity();
  const double inertia = 0.4 * mass * radius * radius;
  return 2.0 * std::numbers::pi * std::sqrt(0.5 * inertia / (12.0 * k));
}

// epsd rolling resistance with its default stiffness, no damping (the studies' --rolling-friction).
inline Resistance epsd_rolling(double friction) {
  Resistance r;
  r.rolling = {true, ResistanceModel::epsd, friction, 0.0, 0.0};
  return r;
}

struct ResistanceHistory {
  Vec3 rolling;                     // N m, the rolling spring's moment on i
  Vec3 rolling_viscous;             // N m, the rest of the rolling moment at the last step (dashpot or constant torque)
  double rolling_stiffness = 0.0;   // N m/rad, k_r when it was loaded
  double twisting = 0.0;            // N m, the twisting spring's moment on i about n
  double twisting_viscous = 0.0;    // N m, the rest of the twisting moment at the last step
  double twisting_stiffness = 0.0;  // N m/rad
};

// The histories' description (law_schema.hpp): a contact table keeps them beside the law's.
struct ResistanceHistories {
  static constexpr const char* name = "rolling-resistance";
  static constexpr bool kept_in_columns = true;  // the contact pass evaluates it in vector lanes
  using History = ResistanceHistory;
  static constexpr auto history_schema() {
    using H = ResistanceHistory;
    return std::tuple{
        history_field("rolling_moment", &H::rolling, HistoryTransform::tangent_vector, "N m, the rolling spring's moment"),
        history_field("rolling_viscous", &H::rolling_viscous, HistoryTransform::tangent_vector,
                      "N m, the rest of the rolling moment (dashpot or constant torque)"),
        history_field("rolling_stiffness", &H::rolling_stiffness, HistoryTransform::scalar, "N m/rad, k_r when loaded"),
        history_field("twisting_moment", &H::twisting, HistoryTransform::scalar, "N m, the twisting spring's moment"),
        history_field("twisting_viscous", &H::twisting_viscous, HistoryTransform::scalar, "N m, the rest of the twisting moment"),
        history_field("twisting_stiffness", &H::twisting_stiffness, HistoryTransform::scalar, "N m/rad, k_t when loaded")};
  }
};

// What the resistance needs of a contact at a step.
struct ResistanceInput {
  Vec3 normal;                        // unit, i towards j
  Vec3 relative_spin;                 // w_i - w_j, rad/s
  double twist = 0.0;                 // the pair's rigid turn about n over the step (kinematics.hpp), rad
  double dt = 0.0;                    // s
  double normal_force = 0.0;          // N, total, >= 0
  double radius = 0.0;                // R*, m
  double overlap = 0.0;               // m
  double normal_stiffness = 0.0;      // N/m, the law's tangent k_n
  double tangential_stiffness = 0.0;  // N/m, the law's k_t
  double rolling_inertia = 0.0;       // I_r, kg m2
  double twisting_inertia = 0.0;      // I_t, kg m2
};

struct ResistanceResult {
  Vec3 moment_on_i;            // N m (j takes the opposite)
  double friction_work = 0.0;  // J dissipated by the springs' plastic slip
  double damping_work = 0.0;   // J dissipated by the dashpots
  bool rolling_mobilised = false, twisting_mobilised = false;
};

// The inertias the dashpots are scaled with: body j's terms vanish for a wall (pass infinite mass).
[[gnu::always_inline]] inline double rolling_inertia(double inertia_i, double mass_i, double radius_i, double inertia_j,
                                                     double mass_j, double radius_j) {
  return 1.0 / (1.0 / (inertia_i + mass_i * radius_i * radius_i) + 1.0 / (inertia_j + mass_j * radius_j * radius_j));
}
[[gnu::always_inline]] inline double twisting_inertia(double inertia_i, double inertia_j) {
  return 1.0 / (1.0 / inertia_i + 1.0 / inertia_j);
}

namespace resistance_detail {
[[gnu::always_inline]] inline double stored(double moment2, double stiffness) {
  return stiffness > 0.0 ? moment2 / (2.0 * stiffness) : 0.0;
}
[[gnu::always_inline]] inline double dashpot(double ratio, double inertia, double stiffness) {
  const double c = ratio * 2.0 * std::sqrt(inertia * stiffness);
  return c < std::numeric_limits<double>::infinity() ? c : 0.0;  // two driven bodies (or NaN): nothing to damp
}
}  // namespace resistance_detail

// The energy the springs store, J.
[[gnu::always_inline]] inline double stored_energy(const ResistanceHistory& h) {
  return resistance_detail::stored(dot(h.rolling, h.rolling), h.rolling_stiffness) +
         resistance_detail::stored(h.twisting * h.twisting, h.twisting_stiffness);
}

// Drops every field when c (the contact has opened), field by field: selects, which vectorise.
[[gnu::always_inline]] inline void forget_if(ResistanceHistory& h, bool c) {
  const auto drop = [c](double& x) __attribute__((always_inline)) { x = c ? 0.0 : x; };
  drop(h.rolling.x), drop(h.rolling.y), drop(h.rolling.z);
  drop(h.rolling_viscous.x), drop(h.rolling_viscous.y), drop(h.rolling_viscous.z);
  drop(h.rolling_stiffness), drop(h.twisting), drop(h.twisting_viscous), drop(h.twisting_stiffness);
}

// What each of the two resistances is, as a number a step is compiled for: the contact pass has
// one branch-free loop per combination (with_kinds), so that it vectorises.
enum ResistanceKind : int { kind_off = 0, kind_epsd = 1, kind_constant_torque = 2 };
inline int kind_of(const ResistanceParameters& p) {
  return !p.on() ? kind_off : p.model == ResistanceModel::epsd ? kind_epsd : kind_constant_torque;
}
// f.template operator()<Rolling, Twisting>() for the model's kinds.
template <class F>
decltype(auto) with_kinds(const Resistance& model, F&& f) {
  switch (kind_of(model.rolling) * 3 + kind_of(model.twisting)) {
    case 1:
      return f.template operator()<kind_off, kind_epsd>();
    case 2:
      return f.template operator()<kind_off, kind_constant_torque>();
    case 3:
      return f.template operator()<kind_epsd, kind_off>();
    case 4:
      return f.template operator()<kind_epsd, kind_epsd>();
    case 5:
      return f.template operator()<kind_epsd, kind_constant_torque>();
    case 6:
      return f.template operator()<kind_constant_torque, kind_off>();
    case 7:
      return f.template operator()<kind_constant_torque, kind_epsd>();
    case 8:
      return f.template operator()<kind_constant_torque, kind_constant_torque>();
    default:
      return f.template operator()<kind_off, kind_off>();
  }
}

// One step of a touching contact for the given kinds: the moment on i, with h updated.
// Branch-free (selects); `turn` turns a stored moment with the pair's twist about n (rotate_about,
// or its series alone in the vectorised loop).
template <int Rolling, int Twisting, class Turn>
[[gnu::always_inline]] inline ResistanceResult resist_as(const Resistance& model, const ResistanceInput& in, ResistanceHistory& h,
                                                         const Turn& turn) {
  using namespace resistance_detail;
  ResistanceResult r;
  const Vec3& n = in.normal;
  const double spin_n = dot(in.relative_spin, n);
  if constexpr (Rolling != kind_off) {
    const ResistanceParameters& roll = model.rolling;
    const Vec3 w = in.relative_spin - n * spin_n;
    const double limit = roll.friction * in.radius * in.normal_force;
    const Vec3 viscous_before = restore_in_tangent_plane(turn(h.rolling_viscous), n, dot(h.rolling_viscous, h.rolling_viscous));
    if constexpr (Rolling == kind_epsd) {
      const double k = roll.stiffness > 0.0 ? roll.stiffness
                                            : 2.25 * in.normal_stiffness * roll.friction * roll.friction * in.radius * in.radius;
      const double length2 = dot(h.rolling, h.rolling);
      const Vec3 start = restore_in_tangent_plane(turn(h.rolling), n, length2);
      const double stored_before = stored(length2, h.rolling_stiffness);
      Vec3 spring = start - w * (k * in.dt);
      const double magnitude = norm(spring);
      r.rolling_mobilised = magnitude > limit;
      spring *= r.rolling_mobilised ? limit / magnitude : 1.0;  // magnitude > limit >= 0 there
      const double c = r.rolling_mobilised ? 0.0 : dashpot(roll.damping, in.rolling_inertia, k);
      const Vec3 viscous = w * -c;
      r.friction_work += stored_before - 0.5 * dot(start + spring, w) * in.dt - stored(dot(spring, spring), k);
      r.damping_work -= 0.5 * dot(viscous_before + viscous, w) * in.dt;
      r.moment_on_i += spring + viscous;
      h.rolling = spring, h.rolling_viscous = viscous, h.rolling_stiffness = k;
    } else {
      const double speed = norm(w);
      r.rolling_mobilised = speed > 0.0;
      const Vec3 m = w * (r.rolling_mobilised ? -limit / speed : 0.0);
      r.friction_work -= 0.5 * dot(viscous_before + m, w) * in.dt;
      r.moment_on_i += m;
      h.rolling_viscous = m;
    }
  }
  if constexpr (Twisting != kind_off) {
    const ResistanceParameters& twist = model.twisting;
    const double limit = twist.friction * in.radius * in.normal_force;
    double moment = 0.0;
    if constexpr (Twisting == kind_epsd) {
      const double k =
          twist.stiffness > 0.0 ? twist.stiffness : 0.5 * in.tangential_stiffness * in.radius * std::max(in.overlap, 0.0);
      const double start = h.twisting;
      double spring = start - spin_n * k * in.dt;
      r.twisting_mobilised = std::abs(spring) > limit;
      spring = r.twisting_mobilised ? (spring > 0.0 ? limit : -limit) : spring;
      const double c = r.twisting_mobilised ? 0.0 : dashpot(twist.damping, in.twisting_inertia, k);
      const double viscous = -c * spin_n;
      r.friction_work +=
          stored(start * start, h.twisting_stiffness) - 0.5 * (start + spring) * spin_n * in.dt - stored(spring * spring, k);
      r.damping_work -= 0.5 * (h.twisting_viscous + viscous) * spin_n * in.dt;
      moment = spring + viscous;
      h.twisting = spring, h.twisting_viscous = viscous, h.twisting_stiffness = k;
    } else {
      moment = spin_n > 0.0 ? -limit : spin_n < 0.0 ? limit : 0.0;
      r.twisting_mobilised = spin_n != 0.0;
      r.friction_work -= 0.5 * (h.twisting_viscous + moment) * spin_n * in.dt;
      h.twisting_viscous = moment;
    }
    r.moment_on_i += n * moment;
  }
  return r;
}

// One step of a touching contact: the moment on i, with h updated.
inline ResistanceResult resist(const Resistance& model, const ResistanceInput& in, ResistanceHistory& h) {
  const auto turn = [&](const Vec3& v) { return rotate_about(v, in.normal, in.twist); };
  return with_kinds(model, [&]<int Rolling, int Twisting>() { return resist_as<Rolling, Twisting>(model, in, h, turn); });
}

}  // namespace granite::contact
