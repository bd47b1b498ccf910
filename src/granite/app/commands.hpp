#pragma once
// Each `granite` sub-command registers itself on the CLI11 application; main() only dispatches.
#include <CLI/CLI.hpp>

#include <stdexcept>
#include <string>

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

// Thrown by a command that ran to its end but failed in part (a sweep some of whose members
// failed); main() prints the message and exits with `code`.
struct CommandFailed : std::runtime_error {
  CommandFailed(int exit_code, const std::string& message) : std::runtime_error(message), code(exit_code) {}
  int code;
};

// A word of a shell command, quoted when the shell would change it (a command shown to the user).
std::string shell_word(const std::string& word);

void add_calibrate_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_study_command(CLI::App& app);
void add_laws_command(CLI::App& app);
void add_keys_command(CLI::App& app);

// Runs the full command line (main() and tests share it); returns the exit code.
int run_cli(int argc, const char* const* argv);

}  // namespace granite::app
