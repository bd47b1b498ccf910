#include <fmt/format.h>

#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <new>

#include "granite/app/commands.hpp"
#include "granite/core/clip.hpp"
#include "granite/core/memory.hpp"
#include "granite/engine/runner.hpp"
#include "granite/io/files.hpp"

namespace granite::app {

namespace {
// The longest message printed: values quoted in it are clipped already; this bounds the rest.
constexpr std::size_t max_message = 2000;
}  // namespace

int run_cli(int argc, const char* const* argv) {
  CLI::App app{"Granite: discrete element simulation of granular materials", "granite"};
  app.set_version_flag("--version", std::string(GRANITE_VERSION));
  app.require_subcommand(1);
  app.fallthrough();  // --threads may follow the command: granite run case.toml --threads 2
  app.add_option_function<int>("--threads", [](int threads) { omp_set_num_threads(threads); },
                               "threads for the engine (default: OMP_NUM_THREADS, else every core); results do not depend on it")
      ->check(CLI::Range(1, 4096));
  add_calibrate_command(app);
  add_run_command(app);
  add_sweep_command(app);
  add_study_command(app);
  add_laws_command(app);
  add_keys_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    fmt::print(stderr, "granite: {}\n", clipped(e.what(), max_message));
    return exit_bad_input;
  } catch (const InputError& e) {
    fmt::print(stderr, "granite: {}\n", clipped(e.what(), max_message));
    return exit_bad_input;
  } catch (const engine::NumericalFault& e) {
    fmt::print(stderr, "granite: numerical fault: {}\n", clipped(e.what(), max_message));
    return exit_numerical_fault;
  } catch (const CommandFailed& e) {
    fmt::print(stderr, "granite: {}\n", clipped(e.what(), max_message));
    return e.code;
  } catch (const engine::Interrupted& e) {
    fmt::print(stderr, "granite: {}\n", clipped(e.what(), max_message));
    return exit_interrupted;
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "granite: {}\n", clipped(e.what(), max_message));
    return exit_bad_input;
  } catch (const io::OutputError& e) {
    fmt::print(stderr, "granite: {}\n", clipped(e.what(), max_message));
    return exit_bad_input;
  } catch (const std::filesystem::filesystem_error& e) {
    fmt::print(stderr, "granite: {}\n", clipped(e.what(), max_message));
    return exit_bad_input;
  } catch (const OutOfMemory& e) {
    fmt::print(stderr, "granite: out of memory: {}\n", clipped(e.what(), max_message));
    return exit_bad_input;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "granite: out of memory: an allocation failed (the case needs more memory than this machine "
                       "gives it; make it smaller)\n");
    return exit_bad_input;
  } catch (const std::exception& e) {
    fmt::print(stderr, "granite: error: {}\n", clipped(e.what(), max_message));
    return exit_bad_input;
  } catch (...) {
    fmt::print(stderr, "granite: error: an unknown exception ended the command\n");
    return exit_bad_input;
  }
  return exit_ok;
}

}  // namespace granite::app
