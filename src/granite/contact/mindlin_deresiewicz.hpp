#pragma once
// mindlin-deresiewicz: Hertz normal force with Mindlin's tangential law and the unloading and
// reloading branches of Mindlin & Deresiewicz (J. Appl. Mech. 20, 1953; Johnson, Contact
// Mechanics, section 7.3):
//   virgin loading  k_t = k_t0 (1 - T / (mu N))^(1/3)
//   unloading       k_t = k_t0 (1 - (T* - T) / (2 mu N))^(1/3)     from the turning point T*
//   reloading       k_t = k_t0 (1 - (T - T**) / (2 mu N))^(1/3)    from the turning point T**
//   k_t0 = 8 G* a,  |T| <= mu N
// Turning-point memory follows Masing's rules: each reversal pushes a turning point; a branch
// that comes back to the turning point where the previous branch began closes that loop and the
// older branch goes on (a first unloading branch from T* rejoins the virgin curve at -T*).
// Up to `max_turning_points` are kept; past that the oldest pair is dropped, which can only
// shorten a memory nobody can resolve at that depth. Full sliding erases the memory.
// Varying normal force and a turning direction in 3-D: projected_tangential.hpp.
#include <array>
#include <cstdint>

#include "granite/contact/hertz_family.hpp"
#include "granite/contact/masing.hpp"
#include "granite/contact/projected_tangential.hpp"

namespace granite::contact {

struct TurningPoints {
  static constexpr int max_turning_points = 8;
  std::array<double, max_turning_points> xi{};          // turning points, T / (mu N)
  std::array<std::int8_t, max_turning_points> direction{};  // of the branch that starts there
  std::int8_t count = 0;

  void scale(double factor) {
    for (int i = 0; i < count; ++i) xi[i] *= factor;
  }
  void forget() { count = 0; }
  double advance(double& now, double dz);

 private:
  void push(double at, double d);
};

class MindlinDeresiewiczLaw {
 public:
  static constexpr const char* name = "mindlin-deresiewicz";

  struct Parameters {
    double restitution = 1.0;  // e in [0, 1]; 1 is no damping
    FrictionBound friction_bound = FrictionBound::total;
  };
  struct History : ProjectedSpring {
    TurningPoints memory;
  };
  struct Energy {
    double normal = 0.0, tangential = 0.0;  // J
  };

  static constexpr auto parameter_schema() {
    return std::tuple{restitution_parameter<Parameters>(), friction_bound_parameter<Parameters>()};
  }
  static constexpr auto history_schema() {
    return std::tuple_cat(projected_spring_schema(),
                          std::tuple{history_field("memory", &History::memory, HistoryTransform::turning_points,
                                                   "the turning points of the 1-D curve, T / (mu N), and their branches")});
  }
  static double critical_time_step(const Parameters&, double radius, double mass, const Material& m) {
    return rayleigh_time_step(radius, mass, m);
  }

  explicit MindlinDeresiewiczLaw(const Parameters& p) : p_(p), damping_(hertz_damping_coefficient(p.restitution)) {}
  const Parameters& parameters() const { return p_; }

  ContactResult evaluate(const ContactKinematics& k, const PairProperties& pair, History& h) const {
    return projected_mindlin_step(k, pair, damping_, p_.friction_bound, h, h.memory);
  }
  double stored_tangential_energy(const History& h) const { return h.stored_energy(); }
  Energy elastic_energy(double overlap, const PairProperties& pair, const History& h) const {
    if (overlap <= 0.0) return {};
    return {hertz::normal_energy(pair.young, pair.radius, overlap), h.stored_energy()};
  }

 private:
  Parameters p_;
  double damping_;
};

}  // namespace granite::contact
