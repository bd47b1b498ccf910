// granite_bench: the benchmarks of bench/README.md (B1 FCC lattice, B2 random dense
// packing), timed as a plain loop: particle-steps per second over the stepping loop only (setup
// and the two measuring steps around it excluded), peak resident set size per particle, and the
// mean number of contacts per sphere.
//
//   granite_bench B1|B2 [--law hertz-mindlin|mindlin-deresiewicz] [--rolling-friction MU] [--particles N]
//                       [--steps S] [--threads T] [--rebuild-every K] [--sort-every K] [--json]
//                       [--packing FILE] [--write-particles FILE] [--write-liggghts FILE] [--final-state FILE]
//
// B2 starts from a packing stored in a text file (by default <build>/bench/b2-<N>.particles),
// generated once with packing::random_packing in a child process (so that its memory does not
// count in the benchmark's peak) and reused afterwards. --write-liggghts writes the LIGGGHTS
// data file of exactly the particle list the benchmark would start from, and exits.
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <omp.h>

#include "granite/contact/laws.hpp"
#include "granite/engine/simulation.hpp"
#include "granite/packing/fcc.hpp"
#include "granite/packing/random.hpp"
#include "granite/parallel/ranks.hpp"

#ifndef GRANITE_BENCH_DATA_DIR
#define GRANITE_BENCH_DATA_DIR "."
#endif

namespace {

using namespace granite;

// The benchmark material: the paper's rock (tests/support/contact_harness.hpp, paper_rock):
// E = 5e5 kgf/cm2 = 4.903e10 Pa, nu = 0.2, rho = 2650 kg/m3, mu = tan 25 deg; d = 2e-4 m.
constexpr double young = 5e5 * 9.80665e4;
constexpr double poisson = 0.2;
constexpr double density = 2650.0;
constexpr double friction = 0.46630765815499858;  // tan 25 deg
constexpr double radius = 1e-4;
constexpr double time_step = 2.5e-8;
constexpr double skin = 2e-5;
constexpr double restitution = 0.5;
constexpr double velocity_amplitude = 1e-3;  // m/s, uniform in +-amplitude per component
constexpr std::uint64_t velocity_seed = 20240601;

contact::Material rock() { return {"rock", young, poisson, density, friction}; }

// A small, portable generator (splitmix64): the same velocities with any standard library.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

void random_velocities(std::vector<engine::ParticleSetup>& ps) {
  SplitMix64 rng{velocity_seed};
  for (auto& p : ps) {
    p.velocity.x = rng.uniform(-velocity_amplitude, velocity_amplitude);
    p.velocity.y = rng.uniform(-velocity_amplitude, velocity_amplitude);
    p.velocity.z = rng.uniform(-velocity_amplitude, velocity_amplitude);
    p.angular_velocity = {};
  }
}

// The particle list a benchmark starts from: spheres and an orthogonal periodic box.
struct Packing {
  std::vector<engine::ParticleSetup> particles;
  Vec3 box;  // edge lengths, m; the box is [0, box)
  std::string note;
};

long rss_now_kib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return 0;
}
long rss_peak_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;  // KiB on Linux
}

Vec3 diagonal_box(const Mat3& edges) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (r != c && std::abs(edges(r, c)) > 1e-12 * std::abs(edges(r, r)))
        throw std::runtime_error("the periodic cell is not orthogonal: the benchmark files need a rectangular box");
  return {edges(0, 0), edges(1, 1), edges(2, 2)};
}

void wrap_into_box(Packing& p) {
  auto wrap = [](double x, double l) {
    double w = x - l * std::floor(x / l);
    return w >= l ? 0.0 : w;
  };
  for (auto& q : p.particles)
    q.position = {wrap(q.position.x, p.box.x), wrap(q.position.y, p.box.y), wrap(q.position.z, p.box.z)};
}

Packing b1_packing(std::size_t requested) {
  const int n = std::max(1, static_cast<int>(std::lround(std::cbrt(static_cast<double>(requested) / 4.0))));
  packing::FccLattice lattice;
  lattice.cubes = {n, n, n};
  lattice.radius = radius;
  lattice.overlap = 2.0 * radius * 5e-4;  // nearest-neighbour spacing d (1 - 5e-4)
  Packing p;
  p.particles = packing::fcc_particles(lattice);
  p.box = diagonal_box(packing::fcc_cell(lattice).edges);
  random_velocities(p.particles);
  p.note = fmt::format("B1 FCC lattice {0} x {0} x {0} cubes, overlap {1:g} m", n, lattice.overlap);
  return p;
}

