#pragma once
// hertz-mindlin: Hertz normal force with Mindlin's no-slip tangential stiffness, the paper's
// "simplified Mindlin" of section 4 (the second term of eq (5) dropped) and the "Hertz-Mindlin
// no-slip" model of most DEM codes: HertzNormal (normal_force.hpp) with the tangential spring of
// tangential_spring.hpp, its stiffness Mindlin's or a ratio of the normal one.
//   F_n = (4/3) E* sqrt(R*) delta^(3/2) + Tsuji dashpot (damping.hpp), clamped at zero
//   k_t = 8 G* a          (Mindlin 1949; = 4 G a / (2 - nu) for equal spheres, eq (5))
//   k_t = r k_n = r 2 E* a  when a ratio r = kt_over_kn is given (the paper's section 4 with
//                          r = 0.7: a p_n-dependent linear law with a chosen stiffness ratio)
//   |S + D| <= mu F_n     F_n the total normal force (FrictionBound, kinematics.hpp), D the
//                          optional tangential dashpot eta sqrt(m* k_t) v_t (v_t = du_t / dt)
// Tangential update, `incremental` (default): S <- carry(S) + k_t du_t. Because k_t follows the
// normal force, S is scaled by k_t,new / k_t,old whenever k_t falls (the contact shrinks), as
// Thornton, Cummins & Cleary (Powder Technol. 210, 2011) show is needed: this keeps the stored
// energy |S|^2 / (2 k_t) from growing without work, so no loading path creates energy. The energy
// the scaling releases, |S|^2 (k_t,old - k_t,new) / (2 k_t,old^2) (S before it), is the microslip of the
// receding edge of the contact (the edge carries tangential traction while its normal pressure
// vanishes, so it slips); it is booked as friction.
// `total-displacement` (LIGGGHTS/LAMMPS compatibility): the history is the displacement U and
// S = k_t U, so S jumps when only the overlap changes; the energy k_t's change puts in or takes
// out, (k_t,old - k_t,new) |U|^2 / 2, is booked as friction too (negative when created).
#include <cmath>
#include <stdexcept>

#include "granite/contact/damping.hpp"
#include "granite/contact/hertz_family.hpp"
#include "granite/contact/kinematics.hpp"
#include "granite/contact/normal_force.hpp"
#include "granite/contact/pair.hpp"
#include "granite/contact/tangential_spring.hpp"

namespace granite::contact {

class HertzMindlinLaw {
 public:
  static constexpr const char* name = "hertz-mindlin";

  struct Parameters {
    double restitution = 1.0;  // e in [0, 1]; 1 is no damping
    double kt_over_kn = 0.0;   // 0: Mindlin's k_t = 8 G* a; > 0: k_t = ratio x tangent k_n
    TangentialUpdate update = TangentialUpdate::incremental;
    FrictionBound friction_bound = FrictionBound::total;
    bool tangential_damping = false;  // a tangential dashpot with the normal one's eta
  };
  struct History {
    Vec3 spring;            // N (incremental) or m (total-displacement: the displacement U)
    double stiffness = 0.0; // k_t at the previous step, N/m
  };
  struct Energy {
    double normal = 0.0, tangential = 0.0;  // J
  };

  static constexpr auto parameter_schema() {
    return std::tuple{
        restitution_parameter<Parameters>(),
        number("kt_over_kn", &Parameters::kt_over_kn, Quantity::dimensionless, positive,
               "k_t = kt_over_kn x the tangent k_n (absent: Mindlin's 8 G* a)"),
        choice("tangential_update", &Parameters::update, tangential_update_names,
               "incremental (the spring S) or total-displacement (S = k_t U, as LIGGGHTS)"),
        friction_bound_parameter<Parameters>(),
        flag("tangential_damping", &Parameters::tangential_damping,
             "a tangential dashpot beside the spring, damped as the normal one"),
    };
  }
  static constexpr auto history_schema() {
    return std::tuple{history_field("spring", &History::spring, HistoryTransform::tangent_vector,
                                    "N, the tangential spring (m: the displacement U with total-displacement)"),
                      history_field("stiffness", &History::stiffness, HistoryTransform::scalar, "N/m, k_t at the previous step")};
  }
  static double critical_time_step(const Parameters&, double radius, double mass, const Material& m) {
    return rayleigh_time_step(radius, mass, m);
  }

