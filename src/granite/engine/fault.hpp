#pragma once
// A run that can no longer give meaningful results stops with one of these: the message says
// what happened, where, and what to change. The command line exits 3 (docs/output.md).
#include <stdexcept>

namespace granite::engine {

struct NumericalFault : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A fault one rank of an MPI run found alone, in data no other rank holds: the ranks cannot
// share the state at it (a fault.bin), and that rank ends them all (app/cli.cpp).
struct RankFault : NumericalFault {
  using NumericalFault::NumericalFault;
};

}  // namespace granite::engine
