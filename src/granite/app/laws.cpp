// `granite laws`: the contact laws and every `[law]` key, from the laws' own schemas (the table
// of docs/case-file.md).
#include <fmt/format.h>

#include "granite/app/commands.hpp"
#include "granite/io/law_reference.hpp"

namespace granite::app {

void add_laws_command(CLI::App& app) {
  CLI::App* laws = app.add_subcommand("laws", "List the contact laws and their [law] keys (a Markdown table)");
  laws->callback([] { fmt::print("{}", io::law_reference_table()); });
}

}  // namespace granite::app
