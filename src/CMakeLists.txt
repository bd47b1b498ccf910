# The core library: everything but the command line.
file(GLOB_RECURSE granite_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/granite/*.cpp)
list(FILTER granite_sources EXCLUDE REGEX "/granite/app/")
add_library(granite_core STATIC ${granite_sources})
# Installed and exported as granite::granite (libgranite.a; the top-level CMakeLists.txt installs it).
set_target_properties(granite_core PROPERTIES OUTPUT_NAME granite EXPORT_NAME granite)
target_include_directories(granite_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_definitions(granite_core PUBLIC GRANITE_VERSION="${PROJECT_VERSION}")
target_link_libraries(granite_core PUBLIC fmt::fmt nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus OpenMP::OpenMP_CXX)
if(GRANITE_MPI)
  target_link_libraries(granite_core PUBLIC MPI::MPI_CXX)
  target_compile_definitions(granite_core PRIVATE GRANITE_MPI)
endif()

# The thin command line on top; its commands live in a library too so tests can call them.
file(GLOB granite_app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/granite/app/*.cpp)
list(FILTER granite_app_sources EXCLUDE REGEX "/main\\.cpp$")
add_library(granite_app STATIC ${granite_app_sources})
target_link_libraries(granite_app PUBLIC granite_core CLI11::CLI11)

add_executable(granite granite/app/main.cpp)
target_link_libraries(granite PRIVATE granite_app)
set_target_properties(granite PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# The plotting scripts, copied to <build>/share/granite: build/granite finds them there, beside
# itself, as an installed <prefix>/bin/granite finds <prefix>/share/granite (app/plotting.hpp), and
# neither reads the source tree. configure_file reconfigures when a script changes: no stale copy.
set(granite_plot_scripts ${PROJECT_SOURCE_DIR}/scripts/plot_study.py ${PROJECT_SOURCE_DIR}/scripts/plot_impacts.py
                         ${PROJECT_SOURCE_DIR}/scripts/plot_cyclic.py)
foreach(script IN LISTS granite_plot_scripts)
  get_filename_component(script_name ${script} NAME)
  configure_file(${script} ${PROJECT_BINARY_DIR}/share/granite/${script_name} COPYONLY)
endforeach()
set(granite_plot_scripts ${granite_plot_scripts} PARENT_SCOPE)
