#pragma once
// The parts of the granite Python module (_core), shared between its files: the case between a
// Python dict and the case reader (case_document.cpp), the simulation a script drives
// (simulation.cpp) and the module's definitions (module.cpp).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <toml++/toml.h>

#include <cstdint>
#include <optional>
#include <string>

#include "granite/engine/setup.hpp"

namespace granite::python {

namespace py = pybind11;

// Where a case came from: the name messages give it (its file, or "case"), the file's text when it
// was read from one (so unchanged values keep their lines), the folder its relative paths are
// from, and its name where it gives none (the file's stem).
struct CaseOrigin {
  std::string name = "case";
  std::optional<std::string> text;
  std::string folder;
  std::string default_name = "case";
};

// The origin as the Python layer passes it: a dict of name, text, folder and default_name.
CaseOrigin origin_of(const py::dict& origin);

py::dict python_table(const toml::table& t);
// The case as the TOML document the reader checks; CaseError for a value TOML cannot hold.
toml::table case_document(py::handle data, const CaseOrigin& origin);
std::string toml_text(const toml::table& doc);
// What a checkpoint of this case is tied to (io/checkpoint.hpp).
std::uint64_t case_fingerprint(py::handle data, const CaseOrigin& origin);
// The case checked in full (CaseError) and, with `generate_packings`, its packing built.
engine::Setup read_setup(py::handle data, const CaseOrigin& origin, bool generate_packings);

void define_simulation(py::module_& m);

}  // namespace granite::python
