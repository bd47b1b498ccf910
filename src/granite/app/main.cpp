#include "granite/app/commands.hpp"
#include "granite/parallel/ranks.hpp"

int main(int argc, char** argv) {
  const granite::parallel::Session mpi(argc, argv);  // MPI only when started by mpirun
  return granite::app::run_cli(argc, argv);
}
