// The simulation a Python script drives (granite._core.Simulation; the Python class of the same name
// in granite/__init__.py wraps it): the engine::Simulation of a case, run through the same runner
// and, with an output directory, the same files as `granite run`, so a case gives the same bits
// either way. The runner pauses between stages or steps where the script asks (engine::RunPause)
// and picks up where it stopped; the GIL is released while it steps and taken only to call the
// script's on_output. A change of the case between stages rebuilds the simulation from the case
// and loads the running state into it, as a checkpoint's resume does.
// Past 500 lines (about 630): one class whose parts, the runs, the change between stages, the read
// access and the observer's hooks, share one state (the simulation, its run state, its files and
// what it measured); the helpers it alone uses sit above it.
#include <fmt/format.h>
#include <omp.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "granite/engine/runner.hpp"
#include "granite/io/case_file.hpp"
#include "granite/io/case_overrides.hpp"
#include "granite/io/checkpoint.hpp"
#include "granite/io/files.hpp"
#include "granite/io/history_csv.hpp"
#include "granite/io/output_directory.hpp"
#include "granite/io/run_files.hpp"
#include "granite/io/summary.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::python {

namespace {

py::object from_json(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

// The rows a run measured, column by column (io::history_columns()).
struct History {
  std::vector<std::string> stage;
  std::vector<std::vector<double>> columns = std::vector<std::vector<double>>(io::history_columns().size());

  void add(const std::string& name, const measure::Measurement& m) {
    stage.push_back(name);
    const auto c = io::history_columns();
    for (std::size_t k = 0; k < c.size(); ++k) columns[k].push_back(c[k].value(m));
  }
};

py::dict row_of(const std::string& stage, const measure::Measurement& m) {
  py::dict row;
  row["stage"] = stage;
  for (const io::HistoryColumn& c : io::history_columns()) {
    const double v = c.value(m);
    if (c.digits == 0)
      row[py::str(std::string(c.name))] = py::int_(static_cast<std::int64_t>(v));
    else
      row[py::str(std::string(c.name))] = py::float_(v);
  }
  return row;
}

// The contacts of one measurement, by particle id (the store is re-sorted as the run goes).
struct Contacts {
  std::int64_t step = -1;
  double time = 0.0;
  std::vector<std::int64_t> id_i, id_j, wall;
  std::vector<double> point, branch, force;
  std::vector<bool> sliding;
  std::vector<double> histories;
  std::size_t width = 0;

  void take(const engine::World& w, const measure::Measurement& m, const measure::ContactSums& sums) {
    *this = Contacts{};
    step = m.step, time = m.time;
    const std::size_t n = sums.records.size();
    id_i.reserve(n), id_j.reserve(n), wall.reserve(n), point.reserve(3 * n), branch.reserve(3 * n), force.reserve(3 * n);
    const auto put = [](std::vector<double>& to, const Vec3& v) { to.insert(to.end(), {v.x, v.y, v.z}); };
    for (const measure::ContactRecord& r : sums.records) {
      const bool on_wall = r.j == UINT32_MAX;
      id_i.push_back(w.particles.id(r.i));
      id_j.push_back(on_wall ? -1 : std::int64_t{w.particles.id(r.j)});
      wall.push_back(on_wall ? std::int64_t{r.wall} : -1);
      put(point, r.point), put(branch, r.branch), put(force, r.force_on_j);
      sliding.push_back(r.sliding);
    }
    histories = sums.record_histories;
    width = sums.history_width;
  }
};

py::array_t<double> vectors(const std::vector<double>& flat) {
  py::array_t<double> a({static_cast<py::ssize_t>(flat.size() / 3), py::ssize_t{3}});
  std::memcpy(a.mutable_data(), flat.data(), flat.size() * sizeof(double));
  return a;
}

// SIGINT while the engine steps: the runner stops between two steps (engine::interrupt_requested),
// and the script gets a KeyboardInterrupt. Python's own handler is put back after.
extern "C" void request_interrupt(int) { engine::interrupt_requested = 1; }
class InterruptHandler {
 public:
  InterruptHandler() {
    engine::interrupt_requested = 0;
    const py::module_ threading = py::module_::import("threading");
    if (!threading.attr("current_thread")().is(threading.attr("main_thread")())) return;  // signals go to the main thread
    struct sigaction a {};
    a.sa_handler = request_interrupt;
    sigemptyset(&a.sa_mask);
    installed_ = sigaction(SIGINT, &a, &previous_) == 0;
  }
  ~InterruptHandler() {
    if (installed_) sigaction(SIGINT, &previous_, nullptr);
    engine::interrupt_requested = 0;
  }
  InterruptHandler(const InterruptHandler&) = delete;
  InterruptHandler& operator=(const InterruptHandler&) = delete;

 private:
  struct sigaction previous_ {};
  bool installed_ = false;
};

// Said once in an MPI run, by rank 0: every rank reads the same case.
void warn(const std::string& message) {
  if (!parallel::ranks().root()) return;
  py::gil_scoped_acquire gil;
  py::module_::import("warnings").attr("warn")(message, py::module_::import("builtins").attr("UserWarning"), 2);
}

class Simulation final : public engine::RunObserver {
 public:
  Simulation(py::object data, CaseOrigin origin, std::optional<int> threads, std::optional<std::string> out, bool force,
             bool contacts_every_output, std::optional<std::string> checkpoint)
      : origin_(std::move(origin)), threads_(threads), contacts_every_output_(contacts_every_output) {
    try {
      start(data, out, force, checkpoint);
    } catch (const std::exception& e) {
      end_every_rank_if_alone(e);
      throw;
    }
  }

  void start(py::object data, const std::optional<std::string>& out, bool force, const std::optional<std::string>& checkpoint) {
    set_threads();
    engine::Setup setup = read_setup(data, origin_, true);
    for (const std::string& w : setup.warnings) warn(w);
    fingerprint_ = case_fingerprint(data, origin_);
    sim_ = std::make_shared<engine::Simulation>(std::move(setup), warn);
    setup_ = std::move(setup);  // all but the particles, which the world holds
    io::OutputState outputs;
    if (checkpoint) {
      std::tie(state_, outputs) = io::load_run_checkpoint(io::read_checkpoint(*checkpoint, fingerprint_), *sim_);
      if (out) io::verify_outputs(*out, outputs, !world().tracked.empty(), !world().walls.empty(), world().cell.has_value());
    } else if (out) {
      std::vector<std::filesystem::path> protect;
      if (origin_.text) protect.emplace_back(origin_.name);  // the case file, never replaced
      std::error_code ec;
      if (setup_.start && std::filesystem::equivalent(
                              *out, setup_.start->source.parent_path().empty() ? "." : setup_.start->source.parent_path(), ec))
        throw std::invalid_argument(
            fmt::format("{}: the output directory is the one the case starts from (packing.from): give another out", *out));
      root_or_throw([&] {
        const std::vector<std::string> kept = io::prepare_output_directory(*out, io::OutputKind::run, force, protect);
        if (!kept.empty())
          warn(fmt::format("{}: kept {} entr{} that an earlier run did not write", *out, kept.size(),
                           kept.size() == 1 ? "y" : "ies"));
      });
    }
    first_step_ = world().step;
    traffic_before_ = parallel::ranks().traffic();
    if (!out) return;
    out_ = *out;
    root_or_throw([&] {
      files_ = std::make_unique<io::RunFiles>(*out, world(), setup_.output.vtk, fingerprint_, checkpoint ? &outputs : nullptr);
    });
    if (!files_) follower_ = std::make_unique<io::RankFollower>(*out, world(), setup_.output.vtk);
  }

  const engine::World& world() const { return sim_->world(); }
  std::size_t stage_index() const { return state_.stage; }
  bool stage_started() const { return state_.stage_started; }
  std::vector<std::string> stage_names() const {
    std::vector<std::string> names;
    for (const engine::StageSetup& s : setup_.stages) names.push_back(s.name);
    return names;
  }
  void set_on_output(py::object f) { on_output_ = std::move(f); }
  py::object on_output() const { return on_output_; }

  // A run in progress (the GIL is released while it steps) may be read from its on_output only:
  // another thread would read what the engine is writing, and a second run would share its state.
  void check_idle(const char* what) const {
    if (running_ && !in_callback_) throw std::runtime_error(fmt::format("{}: the simulation is running in another thread", what));
    if (running_)
      throw std::runtime_error(
          fmt::format("{}: not from on_output, while the simulation runs (return True to end the stage)", what));
  }
  void check_readable() const {
    if (running_ && !in_callback_)
      throw std::runtime_error("the simulation is running in another thread: read it from on_output or after");
  }

  void run() { run_until(engine::RunPause{}); }
  void run_stage(std::size_t index) {
    if (index < state_.stage) throw std::invalid_argument(fmt::format("stage '{}' has run already", setup_.stages[index].name));
    if (index > state_.stage)
      throw std::invalid_argument(fmt::format("stage '{}' comes after '{}', which has not run: run the stages in order",
                                              setup_.stages[index].name, setup_.stages[state_.stage].name));
    run_until(engine::RunPause{index + 1});
  }
  void step(std::int64_t n) {
    if (n < 0) throw std::invalid_argument(fmt::format("step({}): expected a number of steps >= 0", n));
    if (state_.stage >= setup_.stages.size())
      throw std::invalid_argument("every stage has run: add one (case[\"stage\"].append({...})) to go on");
    engine::RunPause pause;
    pause.at_step = world().step + n;
    run_until(pause);
  }

  // The case, changed between stages: the simulation is made anew from it and takes the running
  // state (the particles, contacts and their histories, the cell, walls and clock).
  void apply(py::object data, CaseOrigin origin) {
    check_idle("a change of the case");
    engine::Setup next = read_setup(data, origin, false);
    for (const std::string& w : next.warnings) warn(w);
    const engine::World& w = world();
    if (next.law.history_kind() != sim_->history_kind())
      throw io::CaseError(
          fmt::format("{}: key 'law': the contacts follow {} and the changed case's law {}: a law whose histories "
                      "differ cannot take over a running simulation (start a case from its saved state instead)",
                      origin.name, sim_->history_kind(), next.law.history_kind()));
    if (next.walls.size() != w.walls.size())
      throw io::CaseError(
          fmt::format("{}: key 'wall': {} walls, where the running simulation has {}: walls cannot be added or "
                      "removed between stages",
                      origin.name, next.walls.size(), w.walls.size()));
    if (next.cell.periodic != w.cell.has_value())
      throw io::CaseError(fmt::format("{}: key 'cell': the periodic cell cannot come or go between stages", origin.name));
    if (next.stages.size() < state_.stage + (state_.stage_started ? 1 : 0))
      throw io::CaseError(fmt::format("{}: key 'stage': {} stages, fewer than the {} run or running", origin.name,
                                      next.stages.size(), state_.stage + (state_.stage_started ? 1 : 0)));
    std::uint32_t materials = 0;
    const std::size_t own = w.glued.empty() ? w.particles.size() : std::min<std::size_t>(w.particles.size(), first_glued(w));
    next.particles.assign(own, {});
    for (std::size_t p = 0; p < w.particles.size(); ++p) {
      const std::uint32_t id = w.particles.id(p);
      materials = std::max(materials, w.particles.material(p) + 1);
      if (id >= own) continue;
      engine::ParticleSetup& q = next.particles[id];
      q.position = w.particles.position(p), q.velocity = w.particles.velocity(p), q.angular_velocity = w.particles.spin(p);
      q.radius = w.particles.radius(p), q.material = w.particles.material(p), q.fixed = w.particles.fixed(p);
    }
    for (const std::uint32_t id : w.tracked) next.particles[id].tracked = true;
    if (materials > next.materials.size())
      throw io::CaseError(fmt::format("{}: key 'material': {} materials, where the particles use {}", origin.name,
                                      next.materials.size(), materials));
    next.start.reset();
    if (w.cell) {  // the cell as it stands (a generated packing's is not in the case)
      next.cell.edges = w.cell->edges;
      next.cell.axes = w.cell->periodic;
      next.cell.velocity_gradient = w.cell->velocity_gradient;
      next.cell.last_velocity_gradient = w.cell->last_velocity_gradient;
    }
    BinaryWriter saved;
    sim_->save(saved);
    auto fresh = std::make_shared<engine::Simulation>(next, warn);
    const double time_step = fresh->world().time_step;  // the changed case's integration settings
    const std::string bytes = saved.bytes();
    BinaryReader in(bytes);
    fresh->load(in);
    fresh->world().time_step = time_step;
    next.particles.clear();
    sim_ = std::move(fresh);
    setup_ = std::move(next);
    origin_ = std::move(origin);
    fingerprint_ = case_fingerprint(data, origin_);
    if (files_) files_->rebind(world());
    if (follower_) follower_->rebind(world());
  }

  // A checkpoint tied to the case text `case_text` (Case.to_toml()), and the text beside it in
  // FILE.toml. In an MPI run every rank takes part (the state is shared) and rank 0 writes both
  // before any rank goes on, so that every rank may load them next.
  void save(const std::string& file, const std::string& case_text) const {
    check_idle("save");
    root_or_throw(
        [&] {
          io::write_run_checkpoint(file, fnv1a(case_text + io::fingerprint_text({})), *sim_, state_,
                                   files_ ? files_->written() : io::OutputState{});
          io::write_file_atomically(file + ".toml", case_text, "write the case");
        },
        [&] { io::RankFollower::take_part(*sim_); });
  }

  // ---- read access ----------------------------------------------------------------------------

  py::dict history() const {
    check_readable();
    py::dict d;
    d["stage"] = py::cast(history_.stage);
    const auto c = io::history_columns();
    for (std::size_t k = 0; k < c.size(); ++k) {
      const std::vector<double>& v = history_.columns[k];
      if (c[k].digits == 0) {
        py::array_t<std::int64_t> a(static_cast<py::ssize_t>(v.size()));
        for (std::size_t r = 0; r < v.size(); ++r) a.mutable_at(r) = static_cast<std::int64_t>(v[r]);
        d[py::str(std::string(c[k].name))] = a;
      } else {
        d[py::str(std::string(c[k].name))] = py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
      }
    }
    return d;
  }

  py::object measurement() const {
    check_readable();
    if (!last_) return py::none();
    py::dict d = from_json(io::measurement_json(*last_));
    d["stage"] = last_stage_;
    return d;
  }

  // A read-only view of a field of every particle record, in store order (no copy).
  template <class T>
  py::array view(std::size_t offset, std::size_t width, bool body) const {
    check_readable();
    const engine::ParticleStore& ps = world().particles;
    const char* base = body ? reinterpret_cast<const char*>(ps.body.data()) : reinterpret_cast<const char*>(ps.load.data());
    const py::ssize_t stride = body ? sizeof(engine::Body) : sizeof(engine::Load);
    const py::ssize_t n = static_cast<py::ssize_t>(ps.size());
    // The capsule keeps this simulation's world alive as long as the array is (a change between
    // stages makes a new one).
    auto* keep = new std::shared_ptr<const engine::Simulation>(sim_);
    py::capsule owner(keep, [](void* p) { delete static_cast<std::shared_ptr<const engine::Simulation>*>(p); });
    py::array a = width == 1 ? py::array(py::dtype::of<T>(), {n}, {stride}, reinterpret_cast<const T*>(base + offset), owner)
                             : py::array(py::dtype::of<T>(), {n, static_cast<py::ssize_t>(width)},
                                         {stride, py::ssize_t(sizeof(T))}, reinterpret_cast<const T*>(base + offset), owner);
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
  }
  py::array ids() const { return view<std::uint32_t>(offsetof(engine::Body, id), 1, true); }
  py::array unwrapped_positions() const { return view<double>(offsetof(engine::Body, x), 3, true); }
  py::array velocities() const { return view<double>(offsetof(engine::Body, v), 3, true); }
  py::array spins() const { return view<double>(offsetof(engine::Body, w), 3, true); }
  py::array radii() const { return view<double>(offsetof(engine::Body, radius), 1, true); }
  py::array masses() const { return view<double>(offsetof(engine::Body, mass), 1, true); }
  py::array materials() const { return view<std::uint32_t>(offsetof(engine::Body, material), 1, true); }
  py::array forces() const { return view<double>(offsetof(engine::Load, f), 3, false); }
  py::array torques() const { return view<double>(offsetof(engine::Load, t), 3, false); }
  py::array_t<double> positions() const {  // wrapped into the cell along its periodic axes: a copy
    check_readable();
    const engine::ParticleStore& ps = world().particles;
    py::array_t<double> a({static_cast<py::ssize_t>(ps.size()), py::ssize_t{3}});
    auto x = a.mutable_unchecked<2>();
    const std::optional<boundary::CellGeometry> cell = world().cell ? std::optional(world().cell->geometry()) : std::nullopt;
    for (std::size_t p = 0; p < ps.size(); ++p) {
      const Vec3 at = cell ? cell->wrap(ps.position(p)) : ps.position(p);
      x(p, 0) = at.x, x(p, 1) = at.y, x(p, 2) = at.z;
    }
    return a;
  }
  py::array_t<bool> fixed() const {
    check_readable();
    const engine::ParticleStore& ps = world().particles;
    py::array_t<bool> a(static_cast<py::ssize_t>(ps.size()));
    for (std::size_t p = 0; p < ps.size(); ++p) a.mutable_at(p) = ps.fixed(p);
    return a;
  }

  py::object contacts() const {
    check_readable();
    if (contacts_.step < 0) return py::none();
    const Contacts& c = contacts_;
    py::dict d;
    d["step"] = c.step;
    d["time"] = c.time;
    d["i"] = py::array_t<std::int64_t>(static_cast<py::ssize_t>(c.id_i.size()), c.id_i.data());
    d["j"] = py::array_t<std::int64_t>(static_cast<py::ssize_t>(c.id_j.size()), c.id_j.data());
    d["wall"] = py::array_t<std::int64_t>(static_cast<py::ssize_t>(c.wall.size()), c.wall.data());
    d["point"] = vectors(c.point);
    d["branch"] = vectors(c.branch);
    d["force"] = vectors(c.force);
    // The force on j split along the contact normal (the branch's direction) and across it.
    std::vector<double> normal(c.force.size()), tangential(c.force.size());
    for (std::size_t k = 0; k < c.force.size(); k += 3) {
      const Vec3 b{c.branch[k], c.branch[k + 1], c.branch[k + 2]}, f{c.force[k], c.force[k + 1], c.force[k + 2]};
      const double length = norm(b);
      const Vec3 n = length > 0.0 ? b / length : Vec3{};
      const Vec3 fn = n * dot(f, n), ft = f - fn;
      normal[k] = fn.x, normal[k + 1] = fn.y, normal[k + 2] = fn.z;
      tangential[k] = ft.x, tangential[k + 1] = ft.y, tangential[k + 2] = ft.z;
    }
    d["normal_force"] = vectors(normal);
    d["tangential_force"] = vectors(tangential);
    py::array_t<bool> sliding(static_cast<py::ssize_t>(c.sliding.size()));
    for (std::size_t k = 0; k < c.sliding.size(); ++k) sliding.mutable_at(k) = c.sliding[k];
    d["sliding"] = sliding;
    // The law's history, field by field as it declares them (granite laws --json).
    py::dict state;
    const py::ssize_t rows = static_cast<py::ssize_t>(c.id_i.size());
    std::size_t offset = 0;
    for (const contact::HistoryFieldInfo& f : setup_.law.entry().history) {
      const std::size_t width = f.bytes / sizeof(double);
      py::array_t<double> a =
          width == 1 ? py::array_t<double>(rows) : py::array_t<double>({rows, static_cast<py::ssize_t>(width)});
      double* out = a.mutable_data();
      for (py::ssize_t r = 0; r < rows; ++r)
        for (std::size_t k = 0; k < width; ++k) out[r * width + k] = c.histories[r * c.width + offset + k];
      state[py::str(std::string(f.name))] = a;
      offset += width;
    }
    d["state"] = state;
    return d;
  }

  py::array_t<double> matrix(const Mat3& m) const {
    py::array_t<double> a({py::ssize_t{3}, py::ssize_t{3}});
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) a.mutable_at(r, c) = m(r, c);
    return a;
  }
  py::object cell() const { return world().cell ? py::object(matrix(world().cell->edges)) : py::none(); }
  py::object velocity_gradient() const { return world().cell ? py::object(matrix(world().cell->velocity_gradient)) : py::none(); }
  double time() const { return world().time; }
  std::int64_t current_step() const { return world().step; }
  double time_step() const { return world().time_step; }
  std::string law() const { return std::string(sim_->law_name()); }
  py::list stage_reports() const {
    py::list l;
    for (const engine::StageReport& r : state_.finished) {
      py::dict d;
      d["name"] = r.name, d["steps"] = r.steps, d["time"] = r.time, d["ended_by"] = r.ended_by;
      l.append(d);
    }
    return l;
  }
  py::object summary() const { return summary_ ? from_json(*summary_) : py::none(); }

  // ---- the runner's observer --------------------------------------------------------------------

  void measured(const engine::StageSetup& stage, const measure::Measurement& m, const measure::ContactSums& sums,
                bool snapshot) override {
    history_.add(stage.name, m);
    last_ = m;
    last_stage_ = stage.name;
    if (sums.keep_records && !sums.records_local) contacts_.take(world(), m, sums);  // not a snapshot's pieces
    if (files_) files_->measured(stage, m, sums, snapshot);
    else if (follower_)
      follower_->measured(stage, m, sums, snapshot);
    bool end = false;
    // A script reads the particles from on_output (a script may give one to rank 0 alone): every
    // rank's records current first.
    if (parallel::ranks().distributed() && parallel::ranks().any(!on_output_.is_none())) sim_->share_particles();
    if (!on_output_.is_none()) {
      py::gil_scoped_acquire gil;
      in_callback_ = true;
      struct Leave {
        bool& flag;
        ~Leave() { flag = false; }
      } leave{in_callback_};
      const py::object result = on_output_(row_of(stage.name, m));
      end = !result.is_none() && py::bool_(result);
    }
    // Every rank ends the stage at the same step, when any rank's on_output asks (a script may
    // give one to rank 0 alone).
    end_stage_ = parallel::ranks().distributed() ? parallel::ranks().any(end) : end;
  }
  void progress(const engine::StageSetup&, double, std::int64_t) override {}
  void checkpoint(const engine::Simulation& sim, const engine::RunState& state) override {
    if (files_) files_->checkpoint(sim, state);
    else if (follower_)
      follower_->checkpoint(sim, state);
  }
  void fault(const engine::Simulation& sim, const engine::RunState& state) override {
    if (files_) files_->fault(sim, state);
    else if (follower_)
      follower_->fault(sim, state);
  }
  bool end_stage() override { return std::exchange(end_stage_, false); }
  bool keep_contacts(bool closing) const override { return closing || contacts_every_output_; }

 private:
  static std::uint32_t first_glued(const engine::World& w) {
    std::uint32_t first = UINT32_MAX;
    for (const engine::World::GluedLayer& g : w.glued)
      if (g.count > 0) first = std::min(first, g.first);
    return first;
  }

  void set_threads() const {
    if (threads_) omp_set_num_threads(*threads_);
  }

  // In an MPI run the ranks step together: one that fails alone (its own fault, not one found in
  // what they share) would leave the others waiting at the next exchange. It says why and ends
  // every rank (exit 3 for a numerical fault, else 1, Python's code for an uncaught exception). A
  // failure every rank met raises on each.
  static void end_every_rank_if_alone(const std::exception& e) {
    const bool numerical = dynamic_cast<const engine::NumericalFault*>(&e) != nullptr;
    parallel::ranks().end_all_if_alone(numerical ? 3 : 1,
                                       numerical ? fmt::format("numerical fault: {}", e.what()) : std::string(e.what()));
  }

  // `work` (which writes a file) on rank 0, `others` on the other ranks; every rank raises what
  // rank 0's threw.
  template <class Work, class Others>
  static void root_or_throw(Work&& work, Others&& others) {
    if (const std::string failure = parallel::on_root(work, others); !failure.empty()) throw io::OutputError(failure);
  }
  template <class Work>
  static void root_or_throw(Work&& work) {
    root_or_throw(work, [] {});
  }

  void run_until(const engine::RunPause& pause) {
    check_idle("run");
    set_threads();
    const InterruptHandler interrupts;
    const auto started = std::chrono::steady_clock::now();
    engine::RunReport report;
    struct Running {
      std::atomic<bool>& flag;
      explicit Running(std::atomic<bool>& f) : flag(f) { flag = true; }
      ~Running() { flag = false; }
    };
    try {
      const Running running(running_);
      py::gil_scoped_release released;
      report = engine::run_stages(*sim_, setup_.stages, setup_.output, *this, state_, pause);
      sim_->share_particles();                // read between runs on every rank
    } catch (const engine::Interrupted& e) {  // agreed by every rank
      sim_->share_particles();                // what the script reads next: the whole state, on every rank
      wall_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
      throw py::error_already_set();
    } catch (const std::exception& e) {
      end_every_rank_if_alone(e);
      sim_->share_particles();  // every rank failed at this step: the state there, whole on every rank
      throw;
    }
    wall_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (state_.stage == setup_.stages.size() && !state_.stage_started) finish(report);
  }

  // Every stage has run: the run's closing files, as `granite run` writes them.
  void finish(engine::RunReport report) {
    report.stages = state_.finished;
    if (last_) report.final = *last_;
    report.steps = world().step;
    report.wall_seconds = wall_seconds_;
    const std::filesystem::path dir = out_.value_or("");
    summary_ = io::close_run(setup_, *sim_, report, wall_seconds_, nlohmann::json::object(), traffic_before_,
                             report.steps - first_step_, out_ ? &dir : nullptr, fingerprint_);
  }

  CaseOrigin origin_;
  std::optional<int> threads_;
  bool contacts_every_output_ = false;
  engine::Setup setup_;
  std::shared_ptr<engine::Simulation> sim_;
  engine::RunState state_;
  std::uint64_t fingerprint_ = 0;
  std::optional<std::string> out_;       // the output directory, on every rank
  std::unique_ptr<io::RunFiles> files_;  // rank 0's (every file of an MPI run is rank 0's)
  std::unique_ptr<io::RankFollower> follower_;  // the other ranks': their snapshot pieces, their part in a checkpoint
  std::int64_t first_step_ = 0;          // where this process took the run up
  parallel::Traffic traffic_before_;
  py::object on_output_ = py::none();
  bool end_stage_ = false;
  std::atomic<bool> running_{false};  // run_until is stepping (the GIL released); read by other threads
  bool in_callback_ = false;          // on_output is being called
  History history_;
  std::optional<measure::Measurement> last_;
  std::string last_stage_;
  Contacts contacts_;
  double wall_seconds_ = 0.0;
  std::optional<nlohmann::json> summary_;
};

}  // namespace

