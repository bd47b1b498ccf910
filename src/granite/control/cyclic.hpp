#pragma once
// Strain-controlled cyclic loading of the periodic cell, and the measurement of its loops.
//
// The test: one strain component, the driven strain e (a normal strain eps, compression
// positive, or the engineering shear strain gamma = 2 eps_ij), goes from its value at the stage's
// start e_0 to e_0 + A at a constant rate, then cycles between e_0 - A and e_0 + A: cycle k runs
// from the k-th arrival at e_0 + A down to e_0 - A and back (a triangular wave of period 4 A /
// rate). Meanwhile the other components follow the stage's mixed control: for a normal driven
// strain the two other normal stresses are held (constant lateral stress: the cyclic triaxial
// test of ASTM D3999 and JGS 0542), or they are servoed together so that p stays constant; for a
// shear strain the normal stresses are held (cyclic simple shear); the other shear stresses are
// held at zero.
//
// Each cycle's loop in the (e, s) plane, s the driving stress (q = sigma_dd - (sigma_a + sigma_b)/2
// for a normal component d, the two others a and b; tau = sigma_ij for a shear one), gives
//   equivalent modulus   M_eq = (s_max - s_min) / (e_max - e_min)   (E_eq; G_eq for shear)
//   loop energy          Delta W = closed integral of sigma : d eps (J/m3, trapezoidal at every step,
//                        closed by the chord from the loop's last point to its first)
//   elastic energy       W = M_eq e_a^2 / 2,  e_a = (e_max - e_min) / 2
//   damping ratio        h = Delta W / (4 pi W)
// Delta W is the work done on the sample over the cycle, all components counted. With the other
// stresses held exactly and a loop closed in volume it is the area of the (e, s) loop, the closed
// integral of s de, which is also reported (loop_area). The servo holds those stresses only to
// within its lag, and the lag's work, the closed integral of (sigma - held) d eps, puts a spurious
// area into the (e, s) loop that scales with relaxation_steps over the steps per cycle (a linear
// elastic array shows h = -7e-5 at 5,200 steps per cycle); the work on the sample has no such
// term, and for an elastic array it closes to round-off.
// (Kramer, Geotechnical Earthquake Engineering, 1996, section 6.4; Masing 1926 for the loops of
// a hysteretic material; Hardin & Drnevich, J. Soil Mech. Found. Div. 98, 1972, for the
// modulus-degradation and damping curves these points draw).
#include <array>
#include <cstdint>
#include <vector>

namespace granite::control {

struct CyclicLoading {
  int component = 0;                  // 0..5 = xx yy zz xy yz xz
  double amplitude = 0.0;             // A: eps (normal) or gamma = 2 eps_ij (shear)
  std::int64_t cycles = 0;            // full cycles after the first loading to e_0 + A
  double strain_rate = 0.0;           // of e, 1/s (> 0)
  bool constant_mean = false;         // normal component: the other two normal stresses keep p, not their own values
  std::int64_t rows_per_cycle = 200;  // history rows per cycle at least (the stage's output interval is cut to fit)
  // The stress-controlled components whose target is their stress at the stage's first step (the
  // case gave them no stress of their own).
  std::array<bool, 6> hold_start{};

  bool shear() const { return component >= 3; }
  // The engineering strain e of the tensor strain component (the cell's I - sym F).
  double from_tensor(double strain_component) const { return shear() ? 2.0 * strain_component : strain_component; }
  double period() const { return 4.0 * amplitude / strain_rate; }  // s
};

// One cycle's loop (the formulas above). Strains as e, stresses in Pa.
struct CycleResult {
  std::int64_t cycle = 0;  // 1, 2, ...
  double strain_max = 0.0, strain_min = 0.0, stress_max = 0.0, stress_min = 0.0;
  double modulus = 0.0;         // M_eq, Pa
  double loop_energy = 0.0;     // Delta W, the work on the sample, J/m3
  double loop_area = 0.0;       // the closed integral of s de, J/m3
  double elastic_energy = 0.0;  // W, J/m3
  double damping_ratio = 0.0;   // h
  // Where the loop ends against where it began (e, s): how far it is from closed.
  double strain_gap = 0.0, stress_gap = 0.0;
  double mean_stress = 0.0;  // p at the cycle's end, Pa
  std::int64_t steps = 0;    // time steps the cycle took
  double strain_amplitude() const { return 0.5 * (strain_max - strain_min); }
};

// The six components xx yy zz xy yz xz of a symmetric tensor.
using Components = std::array<double, 6>;

// The loop being traced: points (e, s) in order, one per force evaluation, with the whole strain
// and stress tensors there.
struct LoopSums {
  std::int64_t points = 0;
  double first_strain = 0.0, first_stress = 0.0, last_strain = 0.0, last_stress = 0.0;
  double strain_max = 0.0, strain_min = 0.0, stress_max = 0.0, stress_min = 0.0;
  double area = 0.0;  // integral of s de so far, J/m3
  double work = 0.0;  // integral of sigma : d eps so far, J/m3
  Components first_strain_tensor{}, first_stress_tensor{}, last_strain_tensor{}, last_stress_tensor{};

  void add(double strain, double stress, const Components& strain_tensor, const Components& stress_tensor);
  // The loop from the first point to the last, as a cycle.
  CycleResult close(std::int64_t cycle, double mean_stress) const;
};

// Where a cyclic stage stands between two steps: all a checkpoint needs to go on exactly.
struct CyclicProgress {
  std::int64_t leg = 0;          // 0: first loading to e_0 + A; odd: towards e_0 - A; even: back to e_0 + A
  bool at_turn = false;          // the last step landed on the leg's end: the next force evaluation is the turning point
  bool started = false;          // the first step has set the held stresses
  bool finished = false;         // the last cycle is closed
  double origin = 0.0;           // e_0
  double strain = 0.0;           // e where the next force evaluation happens
  Components strain_tensor{};    // and the whole strain tensor there
  std::array<double, 6> held{};  // the stresses held, Pa (from the stage's first step where the case gives none)
  double mean_stress = 0.0;      // p at the stage's first step, Pa (held at constant p when the case gives none)
  LoopSums loop;
  std::vector<CycleResult> cycles;

  // e_0 + A on the even legs, e_0 - A on the odd ones.
  double leg_end(const CyclicLoading& c) const { return origin + (leg % 2 == 0 ? c.amplitude : -c.amplitude); }
  double direction() const { return leg % 2 == 0 ? 1.0 : -1.0; }
};

}  // namespace granite::control
