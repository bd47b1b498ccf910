# granite_bench: the B1 / B2 benchmarks (bench/README.md). Generated files (the B2 packing)
# go to this build directory, never to the source tree.
option(GRANITE_BENCH "Build the benchmark programme granite_bench" ON)
if(NOT GRANITE_BENCH)
  return()
endif()

# OpenMP (omp_set_num_threads for --threads) comes with granite_core, which links it PUBLIC.
add_executable(granite_bench granite_bench.cpp)
target_link_libraries(granite_bench PRIVATE granite_core CLI11::CLI11)
target_compile_definitions(granite_bench PRIVATE GRANITE_BENCH_DATA_DIR="${CMAKE_CURRENT_BINARY_DIR}")
