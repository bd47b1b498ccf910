// A case between Python and the case reader: a nested dict of TOML values (what Case holds) turned
// into the TOML document the reader checks, and back. Where the case came from a file, every value
// the dict still holds as the file gave it keeps the file's line (so messages are the CLI's), and
// only what Python changed or added has none.
#include <fmt/format.h>
#include <fmt/ostream.h>

#include <bit>
#include <cstdint>
#include <type_traits>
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
  return py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v) ||
         py::isinstance(v, py::module_::import("numpy").attr("ndarray"));
}

// A Python value as a new TOML node of its own kind (a table, an array or a value), handed to `put`.
template <class Put>
void convert(py::handle v, const CaseOrigin& origin, const std::string& path, Put&& put);

py::list items_of(py::handle v) {
  if (py::isinstance(v, py::module_::import("numpy").attr("ndarray"))) return py::list(v.attr("tolist")());
  return py::list(py::reinterpret_borrow<py::object>(v));
}

// Makes `t` hold the dict's keys and values, leaving in place (with their lines) the nodes that
// already hold them: toml++ copies no source region with a node, so a file's lines live only in
// the nodes its parse made.
void patch_table(toml::table& t, py::handle v, const CaseOrigin& origin, const std::string& path);
void patch_array(toml::array& a, py::handle v, const CaseOrigin& origin, const std::string& path);

// Whether node `n` now holds `v`: patched in place where both are tables or arrays, untouched
// where it is the same value; false where it must be replaced.
bool patch(toml::node& n, py::handle v, const CaseOrigin& origin, const std::string& path) {
  if (is_table(v)) {
    if (toml::table* t = n.as_table()) return patch_table(*t, v, origin, path), true;
    return false;
  }
  if (is_array(v)) {
    if (toml::array* a = n.as_array()) return patch_array(*a, v, origin, path), true;
    return false;
  }
  bool same = false;
  convert(v, origin, path, [&](auto&& node) {
    using N = std::decay_t<decltype(node)>;
    if constexpr (requires { node.get(); })
      if (const auto* old = n.as<typename N::value_type>()) {
        if constexpr (std::is_same_v<typename N::value_type, double>)  // bit for bit: a NaN is its own value
          same = std::bit_cast<std::uint64_t>(old->get()) == std::bit_cast<std::uint64_t>(node.get());
        else
          same = old->get() == node.get();
      }
  });
  return same;
}

void patch_table(toml::table& t, py::handle v, const CaseOrigin& origin, const std::string& path) {
  const py::object mapping = py::reinterpret_borrow<py::object>(v);
  std::vector<std::string> gone;
  for (const auto& [key, node] : t)
    if (!mapping.contains(py::str(std::string(key.str())))) gone.emplace_back(key.str());
  for (const std::string& key : gone) t.erase(key);
  for (const auto& item : mapping.attr("items")()) {
    const py::tuple kv = item.cast<py::tuple>();
    if (!py::isinstance<py::str>(kv[0])) fail(origin, path, fmt::format("a key must be a string, got {}", type_name(kv[0])));
    const std::string key = kv[0].cast<std::string>();
    if (toml::node* n = t.get(key); n && patch(*n, kv[1], origin, key_path(path, key))) continue;
    convert(kv[1], origin, key_path(path, key),
            [&](auto&& node) { t.insert_or_assign(key, std::forward<decltype(node)>(node)); });
  }
}

void patch_array(toml::array& a, py::handle v, const CaseOrigin& origin, const std::string& path) {
  const py::list items = items_of(v);
  if (a.size() > items.size()) a.erase(a.cbegin() + static_cast<std::ptrdiff_t>(items.size()), a.cend());
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (k < a.size() && patch(*a.get(k), items[k], origin, item_path(path, k))) continue;
    convert(items[k], origin, item_path(path, k), [&](auto&& node) {
      if (k < a.size())
        a.replace(a.cbegin() + static_cast<std::ptrdiff_t>(k), std::forward<decltype(node)>(node));
      else
        a.push_back(std::forward<decltype(node)>(node));
    });
  }
}

