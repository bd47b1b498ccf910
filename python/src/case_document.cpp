// A case between Python and the case reader: a nested dict of TOML values (what Case holds) turned
// into the TOML document the reader checks, and back. Where the case came from a file, every value
// the dict still holds as the file gave it keeps the file's line (so messages are the CLI's), and
// only what Python changed or added has none.
#include <fmt/format.h>
#include <fmt/ostream.h>

#include <cstdint>
#include <sstream>

#include "bindings.hpp"
#include "granite/core/binary.hpp"
#include "granite/io/case_document.hpp"
#include "granite/io/case_file.hpp"
#include "granite/io/case_overrides.hpp"

namespace granite::python {

namespace {

[[noreturn]] void fail(const CaseOrigin& origin, const std::string& path, const std::string& message) {
  throw io::CaseError(fmt::format("{}: key '{}': {}", origin.name, path, message));
}

std::string item_path(const std::string& path, std::size_t index) { return fmt::format("{}[{}]", path, index); }
std::string key_path(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

std::string type_name(py::handle v) { return py::str(py::type::of(v).attr("__name__")).cast<std::string>(); }

bool is_table(py::handle v) { return py::isinstance(v, py::module_::import("collections.abc").attr("Mapping")); }
bool is_array(py::handle v) {
  return py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v) || py::isinstance(v, py::module_::import("numpy").attr("ndarray"));
}

// A Python value as a TOML node of its own kind, visited by `put` (a table, an array, or a value).
// `original`: the file's node at this place; returned as it is when the value is still its value.
template <class Put>
void convert(py::handle v, const toml::node* original, const CaseOrigin& origin, const std::string& path, Put&& put);

toml::table table_of(py::handle v, const toml::table* original, const CaseOrigin& origin, const std::string& path) {
  // A copy of the file's table, emptied, keeps its line; its keys keep theirs (std::map keys).
  toml::table t = original ? toml::table(*original) : toml::table{};
  t.clear();
  for (const auto& item : py::reinterpret_borrow<py::object>(v).attr("items")()) {
    const py::tuple kv = item.cast<py::tuple>();
    if (!py::isinstance<py::str>(kv[0])) fail(origin, path, fmt::format("a key must be a string, got {}", type_name(kv[0])));
    const std::string key = kv[0].cast<std::string>();
    const toml::node* before = nullptr;
    toml::key name(key);
    if (original)
      if (const auto found = original->find(key); found != original->end()) before = &found->second, name = found->first;
    convert(kv[1], before, origin, key_path(path, key), [&](auto&& node) { t.insert_or_assign(name, std::forward<decltype(node)>(node)); });
  }
  return t;
}

toml::array array_of(py::handle v, const toml::array* original, const CaseOrigin& origin, const std::string& path) {
  toml::array a = original ? toml::array(*original) : toml::array{};
  a.clear();
  const py::list items = py::isinstance(v, py::module_::import("numpy").attr("ndarray")) ? py::list(v.attr("tolist")()) : py::list(py::reinterpret_borrow<py::object>(v));
  for (std::size_t k = 0; k < items.size(); ++k) {
    const toml::node* before = original && k < original->size() ? original->get(k) : nullptr;
    convert(items[k], before, origin, item_path(path, k), [&](auto&& node) { a.push_back(std::forward<decltype(node)>(node)); });
  }
  return a;
}

template <class T, class Put>
void scalar(const T& x, const toml::node* original, Put&& put) {
  if (original)
    if (const auto* same = original->as<T>(); same && same->get() == x) return put(toml::value<T>(*same));  // keeps its line
  put(toml::value<T>(x));
}

template <class Put>
void convert(py::handle v, const toml::node* original, const CaseOrigin& origin, const std::string& path, Put&& put) {
  const py::module_ datetime = py::module_::import("datetime");
  if (py::isinstance<py::bool_>(v)) return scalar(v.cast<bool>(), original, put);
  if (py::isinstance(v, py::module_::import("numbers").attr("Integral"))) {
    std::int64_t x = 0;
    try {
      x = py::int_(py::reinterpret_borrow<py::object>(v)).cast<std::int64_t>();
    } catch (const py::cast_error&) {
      fail(origin, path, "an integer beyond the 64 bits TOML holds");
    }
    return scalar(x, original, put);
  }
  if (py::isinstance(v, py::module_::import("numbers").attr("Real"))) return scalar(py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>(), original, put);
  if (py::isinstance<py::str>(v)) return scalar(v.cast<std::string>(), original, put);
  if (is_table(v)) return put(table_of(v, original ? original->as_table() : nullptr, origin, path));
  if (is_array(v)) return put(array_of(v, original ? original->as_array() : nullptr, origin, path));
  if (py::isinstance(v, datetime.attr("datetime"))) {
    if (v.attr("tzinfo").is_none() == false)
      fail(origin, path, "a date-time with a time zone is not read by any key; give a number or a string");
    const toml::date_time t{toml::date(v.attr("year").cast<int>(), v.attr("month").cast<int>(), v.attr("day").cast<int>()),
                            toml::time(v.attr("hour").cast<int>(), v.attr("minute").cast<int>(), v.attr("second").cast<int>(),
                                       v.attr("microsecond").cast<int>() * 1000)};
    return scalar(t, original, put);
  }
  if (py::isinstance(v, datetime.attr("date")))
    return scalar(toml::date(v.attr("year").cast<int>(), v.attr("month").cast<int>(), v.attr("day").cast<int>()), original, put);
  if (py::isinstance(v, datetime.attr("time")))
    return scalar(toml::time(v.attr("hour").cast<int>(), v.attr("minute").cast<int>(), v.attr("second").cast<int>(),
                             v.attr("microsecond").cast<int>() * 1000),
                  original, put);
  if (v.is_none()) fail(origin, path, "None is no TOML value: leave the key out (del case[...]) for its default");
  fail(origin, path, fmt::format("expected a TOML value (a number, string, bool, list or dict), got {}", type_name(v)));
}

py::object python_value(const toml::node& n) {
  if (const auto* t = n.as_table()) return python_table(*t);
  if (const auto* a = n.as_array()) {
    py::list l;
    for (const toml::node& e : *a) l.append(python_value(e));
    return std::move(l);
  }
  if (const auto* b = n.as_boolean()) return py::bool_(b->get());
  if (const auto* i = n.as_integer()) return py::int_(i->get());
  if (const auto* f = n.as_floating_point()) return py::float_(f->get());
  if (const auto* s = n.as_string()) return py::str(s->get());
  const py::module_ datetime = py::module_::import("datetime");
  const auto date = [&](const toml::date& d) { return datetime.attr("date")(d.year, d.month, d.day); };
  const auto time = [&](const toml::time& t) { return datetime.attr("time")(t.hour, t.minute, t.second, t.nanosecond / 1000); };
  if (const auto* d = n.as_date()) return date(d->get());
  if (const auto* t = n.as_time()) return time(t->get());
  if (const auto* dt = n.as_date_time()) {
    const toml::date_time& v = dt->get();
    if (v.offset) return py::str(fmt::format("{}", fmt::streamed(v)));  // a zone no key reads: kept as text
    return datetime.attr("datetime")(v.date.year, v.date.month, v.date.day, v.time.hour, v.time.minute, v.time.second,
                                     v.time.nanosecond / 1000);
  }
  return py::none();
}

}  // namespace

py::dict python_table(const toml::table& t) {
  py::dict d;
  for (const auto& [key, node] : t) d[py::str(std::string(key.str()))] = python_value(node);
  return d;
}

toml::table case_document(py::handle data, const CaseOrigin& origin) {
  if (!is_table(data)) throw io::CaseError(fmt::format("{}: a case is a dict of its sections, got {}", origin.name, type_name(data)));
  const std::optional<toml::table> file = origin.text ? std::optional(io::parse_case_text(*origin.text, origin.name)) : std::nullopt;
  return table_of(data, file ? &*file : nullptr, origin, "");
}

std::string toml_text(const toml::table& doc) {
  std::ostringstream out;
  out << toml::toml_formatter(doc) << '\n';
  return out.str();
}

std::uint64_t case_fingerprint(py::handle data, const CaseOrigin& origin) {
  // A case still as its file gives it has the fingerprint `granite run` gives the file, so either
  // resumes the other's checkpoints; an edited one, its TOML text's.
  if (origin.text && python_table(io::parse_case_text(*origin.text, origin.name)).equal(py::reinterpret_borrow<py::object>(data)))
    return fnv1a(*origin.text + io::fingerprint_text({}));
  return fnv1a(toml_text(case_document(data, origin)));
}

engine::Setup read_setup(py::handle data, const CaseOrigin& origin, bool generate_packings) {
  const toml::table doc = case_document(data, origin);
  return io::read_case_document(doc, io::CaseSource{origin.name, origin.default_name, origin.folder}, generate_packings);
}

}  // namespace granite::python