void define_simulation(py::module_& m) {
  py::class_<Simulation>(m, "Simulation")
      .def(py::init([](py::object data, const py::dict& origin, std::optional<int> threads, std::optional<std::string> out,
                       bool force, bool contacts_every_output, std::optional<std::string> checkpoint) {
             return std::make_unique<Simulation>(data, origin_of(origin), threads, out, force, contacts_every_output, checkpoint);
           }),
           py::arg("data"), py::arg("origin"), py::arg("threads"), py::arg("out"), py::arg("force"),
           py::arg("contacts_every_output"), py::arg("checkpoint"))
      .def("run", &Simulation::run)
      .def("run_stage", &Simulation::run_stage)
      .def("step", &Simulation::step)
      .def("apply", [](Simulation& s, py::object data, const py::dict& origin) { s.apply(data, origin_of(origin)); })
      .def("save", &Simulation::save)
      .def_property("on_output", &Simulation::on_output, &Simulation::set_on_output)
      .def_property_readonly("stage_index", &Simulation::stage_index)
      .def_property_readonly("stage_started", &Simulation::stage_started)
      .def_property_readonly("stage_names", &Simulation::stage_names)
      .def_property_readonly("history", &Simulation::history)
      .def_property_readonly("measurement", &Simulation::measurement)
      .def_property_readonly("ids", &Simulation::ids)
      .def_property_readonly("positions", &Simulation::positions)
      .def_property_readonly("unwrapped_positions", &Simulation::unwrapped_positions)
      .def_property_readonly("velocities", &Simulation::velocities)
      .def_property_readonly("spins", &Simulation::spins)
      .def_property_readonly("radii", &Simulation::radii)
      .def_property_readonly("masses", &Simulation::masses)
      .def_property_readonly("materials", &Simulation::materials)
      .def_property_readonly("fixed", &Simulation::fixed)
      .def_property_readonly("forces", &Simulation::forces)
      .def_property_readonly("torques", &Simulation::torques)
      .def_property_readonly("contacts", &Simulation::contacts)
      .def_property_readonly("cell", &Simulation::cell)
      .def_property_readonly("velocity_gradient", &Simulation::velocity_gradient)
      .def_property_readonly("time", &Simulation::time)
      .def_property_readonly("current_step", &Simulation::current_step)
      .def_property_readonly("time_step", &Simulation::time_step)
      .def_property_readonly("law", &Simulation::law)
      .def_property_readonly("stages", &Simulation::stage_reports)
      .def_property_readonly("summary", &Simulation::summary);
}

}  // namespace granite::python