template <class Put>
void convert(py::handle v, const CaseOrigin& origin, const std::string& path, Put&& put) {
  const py::module_ datetime = py::module_::import("datetime");
  if (py::isinstance<py::bool_>(v)) return put(toml::value<bool>(v.cast<bool>()));
  if (py::isinstance(v, py::module_::import("numbers").attr("Integral"))) {
    std::int64_t x = 0;
    try {
      x = py::int_(py::reinterpret_borrow<py::object>(v)).cast<std::int64_t>();
    } catch (const py::cast_error&) {
      fail(origin, path, "an integer beyond the 64 bits TOML holds");
    }
    return put(toml::value<std::int64_t>(x));
  }
  if (py::isinstance(v, py::module_::import("numbers").attr("Real")))
    return put(toml::value<double>(py::float_(py::reinterpret_borrow<py::object>(v)).cast<double>()));
  if (py::isinstance<py::str>(v)) return put(toml::value<std::string>(v.cast<std::string>()));
  if (is_table(v)) {
    toml::table t;
    patch_table(t, v, origin, path);
    return put(std::move(t));
  }
  if (is_array(v)) {
    toml::array a;
    patch_array(a, v, origin, path);
    return put(std::move(a));
  }
  const auto time_of = [](py::handle t) {
    return toml::time(t.attr("hour").cast<int>(), t.attr("minute").cast<int>(), t.attr("second").cast<int>(),
                      t.attr("microsecond").cast<int>() * 1000);
  };
  const auto date_of = [](py::handle d) {
    return toml::date(d.attr("year").cast<int>(), d.attr("month").cast<int>(), d.attr("day").cast<int>());
  };
  if (py::isinstance(v, datetime.attr("datetime"))) {
    if (!v.attr("tzinfo").is_none())
      fail(origin, path, "a date-time with a time zone is not read by any key; give a number or a string");
    return put(toml::value<toml::date_time>(toml::date_time{date_of(v), time_of(v)}));
  }
  if (py::isinstance(v, datetime.attr("date"))) return put(toml::value<toml::date>(date_of(v)));
  if (py::isinstance(v, datetime.attr("time"))) return put(toml::value<toml::time>(time_of(v)));
  if (v.is_none()) fail(origin, path, "None is no TOML value: leave the key out (del case[...]) for its default");
  fail(origin, path, fmt::format("expected a TOML value (a number, string, bool, list or dict), got {}", type_name(v)));
}

py::object python_value(const toml::node& n) {
  if (const auto* t = n.as_table()) return python_table(*t);
  if (const auto* a = n.as_array()) {
    py::list l;
    for (const toml::node& e : *a) l.append(python_value(e));
    return l;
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

CaseOrigin origin_of(const py::dict& o) {
  CaseOrigin origin;
  origin.name = o["name"].cast<std::string>();
  if (!o["text"].is_none()) origin.text = o["text"].cast<std::string>();
  origin.folder = o["folder"].cast<std::string>();
  origin.default_name = o["default_name"].cast<std::string>();
  return origin;
}

py::dict python_table(const toml::table& t) {
  py::dict d;
  for (const auto& [key, node] : t) d[py::str(std::string(key.str()))] = python_value(node);
  return d;
}

toml::table case_document(py::handle data, const CaseOrigin& origin) {
  if (!is_table(data))
    throw io::CaseError(fmt::format("{}: a case is a dict of its sections, got {}", origin.name, type_name(data)));
  toml::table doc = origin.text ? io::parse_case_text(*origin.text, origin.name) : toml::table{};
  patch_table(doc, data, origin, "");
  return doc;
}

std::string toml_text(const toml::table& doc) {
  std::ostringstream out;
  out << toml::toml_formatter(doc) << '\n';
  return out.str();
}

std::uint64_t case_fingerprint(py::handle data, const CaseOrigin& origin) {
  // A case still as its file gives it has the fingerprint `granite run` gives the file, so either
  // resumes the other's checkpoints; an edited one, that of its TOML text (to_toml).
  if (origin.text && python_table(io::parse_case_text(*origin.text, origin.name)).equal(py::reinterpret_borrow<py::object>(data)))
    return fnv1a(*origin.text + io::fingerprint_text({}));
  return fnv1a(toml_text(case_document(data, origin)) + io::fingerprint_text({}));
}

engine::Setup read_setup(py::handle data, const CaseOrigin& origin, bool generate_packings) {
  const toml::table doc = case_document(data, origin);
  return io::read_case_document(doc, io::CaseSource{origin.name, origin.default_name, origin.folder}, generate_packings);
}

}  // namespace granite::python
