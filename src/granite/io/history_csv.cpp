#include "granite/io/history_csv.hpp"

#include <fmt/format.h>

#include <array>

namespace granite::io {

namespace {
using M = measure::Measurement;
constexpr int row[6] = {0, 1, 2, 0, 1, 0}, column[6] = {0, 1, 2, 1, 2, 2};

// A tensor's six components as columns prefix_xx ... prefix_xz.
#define GRANITE_TENSOR_COLUMNS(prefix, member)                                          \
  HistoryColumn{prefix "_xx", 10, [](const M& m) { return m.member(row[0], column[0]); }}, \
      HistoryColumn{prefix "_yy", 10, [](const M& m) { return m.member(row[1], column[1]); }}, \
      HistoryColumn{prefix "_zz", 10, [](const M& m) { return m.member(row[2], column[2]); }}, \
      HistoryColumn{prefix "_xy", 10, [](const M& m) { return m.member(row[3], column[3]); }}, \
      HistoryColumn{prefix "_yz", 10, [](const M& m) { return m.member(row[4], column[4]); }}, \
      HistoryColumn{prefix "_xz", 10, [](const M& m) { return m.member(row[5], column[5]); }}

const auto columns = std::to_array<HistoryColumn>({
    {"step", 0, [](const M& m) { return static_cast<double>(m.step); }},
    {"time", 10, [](const M& m) { return m.time; }},
    GRANITE_TENSOR_COLUMNS("strain", strain),
    GRANITE_TENSOR_COLUMNS("stress", stress),
    {"sigma_1", 10, [](const M& m) { return m.principal[0]; }},
    {"sigma_2", 10, [](const M& m) { return m.principal[1]; }},
    {"sigma_3", 10, [](const M& m) { return m.principal[2]; }},
    {"p", 10, [](const M& m) { return m.p; }},
    {"q", 10, [](const M& m) { return m.q; }},
    {"lode", 10, [](const M& m) { return m.lode; }},
    {"volumetric_strain", 10, [](const M& m) { return m.volumetric_strain; }},
    {"coordination", 10, [](const M& m) { return m.coordination; }},
    {"sliding_fraction", 10, [](const M& m) { return m.sliding_fraction; }},
    {"kinetic_energy", 10, [](const M& m) { return m.energy.kinetic(); }},
    {"elastic_energy", 10, [](const M& m) { return m.energy.elastic(); }},
    {"dissipated_friction", 10, [](const M& m) { return m.energy.friction; }},
    {"dissipated_damping", 10, [](const M& m) { return m.energy.dissipated_damping(); }},
    {"energy_error", 6, [](const M& m) { return m.energy.balance_error; }},
    GRANITE_TENSOR_COLUMNS("log_strain", log_strain),
    GRANITE_TENSOR_COLUMNS("kinetic_stress", kinetic_stress),
    GRANITE_TENSOR_COLUMNS("fabric", fabric),
    {"mechanical_coordination", 10, [](const M& m) { return m.mechanical_coordination; }},
    {"contacts", 0, [](const M& m) { return static_cast<double>(m.contacts); }},
    {"wall_contacts", 0, [](const M& m) { return static_cast<double>(m.wall_contacts); }},
    {"mean_normal_force", 10, [](const M& m) { return m.mean_normal_force; }},
    {"unbalanced_force", 6, [](const M& m) { return m.unbalanced_force; }},
    {"kinetic_rotational", 10, [](const M& m) { return m.energy.kinetic_rotational; }},
    {"elastic_normal", 10, [](const M& m) { return m.energy.elastic_normal; }},
    {"elastic_tangential", 10, [](const M& m) { return m.energy.elastic_tangential; }},
    {"boundary_work", 10, [](const M& m) { return m.energy.boundary_work; }},
    {"body_work", 10, [](const M& m) { return m.energy.body_work; }},
    {"volume", 10, [](const M& m) { return m.volume; }},
    {"fluctuation", 6, [](const M& m) { return m.fluctuation; }},
    {"max_spin", 6, [](const M& m) { return m.max_spin; }},
    {"elastic_rolling", 10, [](const M& m) { return m.energy.elastic_rolling; }},
});
#undef GRANITE_TENSOR_COLUMNS
}  // namespace

std::span<const HistoryColumn> history_columns() { return columns; }

std::string HistoryCsv::header() {
  std::string h = "stage";
  for (const HistoryColumn& c : columns) h += fmt::format(",{}", c.name);
  return h;
}

void HistoryCsv::write(const std::string& stage, const measure::Measurement& m) {
  std::string r = stage;
  for (const HistoryColumn& c : columns) {
    const double v = c.value(m);
    if (c.digits == 0)
      r += fmt::format(",{}", static_cast<std::int64_t>(v));
    else
      r += fmt::format(",{:.{}g}", v, c.digits);
  }
  r += '\n';
  file_.write(r);
}

}  // namespace granite::io
