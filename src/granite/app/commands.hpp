#pragma once
// Each `granite` sub-command registers itself on the CLI11 application; main() only dispatches.
#include <CLI/CLI.hpp>

#include <stdexcept>

namespace granite::app {

// Exit codes shared by every command.
inline constexpr int exit_ok = 0;
inline constexpr int exit_bad_input = 2;  // malformed flag, value, unit or case file
inline constexpr int exit_numerical_fault = 3;  // engine::NumericalFault
inline constexpr int exit_interrupted = 130;    // SIGINT/SIGTERM: a checkpoint was written

// Thrown by a command for input that parsed but is not acceptable; main() prints it, exits 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

void add_calibrate_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_study_command(CLI::App& app);
void add_laws_command(CLI::App& app);
void add_keys_command(CLI::App& app);

// Runs the full command line (main() and tests share it); returns the exit code.
int run_cli(int argc, const char* const* argv);

}  // namespace granite::app
