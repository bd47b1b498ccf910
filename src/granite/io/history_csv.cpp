#include "granite/io/history_csv.hpp"

#include <fmt/format.h>


namespace granite::io {

namespace {
constexpr int row[6] = {0, 1, 2, 0, 1, 0}, column[6] = {0, 1, 2, 1, 2, 2};
constexpr const char* suffix[6] = {"xx", "yy", "zz", "xy", "yz", "xz"};
}  // namespace

std::string HistoryCsv::header() {
  std::string h = "stage,step,time";
  for (const char* s : suffix) h += fmt::format(",strain_{}", s);
  for (const char* s : suffix) h += fmt::format(",stress_{}", s);
  h += ",sigma_1,sigma_2,sigma_3,p,q,lode,volumetric_strain,coordination,sliding_fraction,kinetic_energy,"
       "elastic_energy,dissipated_friction,dissipated_damping,energy_error";
  for (const char* s : suffix) h += fmt::format(",log_strain_{}", s);
  for (const char* s : suffix) h += fmt::format(",kinetic_stress_{}", s);
  for (const char* s : suffix) h += fmt::format(",fabric_{}", s);
  h += ",mechanical_coordination,contacts,wall_contacts,mean_normal_force,unbalanced_force,kinetic_rotational,"
       "elastic_normal,elastic_tangential,boundary_work,body_work,volume,fluctuation,max_spin,elastic_rolling";
  return h;
}

void HistoryCsv::write(const std::string& stage, const measure::Measurement& m) {
  std::string r = fmt::format("{},{},{:.10g}", stage, m.step, m.time);
  auto components = [&](const Mat3& t) {
    for (int c = 0; c < 6; ++c) r += fmt::format(",{:.10g}", t(row[c], column[c]));
  };
  components(m.strain);
  components(m.stress);
  const auto& e = m.energy;
  r += fmt::format(",{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.6g}",
                   m.principal[0], m.principal[1], m.principal[2], m.p, m.q, m.lode, m.volumetric_strain, m.coordination,
                   m.sliding_fraction, e.kinetic(), e.elastic(), e.friction, e.dissipated_damping(), e.balance_error);
  components(m.log_strain);
  components(m.kinetic_stress);
  components(m.fabric);
  r += fmt::format(",{:.10g},{},{},{:.10g},{:.6g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.6g},{:.6g},{:.10g}\n",
                   m.mechanical_coordination, m.contacts, m.wall_contacts, m.mean_normal_force, m.unbalanced_force,
                   e.kinetic_rotational, e.elastic_normal, e.elastic_tangential, e.boundary_work, e.body_work, m.volume,
                   m.fluctuation, m.max_spin, e.elastic_rolling);
  file_.write(r);
}

}  // namespace granite::io
