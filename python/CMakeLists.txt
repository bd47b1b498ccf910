# The granite Python module: the compiled part granite/_core (pybind11) and the package's Python
# files, laid out in <build>/python/granite so that PYTHONPATH=<build>/python imports it from the
# build tree, and installed under the prefix where Debian's python3 looks (GRANITE_PYTHON_DIR).
# The interpreter is Debian's /usr/bin/python3 unless Python3_EXECUTABLE says otherwise: a pyenv or
# venv python3 first on PATH lacks Debian's numpy and pytest.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)

file(GLOB granite_python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(granite_python MODULE ${granite_python_sources})
target_link_libraries(granite_python PRIVATE granite_app Python3::NumPy)
set_target_properties(granite_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/granite)

# The package's Python files, copied beside the module (configure_file: a changed file is copied
# again at the next build, and no stale copy is read).
file(GLOB granite_python_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/granite/*.py)
foreach(file IN LISTS granite_python_files)
  get_filename_component(name ${file} NAME)
  configure_file(${file} ${PROJECT_BINARY_DIR}/python/granite/${name} COPYONLY)
endforeach()

# Debian's python3 reads /usr/local/lib/python3.X/dist-packages and /usr/lib/python3.X/dist-packages:
# the module goes to lib/python3.X/dist-packages under the prefix (`cmake --install --prefix` may
# choose the prefix after the configure; this stays relative to it).
set(GRANITE_PYTHON_DIR lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
    CACHE STRING "Where the granite package is installed, relative to the prefix")
install(TARGETS granite_python LIBRARY DESTINATION ${GRANITE_PYTHON_DIR}/granite)
install(FILES ${granite_python_files} DESTINATION ${GRANITE_PYTHON_DIR}/granite)
set(GRANITE_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
