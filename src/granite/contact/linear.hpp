#pragma once
// linear: constant normal and tangential springs with a Coulomb slider (Cundall & Strack,
// Geotechnique 29, 1979): LinearNormal (normal_force.hpp) with the constant tangential spring
// (tangential_spring.hpp).
//   F_n = k_n delta + c_n d(delta)/dt  (clamped at zero),  c_n = 2 zeta sqrt(m* k_n)
//   dS  = k_t du_t,  |S + D| <= mu F_n   (S the tangential spring, u_t the tangential displacement,
//   F_n the total normal force or its elastic part: FrictionBound; D the optional tangential
//   dashpot c_t v_t, c_t = 2 zeta sqrt(m* k_t), v_t = du_t / dt)
// With constant k_t the incremental and total-displacement forms agree, so there is one form.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "granite/contact/kinematics.hpp"
#include "granite/contact/law_schema.hpp"
#include "granite/contact/material.hpp"
#include "granite/contact/normal_force.hpp"
#include "granite/contact/pair.hpp"
#include "granite/contact/tangential_spring.hpp"

namespace granite::contact {

class LinearLaw {
 public:
  static constexpr const char* name = "linear";

  struct Parameters {
    double normal_stiffness = 0.0;      // k_n, N/m
    double tangential_stiffness = 0.0;  // k_t, N/m (or through kt_over_kn)
    double damping_ratio = 0.0;         // zeta, fraction of critical normal damping, in [0, 1)
    FrictionBound friction_bound = FrictionBound::total;
    bool tangential_damping = false;    // a tangential dashpot with the normal one's zeta
    double kt_over_kn = 0.0;            // k_t = ratio x k_n when k_t is not given

    // k_t: given, or the ratio times k_n.
    double resolved_tangential_stiffness() const {
      return kt_over_kn > 0.0 && tangential_stiffness == 0.0 ? kt_over_kn * normal_stiffness : tangential_stiffness;
    }
  };
  struct History {
    Vec3 spring;  // N, tangential spring force (force on i is -spring)
  };

  static constexpr auto parameter_schema() {
    return std::tuple{
        required_number("normal_stiffness", &Parameters::normal_stiffness, Quantity::stiffness, positive, "k_n, N/m"),
        number_or("tangential_stiffness", &Parameters::tangential_stiffness, "kt_over_kn", Quantity::stiffness, non_negative,
                  "k_t, N/m (or kt_over_kn)"),
        number_or("kt_over_kn", &Parameters::kt_over_kn, "tangential_stiffness", Quantity::dimensionless, positive,
                  "k_t = kt_over_kn x k_n (or tangential_stiffness)"),
        number("damping_ratio", &Parameters::damping_ratio, Quantity::dimensionless, unit_interval_closed_open,
               "fraction of critical damping of the normal spring"),
        choice("friction_bound", &Parameters::friction_bound, friction_bound_names,
               "the normal force that bounds friction: the total (with the dashpot) or its elastic part"),
        flag("tangential_damping", &Parameters::tangential_damping,
             "a tangential dashpot beside the spring, damped as the normal one"),
    };
  }
  static constexpr auto history_schema() {
    return std::tuple{
        history_field("spring", &History::spring, HistoryTransform::tangent_vector, "N, the tangential spring force")};
  }
  // The period of the stiffest spring k on the lightest pair (m* = m/2), with the 12 contacts an
  // equal sphere has at most: 2 pi sqrt(m* / (12 k)). A single-spring period would put 0.2 of it
  // above the leapfrog's stability limit in a dense packing.
  static double critical_time_step(const Parameters& p, double /*radius*/, double mass, const Material&) {
    const double k = std::max(p.normal_stiffness, p.resolved_tangential_stiffness());
    return 2.0 * std::numbers::pi * std::sqrt(0.5 * mass / (12.0 * k));
  }
  struct Energy {
    double normal = 0.0, tangential = 0.0;  // J
  };

  explicit LinearLaw(const Parameters& given) : p_(given) {
    p_.tangential_stiffness = given.resolved_tangential_stiffness();
    const Parameters& p = p_;
    if (!(p.normal_stiffness > 0.0)) throw std::invalid_argument("linear law: normal stiffness must be > 0");
    if (!(p.tangential_stiffness >= 0.0)) throw std::invalid_argument("linear law: tangential stiffness must be >= 0");
    if (!(p.kt_over_kn >= 0.0)) throw std::invalid_argument("linear law: kt_over_kn must be >= 0");
    if (!(p.damping_ratio >= 0.0 && p.damping_ratio < 1.0)) throw std::invalid_argument("linear law: damping ratio must lie in [0, 1)");
  }
  const Parameters& parameters() const { return p_; }

  ContactResult evaluate(const ContactKinematics& k, const PairProperties& pair, History& h) const {
    const double length2 = dot(h.spring, h.spring);
    h.spring = rotate_about(h.spring, k.normal, k.twist);
    return tangential_dashpot() ? evaluate_turned<true>(k, pair, h, length2) : evaluate_turned<false>(k, pair, h, length2);
  }

  // Whether the tangential dashpot acts (the vectorised pass is instantiated with and without it).
  bool tangential_dashpot() const { return p_.tangential_damping && p_.damping_ratio > 0.0; }

  // The law once the stored spring has been turned with the pair's twist (`length2`: its squared
  // length before the turn); branch-free for the engine's vectorised contact pass (hertz_mindlin.hpp).
  template <bool with_tangential_dashpot = false>
  [[gnu::always_inline]] ContactResult evaluate_turned(const ContactKinematics& k, const PairProperties& pair, History& h, double length2) const {
    const bool touching = k.overlap > 0.0;
    const LinearNormal n(k, pair, p_.normal_stiffness, p_.damping_ratio);
    const double kt = p_.tangential_stiffness;
    const double dashpot = with_tangential_dashpot ? 2.0 * p_.damping_ratio * std::sqrt(pair.mass * kt) : 0.0;
    const TangentialStep t = tangential_spring_step<with_tangential_dashpot>(
        restore_in_tangent_plane(h.spring, k.normal, length2), length2, ConstantStiffness{kt}, kt, k.tangential_displacement(),
        dashpot, k.dt, pair.friction * friction_normal_force(p_.friction_bound, n.elastic, n.total), TangentialUpdate::incremental);
    h.spring = select(touching, t.history, Vec3{});
    ContactResult r;
    // An opening contact releases what its spring stored.
    r.friction_work = touching ? t.friction_work : t.stored_before;
    r.damping_work = touching ? n.damping_work + t.dashpot_work : 0.0;
    r.sliding = t.sliding & touching;
    r.tangential_force = select(touching, -t.force, Vec3{});
    r.normal_force = touching ? n.total : 0.0;
    r.normal_elastic = touching ? n.elastic : 0.0;
    r.normal_stiffness = touching ? n.stiffness : 0.0;
    r.tangential_stiffness = touching ? kt : 0.0;
    return r;
  }

  double stored_tangential_energy(const History& h) const {
    return p_.tangential_stiffness > 0.0 ? dot(h.spring, h.spring) / (2.0 * p_.tangential_stiffness) : 0.0;
  }

  Energy elastic_energy(double overlap, const PairProperties&, const History& h) const {
    if (overlap <= 0.0) return {};
    return {0.5 * p_.normal_stiffness * overlap * overlap, stored_tangential_energy(h)};
  }

 private:
  Parameters p_;
};

}  // namespace granite::contact
