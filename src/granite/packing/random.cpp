#include "granite/packing/random.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <unordered_map>

#include "granite/contact/laws.hpp"
#include "granite/engine/runner.hpp"
#include "granite/engine/simulation.hpp"

namespace granite::packing {

namespace {

// Bit-reproducible uniform numbers in [0, 1) from the seed (std::uniform_real_distribution
// may differ between standard libraries).
struct Uniform {
  std::mt19937_64 engine;
  double operator()() { return static_cast<double>(engine() >> 11) * 0x1.0p-53; }
};

std::vector<double> draw_radii(std::size_t count, const SizeDistribution& d, Uniform& u) {
  std::vector<double> r(count);
  if (d.radii.empty()) {
    if (!(d.min_radius > 0.0) || d.max_radius < d.min_radius) throw std::invalid_argument("random packing: need 0 < min_radius <= max_radius");
    for (double& x : r) x = d.min_radius + (d.max_radius - d.min_radius) * u();
    return r;
  }
  if (d.radii.size() != d.fractions.size()) throw std::invalid_argument("random packing: one fraction per listed radius");
  double total = 0.0;
  for (std::size_t k = 0; k < d.radii.size(); ++k) {
    if (!(d.radii[k] > 0.0) || !(d.fractions[k] >= 0.0)) throw std::invalid_argument("random packing: radii > 0, fractions >= 0");
    total += d.fractions[k];
  }
  if (std::abs(total - 1.0) > 1e-9) throw std::invalid_argument("random packing: the fractions must sum to 1");
  // Exact counts per class (largest remainder), then shuffled, so small samples keep the mix.
  std::size_t placed = 0;
  for (std::size_t k = 0; k < d.radii.size(); ++k) {
    const std::size_t n = k + 1 == d.radii.size() ? count - placed : static_cast<std::size_t>(std::llround(d.fractions[k] * count));
    for (std::size_t i = 0; i < n && placed < count; ++i) r[placed++] = d.radii[k];
  }
  for (std::size_t i = r.size(); i > 1; --i) std::swap(r[i - 1], r[static_cast<std::size_t>(u() * i)]);
  return r;
}

double solid_volume(const std::vector<engine::ParticleSetup>& ps, double growth) {
  double v = 0.0;
  for (const auto& p : ps) v += 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius * growth, 3);
  return v;
}

// Random sequential insertion, largest spheres first: each sphere at uniform random positions
// in the box [0, L) until it overlaps none placed (across the periodic sides; along a
// non-periodic axis its centre stays a radius from both faces).
std::vector<engine::ParticleSetup> place_without_overlap(const std::vector<double>& radii, const std::array<double, 3>& length,
                                                         const std::array<bool, 3>& periodic, Uniform& u) {
  std::vector<engine::ParticleSetup> ps(radii.size());
  std::vector<std::size_t> order(radii.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return radii[a] > radii[b]; });
  double largest = 0.0;
  for (double r : radii) largest = std::max(largest, r);
  std::array<int, 3> bins{};
  std::array<double, 3> bin{};
  for (int k = 0; k < 3; ++k) bins[k] = std::max(1, static_cast<int>(length[k] / (2.0 * largest))), bin[k] = length[k] / bins[k];
  std::unordered_map<long long, std::vector<std::size_t>> grid;
  auto key = [&bins](int i, int j, int k) {
    auto w = [](int a, int n) { return ((a % n) + n) % n; };
    return (static_cast<long long>(w(i, bins[0])) * bins[1] + w(j, bins[1])) * bins[2] + w(k, bins[2]);
  };
  // Along a periodic axis, anywhere in [0, L); along a walled one, a radius from either face.
  auto coordinate = [&](int k, double r) { return periodic[k] ? u() * length[k] : r + u() * (length[k] - 2.0 * r); };
  auto image = [&](double d, int k) { return periodic[k] ? d - length[k] * std::round(d / length[k]) : d; };
  for (std::size_t n = 0; n < order.size(); ++n) {
    const std::size_t p = order[n];
    bool placed = false;
    for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
      const double cx = coordinate(0, radii[p]), cy = coordinate(1, radii[p]);
      const Vec3 x{cx, cy, coordinate(2, radii[p])};
      const int bi = static_cast<int>(x.x / bin[0]), bj = static_cast<int>(x.y / bin[1]), bk = static_cast<int>(x.z / bin[2]);
      bool clear = true;
      for (int di = -1; di <= 1 && clear; ++di)
        for (int dj = -1; dj <= 1 && clear; ++dj)
          for (int dk = -1; dk <= 1 && clear; ++dk) {
            auto it = grid.find(key(bi + di, bj + dj, bk + dk));
            if (it == grid.end()) continue;
            for (std::size_t q : it->second) {
              Vec3 d = ps[q].position - x;
              d = {image(d.x, 0), image(d.y, 1), image(d.z, 2)};
              if (dot(d, d) < (radii[p] + radii[q]) * (radii[p] + radii[q])) {
                clear = false;
                break;
              }
            }
          }
      if (!clear) continue;
      ps[p].position = x;
      ps[p].radius = radii[p];
      grid[key(bi, bj, bk)].push_back(p);
      placed = true;
    }
    if (!placed)
      throw std::runtime_error(fmt::format("could not place sphere {} of {} without overlap after 100000 tries", n + 1, order.size()));
  }
  return ps;
}

}  // namespace