// ---- the particle file ----------------------------------------------------------------------
// Text, one particle per line after a small header:
//   # comment lines
//   box LX LY LZ
//   particles N
//   x y z radius vx vy vz
// Numbers are written in their shortest round-trip form, so reading gives back the same doubles.

void write_particles(const std::filesystem::path& file, const Packing& p) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out << "# granite_bench particle file 1\n# " << p.note << "\n";
    out << fmt::format("box {} {} {}\nparticles {}\n", p.box.x, p.box.y, p.box.z, p.particles.size());
    for (const auto& q : p.particles)
      out << fmt::format("{} {} {} {} {} {} {}\n", q.position.x, q.position.y, q.position.z, q.radius, q.velocity.x,
                         q.velocity.y, q.velocity.z);
    if (!out) throw std::runtime_error("error writing " + tmp.string());
  }
  std::filesystem::rename(tmp, file);
}

Packing read_particles(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  Packing p;
  std::string line, word;
  std::size_t count = 0;
  bool have_box = false, have_count = false;
  while (!have_count && std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (line.rfind("# granite_bench", 0) != 0 && p.note.empty()) p.note = line.substr(2);
      continue;
    }
    std::istringstream s(line);
    s >> word;
    if (word == "box") {
      s >> p.box.x >> p.box.y >> p.box.z;
      have_box = static_cast<bool>(s);
    } else if (word == "particles") {
      s >> count;
      have_count = static_cast<bool>(s);
    } else {
      throw std::runtime_error(file.string() + ": unexpected line '" + line + "'");
    }
  }
  if (!have_box || !have_count) throw std::runtime_error(file.string() + ": missing 'box' or 'particles' line");
  p.particles.resize(count);
  for (auto& q : p.particles) {
    if (!(in >> q.position.x >> q.position.y >> q.position.z >> q.radius >> q.velocity.x >> q.velocity.y >> q.velocity.z))
      throw std::runtime_error(file.string() + ": fewer particles than announced");
  }
  return p;
}

// LIGGGHTS (atom_style granular) data file of the same list: diameter, density, position, and
// the velocities (spins zero).
void write_liggghts(const std::filesystem::path& file, const Packing& p) {
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file.string());
  out << "LIGGGHTS data file written by granite_bench: " << p.note << "\n\n";
  out << p.particles.size() << " atoms\n1 atom types\n\n";
  out << fmt::format("0 {} xlo xhi\n0 {} ylo yhi\n0 {} zlo zhi\n\nAtoms\n\n", p.box.x, p.box.y, p.box.z);
  for (std::size_t k = 0; k < p.particles.size(); ++k) {
    const auto& q = p.particles[k];
    out << fmt::format("{} 1 {} {} {} {} {}\n", k + 1, 2.0 * q.radius, density, q.position.x, q.position.y, q.position.z);
  }
  out << "\nVelocities\n\n";
  for (std::size_t k = 0; k < p.particles.size(); ++k) {
    const auto& q = p.particles[k];
    out << fmt::format("{} {} {} {} 0 0 0\n", k + 1, q.velocity.x, q.velocity.y, q.velocity.z);
  }
  if (!out) throw std::runtime_error("error writing " + file.string());
}

// ---- B2: the random dense packing --------------------------------------------------------------

struct PackingRecipe {
  double friction = 0.1;        // while packing (0.3 reaches only 0.57 at 5e5 Pa)
  double solid_fraction = 0.0;  // target; 0 = use the pressure
  double pressure = 5e5;        // target mean stress, Pa
  std::uint64_t seed = 1;
};

