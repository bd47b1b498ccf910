// granite._core: the compiled part of the granite Python module (docs/python.md). The package's
// Python files (python/granite/) give the API its shape; this gives them the case reader, the
// calibration, the studies and the simulation, and turns Granite's errors into Python exceptions
// with the command line's messages.
#include <fmt/format.h>

#include "bindings.hpp"
#include "granite/app/commands.hpp"
#include "granite/core/binary.hpp"
#include "granite/engine/fault.hpp"
#include "granite/engine/law_registry.hpp"
#include "granite/io/case_document.hpp"
#include "granite/io/case_file.hpp"
#include "granite/io/files.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::python {

namespace {

template <class Json>
py::object from_json(const Json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

std::optional<std::string> text_of(const py::object& value) {
  if (value.is_none()) return std::nullopt;
  return py::str(value).cast<std::string>();
}

}  // namespace

}  // namespace granite::python

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  using namespace granite;
  using namespace granite::python;
  m.doc() = "The compiled part of the granite module; use the granite package (docs/python.md).";
  m.attr("version") = GRANITE_VERSION;

  static py::exception<app::InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<io::CaseError> case_error(m, "CaseError", input_error.ptr());
  static py::exception<CheckpointError> checkpoint_error(m, "CheckpointError", input_error.ptr());
  static py::exception<engine::NumericalFault> numerical_fault(m, "NumericalFault", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::CaseError& e) {
      case_error(e.what());
    } catch (const CheckpointError& e) {
      checkpoint_error(e.what());
    } catch (const engine::NumericalFault& e) {
      numerical_fault(e.what());
    } catch (const app::InputError& e) {
      input_error(e.what());
    } catch (const io::OutputError& e) {
      input_error(e.what());
    } catch (const std::invalid_argument& e) {
      input_error(e.what());
    }
  });

  m.def("read_case_file", [](const std::string& file) {
    // The text and the case as a dict; a syntax error is the reader's CaseError.
    const std::string text = io::read_case_file_text(file);
    return py::make_tuple(python_table(io::parse_case_text(text, file)), text);
  });
  m.def("to_toml", [](py::object data, const py::dict& origin) { return toml_text(case_document(data, origin_of(origin))); });
  m.def("check_case", [](py::object data, const py::dict& origin) {
    const engine::Setup setup = read_setup(data, origin_of(origin), false);
    return py::cast(setup.warnings);
  });

  m.def(
      "calibrate",
      [](py::object young, py::object poisson, py::object radius, py::object pressure, py::object contacts_per_cell,
         py::object coordination, py::object solid_fraction, py::object friction_angle) {
        app::CalibrationRequest r;
        r.young = text_of(young), r.poisson = text_of(poisson), r.radius = text_of(radius), r.pressure = text_of(pressure);
        r.contacts_per_cell = text_of(contacts_per_cell), r.coordination = text_of(coordination);
        r.solid_fraction = text_of(solid_fraction), r.friction_angle = text_of(friction_angle);
        r.keywords = true;
        return from_json(app::calibrate(r));
      },
      py::arg("young") = py::none(), py::arg("poisson") = py::none(), py::arg("radius") = py::none(),
      py::arg("pressure") = py::none(), py::arg("contacts_per_cell") = py::none(), py::arg("coordination") = py::none(),
      py::arg("solid_fraction") = py::none(), py::arg("friction_angle") = py::none());

  m.def(
      "study",
      [](const std::string& which, const std::string& packing, std::size_t particles, std::uint64_t seed, double strain,
         bool free_runs, const std::vector<double>& amplitudes, double rolling_friction, const std::string& out, bool force) {
        app::StudyRequest r;
        r.which = which, r.packing = packing, r.particles = particles, r.seed = seed, r.final_strain = strain;
        r.free_runs = free_runs, r.amplitudes = amplitudes, r.rolling_friction = rolling_friction, r.out = out, r.force = force;
        r.command = false;
        nlohmann::json summary;
        {
          py::gil_scoped_release released;
          summary = app::run_study(r);
        }
        return from_json(summary);
      },
      py::arg("which"), py::arg("packing"), py::arg("particles"), py::arg("seed"), py::arg("strain"), py::arg("free_runs"),
      py::arg("amplitudes"), py::arg("rolling_friction"), py::arg("out"), py::arg("force"));

  m.def("law_histories", [] {
    py::dict laws;
    for (const engine::LawEntry* law : engine::laws()) {
      py::list fields;
      for (const contact::HistoryFieldInfo& f : law->history)
        fields.append(py::make_tuple(std::string(f.name), f.bytes / sizeof(double), std::string(f.doc)));
      laws[py::str(std::string(law->name))] = fields;
    }
    return laws;
  });

  // A script under mpirun shares each Simulation's run among the processes (docs/python.md, "Many
  // processes"): mpi4py starts MPI, and the module joins it.
  m.attr("built_with_mpi") = parallel::built_with_mpi();
  m.def("join_mpi", [] { return parallel::join_running_mpi(); });
  m.def("rank", [] { return parallel::ranks().rank(); });
  m.def("ranks", [] { return parallel::ranks().size(); });

  define_simulation(m);
}