RandomPacking random_packing(const RandomPackingSpec& spec, const PackingProgress& progress) {
  if (spec.count < 2) throw std::invalid_argument("random packing: at least two spheres");
  if (!(spec.solid_fraction > 0.0) && !(spec.pressure > 0.0)) throw std::invalid_argument("random packing: give a solid fraction or a pressure");
  if (spec.solid_fraction >= 0.74) throw std::invalid_argument("random packing: solid fraction must be below 0.74");
  Uniform u{std::mt19937_64(spec.seed)};
  const std::vector<double> radii = draw_radii(spec.count, spec.sizes, u);

  // Random sequential insertion at a dilute solid fraction, largest spheres first.
  constexpr double dilute = 0.25;
  double volume = 0.0, largest = 0.0;
  for (double r : radii) volume += 4.0 / 3.0 * std::numbers::pi * r * r * r, largest = std::max(largest, r);
  const double edge = std::cbrt(volume / dilute);
  const std::vector<engine::ParticleSetup> ps = place_without_overlap(radii, {edge, edge, edge}, boundary::all_axes, u);

  // Grow all radii together, damped, until the target; then relax.
  engine::Setup setup;
  setup.name = "random-packing";
  setup.materials = {spec.material};
  setup.materials[0].friction = spec.packing_friction;
  // The elastic bound: a packing is a starting state, not an experiment, and this bound keeps every
  // seed's packing what earlier versions made (near jamming the growth is chaotic, so any change
  // of the friction model moves every sphere).
  setup.law =
      engine::LawSetup::of<contact::HertzMindlinLaw>({.restitution = 0.3, .friction_bound = contact::FrictionBound::elastic});
  setup.particles = ps;
  setup.cell.periodic = true;
  setup.cell.edges = Mat3::diagonal(edge, edge, edge);
  setup.integration.local_damping = 0.3;
  setup.integration.time_step_fraction = 0.2;
  engine::Simulation sim(std::move(setup));  // takes only the particle list (a copy of ps)
  engine::World& w = sim.world();
  // By particle id, the order of `ps`: the engine sorts its store along a space-filling curve from
  // 4,096 spheres on, so the store's order is not the ids'.
  std::vector<double> drawn;
  for (const engine::ParticleSetup& q : ps) drawn.push_back(q.radius);
  const double cell_volume = edge * edge * edge;
  const double target_growth =
      spec.solid_fraction > 0.0 ? std::cbrt(spec.solid_fraction * cell_volume / solid_volume(ps, 1.0)) : 1e9;
  // Fractional radius growth per step: fast through the gas, slow once a load-bearing network can
  // form (solid fraction 0.5, below random loose packing, or 1% of the target stress). Towards a
  // target stress the slow rate keeps the inertial number of the growth near 5e-3, whatever the
  // stiffness: with dt = 0.2 t_R, I = rate / dt d sqrt(rho / p) is about 3.5 rate / sqrt(p / G).
  const double rate_fast = 2e-4;
  const double rate_slow =
      spec.pressure > 0.0 ? std::min(2e-5, 1.5e-3 * std::sqrt(spec.pressure / spec.material.shear_modulus())) : 2e-5;
  double growth = 1.0;
  const std::int64_t check = 50;
  measure::Measurement m = sim.step_and_measure();
  bool settled = false;
  const double first_fraction = solid_volume(ps, 1.0) / cell_volume;
  double first_unbalanced = std::numeric_limits<double>::quiet_NaN(), shown = 0.0;  // progress, never reported lower
  for (std::int64_t step = 0; step < spec.max_steps && !settled; ++step) {
    if (engine::interrupt_requested)
      throw engine::Interrupted(fmt::format("interrupted while growing the random packing (step {}); no checkpoint is "
                                            "written before the packing is complete: the run starts again from the case",
                                            step));
    const double phi = solid_volume(ps, growth) / cell_volume;
    const bool near = spec.solid_fraction > 0.0 ? phi > spec.solid_fraction - 0.05 : phi > 0.5 || m.p > 0.01 * spec.pressure;
    double rate = near ? rate_slow : rate_fast;
    if (spec.pressure > 0.0 && spec.solid_fraction <= 0.0 && near)
      rate = rate_slow * std::clamp((spec.pressure - m.p) / spec.pressure, -1.0, 1.0);
    growth = std::min(growth * (1.0 + rate), target_growth);
    if (growth <= 0.0) throw std::runtime_error("random packing: radii collapsed");
    for (std::size_t p = 0; p < drawn.size(); ++p) w.particles.body[p].radius = drawn[w.particles.id(p)] * growth;
    // The skin must cover the growth between rebuilds.
    sim.set_rebuild_every(std::max<std::int64_t>(1, static_cast<std::int64_t>(0.25 * w.skin / (largest * growth * std::max(std::abs(rate), 1e-12)))));
    if (step % check == 0) {
      m = sim.step_and_measure();
      const bool reached = spec.solid_fraction > 0.0 ? growth >= target_growth
                                                      : std::abs(m.p - spec.pressure) < 0.02 * spec.pressure;
      settled = reached && m.unbalanced_force < spec.unbalanced_force;
      if (progress) {
        // Both must hold: the target (the solid fraction grown to, or the pressure error towards
        // its 2% on a log scale, as a stress-controlled stage) and the unbalanced force (log scale).
        const double now = solid_volume(ps, growth) / cell_volume;
        const double target = spec.solid_fraction > 0.0
                                  ? engine::linear_progress({first_fraction, now, spec.solid_fraction})
                                  : engine::log_progress({1.0, std::abs(m.p - spec.pressure) / spec.pressure, 0.02});
        if (m.contacts > 0 && std::isnan(first_unbalanced)) first_unbalanced = m.unbalanced_force;
        const double balance =
            m.contacts > 0 ? engine::log_progress({first_unbalanced, m.unbalanced_force, spec.unbalanced_force}) : 0.0;
        shown = std::max(shown, std::min(target, balance));
        progress(settled ? 1.0 : shown, w.step);
      }
    } else {
      sim.advance(1);
    }
  }
  // A packing that did not settle is not the one asked for: an error, not a silent substitute.
  if (!settled)
    throw std::runtime_error(fmt::format(
        "it did not settle at its target within {} steps (solid fraction {:.4g}{}, mean stress {:.4g} Pa{}, unbalanced "
        "force {:.3g}, to be below {:.3g}): a packing near jamming (a solid fraction of about 0.55-0.64, by friction) "
        "may keep rearranging; ask for a solid fraction away from it, or a pressure",
        spec.max_steps, solid_volume(ps, growth) / cell_volume,
        spec.solid_fraction > 0.0 ? fmt::format(" of {:.4g}", spec.solid_fraction) : std::string(), m.p,
        spec.pressure > 0.0 && spec.solid_fraction <= 0.0 ? fmt::format(" of {:.4g}", spec.pressure) : std::string(),
        m.unbalanced_force, spec.unbalanced_force));
  // Scale the packing back so its radii are the drawn ones. Positions, radii and overlaps scale
  // together, so the contact geometry is the same and the Hertz stress, which depends on
  // overlap / radius only, is unchanged.
  RandomPacking out;
  // Under MPI each rank's records are current only for the particles it moves and its ghosts:
  // every rank takes the packing from the whole state, so every rank's case starts from the same one.
  sim.share_particles();
  const double back = 1.0 / growth;
  out.cell = setup.cell;
  out.cell.edges = out.cell.edges * back;
  out.particles.resize(drawn.size());
  for (std::size_t p = 0; p < drawn.size(); ++p) {
    engine::ParticleSetup& q = out.particles[w.particles.id(p)];
    q.position = w.particles.position(p) * back;
    q.radius = drawn[w.particles.id(p)];
  }
  out.growth = growth;
  out.solid_fraction = solid_volume(ps, growth) / cell_volume;
  out.pressure = m.p;
  out.coordination = m.coordination;
  out.steps = w.step;
  return out;
}

