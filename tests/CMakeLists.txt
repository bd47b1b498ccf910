find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB_RECURSE granite_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER granite_test_sources EXCLUDE REGEX "/install/consumer/")  # its own project (Install test below)
add_executable(granite_tests ${granite_test_sources})
target_link_libraries(granite_tests PRIVATE granite_app GTest::gtest_main GTest::gmock)
target_include_directories(granite_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(granite_tests PRIVATE GRANITE_BINARY="$<TARGET_FILE:granite>"
                                                 GRANITE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(granite_tests granite)
gtest_discover_tests(granite_tests DISCOVERY_TIMEOUT 60)

# Installs this build into <build>/install-test/prefix and builds tests/install/consumer against
# it (check_install.cmake). Not under the sanitizers: libgranite.a then needs the ASan/UBSan
# runtimes, which a consumer built with plain flags does not link.
if(NOT GRANITE_SANITIZE)
  add_test(NAME Install.ConsumerFindsThePackage
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${PROJECT_BINARY_DIR}/install-test
                   -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/install/consumer -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                   -DVERSION=${PROJECT_VERSION} -DPYTHON=${GRANITE_PYTHON_EXECUTABLE} -DPYTHON_DIR=${GRANITE_PYTHON_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.cmake)
  set_tests_properties(Install.ConsumerFindsThePackage PROPERTIES TIMEOUT 300)
endif()

# Runs a small case with VTK output and reads it back with VTK's own Python readers (python3-vtk9,
# a declared dependency: the test fails, saying so, without it).
add_test(NAME Vtk.SnapshotsReadWholeWithVtksReaders
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/vtk/check_snapshots.py $<TARGET_FILE:granite>
                 ${CMAKE_CURRENT_BINARY_DIR}/vtk-snapshots ${CMAKE_CURRENT_SOURCE_DIR}/vtk/periodic.toml
                 ${CMAKE_CURRENT_SOURCE_DIR}/vtk/walls.toml)
set_tests_properties(Vtk.SnapshotsReadWholeWithVtksReaders PROPERTIES TIMEOUT 120)

# docs/tutorial.md, run as a reader would (every file written, every command run) with the physics
# it quotes checked. Not under the sanitizers: its runs are the length a physical test needs
# (half a minute here, ten times that there), and the shorter tests cover the same code.
if(NOT GRANITE_SANITIZE)
  add_test(NAME Tutorial.CommandsRunAndGiveThePhysics
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_tutorial.py $<TARGET_FILE:granite>
                   ${PROJECT_SOURCE_DIR}/docs/tutorial.md ${CMAKE_CURRENT_BINARY_DIR}/tutorial)
  set_tests_properties(Tutorial.CommandsRunAndGiveThePhysics PROPERTIES TIMEOUT 300)
endif()

# Every document section a tracked file cites (a .md file, then the section in quotes) exists; nothing cites a folder
# outside the checkout or a tracker issue.
add_test(NAME Docs.ReferencesResolveInsideTheProject
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_references.py ${PROJECT_SOURCE_DIR})

# One run on many processes (tests/mpi): mpirun with 1 to 4 ranks, oversubscribed on a machine
# with fewer cores, against one process. Where the build has MPI (GRANITE_MPI).
if(GRANITE_MPI)
  add_test(NAME Mpi.RanksGiveTheBitsOfOneProcess COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
           ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_ranks.py WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(Mpi.RanksGiveTheBitsOfOneProcess PROPERTIES TIMEOUT 1200
                       ENVIRONMENT "GRANITE_BINARY=$<TARGET_FILE:granite>;GRANITE_MPIEXEC=${MPIEXEC_EXECUTABLE};PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  # A Python script under mpirun (mpi4py): the module's runs shared among the processes.
  if(GRANITE_PYTHON)
    add_test(NAME Mpi.PythonScriptsShareTheirRuns COMMAND ${GRANITE_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
             ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_python_ranks.py WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(Mpi.PythonScriptsShareTheirRuns PROPERTIES TIMEOUT 900
                         ENVIRONMENT "GRANITE_BINARY=$<TARGET_FILE:granite>;GRANITE_MPIEXEC=${MPIEXEC_EXECUTABLE};PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  endif()
endif()

# The Python module's tests (tests/python, pytest), one CTest test per file so they run in
# parallel, with Debian's interpreter (the one the module is built for, not a pyenv or venv
# python3 first on PATH) and the module from the build tree.
if(GRANITE_PYTHON)
  file(GLOB granite_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(test_file IN LISTS granite_python_tests)
    get_filename_component(test_name ${test_file} NAME_WE)
    add_test(NAME Python.${test_name} COMMAND ${GRANITE_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(Python.${test_name} PROPERTIES TIMEOUT 600
                         ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;GRANITE_BINARY=$<TARGET_FILE:granite>;GRANITE_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
