#pragma once
// Stress-path control of the periodic cell: each of the six components (xx yy zz xy yz xz) of
// the cell's stretching either follows a prescribed strain rate or is servo-controlled to a
// stress, through the velocity gradient L (symmetric: the cell does not spin). Two common paths
// are built in, both holding the shear stresses at zero so that x, y, z stay the principal axes
// (an irregular packing would otherwise build up shear stresses and turn them):
//   isotropic   sigma_xx = sigma_yy = sigma_zz = p;
//   lode_shear  the x axis is compressed at a given rate; y and z are servoed so that the mean
//               stress p and the Lode parameter mu_sigma stay fixed. With s1 = sigma_xx,
//               s2 = (2 mu s1 + 3 p (1 - mu)) / (3 - mu) (on y) and s3 = 3 p - s1 - s2 (on z)
//               (docs/theory.md; the paper's section 3 with mu_sigma = -0.5).
//   constant_mean  the normal component `driven` follows a strain rate; the other two are servoed
//               together to (3 p - sigma_driven) / 2, so p stays fixed and they stay equal (the
//               cyclic triaxial test at constant p, cyclic.hpp).
// The servo closes a stress gap Delta sigma in about `relaxation_steps` steps: it sets the
// strain rate Delta sigma / (M tau), with M the cell's current modulus for that component
// estimated from the contacts' tangent stiffnesses (ContactSums::stiffness) and
// tau = relaxation_steps dt, capped at max_strain_rate; without contacts (a gas, M = 0) a stress
// still to be reached by compression is approached at max_strain_rate. Strain rates are
// compression positive.
#include <array>
#include <optional>

#include "granite/core/mat3.hpp"

namespace granite::control {

struct ComponentTarget {
  enum Kind { strain_rate, stress } kind = strain_rate;
  double value = 0.0;  // 1/s (compression positive) or Pa (compression positive)
};

struct StressPath {
  enum class Kind { mixed, isotropic, lode_shear, constant_mean } kind = Kind::mixed;
  // mixed: by default the normal components keep their length (strain rate 0) and the shear
  // components are held at zero stress, so that x, y, z stay the principal axes as on the named
  // paths (a shear strain rate of 0 instead lets an irregular packing build up shear stress and
  // drifts a true triaxial's Lode parameter).
  std::array<ComponentTarget, 6> components{{{ComponentTarget::strain_rate, 0.0},
                                             {ComponentTarget::strain_rate, 0.0},
                                             {ComponentTarget::strain_rate, 0.0},
                                             {ComponentTarget::stress, 0.0},
                                             {ComponentTarget::stress, 0.0},
                                             {ComponentTarget::stress, 0.0}}};
  double mean_stress = 0.0;       // Pa: isotropic, lode_shear
  double lode = 0.0;              // lode_shear, in [-1, 1]
  double axial_strain_rate = 0.0; // lode_shear: compression rate of x; constant_mean: of `driven`, 1/s
  int driven = 0;                 // constant_mean: the driven normal component, 0..2
  double max_strain_rate = 0.0;   // cap on servo-driven rates, 1/s; 0 = none
  double relaxation_steps = 100.0;
  double stress_tolerance = 1e-4; // |sigma - target| / p_ref that counts as on target
};

// Indices of component c = 0..5 in a 3x3 tensor.
inline constexpr int component_row[6] = {0, 1, 2, 0, 1, 0};
inline constexpr int component_column[6] = {0, 1, 2, 1, 2, 2};

class CellServo {
 public:
  explicit CellServo(const StressPath& path);
  const StressPath& path() const { return path_; }

  // The controls for the current state: what each component follows.
  std::array<ComponentTarget, 6> targets(const Mat3& stress) const;
  // The velocity gradient for the next step, from the contact stress (Pa) and the stiffness
  // sums over the volume (Pa), with time step dt.
  Mat3 velocity_gradient(const Mat3& stress, const Mat3& modulus, double dt) const;
  // Largest |sigma_c - target_c| over the stress-controlled components, divided by the reference
  // stress (the path's mean stress, or the largest target).
  double stress_error(const Mat3& stress) const;

 private:
  StressPath path_;
};

}  // namespace granite::control
