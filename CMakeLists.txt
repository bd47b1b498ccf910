cmake_minimum_required(VERSION 3.25)
project(granite VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# The contact pass is written to vectorise; -march=native lets it use the machine's widest vectors
# (AVX-512 where there is one). Turn it off to build a binary for another machine.
option(GRANITE_NATIVE "Compile for this machine's CPU (-march=native); the binary may not run elsewhere" ON)
option(GRANITE_TESTS "Build the test suite" ON)
option(GRANITE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRANITE_FUZZ "Build the libFuzzer targets (clang; implies the sanitizers)" OFF)
# The Python module (python/, docs/python.md): pybind11 from Debian's pybind11-dev, for /usr/bin/python3.
# Not under the sanitizers: an interpreter would need their runtimes preloaded.
option(GRANITE_PYTHON "Build the granite Python module" ON)
if(GRANITE_FUZZ)
  set(GRANITE_SANITIZE ON)
  set(GRANITE_PYTHON OFF)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(OpenMP REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
# Only IEEE basic operations, each rounded once (no fused multiply-add contraction), so that a
# contact computed in a vector lane and one computed by scalar code give the same bits: results
# do not depend on where a contact falls in the list. sqrt without errno, and no floating-point
# traps (Granite never enables them), let sqrt and branch-free selects vectorise; neither
# changes a result.
add_compile_options(-ffp-contract=off -fno-math-errno -fno-trapping-math)
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native GRANITE_HAS_MARCH_NATIVE)
if(GRANITE_NATIVE AND GRANITE_HAS_MARCH_NATIVE)
  add_compile_options(-march=native)
endif()
if(GRANITE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(GRANITE_SANITIZE)
  set(GRANITE_PYTHON OFF)
endif()
if(GRANITE_PYTHON)
  # The module links the same library objects as the command line, so both give the same bits;
  # a shared module needs them position-independent (which changes no floating-point operation).
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)  # inline as a static build does
  # The library's symbols hidden: inside the module its calls are then direct (no PLT, no GOT),
  # as in the executable, and the module exports only its entry point.
  set(CMAKE_CXX_VISIBILITY_PRESET hidden)
  set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
endif()

# MPI (Open MPI from Debian's libopenmpi-dev): one run over many processes, `mpirun -n P granite run`
# (docs/architecture.md, "Many processes"). Off where Open MPI is missing (one process, as before),
# and under the sanitizers, which would report the MPI library's own allocations.
option(GRANITE_MPI "Build with MPI where Open MPI is found" ON)
if(GRANITE_SANITIZE)
  set(GRANITE_MPI OFF)
endif()
if(GRANITE_MPI)
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    message(STATUS "MPI not found: building for one process (scripts/install-deps.sh installs Open MPI)")
    set(GRANITE_MPI OFF)
  endif()
endif()

include(GNUInstallDirs)
add_subdirectory(src)
if(GRANITE_PYTHON)
  add_subdirectory(python)
endif()
if(GRANITE_FUZZ)
  add_subdirectory(fuzz)
endif()
add_subdirectory(bench)  # granite_bench, unless -DGRANITE_BENCH=OFF (bench/CMakeLists.txt)
if(GRANITE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# `cmake --install build --prefix P` (make install PREFIX=P): bin/granite, lib/libgranite.a with
# include/granite/ (the headers but app/, which is the command line), share/granite/ (the plotting
# scripts), and the CMake package lib/cmake/granite: find_package(granite) gives granite::granite.
install(TARGETS granite RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS granite_core EXPORT graniteTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY src/granite/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/granite
        FILES_MATCHING PATTERN "*.hpp" PATTERN "app" EXCLUDE)
install(FILES ${granite_plot_scripts} DESTINATION ${CMAKE_INSTALL_DATADIR}/granite)
set(granite_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/granite)
install(EXPORT graniteTargets NAMESPACE granite:: DESTINATION ${granite_cmake_dir})
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/graniteConfig.cmake.in ${PROJECT_BINARY_DIR}/graniteConfig.cmake
                              INSTALL_DESTINATION ${granite_cmake_dir})
# 0.x: a minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/graniteConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/graniteConfig.cmake ${PROJECT_BINARY_DIR}/graniteConfigVersion.cmake
        DESTINATION ${granite_cmake_dir})
