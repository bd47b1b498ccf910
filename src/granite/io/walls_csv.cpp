#include "granite/io/walls_csv.hpp"

#include <fmt/format.h>

#include <cmath>

namespace granite::io {

std::string WallsCsv::header() { return "stage,step,time,wall,x,y,z,force_x,force_y,force_z,stress"; }

void WallsCsv::write(const std::string& stage, const measure::Measurement& m) {
  std::string rows;
  for (std::size_t k = 0; k < m.walls.size() && k < names_.size(); ++k) {
    const measure::Measurement::WallReading& w = m.walls[k];
    rows += fmt::format("{},{},{:.10g},{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},", stage, m.step, m.time, names_[k],
                        w.point.x, w.point.y, w.point.z, w.force.x, w.force.y, w.force.z);
    rows += std::isfinite(w.stress) ? fmt::format("{:.10g}\n", w.stress) : std::string("\n");
  }
  file_.write(rows);
}

}  // namespace granite::io
