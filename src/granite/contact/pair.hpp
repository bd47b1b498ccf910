#pragma once
// Reduced quantities of a contact between body i (a sphere) and body j (a sphere or a wall).
// One function serves every contact type, so sphere-sphere and sphere-wall share the laws:
//   1/R* = 1/R_i + 1/R_j           (a plane wall has 1/R_j = 0)
//   1/m* = 1/m_i + 1/m_j           (a wall, driven kinematically, has 1/m_j = 0)
//   1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j
//   1/G* = 2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j    (Mindlin's combination)
// A rigid body contributes no compliance term. mu of the pair is the smaller of the two
// coefficients (a contact slides on its weaker surface, as in Yade's FrictMat).
#include "granite/contact/material.hpp"

namespace granite::contact {

struct Body {
  double inverse_radius = 0.0;  // 1/m; 0 for a plane wall
  double inverse_mass = 0.0;    // 1/kg; 0 for a wall
  const Material* material = nullptr;
  bool rigid = false;           // a rigid wall: no elastic compliance

  static Body sphere(double radius, double mass, const Material& m) { return {1.0 / radius, 1.0 / mass, &m, false}; }
  static Body wall(const Material& m, bool rigid) { return {0.0, 0.0, &m, rigid}; }
};

struct PairProperties {
  double radius = 0.0;    // R*, m
  double mass = 0.0;      // m*, kg
  double young = 0.0;     // E*, Pa
  double shear = 0.0;     // G*, Pa
  double friction = 0.0;  // mu
};

// The material part of the reduced quantities (E*, G*, mu), which the engine tabulates once per
// pair of materials; the geometric part (R*, m*) comes from the two bodies at each contact.
struct ElasticPair {
  double young = 0.0, shear = 0.0, friction = 0.0;
};
ElasticPair combine(const Body& i, const Body& j);

inline PairProperties reduce(const ElasticPair& e, double inverse_radius_sum, double inverse_mass_sum) {
  return {1.0 / inverse_radius_sum, 1.0 / inverse_mass_sum, e.young, e.shear, e.friction};
}
// The same for two spheres, in the hot loop's form: R* = R_i R_j / (R_i + R_j) and
// m* = m_i m_j / (m_i + m_j) through one division (the vectorised contact pass is bound by its
// divisions and square roots).
inline PairProperties reduce_spheres(const ElasticPair& e, double r_i, double r_j, double m_i, double m_j) {
  const double radii = r_i + r_j, masses = m_i + m_j;
  const double inverse = 1.0 / (radii * masses);
  return {r_i * r_j * masses * inverse, m_i * m_j * radii * inverse, e.young, e.shear, e.friction};
}

PairProperties reduce(const Body& i, const Body& j);

}  // namespace granite::contact