Packing generate_b2(std::size_t count, const PackingRecipe& recipe) {
  packing::RandomPackingSpec spec;
  spec.count = count;
  spec.sizes.min_radius = spec.sizes.max_radius = radius;
  spec.seed = recipe.seed;
  spec.solid_fraction = recipe.solid_fraction;
  spec.pressure = recipe.solid_fraction > 0.0 ? 0.0 : recipe.pressure;
  spec.packing_friction = recipe.friction;
  spec.material = rock();
  spec.material.friction = spec.packing_friction;
  const packing::RandomPacking r = packing::random_packing(spec);
  Packing p;
  p.particles = r.particles;
  p.box = diagonal_box(r.cell.edges);
  // Scale the packing so that the spheres have exactly d = 2e-4 m: with Hertz contacts a
  // geometric scaling leaves the relative overlaps, the contacts and the stresses unchanged.
  double mean_radius = 0.0;
  for (const auto& q : p.particles) mean_radius += q.radius;
  mean_radius /= static_cast<double>(p.particles.size());
  const double scale = radius / mean_radius;
  for (auto& q : p.particles) {
    q.position = q.position * scale;
    q.radius = q.radius == mean_radius ? radius : q.radius * scale;
  }
  p.box = p.box * scale;
  wrap_into_box(p);
  random_velocities(p.particles);
  p.note = fmt::format(
      "B2 random dense packing: {} spheres, seed {}, packing friction {}, solid fraction {:.4f}, mean stress {:.4g} Pa, "
      "coordination {:.3f}, {} packing steps, scaled by {:.6g}",
      p.particles.size(), spec.seed, spec.packing_friction, r.solid_fraction, r.pressure, r.coordination, r.steps, scale);
  return p;
}

