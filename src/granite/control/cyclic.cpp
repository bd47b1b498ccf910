#include "granite/control/cyclic.hpp"

#include <algorithm>
#include <numbers>

namespace granite::control {

namespace {
// sigma : d eps over a straight segment (trapezoidal), the shear components counted twice, J/m3.
double segment_work(const Components& e0, const Components& s0, const Components& e1, const Components& s1) {
  double w = 0.0;
  for (int c = 0; c < 6; ++c) w += (c < 3 ? 0.5 : 1.0) * (s0[c] + s1[c]) * (e1[c] - e0[c]);
  return w;
}
}  // namespace

void LoopSums::add(double strain, double stress, const Components& strain_tensor, const Components& stress_tensor) {
  if (points == 0) {
    first_strain = strain_max = strain_min = strain;
    first_stress = stress_max = stress_min = stress;
    first_strain_tensor = strain_tensor, first_stress_tensor = stress_tensor;
  } else {
    area += 0.5 * (stress + last_stress) * (strain - last_strain);
    work += segment_work(last_strain_tensor, last_stress_tensor, strain_tensor, stress_tensor);
    strain_max = std::max(strain_max, strain), strain_min = std::min(strain_min, strain);
    stress_max = std::max(stress_max, stress), stress_min = std::min(stress_min, stress);
  }
  last_strain = strain, last_stress = stress;
  last_strain_tensor = strain_tensor, last_stress_tensor = stress_tensor;
  ++points;
}

CycleResult LoopSums::close(std::int64_t cycle, double mean_stress) const {
  CycleResult r;
  r.cycle = cycle;
  r.strain_max = strain_max, r.strain_min = strain_min, r.stress_max = stress_max, r.stress_min = stress_min;
  const double span = strain_max - strain_min;
  r.modulus = span > 0.0 ? (stress_max - stress_min) / span : 0.0;
  // A dissipating loop runs clockwise in (e, s), its loading branch (de > 0) above its unloading one.
  // Closed by the chord from the last point back to the first: the few 1e-5 Pa by which an elastic
  // loop misses its start are otherwise p times the volume change they carry, as large as a weak
  // loop's whole area.
  r.loop_energy = work + segment_work(last_strain_tensor, last_stress_tensor, first_strain_tensor, first_stress_tensor);
  r.loop_area = area;
  r.elastic_energy = 0.5 * r.modulus * r.strain_amplitude() * r.strain_amplitude();
  r.damping_ratio = r.elastic_energy > 0.0 ? r.loop_energy / (4.0 * std::numbers::pi * r.elastic_energy) : 0.0;
  r.strain_gap = last_strain - first_strain, r.stress_gap = last_stress - first_stress;
  r.mean_stress = mean_stress;
  r.steps = points - 1;
  return r;
}

}  // namespace granite::control
