#include "granite/study/chung_ooi.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <map>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "granite/contact/pair.hpp"
#include "granite/engine/simulation.hpp"
#include "granite/io/case_file.hpp"
#include "granite/io/files.hpp"
#include "granite/study/impact_theory.hpp"

namespace granite::study {

namespace {

constexpr double pi = std::numbers::pi;

std::vector<ImpactPoint> oblique_angles() {  // test 4: 3.9 m/s at 5 ... 85 deg from the normal
  std::vector<ImpactPoint> points;
  for (int deg = 5; deg <= 85; deg += 5) {
    const double a = deg * pi / 180.0;
    points.push_back({double(deg), 3.9 * std::cos(a), 3.9 * std::sin(a), 0.0});
  }
  return points;
}
std::vector<ImpactPoint> tangential_speeds() {  // test 5: v_n = 5 m/s
  std::vector<ImpactPoint> points;
  for (double vt : {0.1, 0.3, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 50.0, 70.0})
    points.push_back({vt, 5.0, vt, 0.0});
  return points;
}
std::vector<ImpactPoint> spins() {  // tests 6, 7: v_n = 0.2 m/s, spin only
  std::vector<ImpactPoint> points;
  for (double w : {0.175, 0.3, 0.5, 0.7, 1.0, 1.3, 2.0, 3.0, 4.0, 5.0, 7.0, 9.0, 12.0, 16.0, 22.0, 30.0, 45.0})
    points.push_back({w, 0.2, 0.0, w});
  return points;
}
std::vector<ImpactPoint> sliding_speeds() {  // test 8: v_n = 0.2 m/s
  std::vector<ImpactPoint> points;
  for (double vt : {0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.0})
    points.push_back({vt, 0.2, vt, 0.0});
  return points;
}

std::vector<ImpactTest> make_tests() {
  const ImpactMaterial glass{"glass", 4.8e10, 0.20, 2800}, limestone{"limestone", 2.0e10, 0.25, 2500};
  const ImpactMaterial al_alloy_2{"al-alloy", 7.0e10, 0.30, 2699}, mg_alloy{"mg-alloy", 4.0e10, 0.35, 1800};
  const ImpactMaterial al_oxide{"al-oxide", 3.8e11, 0.23, 4000}, cast_iron{"cast-iron", 1.0e11, 0.25, 7000};
  const ImpactMaterial al_alloy{"al-alloy", 7.0e10, 0.33, 2700}, nylon{"nylon", 2.5e9, 0.40, 1000};
  const ImpactMaterial steel{"steel", 2.08e11, 0.30, 7850}, polyethylene{"polyethylene", 1.0e9, 0.40, 1400};
  const ImpactMaterial copper{"copper", 1.2e11, 0.35, 8900};
  using G = ImpactGeometry;
  std::vector<ImpactTest> t;
  t.push_back({1, "Elastic normal impact of two identical spheres", "", "", G::sphere_sphere, {glass, limestone}, 0.01, 0.01, 0.35, 1.0,
               {}, {{20.0, 20.0, 0.0, 0.0}}});
  t.push_back({2, "Elastic normal impact of a sphere with a rigid plane", "", "", G::sphere_wall, {al_alloy_2, mg_alloy}, 0.1, 0.0, 0.0,
               1.0, {}, {{0.2, 0.2, 0.0, 0.0}}});
  t.push_back({3, "Normal impact with different coefficients of restitution", "", "", G::sphere_wall,
               {al_oxide, cast_iron}, 0.0025, 0.0, 0.0, 1.0, {0.0, 0.2, 0.4, 0.6, 0.8, 1.0}, {{3.9, 3.9, 0.0, 0.0}}});
  t.push_back({4, "Oblique impact at constant speed and different incident angles", "incident angle", "deg", G::sphere_wall,
               {al_oxide, al_alloy}, 0.0025, 0.0, 0.092, 0.98, {}, oblique_angles()});
  t.push_back({5, "Oblique impact at constant normal speed and different tangential speeds", "tangential speed", "m/s",
               G::sphere_wall, {steel, polyethylene}, 0.01, 0.0, 0.3, 1.0, {}, tangential_speeds()});
  t.push_back({6, "Impact of a spinning sphere with a rigid plane", "initial spin", "rad/s", G::sphere_wall, {al_alloy, nylon}, 0.1,
               0.0, 0.4, 0.5, {}, spins()});
  t.push_back({7, "Impact of two identical spinning spheres", "initial spin", "rad/s", G::sphere_sphere, {copper, glass}, 0.1, 0.1,
               0.4, 0.5, {}, spins()});
  t.push_back({8, "Oblique impact of a sphere with a fixed sphere five times larger", "tangential speed", "m/s",
               G::sphere_fixed_sphere, {al_alloy, nylon}, 0.1, 0.5, 0.4, 0.5, {}, sliding_speeds()});
  return t;
}

std::string number(double x) { return fmt::format("{}", x); }  // the shortest text that reads back as x

double sphere_mass(const ImpactMaterial& m, double r) { return m.density * 4.0 / 3.0 * pi * r * r * r; }

// Reduced quantities of the test's contact (sphere 1 with sphere 2 or the rigid plane).
struct Reduced {
  contact::PairProperties pair;
  double kappa = 3.5;
};
Reduced reduced(const ImpactTest& t, const ImpactMaterial& m) {
  contact::Material mat;
  mat.young = m.young, mat.poisson = m.poisson, mat.density = m.density, mat.friction = t.friction;
  const double m1 = sphere_mass(m, t.radius);
  contact::Body one = contact::Body::sphere(t.radius, m1, mat);
  contact::Body two = t.geometry == ImpactGeometry::sphere_wall
                          ? contact::Body::wall(mat, true)
                          : contact::Body::sphere(t.other_radius, sphere_mass(m, t.other_radius), mat);
  if (t.geometry == ImpactGeometry::sphere_fixed_sphere) two.inverse_mass = 0.0;
  Reduced r{contact::reduce(one, two), 0.0};
  double compliance = 1.0 / m1 + t.radius * t.radius / (0.4 * m1 * t.radius * t.radius);
  if (t.geometry == ImpactGeometry::sphere_sphere) compliance *= 2.0;  // two equal spheres
  r.kappa = r.pair.mass * compliance;
  return r;
}

// A linear law for the test: k_n the Hertz secant at the fastest point's peak, k_t/k_n Mindlin's
// 2(1-nu)/(2-nu), and the damping ratio of the restitution asked (before the zero-force clamp).
std::string law_table(const ImpactCase& c) {
  const std::string restitution = number(c.restitution);
  if (c.law == "hertz-mindlin") return fmt::format("[law]\nname = \"hertz-mindlin\"\nrestitution = {}\n", restitution);
  if (c.law == "hertz-mindlin-total")
    return fmt::format("[law]\nname = \"hertz-mindlin\"\nrestitution = {}\ntangential_update = \"total-displacement\"\n", restitution);
  if (c.law == "mindlin" || c.law == "mindlin-deresiewicz" || c.law == "mindlin-mdr")
    return fmt::format("[law]\nname = \"{}\"\nrestitution = {}\n", c.law, restitution);
  if (c.law == "linear") {
    const Reduced r = reduced(*c.test, *c.material);
    double fastest = 0.0;
    for (const ImpactPoint& p : c.test->points) fastest = std::max(fastest, p.normal_speed);
    const HertzImpact h = hertz_impact(r.pair.young, r.pair.radius, r.pair.mass, fastest);
    const double nu = c.material->poisson, log_e = std::log(c.restitution);
    const double zeta = c.restitution >= 1.0 ? 0.0 : -log_e / std::sqrt(pi * pi + log_e * log_e);
    return fmt::format("[law]\nname = \"linear\"\nnormal_stiffness = \"{}N/m\"\nkt_over_kn = {}\ndamping_ratio = {}\n",
                       number(h.peak_force / h.peak_overlap), number(2.0 * (1.0 - nu) / (2.0 - nu)), number(zeta));
  }
  throw std::invalid_argument("impact study: unknown law " + c.law);
}

// Time step and layout: every sphere touches at the same instant, 20 steps in; the run lasts
// until the slowest contact has ended, with 2000 steps in the shortest contact.
struct Timing {
  double dt = 0.0, first_contact = 0.0, duration = 0.0;
};
Timing timing(const ImpactTest& t, const ImpactMaterial& m) {
  const Reduced r = reduced(t, m);
  double shortest = 1e300, longest = 0.0;
  for (const ImpactPoint& p : t.points) {
    const double tc = hertz_impact(r.pair.young, r.pair.radius, r.pair.mass, p.normal_speed).contact_time;
    shortest = std::min(shortest, tc), longest = std::max(longest, tc);
  }
  Timing s;
  s.dt = shortest / 2000.0;
  s.first_contact = 20.0 * s.dt;
  s.duration = s.first_contact + 1.6 * longest + 20.0 * s.dt;
  return s;
}

double spacing(const ImpactTest& t) { return 3.0 * (t.radius + t.other_radius) + 2.0 * t.radius; }

}  // namespace

const std::vector<ImpactTest>& chung_ooi_tests() {
  static const std::vector<ImpactTest> tests = make_tests();
  return tests;
}

std::string ImpactCase::file_name() const {
  if (test->number == 3) return fmt::format("test3-{}-e{:.1f}.toml", material->name, restitution);
  return fmt::format("test{}-{}.toml", test->number, material->name);
}

std::vector<ImpactCase> chung_ooi_cases(const std::string& law) {
  std::vector<ImpactCase> cases;
  for (const ImpactTest& t : chung_ooi_tests())
    for (const ImpactMaterial& m : t.materials) {
      if (t.restitutions.empty()) {
        cases.push_back({&t, &m, t.restitution, law});
        continue;
      }
      for (double e : t.restitutions)
        if (!(law == "linear" && e == 0.0)) cases.push_back({&t, &m, e, law});  // a linear dashpot cannot reach e = 0
    }
  return cases;
}

std::string case_text(const ImpactCase& c) {
  const ImpactTest& t = *c.test;
  const ImpactMaterial& m = *c.material;
  const Timing s = timing(t, m);
  std::string text = fmt::format(
      "# Chung & Ooi (Granular Matter 13, 2011), test {}: {}.\n"
      "# Material {}: one sphere (test 7 and 8: one pair) per point of the sweep, side by side so that they never\n"
      "# meet; `granite study impacts` runs every test and compares each with its reference (docs/theory.md,\n"
      "# \"Impacts\"). Generated by the study (src/granite/study/chung_ooi.cpp). Values without a unit are SI (m, m/s, rad/s).\n"
      "name = \"{}\"\n\n"
      "[[material]]\nname = \"{}\"\nyoung = \"{}Pa\"\npoisson = {}\ndensity = \"{}kg/m3\"\nfriction = {}\n\n{}\n",
      t.number, t.title, m.name, c.file_name().substr(0, c.file_name().size() - 5), m.name, number(m.young), number(m.poisson),
      number(m.density), number(t.friction), law_table(c));
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    const ImpactPoint& p = t.points[k];
    const double y = spacing(t) * static_cast<double>(k);
    const std::string comment = t.sweep_name.empty() ? "" : fmt::format("# {} {} {}\n", t.sweep_name, number(p.sweep), t.sweep_unit);
    if (t.geometry == ImpactGeometry::sphere_wall) {
      text += fmt::format("{}[[particle]]\nposition = [0, {}, {}]\nvelocity = [{}, 0, {}]\n"
                          "angular_velocity = [0, {}, 0]\nradius = {}\ntrack = true\n\n",
                          comment, number(y), number(t.radius + p.normal_speed * s.first_contact), number(p.tangential_speed),
                          number(-p.normal_speed), number(p.spin), number(t.radius));
    } else if (t.geometry == ImpactGeometry::sphere_sphere) {  // each comes at half the approach speed
      const double gap = 0.5 * p.normal_speed * s.first_contact;
      text += fmt::format(
          "{}[[particle]]\nposition = [0, {}, {}]\nvelocity = [{}, 0, {}]\nangular_velocity = [0, {}, 0]\n"
          "radius = {}\ntrack = true\n\n"
          "[[particle]]\nposition = [0, {}, {}]\nvelocity = [0, 0, {}]\nangular_velocity = [0, {}, 0]\nradius = {}\ntrack = true\n\n",
          comment, number(y), number(t.radius + gap), number(p.tangential_speed), number(-0.5 * p.normal_speed), number(p.spin),
          number(t.radius), number(y), number(-t.other_radius - gap), number(0.5 * p.normal_speed), number(p.spin),
          number(t.other_radius));
    } else {
      text += fmt::format(
          "{}[[particle]]\nposition = [0, {}, {}]\nvelocity = [{}, 0, {}]\nradius = {}\ntrack = true\n\n"
          "[[particle]]\nposition = [0, {}, {}]\nradius = {}\nfixed = true\n\n",
          comment, number(y), number(t.radius + p.normal_speed * s.first_contact), number(p.tangential_speed), number(-p.normal_speed),
          number(t.radius), number(y), number(-t.other_radius), number(t.other_radius));
    }
  }
  if (t.geometry == ImpactGeometry::sphere_wall)
    text += fmt::format("[[material]]\nname = \"plane\"\nyoung = \"{}Pa\"\npoisson = {}\ndensity = \"{}kg/m3\"\nfriction = {}\n\n"
                        "[[wall]]\nname = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nmaterial = \"plane\"\nrigid = true\n\n",
                        number(m.young), number(m.poisson), number(m.density), number(t.friction));
  text += fmt::format("[integration]\ntime_step = \"{}s\"\n\n[[stage]]\nname = \"impact\"\nduration = \"{}s\"\n\n"
                      "[output]\ninterval = 1000\nvtk = false\n",
                      number(s.dt), number(s.duration));
  return text;
}