std::vector<engine::ParticleSetup> gas_packing(const GasSpec& spec) {
  if (spec.count < 1) throw std::invalid_argument("gas packing: at least one sphere");
  Uniform u{std::mt19937_64(spec.seed)};
  const std::vector<double> radii = draw_radii(spec.count, spec.sizes, u);
  double largest = 0.0, volume = 0.0;
  for (double r : radii) largest = std::max(largest, r), volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  for (int k = 0; k < 3; ++k)
    if (!(spec.box[k] > 2.0 * largest))
      throw std::invalid_argument(fmt::format("the box is {:.6g} m long along {}, not more than the largest diameter {:.6g} m",
                                              spec.box[k], "xyz"[k], 2.0 * largest));
  const double fraction = volume / (spec.box[0] * spec.box[1] * spec.box[2]);
  if (fraction > max_gas_fraction)
    throw std::invalid_argument(fmt::format("the spheres fill {:.3g} of the box, more than the {} random placement reaches: "
                                            "enlarge the cell or place fewer spheres",
                                            fraction, max_gas_fraction));
  try {
    return place_without_overlap(radii, spec.box, spec.periodic, u);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(fmt::format("{} (solid fraction {:.3g}): enlarge the cell", e.what(), fraction));
  }
}

}  // namespace granite::packing
