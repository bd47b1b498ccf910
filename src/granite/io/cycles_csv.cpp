#include "granite/io/cycles_csv.hpp"

#include <fmt/format.h>

#include "granite/io/files.hpp"

namespace granite::io {

nlohmann::json cycle_json(const control::CycleResult& c) {
  return {{"cycle", c.cycle},
          {"strain_amplitude", c.strain_amplitude()},
          {"modulus", c.modulus},
          {"damping_ratio", c.damping_ratio},
          {"loop_energy", c.loop_energy},
          {"loop_area", c.loop_area},
          {"elastic_energy", c.elastic_energy},
          {"strain_max", c.strain_max},
          {"strain_min", c.strain_min},
          {"stress_max", c.stress_max},
          {"stress_min", c.stress_min},
          {"strain_gap", c.strain_gap},
          {"stress_gap", c.stress_gap},
          {"mean_stress", c.mean_stress},
          {"steps", c.steps}};
}

std::string cycle_csv_header() {
  return "cycle,strain_amplitude,modulus_Pa,damping_ratio,loop_energy_J_m3,loop_area_J_m3,elastic_energy_J_m3,strain_max,strain_"
         "min,"
         "stress_max_Pa,stress_min_Pa,strain_gap,stress_gap_Pa,mean_stress_Pa,steps";
}

std::string cycle_csv_values(const control::CycleResult& c) {
  return fmt::format(
      "{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.6g},{:.6g},{:.10g},{}", c.cycle,
      c.strain_amplitude(), c.modulus, c.damping_ratio, c.loop_energy, c.loop_area, c.elastic_energy, c.strain_max, c.strain_min,
      c.stress_max, c.stress_min, c.strain_gap, c.stress_gap, c.mean_stress, c.steps);
}

void write_cycles_csv(const std::filesystem::path& file, const std::vector<engine::StageReport>& stages) {
  std::string text = "stage," + cycle_csv_header() + "\n";
  bool any = false;
  for (const engine::StageReport& s : stages)
    for (const control::CycleResult& c : s.cycles) text += s.name + "," + cycle_csv_values(c) + "\n", any = true;
  if (any) write_file_atomically(file, text, "write the cycles table");
}

}  // namespace granite::io
