#pragma once
// Each `granite` sub-command registers itself on the CLI11 application; main() only dispatches.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>
#include <cstdint>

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

// `granite calibrate`'s values, as given (each a number with or without a unit, as on the command
// line); absent: not given. `keywords`: messages name them as keywords (young) rather than flags
// (--young), for the Python module.
struct CalibrationRequest {
  std::optional<std::string> young, poisson, radius, pressure;
  std::optional<std::string> contacts_per_cell;           // FCC: 12 or 24 (default 24)
  std::optional<std::string> coordination, solid_fraction;  // a general packing instead
  std::optional<std::string> friction_angle;
  bool keywords = false;
};
// What `granite calibrate --json` prints, all values SI. Throws InputError.
nlohmann::ordered_json calibrate(const CalibrationRequest& request);

// `granite study WHICH`'s options. `command`: the command line's defaults (an output directory
// results/..., progress on stderr, the plots, a closing line); without it, the Python module's:
// files only where `out` is given, no progress, no plots. Returns the study's summary.json.
// Throws InputError.
struct StudyRequest {
  std::string which;  // paper, cyclic or impacts
  std::string out;
  std::string packing = "fcc";
  std::size_t particles = 0;  // default 2000 (paper), 1000 (cyclic)
  std::uint64_t seed = 1;
  double final_strain = 0.005;
  bool free_runs = true;
  bool force = false;
  std::vector<double> amplitudes;  // cyclic: absent = the study's own
  double rolling_friction = 0.0;   // paper, cyclic: mu_r of an epsd rolling resistance; 0 = none
  bool command = true;
};
nlohmann::json run_study(const StudyRequest& request);

void add_calibrate_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_study_command(CLI::App& app);
void add_laws_command(CLI::App& app);
void add_keys_command(CLI::App& app);

// Runs the full command line (main() and tests share it); returns the exit code.
int run_cli(int argc, const char* const* argv);

}  // namespace granite::app