std::vector<ImpactRecord> run_impact_case(const ImpactCase& c) {
  const ImpactTest& t = *c.test;
  const ImpactMaterial& m = *c.material;
  engine::Setup setup = io::read_case_text(case_text(c), c.file_name());
  const std::size_t per_point = t.geometry == ImpactGeometry::sphere_wall ? 1 : 2;
  engine::Simulation sim(setup, [](const std::string&) {});
  const engine::ParticleStore& ps = sim.world().particles;
  std::vector<std::size_t> index(ps.size());  // store index by particle id
  auto locate = [&] {
    for (std::size_t p = 0; p < ps.size(); ++p) index[ps.id(p)] = p;
  };
  locate();
  const Reduced red = reduced(t, m);
  const double dt = setup.integration.time_step;
  const auto steps = static_cast<std::int64_t>(std::ceil(setup.stages.front().end.duration.value() / dt));

  // Sphere 1's gap to what it strikes, for the contact time of the head-on tests.
  auto gap = [&](std::size_t k) {
    const std::size_t one = index[k * per_point];
    if (per_point == 1) return ps.position(one).z - ps.radius(one);
    const std::size_t two = index[k * per_point + 1];
    return norm(ps.position(one) - ps.position(two)) - ps.radius(one) - ps.radius(two);
  };
  std::vector<ImpactRecord> out(t.points.size());
  std::vector<double> previous(t.points.size()), start(t.points.size(), -1.0);
  for (std::size_t k = 0; k < t.points.size(); ++k) previous[k] = gap(k);
  const bool head_on = t.number <= 2;
  for (std::int64_t step = 0; step < steps; ++step) {
    const double t0 = sim.world().time;
    sim.advance(1);
    if (!head_on) continue;
    locate();
    for (std::size_t k = 0; k < t.points.size(); ++k) {
      const double now = gap(k);
      ImpactRecord& r = out[k];
      r.peak_overlap = std::max(r.peak_overlap, -now);
      r.peak_force = std::max(r.peak_force, norm(ps.force(index[k * per_point])));
      if (start[k] < 0 && now < 0 && previous[k] >= 0) start[k] = t0 + dt * previous[k] / (previous[k] - now);
      if (start[k] >= 0 && r.contact_time == 0.0 && now >= 0 && previous[k] < 0)
        r.contact_time = t0 + dt * previous[k] / (previous[k] - now) - start[k];
      previous[k] = now;
    }
  }
  const double energy_error = sim.step_and_measure().energy.balance_error;
  locate();
  const double m1 = sphere_mass(m, t.radius);
  for (std::size_t k = 0; k < t.points.size(); ++k) {
    const ImpactPoint& p = t.points[k];
    ImpactRecord& r = out[k];
    r.test = t.number, r.material = m.name, r.law = c.law, r.restitution = c.restitution, r.point = p;
    r.energy_error = energy_error;
    const std::size_t one = index[k * per_point];
    const Vec3 v = ps.velocity(one), w = ps.spin(one);
    // Contact-point velocities along x (sphere 1 touches with its bottom, sphere 2 with its top).
    double before = p.tangential_speed - t.radius * p.spin, after = v.x - t.radius * w.y;
    double normal_after = v.z;  // separation speed of the contact
    if (t.geometry == ImpactGeometry::sphere_sphere) {
      const std::size_t two = index[k * per_point + 1];
      before -= t.other_radius * p.spin;
      after -= ps.velocity(two).x + t.other_radius * ps.spin(two).y;
      normal_after = v.z - ps.velocity(two).z;
    }
    r.rebound = normal_after / p.normal_speed;
    r.slip = before, r.slip_after = after;
    r.tangential_after = v.x, r.spin_after = w.y;
    const double approach = t.geometry == ImpactGeometry::sphere_sphere ? 0.5 * p.normal_speed : p.normal_speed;  // sphere 1's
    const double normal_impulse = m1 * (v.z + approach);
    const double tangential_impulse = m1 * (p.tangential_speed - v.x);
    r.friction_ratio = t.friction > 0.0 && normal_impulse > 0.0 ? std::abs(tangential_impulse) / (t.friction * normal_impulse) : 0.0;
    const HertzImpact h = hertz_impact(red.pair.young, red.pair.radius, red.pair.mass, p.normal_speed);
    r.hertz_overlap = h.peak_overlap, r.hertz_force = h.peak_force, r.hertz_time = h.contact_time;
    if (t.number >= 4 && before != 0.0) {
      r.chi = red.kappa * t.friction * (1.0 + c.restitution) * p.normal_speed / std::abs(before);
      r.beta = -after / before;
    }
  }
  return out;
}

