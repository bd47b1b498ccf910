#pragma once
// mindlin: Hertz normal force with the tangential stiffness of eq (5) alone, as the paper's
// section 3 uses it:
//   k_t = 8 G* a (1 - |T| / (mu N))^(1/3)          (Mindlin 1949; eq (5), 4 G a / (2 - nu) = 8 G* a)
// The stiffness follows the current |T| / (mu N) whatever the direction of loading, so the
// curve is retraced on unloading: exact for monotonic loading at constant normal force only
// (for unloading and reloading use mindlin-deresiewicz). The 1-D curve is integrated exactly
// (masing.hpp) and driven in 3-D as projected_tangential.hpp describes.
#include "granite/contact/hertz_family.hpp"
#include "granite/contact/masing.hpp"
#include "granite/contact/projected_tangential.hpp"

namespace granite::contact {

class MindlinLaw {
 public:
  static constexpr const char* name = "mindlin";

  struct Parameters {
    double restitution = 1.0;  // e in [0, 1]; 1 is no damping
    FrictionBound friction_bound = FrictionBound::total;
  };
  using History = ProjectedSpring;
  struct Energy {
    double normal = 0.0, tangential = 0.0;  // J
  };

  static constexpr auto parameter_schema() {
    return std::tuple{restitution_parameter<Parameters>(), friction_bound_parameter<Parameters>()};
  }
  static constexpr auto history_schema() {
    return projected_spring_schema();
  }
  static double critical_time_step(const Parameters&, double radius, double mass, const Material& m) {
    return rayleigh_time_step(radius, mass, m);
  }

  explicit MindlinLaw(const Parameters& p) : p_(p), damping_(hertz_damping_coefficient(p.restitution)) {}
  const Parameters& parameters() const { return p_; }

  ContactResult evaluate(const ContactKinematics& k, const PairProperties& pair, History& h) const {
    NoMemory memory;
    return projected_mindlin_step(k, pair, damping_, p_.friction_bound, h, memory);
  }
  double stored_tangential_energy(const History& h) const { return h.stored_energy(); }
  Energy elastic_energy(double overlap, const PairProperties& pair, const History& h) const {
    if (overlap <= 0.0) return {};
    return {hertz::normal_energy(pair.young, pair.radius, overlap), h.stored_energy()};
  }

 private:
  struct NoMemory {
    void scale(double) {}
    double advance(double& xi, double dz) { return masing::advance_virgin_without_memory(xi, dz); }
    void forget_if(bool) {}
  };
  Parameters p_;
  double damping_;
};

}  // namespace granite::contact
