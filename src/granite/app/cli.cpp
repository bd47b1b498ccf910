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
#include "granite/parallel/ranks.hpp"

namespace granite::app {

namespace {
// The longest message printed: values quoted in it are clipped already; this bounds the rest.
constexpr std::size_t max_message = 2000;

// Reports a failure (`text` starts "granite: ") and gives the exit code. In an MPI run, a
// failure every rank met at once (a case error, a fault found in data they share) is said once,
// by rank 0; one that a rank met alone is said by it, and it ends every rank with the same code.
int fail(int code, const std::string& text) {
  parallel::Ranks& group = parallel::ranks();
  if (group.distributed()) {
    std::string what = text.substr(std::string("granite: ").size());
    if (!what.empty() && what.back() == '\n') what.pop_back();
    group.end_all_if_alone(code, what);
  }
  if (group.root()) fmt::print(stderr, "{}", text);
  return code;
}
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
  app.parse_complete_callback([&app] {
    if (parallel::ranks().distributed() && !app.got_subcommand("run"))
      throw InputError("under mpirun only `granite run` shares its work among the ranks: run the other commands as one process");
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(exit_bad_input, fmt::format("granite: {}\n", clipped(e.what(), max_message)));
  } catch (const InputError& e) {
    return fail(exit_bad_input, fmt::format("granite: {}\n", clipped(e.what(), max_message)));
  } catch (const engine::NumericalFault& e) {
    return fail(exit_numerical_fault, fmt::format("granite: numerical fault: {}\n", clipped(e.what(), max_message)));
  } catch (const CommandFailed& e) {
    return fail(e.code, fmt::format("granite: {}\n", clipped(e.what(), max_message)));
  } catch (const engine::Interrupted& e) {
    return fail(exit_interrupted, fmt::format("granite: {}\n", clipped(e.what(), max_message)));
  } catch (const std::invalid_argument& e) {
    return fail(exit_bad_input, fmt::format("granite: {}\n", clipped(e.what(), max_message)));
  } catch (const io::OutputError& e) {
    return fail(exit_bad_input, fmt::format("granite: {}\n", clipped(e.what(), max_message)));
  } catch (const std::filesystem::filesystem_error& e) {
    return fail(exit_bad_input, fmt::format("granite: {}\n", clipped(e.what(), max_message)));
  } catch (const OutOfMemory& e) {
    return fail(exit_bad_input, fmt::format("granite: out of memory: {}\n", clipped(e.what(), max_message)));
  } catch (const std::bad_alloc&) {
    return fail(exit_bad_input, fmt::format("granite: out of memory: an allocation failed (the case needs more memory than this machine "
                       "gives it; make it smaller)\n"));
  } catch (const std::exception& e) {
    return fail(exit_bad_input, fmt::format("granite: error: {}\n", clipped(e.what(), max_message)));
  } catch (...) {
    return fail(exit_bad_input, fmt::format("granite: error: an unknown exception ended the command\n"));
  }
  return exit_ok;
}

}  // namespace granite::app