// Generates the packing in a child process, so that the parent's peak RSS is the benchmark's.
void generate_b2_file(const std::filesystem::path& file, std::size_t count, const PackingRecipe& recipe) {
  fmt::print(stderr, "granite_bench: generating the B2 packing of {} spheres into {} (once)...\n", count, file.string());
  std::fflush(nullptr);
  const auto started = std::chrono::steady_clock::now();
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error("fork failed");
  if (child == 0) {
    try {
      write_particles(file, generate_b2(count, recipe));
      std::fflush(nullptr);
      _exit(0);
    } catch (const std::exception& e) {
      fmt::print(stderr, "granite_bench: {}\n", e.what());
      std::fflush(nullptr);
      _exit(1);
    }
  }
  int status = 0;
  waitpid(child, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw std::runtime_error("generating the B2 packing failed");
  fmt::print(stderr, "granite_bench: packing generated in {:.1f} s\n",
             std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
}

double solid_fraction(const Packing& p) {
  double v = 0.0;
  for (const auto& q : p.particles) v += 4.0 / 3.0 * std::numbers::pi * q.radius * q.radius * q.radius;
  return v / (p.box.x * p.box.y * p.box.z);
}

// The benchmark's law, with the same restitution in either.
engine::LawSetup bench_law(const std::string& law) {
  if (law == contact::MindlinDeresiewiczLaw::name)
    return engine::LawSetup::of<contact::MindlinDeresiewiczLaw>({.restitution = restitution});
  return engine::LawSetup::of<contact::HertzMindlinLaw>({.restitution = restitution});
}

// Takes the packing's particles (one copy of the list fewer at the peak).
engine::Setup make_setup(Packing&& p, const std::string& name, const std::string& law, double rolling_friction) {
  engine::Setup s;
  s.name = name;
  s.materials = {rock()};
  s.law = bench_law(law);
  if (rolling_friction > 0.0) s.law.set_resistance(contact::epsd_rolling(rolling_friction));
  s.particles = std::move(p.particles);
  s.cell.periodic = true;
  s.cell.edges = Mat3::diagonal(p.box.x, p.box.y, p.box.z);
  s.integration.time_step = time_step;
  s.integration.skin = skin;
  s.integration.allow_initial_overlap = true;
  s.output.vtk = false;
  s.output.progress = false;
  return s;
}

// Every particle's position, velocity and spin after the measuring step, by id, in hexadecimal
// floats: two builds give the same bits exactly when these files are identical.
void write_final_state(const std::string& file, const engine::ParticleStore& ps) {
  std::vector<std::uint32_t> by_id(ps.size());
  for (std::uint32_t p = 0; p < ps.size(); ++p) by_id[ps.id(p)] = p;
  std::string text;
  for (const std::uint32_t p : by_id) {
    const engine::Body& b = ps.body[p];
    text += fmt::format("{} {:a} {:a} {:a} {:a} {:a} {:a} {:a} {:a} {:a}\n", ps.id(p), b.x.x, b.x.y, b.x.z, b.v.x, b.v.y, b.v.z,
                        b.w.x, b.w.y, b.w.z);
  }
  std::ofstream out(file);
  out << text;
  if (!out.flush()) throw std::runtime_error("cannot write " + file);
}

struct Options {
  std::string benchmark;
  std::string law = contact::HertzMindlinLaw::name;
  double rolling_friction = 0.0;  // mu_r of an epsd rolling resistance; 0: none
  std::size_t particles = 32000;
  std::int64_t steps = 2000;
  int threads = 1;
  std::int64_t rebuild_every = 0;  // 0: when the skin requires it
  std::int64_t sort_every = -1;    // -1: the engine's interval
  bool json = false;
  std::string packing_file;
  std::string write_particles_file;
  std::string write_liggghts_file;
  std::string final_state_file;
  PackingRecipe recipe;
};

int run(const Options& o) {
  const long rss_start = rss_now_kib();
  const long peak_start = rss_peak_kib();
  if (o.threads < 1) throw std::runtime_error("--threads must be >= 1");
  setenv("OMP_NUM_THREADS", std::to_string(o.threads).c_str(), 1);
  omp_set_num_threads(o.threads);
  if (o.steps < 1) throw std::runtime_error("--steps must be >= 1");

  // The starting particle list.
  Packing packing;
  std::string source;
  if (o.benchmark == "B1") {
    packing = b1_packing(o.particles);
    source = "fcc_particles";
  } else {
    const std::filesystem::path file =
        o.packing_file.empty() ? std::filesystem::path(GRANITE_BENCH_DATA_DIR) / fmt::format("b2-{}.particles", o.particles)
                               : std::filesystem::path(o.packing_file);
    if (!std::filesystem::exists(file)) {
      if (parallel::ranks().distributed())  // every rank would write it
        throw std::runtime_error(fmt::format("{} is missing: generate it first as one process (granite_bench B2 -n {} --steps 1)",
                                             file.string(), o.particles));
      generate_b2_file(file, o.particles, o.recipe);
    }
    packing = read_particles(file);
    source = file.string();
  }
  if (!o.write_particles_file.empty()) write_particles(o.write_particles_file, packing);
  if (!o.write_liggghts_file.empty()) {
    write_liggghts(o.write_liggghts_file, packing);
    fmt::print(stderr, "granite_bench: wrote {} ({} atoms, box {} x {} x {} m)\n", o.write_liggghts_file,
               packing.particles.size(), packing.box.x, packing.box.y, packing.box.z);
  }
  if (!o.write_particles_file.empty() || !o.write_liggghts_file.empty()) return 0;
  parallel::Ranks& group = parallel::ranks();

  const std::size_t n = packing.particles.size();
  const double phi = solid_fraction(packing);
  const std::string note = packing.note;

  // Setup: the world, the neighbour lists, one measuring step (contacts at the start).
  const auto setup_started = std::chrono::steady_clock::now();
  engine::Simulation sim(make_setup(std::move(packing), o.benchmark, o.law, o.rolling_friction), nullptr);
  const double kinetic_start = sim.step_and_measure().energy.kinetic();
  const double contacts_start = 2.0 * static_cast<double>(sim.last_sums().contacts) / static_cast<double>(n);
  const double setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - setup_started).count();
  sim.set_rebuild_every(o.rebuild_every);
  if (o.sort_every >= 0) sim.set_spatial_sort_interval(o.sort_every);
  const std::int64_t rebuilds_before = sim.rebuilds();

  // The timed loop.
  const parallel::Traffic traffic_before = group.traffic(), shares_before = sim.rank_share().whole_share_traffic;
  const std::int64_t whole_shares_before = sim.rank_share().whole_shares;
  const parallel::Traffic halo_before = sim.rank_share().halo_traffic;
  const std::int64_t halo_refreshes_before = sim.rank_share().halo_refreshes;
  const auto started = std::chrono::steady_clock::now();
  sim.advance(o.steps);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const std::vector<parallel::Traffic> traffic = group.gather(group.traffic() - traffic_before);
  const std::vector<parallel::Traffic> share_traffic = group.gather(sim.rank_share().whole_share_traffic - shares_before);
  const std::int64_t whole_shares = sim.rank_share().whole_shares - whole_shares_before;
  const std::vector<parallel::Traffic> halo_traffic = group.gather(sim.rank_share().halo_traffic - halo_before);
  const std::int64_t halo_refreshes = sim.rank_share().halo_refreshes - halo_refreshes_before;
  const std::int64_t rebuilds = sim.rebuilds() - rebuilds_before;

  const long rss_loop = rss_now_kib();
  const measure::Measurement end = sim.step_and_measure();
  const double contacts_end = 2.0 * static_cast<double>(sim.last_sums().contacts) / static_cast<double>(n);
  const long peak = rss_peak_kib();
  // In an MPI run each rank holds its own particles' records current, the others' as they were
  // at the last share: rank 0 needs them all for the final state and the check below.
  sim.share_particles();

  const double rate = static_cast<double>(n) * static_cast<double>(o.steps) / seconds;
  const double bytes_total = 1024.0 * static_cast<double>(peak) / static_cast<double>(n);
  const double bytes_increase = 1024.0 * static_cast<double>(peak - std::max(peak_start, rss_start)) / static_cast<double>(n);
  bool finite = true;
  for (const engine::Body& b : sim.world().particles.body) finite = finite && std::isfinite(b.x.x) && std::isfinite(b.v.x);
  if (!group.root()) return finite ? 0 : 3;  // in an MPI run rank 0 reports and writes
  if (!o.final_state_file.empty()) write_final_state(o.final_state_file, sim.world().particles);
  // The communication of the timed loop, per step and rank: all of it, the part in the shares of
  // the whole state and the part in the halos' refreshes at rebuilds and inner-list updates
  // (engine/distribution.hpp), bytes sent and received, messages sent.
  const auto per_step = [&o](const std::vector<parallel::Traffic>& ts) {
    nlohmann::json j = {{"bytes", nlohmann::json::array()}, {"received", nlohmann::json::array()}, {"messages", nlohmann::json::array()}};
    for (const parallel::Traffic& t : ts) {
      j["bytes"].push_back(static_cast<double>(t.bytes) / static_cast<double>(o.steps));
      j["received"].push_back(static_cast<double>(t.received) / static_cast<double>(o.steps));
      j["messages"].push_back(static_cast<double>(t.messages) / static_cast<double>(o.steps));
    }
    return j;
  };
  const nlohmann::json communication = {{"per_step", per_step(traffic)},
                                        {"whole_state_shares", whole_shares},
                                        {"in_whole_state_shares_per_step", per_step(share_traffic)},
                                        {"halo_refreshes", halo_refreshes},
                                        {"in_halo_refreshes_per_step", per_step(halo_traffic)}};

  if (o.json) {
    nlohmann::json j;
    j["code"] = "granite";
    j["benchmark"] = o.benchmark;
    j["law"] = o.law;
    j["rolling_friction"] = o.rolling_friction;
    j["particles"] = n;
    j["steps"] = o.steps;
    j["threads"] = o.threads;
    j["ranks"] = group.size();
    j["communication"] = communication;
    j["seconds"] = seconds;
    j["setup_seconds"] = setup_seconds;
    j["particle_steps_per_second"] = rate;
    j["rss_before_kib"] = std::max(peak_start, rss_start);
    j["rss_peak_kib"] = peak;
    j["rss_after_loop_kib"] = rss_loop;
    j["bytes_per_particle"] = bytes_total;
    j["bytes_per_particle_increase"] = bytes_increase;
    j["contacts_per_sphere_start"] = contacts_start;
    j["contacts_per_sphere_end"] = contacts_end;
    j["kinetic_energy_start"] = kinetic_start;
    j["kinetic_energy_end"] = end.energy.kinetic();
    j["mean_stress_end"] = end.p;
    j["listed_pairs"] = sim.listed_pairs();
    j["active_pairs"] = sim.active_pairs();
    j["blocks"] = sim.blocks();
    j["export_slots"] = sim.export_slots();
    j["rebuilds"] = rebuilds;
    j["solid_fraction"] = phi;
    j["source"] = source;
    j["finite"] = finite;
    fmt::print("{}\n", j.dump());
  } else {
    fmt::print("granite_bench {} ({}): {} spheres, {} steps, {} rank(s) x {} thread(s), solid fraction {:.4f}\n", o.benchmark,
               o.law, n, o.steps, group.size(), o.threads, phi);
    fmt::print("  start: {} ({})\n", source, note);
    fmt::print("  setup {:.3f} s, stepping loop {:.3f} s, {} neighbour rebuild(s) in the loop\n", setup_seconds, seconds,
               rebuilds);
    fmt::print("  throughput: {:.4g} particle-steps/s\n", rate);
    fmt::print("  memory: peak RSS {:.1f} MiB = {:.0f} bytes/particle (RSS before setup {:.1f} MiB; increase {:.0f} "
               "bytes/particle; RSS after the loop {:.1f} MiB)\n",
               peak / 1024.0, bytes_total, std::max(peak_start, rss_start) / 1024.0, bytes_increase, rss_loop / 1024.0);
    fmt::print("  mean contacts per sphere: {:.3f} at the start, {:.3f} at the end ({} listed pairs, {} active; {} blocks, "
               "{} pairs across blocks)\n",
               contacts_start, contacts_end, sim.listed_pairs(), sim.active_pairs(), sim.blocks(), sim.export_slots());
    fmt::print("  kinetic energy {:.4g} J at the start, {:.4g} J at the end; mean stress {:.4g} Pa at the end\n",
               kinetic_start, end.energy.kinetic(), end.p);
    if (group.distributed())
      fmt::print("  communication per step and rank: {}\n", communication.dump());
    if (!finite) fmt::print("  WARNING: the state is not finite at the end\n");
  }
  return finite ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  const parallel::Session mpi(argc, argv);  // MPI only when started by mpirun
  CLI::App app{"granite_bench: the B1 (FCC lattice) and B2 (random dense packing) benchmarks"};
  Options o;
  app.add_option("benchmark", o.benchmark, "B1 or B2")->required()->check(CLI::IsMember({"B1", "B2"}));
  app.add_option("--law", o.law, "the contact law (restitution 0.5 in either)")
      ->check(CLI::IsMember({contact::HertzMindlinLaw::name, contact::MindlinDeresiewiczLaw::name}))
      ->capture_default_str();
  app.add_option("--rolling-friction", o.rolling_friction,
                 "mu_r of an epsd rolling resistance on every contact (default 0: none; the cost of the resistance)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--particles,-n", o.particles, "number of spheres (B1: rounded to 4 n^3)")->capture_default_str();
  app.add_option("--steps,-s", o.steps, "time steps in the timed loop")->capture_default_str();
  app.add_option("--threads,-t", o.threads, "threads (sets OMP_NUM_THREADS)")->capture_default_str();
  app.add_option("--sort-every", o.sort_every,
                 "re-sort the particles along the curve every K steps of the loop (a re-sort's cost; 0: never; default the "
                 "engine's 1,000)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--rebuild-every", o.rebuild_every,
                 "rebuild the neighbour lists every K steps of the loop (their cost and memory peak; 0: when the skin requires)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--json", o.json, "one line of JSON instead of the text report");
  app.add_option("--packing", o.packing_file, "B2: the particle file to start from, generated there when missing (default <build>/bench/b2-N.particles)");
  app.add_option("--write-particles", o.write_particles_file, "write the starting particle list as a particle file and exit");
  app.add_option("--write-liggghts", o.write_liggghts_file, "write the starting particle list as a LIGGGHTS data file and exit");
  app.add_option("--final-state", o.final_state_file, "write every particle's final position, velocity and spin (hex floats)");
  app.add_option("--packing-friction", o.recipe.friction, "B2 generation: friction while packing")->capture_default_str();
  app.add_option("--packing-pressure", o.recipe.pressure, "B2 generation: target mean stress, Pa")->capture_default_str();
  app.add_option("--packing-fraction", o.recipe.solid_fraction, "B2 generation: target solid fraction instead of a pressure")
      ->capture_default_str();
  app.add_option("--packing-seed", o.recipe.seed, "B2 generation: seed")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    fmt::print(stderr, "granite_bench: {}\n", e.what());
    return 1;
  }
}
