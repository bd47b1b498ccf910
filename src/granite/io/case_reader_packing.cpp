// The case reader's [packing]: an FCC lattice, a random packing, a gas, a saved state (case_reader.hpp).
#include "granite/io/case_reader.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "granite/core/memory.hpp"
#include "granite/engine/runner.hpp"
#include "granite/engine/start_state.hpp"
#include "granite/io/checkpoint.hpp"
#include "granite/packing/fcc.hpp"
#include "granite/packing/random.hpp"

namespace granite::io::case_reader {

void Reader::read_packing() {
  std::optional<Table> packing = root_.table("packing");
  if (!packing) return;
  packing_line_ = packing->line();
  const std::string kind = read_kind(*packing);
  if (kind == "fcc") {
    read_fcc(*packing);
  } else if (kind == "random") {
    read_random(*packing);
  } else if (kind == "gas") {
    read_gas(*packing);
  } else {
    read_saved_state(*packing);
  }
  packing->finish();
}

void Reader::read_saved_state(Table& t) {
  const std::optional<std::string> from = t.string("from");
  if (!from) t.fail_missing("from", "a run's output directory (its state.bin), or a state.bin, checkpoint.bin or fault.bin");
  std::filesystem::path file = cx_.folder() / *from;
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) file /= "state.bin";
  if (!std::filesystem::exists(file, ec))
    t.fail("from", fmt::format("{}: no such file (a run writes state.bin to its output directory when it ends; a "
                               "relative path is from the case file's folder)",
                               file.string()));
  const auto started = std::chrono::steady_clock::now();
  try {
    const std::string payload = read_checkpoint_of_any_case(file);
    BinaryReader in(payload);
    start_ = std::make_shared<engine::StartState>(engine::read_start_state(in));
  } catch (const CheckpointError& e) {
    t.fail("from", e.what());
  }
  reading_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  start_line_ = t.has("contacts") ? t.line("contacts") : t.line("from");
  s_.start = engine::StartSetup{start_, t.boolean("contacts").value_or(true), file};
  s_.particles = engine::particles_by_id(*start_);
  packing_fills_cell_ = start_->world.cell.has_value();
  if (packing_fills_cell_) s_.cell = engine::cell_of(*start_);
}

void Reader::check_start() const {
  if (!start_) return;
  std::uint32_t used = 0;
  for (const engine::ParticleSetup& p : s_.particles) used = std::max(used, p.material + 1);
  if (used > s_.materials.size())
    cx_.fail_key(start_line_, "packing.from",
                 fmt::format("the saved particles use {} materials (by their order in the saved case); this case has {}", used,
                             s_.materials.size()));
  if (!s_.start->contacts) return;
  const std::string law = s_.law.history_kind();
  if (start_->header.law != law)
    cx_.fail_key(start_line_, "packing.contacts",
                 fmt::format("the saved contacts follow the '{}' law and this case's law is '{}', so their histories do "
                             "not carry over: set packing.contacts = false to start every contact afresh",
                             start_->header.law, law));
  std::vector<std::string> walls;
  for (const engine::WallSetup& w : s_.walls) walls.push_back(w.name);
  if (walls != start_->header.walls)
    cx_.fail_key(start_line_, "packing.contacts",
                 fmt::format("the saved run's walls are [{}] and this case's are [{}], so the wall contacts do not carry "
                             "over: give the same walls in the same order, or set packing.contacts = false",
                             fmt::join(start_->header.walls, ", "), fmt::join(walls, ", ")));
}

void Reader::check_memory(Table& t, std::string_view key, std::int64_t spheres, std::string_view what) {
  const double needed = static_cast<double>(spheres) * static_cast<double>(peak_bytes_per_sphere);
  const double available = static_cast<double>(physical_memory_bytes());
  if (needed > available)
    t.fail(key, fmt::format("{} of {} spheres needs about {:.3g} GB ({} bytes a sphere), more than this machine's {:.3g} GB "
                            "of memory",
                            what, spheres, needed / 1e9, peak_bytes_per_sphere, available / 1e9));
}

void Reader::read_fcc(Table& t) {
  packing::FccLattice f;
  const Range& each = t.declared("cubes", KeyKind::integers).range;
  const toml::node* n = t.get("cubes");
  if (n == nullptr) t.fail_missing("cubes", fmt::format("an array of 3 integers {}, such as [2, 2, 2]", each.text));
  const auto* a = n->as_array();
  if (a == nullptr || a->size() != 3)
    t.fail("cubes", fmt::format("expected an array of 3 integers {}, got {}", each.text, describe(*n)));
  std::int64_t spheres = 4;
  for (std::size_t i = 0; i < 3; ++i) {
    const toml::node& e = *a->get(i);
    const auto* v = e.as_integer();
    if (v == nullptr || !each.contains(static_cast<double>(v->get())))
      cx_.fail_key(line_of(e), fmt::format("{}[{}]", t.key_path("cubes"), i),
                   fmt::format("expected an integer {}, got {}", each.text, describe(e)));
    if (v->get() > max_generated / spheres)
      t.fail("cubes", fmt::format("the lattice would hold more than {} spheres", max_generated));
    spheres *= v->get();
    f.cubes[i] = static_cast<int>(v->get());
  }
  check_memory(t, "cubes", spheres, "the lattice");
  f.radius = t.required_number("radius");
  f.overlap = t.number_or("overlap", 0.0);
  if (!(f.overlap < f.radius))
    t.fail("overlap", fmt::format("expected a length in [0, radius) = [0, {}) m, got {}", format_double(f.radius),
                                  describe(*t.get("overlap"))));
  f.material = material_of(t);
  fcc_ = f;
}