void add_theory(const ImpactCase& c, std::vector<ImpactRecord>& records, int springs) {
  const ImpactTest& t = *c.test;
  if (t.number < 4) return;
  const Reduced red = reduced(t, *c.material);
  const bool two_free = t.geometry == ImpactGeometry::sphere_sphere;
  ImpactPair pair{red.pair.radius, red.pair.young, red.pair.shear, red.pair.mass, t.friction, c.restitution};
  pair.plane = t.geometry == ImpactGeometry::sphere_wall;
  for (int b = 0; b < 2; ++b) {
    const double r = b == 0 ? t.radius : t.other_radius, m = sphere_mass(*c.material, r);
    pair.radius[b] = r;
    pair.inverse_mass[b] = b == 0 || two_free ? 1.0 / m : 0.0;
    pair.inverse_inertia[b] = b == 0 || two_free ? 1.0 / (0.4 * m * r * r) : 0.0;
  }
  for (ImpactRecord& r : records) {
    const ImpactPoint& p = r.point;
    if (r.slip == 0.0) continue;
    const ImpactStart start{p.normal_speed, p.tangential_speed, {p.spin, two_free ? p.spin : 0.0}};
    const ImpactOutcome o = mdr_impact(pair, start, {springs, 2 * springs});
    r.theory_beta = -o.rebound_slip / r.slip;
    r.theory_tangential_after = o.tangential_after;
    r.theory_spin_after = o.spin_after;
  }
}

