#pragma once
// linear: constant normal and tangential springs with a Coulomb slider (Cundall & Strack,
// Geotechnique 29, 1979).
//   F_n = k_n delta + c_n d(delta)/dt  (clamped at zero),  c_n = 2 zeta sqrt(m* k_n)
//   dS  = k_t du_t,  |S| <= mu F_n,el   (S the tangential spring, u_t the tangential displacement)
// With constant k_t the incremental and total-displacement forms agree, so there is one form.
#include <cmath>
#include <stdexcept>

#include "granite/contact/kinematics.hpp"
#include "granite/contact/pair.hpp"

namespace granite::contact {

class LinearLaw {
 public:
  static constexpr const char* name = "linear";

  struct Parameters {
    double normal_stiffness = 0.0;      // k_n, N/m
    double tangential_stiffness = 0.0;  // k_t, N/m
    double damping_ratio = 0.0;         // zeta, fraction of critical normal damping, in [0, 1)
  };
  struct History {
    Vec3 spring;  // N, tangential spring force (force on i is -spring)
  };
  struct Energy {
    double normal = 0.0, tangential = 0.0;  // J
  };

  explicit LinearLaw(const Parameters& p) : p_(p) {
    if (!(p.normal_stiffness > 0.0)) throw std::invalid_argument("linear law: normal stiffness must be > 0");
    if (!(p.tangential_stiffness >= 0.0)) throw std::invalid_argument("linear law: tangential stiffness must be >= 0");
    if (!(p.damping_ratio >= 0.0 && p.damping_ratio < 1.0)) throw std::invalid_argument("linear law: damping ratio must lie in [0, 1)");
  }
  const Parameters& parameters() const { return p_; }

  ContactResult evaluate(const ContactKinematics& k, const PairProperties& pair, History& h) const {
    const double length2 = dot(h.spring, h.spring);
    h.spring = rotate_about(h.spring, k.normal, k.twist);
    return evaluate_turned(k, pair, h, length2);
  }

  // The law once the stored spring has been turned with the pair's twist (`length2`: its squared
  // length before the turn); branch-free for the engine's vectorised contact pass (hertz_mindlin.hpp).
  [[gnu::always_inline]] ContactResult evaluate_turned(const ContactKinematics& k, const PairProperties& pair, History& h, double length2) const {
    const bool touching = k.overlap > 0.0;
    ContactResult r;
    const double rate = k.normal_speed();
    r.normal_elastic = p_.normal_stiffness * k.overlap;
    const double dashpot = 2.0 * p_.damping_ratio * std::sqrt(pair.mass * p_.normal_stiffness);
    r.normal_force = std::max(0.0, r.normal_elastic + dashpot * rate);
    r.damping_work = (r.normal_force - r.normal_elastic) * rate * k.dt;

    Vec3 spring = restore_in_tangent_plane(h.spring, k.normal, length2) + k.tangential_displacement() * p_.tangential_stiffness;
    clamp_to_coulomb(spring, pair.friction * r.normal_elastic, p_.tangential_stiffness, r.sliding, r.friction_work);
    h.spring = touching ? spring : Vec3{};
    if (!touching) return {};
    r.tangential_force = -spring;
    r.normal_stiffness = p_.normal_stiffness;
    r.tangential_stiffness = p_.tangential_stiffness;
    return r;
  }

  Energy elastic_energy(double overlap, const PairProperties&, const History& h) const {
    if (overlap <= 0.0) return {};
    const double t = p_.tangential_stiffness > 0.0 ? dot(h.spring, h.spring) / (2.0 * p_.tangential_stiffness) : 0.0;
    return {0.5 * p_.normal_stiffness * overlap * overlap, t};
  }

 private:
  Parameters p_;
};

}  // namespace granite::contact