  explicit HertzMindlinLaw(const Parameters& p) : p_(p), damping_(hertz_damping_coefficient(p.restitution)) {
    if (!(p.kt_over_kn >= 0.0)) throw std::invalid_argument("hertz-mindlin law: kt_over_kn must be >= 0");
  }
  const Parameters& parameters() const { return p_; }
  double damping_coefficient() const { return damping_; }

  [[gnu::always_inline]] double tangential_stiffness(const PairProperties& pair, double contact_radius) const {
    return MindlinTangentialStiffness{p_.kt_over_kn}(pair, contact_radius);
  }

  ContactResult evaluate(const ContactKinematics& k, const PairProperties& pair, History& h) const {
    const double length2 = dot(h.spring, h.spring);
    h.spring = rotate_about(h.spring, k.normal, k.twist);
    return tangential_dashpot() ? evaluate_turned<true>(k, pair, h, length2) : evaluate_turned<false>(k, pair, h, length2);
  }

  // Whether the tangential dashpot acts: the engine's vectorised pass instantiates the law with
  // and without it, so that the plain pass does none of its work.
  bool tangential_dashpot() const { return p_.tangential_damping && damping_ > 0.0; }

  // The law once the stored spring has been turned with the pair's twist (`length2`: its squared
  // length before the turn). Branch-free, so that the engine's contact pass vectorises it; a pair
  // that does not touch (overlap <= 0) gets no force and a cleared history.
  template <bool with_tangential_dashpot = false>
  [[gnu::always_inline]] ContactResult evaluate_turned(const ContactKinematics& k, const PairProperties& pair, History& h, double length2) const {
    const bool touching = k.overlap > 0.0;
    const HertzNormal n(k, pair, damping_);
    const double kt = tangential_stiffness(pair, n.contact_radius);
    const double dashpot = with_tangential_dashpot ? dashpot_coefficient(damping_, pair.mass, kt, k.dt) : 0.0;
    const TangentialStep t = tangential_spring_step<with_tangential_dashpot>(
        restore_in_tangent_plane(h.spring, k.normal, length2), length2, PreviousStiffness{h.stiffness}, kt,
        k.tangential_displacement(), dashpot, k.dt, pair.friction * friction_normal_force(p_.friction_bound, n.elastic, n.total),
        p_.update);
    h.spring = select(touching, t.history, Vec3{});
    h.stiffness = touching ? kt : 0.0;
    ContactResult r;
    r.sliding = t.sliding & touching;
    // A contact that opens releases what its spring stored.
    r.friction_work = touching ? t.friction_work : t.stored_before;
    r.tangential_force = select(touching, -t.force, Vec3{});
    r.normal_elastic = touching ? n.elastic : 0.0;
    r.normal_force = touching ? n.total : 0.0;
    r.damping_work = touching ? n.damping_work + t.dashpot_work : 0.0;
    r.normal_stiffness = touching ? n.stiffness : 0.0;
    r.tangential_stiffness = touching ? kt : 0.0;
    return r;
  }

  // What the spring stores (released when the contact opens), J.
  double stored_tangential_energy(const History& h) const {
    if (h.stiffness <= 0.0) return 0.0;
    const double s2 = dot(h.spring, h.spring);
    return p_.update == TangentialUpdate::incremental ? s2 / (2.0 * h.stiffness) : 0.5 * h.stiffness * s2;
  }

  Energy elastic_energy(double overlap, const PairProperties& pair, const History& h) const {
    if (overlap <= 0.0) return {};
    return {hertz::normal_energy(pair.young, pair.radius, overlap), stored_tangential_energy(h)};
  }

 private:
  Parameters p_;
  double damping_;
};

}  // namespace granite::contact