void Reader::read_random(Table& t) {
  packing::RandomPackingSpec r;
  read_drawn(t, r.count, r.sizes, r.seed);
  if (t.has("solid_fraction") && t.has("pressure"))
    t.fail(t.line("solid_fraction") >= t.line("pressure") ? "solid_fraction" : "pressure",
           "give solid_fraction or pressure, not both");
  if (const auto phi = t.number("solid_fraction")) {
    r.solid_fraction = *phi;
  } else if (const auto p = t.number("pressure")) {
    r.pressure = *p;
  } else {
    t.fail_missing("pressure", "give the target pressure or solid_fraction");
  }
  r.packing_friction = t.number_or("packing_friction", r.packing_friction);
  r.unbalanced_force = t.number_or("unbalanced_force", r.unbalanced_force);
  random_material_ = material_of(t);
  r.material = s_.materials[random_material_];
  random_ = r;
}

void Reader::read_drawn(Table& t, std::size_t& spheres, packing::SizeDistribution& d, std::uint64_t& seed) {
  const std::optional<std::int64_t> count = t.integer("count");
  if (!count) t.fail_missing("count", "the number of spheres, >= 2");
  if (*count > max_generated) t.fail("count", fmt::format("expected at most {} spheres, got {}", max_generated, *count));
  spheres = static_cast<std::size_t>(*count);
  check_memory(t, "count", *count, "the packing");

  const bool uniform = t.has("min_radius") || t.has("max_radius");
  const bool listed = t.has("radii") || t.has("fractions");
  if (uniform && listed) {
    // Reported at the first key of whichever form comes second.
    const auto first_of = [&t](std::string_view a, std::string_view b) {
      if (!t.has(a)) return b;
      if (!t.has(b)) return a;
      return t.line(a) <= t.line(b) ? a : b;
    };
    const std::string_view u = first_of("min_radius", "max_radius"), l = first_of("radii", "fractions");
    t.fail(t.line(l) >= t.line(u) ? l : u, "give min_radius and max_radius, or radii and fractions, not both");
  }
  if (listed) {
    const auto radii = t.list("radii");
    if (!radii) t.fail_missing("radii", "the listed radii go with their fractions");
    const auto fractions = t.list("fractions");
    if (!fractions) t.fail_missing("fractions", "one number fraction per listed radius, summing to 1");
    if (fractions->size() != radii->size())
      t.fail("fractions", fmt::format("expected {} fraction{}, one per radius, got {}", radii->size(),
                                      radii->size() == 1 ? "" : "s", fractions->size()));
    double sum = 0.0;
    for (double x : *fractions) sum += x;
    if (!(std::abs(sum - 1.0) <= fraction_sum_tolerance))
      t.fail("fractions", fmt::format("expected fractions summing to 1, got a sum of {}", format_double(sum)));
    d.radii = *radii;
    d.fractions = *fractions;
  } else {
    if (!uniform) t.fail_missing("min_radius", "give min_radius and max_radius, or radii and fractions");
    d.min_radius = t.required_number("min_radius");
    d.max_radius = t.required_number("max_radius");
    if (d.max_radius < d.min_radius)
      t.fail("max_radius", fmt::format("expected a length >= min_radius ({} m), got {}", format_double(d.min_radius),
                                       describe(*t.get("max_radius"))));
  }
  seed = static_cast<std::uint64_t>(t.integer("seed").value_or(static_cast<std::int64_t>(seed)));
}

void Reader::read_gas(Table& t) {
  packing::GasSpec g;
  read_drawn(t, g.count, g.sizes, g.seed);
  random_material_ = material_of(t);
  gas_ = g;
}

void Reader::generate(const packing::PackingProgress& progress) {
  const Mat3 gradient = s_.cell.velocity_gradient;  // from [cell], if any
  if (fcc_) {
    s_.particles = packing::fcc_particles(*fcc_);
    s_.cell = packing::fcc_cell(*fcc_);
  } else if (random_) {
    packing::RandomPacking pk;
    try {
      pk = packing::random_packing(*random_, progress);
    } catch (const engine::Interrupted&) {
      throw;
    } catch (const std::exception& e) {
      cx_.fail(packing_line_, fmt::format("key 'packing': the random packing failed: {}", e.what()));
    }
    for (engine::ParticleSetup& p : pk.particles) p.material = random_material_;
    s_.particles = std::move(pk.particles);
    s_.cell = pk.cell;
  } else if (gas_) {
    try {
      s_.particles = packing::gas_packing(*gas_);
    } catch (const std::exception& e) {
      cx_.fail(packing_line_, fmt::format("key 'packing': the gas could not be placed: {}", e.what()));
    }
    for (engine::ParticleSetup& p : s_.particles) p.material = random_material_;
    return;
  } else {
    return;
  }
  s_.cell.velocity_gradient = gradient;
}

}  // namespace granite::io::case_reader
