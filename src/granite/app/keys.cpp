// `granite keys`: every case-file key, section by section, from the declared schemas: the
// reference tables of docs/case-file.md, each between the markers the docs hold it in.
#include <fmt/format.h>

#include "granite/app/commands.hpp"
#include "granite/io/case_reference.hpp"

namespace granite::app {

void add_keys_command(CLI::App& app) {
  CLI::App* keys = app.add_subcommand("keys", "List every case-file key by section (the Markdown tables of docs/case-file.md)");
  keys->callback([] { fmt::print("{}", io::case_reference()); });
}

}  // namespace granite::app