ImpactStudyResult run_impact_study(const std::function<void(const std::string&)>& progress) {
  const auto started = std::chrono::steady_clock::now();
  ImpactStudyResult result;
  // The theory is the law's own: computed with the first law, by case file, then copied.
  std::map<std::string, std::vector<ImpactRecord>> theory;
  for (const std::string& law : impact_study_laws) {
    progress(law);
    for (const ImpactCase& c : chung_ooi_cases(law)) {
      std::vector<ImpactRecord> records = run_impact_case(c);
      const auto [known, added] = theory.try_emplace(c.file_name());
      if (added) {
        add_theory(c, records, 2000);
        known->second = records;
      }
      for (std::size_t i = 0; i < records.size(); ++i) {
        records[i].theory_beta = known->second[i].theory_beta;
        records[i].theory_tangential_after = known->second[i].theory_tangential_after;
        records[i].theory_spin_after = known->second[i].theory_spin_after;
      }
      result.records.insert(result.records.end(), records.begin(), records.end());
    }
  }
  result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

void write_impact_outputs(const ImpactStudyResult& result, const std::filesystem::path& dir) {
  std::string csv =
      "test,material,law,restitution,sweep,normal_speed,tangential_speed,spin,peak_overlap,peak_force,contact_time,"
      "hertz_overlap,hertz_force,hertz_time,rebound,slip,slip_after,tangential_after,spin_after,friction_ratio,chi,beta,"
      "theory_beta,theory_tangential_after,theory_spin_after,energy_error\n";
  nlohmann::json summary = nlohmann::json::object();
  for (const ImpactRecord& r : result.records) {
    csv += fmt::format("{},{},{},{},{},{},{},{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},"
                       "{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.4g}\n",
                       r.test, r.material, r.law, r.restitution, r.point.sweep, r.point.normal_speed, r.point.tangential_speed,
                       r.point.spin, r.peak_overlap, r.peak_force, r.contact_time, r.hertz_overlap, r.hertz_force, r.hertz_time,
                       r.rebound, r.slip, r.slip_after, r.tangential_after, r.spin_after, r.friction_ratio, r.chi, r.beta,
                       r.theory_beta, r.theory_tangential_after, r.theory_spin_after, r.energy_error);
    nlohmann::json& s = summary[fmt::format("test{}", r.test)][r.law];
    auto keep_max = [&s](const char* key, double x) { s[key] = std::max(s.contains(key) ? s[key].get<double>() : 0.0, x); };
    keep_max("energy_error", std::abs(r.energy_error));
    if (r.test <= 2 && r.law != "linear") {
      keep_max("hertz_overlap_error", std::abs(r.peak_overlap / r.hertz_overlap - 1.0));
      keep_max("hertz_force_error", std::abs(r.peak_force / r.hertz_force - 1.0));
      keep_max("hertz_time_error", std::abs(r.contact_time / r.hertz_time - 1.0));
    }
    if (r.test == 3) keep_max("restitution_error", std::abs(r.rebound - r.restitution));
    if (r.test >= 4) {
      if (r.chi <= sliding_chi) {
        keep_max("sliding_friction_error", std::abs(r.friction_ratio - 1.0));
        keep_max("sliding_beta_error", std::abs(r.beta - (r.chi - 1.0)));
      }
      keep_max("theory_beta_error", std::abs(r.beta - r.theory_beta));
    }
  }
  summary["wall_time"] = result.wall_seconds;
  io::write_file_atomically(dir / "impacts.csv", csv, "write the impact results");
  io::write_file_atomically(dir / "summary.json", summary.dump(2) + "\n", "write the study summary");
  std::filesystem::create_directories(dir / "cases");
  for (const ImpactCase& c : chung_ooi_cases("hertz-mindlin"))
    io::write_file_atomically(dir / "cases" / c.file_name(), case_text(c), "write a case file");
}

}  // namespace granite::study
