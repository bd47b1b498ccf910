#pragma once
// mindlin-mdr: Hertz normal force with the tangential contact of Mindlin & Deresiewicz under any
// history of normal and tangential load, by the method of dimensionality reduction (Popov & Hess,
// Method of Dimensionality Reduction in Contact Mechanics and Friction, Springer 2015, ch. 5):
// the circular contact of radius a becomes a row of independent springs on the profile
// g(x) = x^2 / R*, |x| < a, each with normal stiffness E* dx and tangential stiffness 4 G* dx,
//   normal force of a spring     f_z(x) = E* dx (delta - x^2 / R*)   (they sum to Hertz's force)
//   tangential force             df_t = 4 G* dx du_t,   |f_t| <= mu f_z   (Coulomb, spring by spring)
// A spring that enters the contact starts unloaded; one that leaves releases its force; the
// springs at the edge slip as their normal force vanishes. For constant N and in-line loading this
// is Mindlin's curve (k_t = 8 G* a (1 - T/(mu N))^(1/3)) with the Masing branches of Mindlin &
// Deresiewicz; under a rising and falling N it is the microslip solution of Maw, Barber & Fawcett
// (Wear 38, 1976) for oblique impacts, which the compact laws only approximate (docs/theory.md,
// "Impacts"). Each spring's force is a vector in the tangent plane, carried with the contact like
// every stored spring, so the directions may turn.
// The springs are `springs` equal intervals of [0, X) on the half line (each stands for +-x);
// when the contact outgrows X the interval doubles and neighbours merge (forces add), so at the
// largest contact 16 to 32 springs carry it. The normal forces are those of the springs, scaled
// to the law's normal force (so the dashpot and the Coulomb bound act as in the other Hertz laws).
// Energy: the springs store sum |f_t|^2 / (2 k_spring), exactly; the rest of the tangential work
// is friction (tangential_dissipation). Its history (32 springs) is 25 times hertz-mindlin's: a
// law for impacts and small assemblies, not for large packings.
#include <array>

#include "granite/contact/damping.hpp"
#include "granite/contact/hertz_family.hpp"
#include "granite/contact/kinematics.hpp"
#include "granite/contact/normal_force.hpp"
#include "granite/contact/pair.hpp"

namespace granite::contact {

class MindlinMdrLaw {
 public:
  static constexpr const char* name = "mindlin-mdr";
  static constexpr int springs = 32;

  struct Parameters {
    double restitution = 1.0;  // e in [0, 1]; 1 is no damping
    FrictionBound friction_bound = FrictionBound::total;
  };
  struct History {
    std::array<Vec3, springs> force{};  // N, spring sense (the force on i is minus their sum)
    double spacing = 0.0;               // m, between springs (0 before contact)
    double stiffness = 0.0;             // N/m, tangential stiffness of one spring, 2 x 4 G* spacing
  };
  struct Energy {
    double normal = 0.0, tangential = 0.0;  // J
  };

  static constexpr auto parameter_schema() {
    return std::tuple{restitution_parameter<Parameters>(), friction_bound_parameter<Parameters>()};
  }
  static constexpr auto history_schema() {
    return std::tuple{history_field("force", &History::force, HistoryTransform::tangent_vectors,
                                    "N, each spring's tangential force"),
                      history_field("spacing", &History::spacing, HistoryTransform::scalar, "m, between springs"),
                      history_field("stiffness", &History::stiffness, HistoryTransform::scalar, "N/m, one spring's stiffness")};
  }
  static double critical_time_step(const Parameters&, double radius, double mass, const Material& m) {
    return rayleigh_time_step(radius, mass, m);
  }

  explicit MindlinMdrLaw(const Parameters& p) : p_(p), damping_(hertz_damping_coefficient(p.restitution)) {}
  const Parameters& parameters() const { return p_; }

  ContactResult evaluate(const ContactKinematics& k, const PairProperties& pair, History& h) const;

  double stored_tangential_energy(const History& h) const {
    if (h.stiffness <= 0.0) return 0.0;
    double s = 0.0;
    for (const Vec3& f : h.force) s += dot(f, f);
    return s / (2.0 * h.stiffness);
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
