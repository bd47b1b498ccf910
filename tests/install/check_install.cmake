# Installs a Granite build into a scratch prefix and uses it as a user would: a consumer project
# outside the tree with find_package(granite), then the installed granite itself (--version, and
# an impact study whose figures need share/granite/plot_impacts.py found relative to bin/granite).
# cmake -DBUILD_DIR=... -DWORK_DIR=... -DCONSUMER_DIR=... -DCXX_COMPILER=... -DVERSION=... -P check_install.cmake
foreach(variable BUILD_DIR WORK_DIR CONSUMER_DIR CXX_COMPILER VERSION)
  if(NOT DEFINED ${variable})
    message(FATAL_ERROR "check_install.cmake: -D${variable}=... is required")
  endif()
endforeach()

# Runs a command; any failure fails the test with its output.
function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "${what} failed (${code}):\n${out}\n${err}")
  endif()
  message(STATUS "${what}: ok")
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

set(prefix ${WORK_DIR}/prefix)
file(REMOVE_RECURSE ${WORK_DIR})
run_step("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})

foreach(file bin/granite lib/libgranite.a include/granite/engine/simulation.hpp include/granite/contact/hertz.hpp
             share/granite/plot_study.py share/granite/plot_impacts.py
             lib/cmake/granite/graniteConfig.cmake lib/cmake/granite/graniteConfigVersion.cmake
             lib/cmake/granite/graniteTargets.cmake)
  if(NOT EXISTS ${prefix}/${file})
    message(FATAL_ERROR "not installed: ${prefix}/${file}")
  endif()
endforeach()
if(EXISTS ${prefix}/include/granite/app)
  message(FATAL_ERROR "include/granite/app/ installed: the command line's headers are not part of the library")
endif()

# The same compiler as the build: the library's C++ ABI and OpenMP runtime are the consumer's.
run_step("consumer: configure" ${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${WORK_DIR}/consumer -DCMAKE_BUILD_TYPE=Release
         -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_PREFIX_PATH=${prefix})
run_step("consumer: build" ${CMAKE_COMMAND} --build ${WORK_DIR}/consumer)
run_step("consumer: run" ${WORK_DIR}/consumer/consumer)
message(STATUS "${step_output}")

run_step("granite --version" ${prefix}/bin/granite --version)
string(STRIP "${step_output}" printed)
if(NOT printed STREQUAL VERSION)
  message(FATAL_ERROR "installed granite --version printed '${printed}', expected '${VERSION}'")
endif()

# The installed binary draws with the installed script (the build tree's copy is not beside it).
run_step("installed granite study impacts" ${prefix}/bin/granite study impacts --out ${WORK_DIR}/impacts)
foreach(figure test1.png test8.png)
  if(NOT EXISTS ${WORK_DIR}/impacts/${figure})
    message(FATAL_ERROR "installed granite study impacts drew no ${figure} (script or Python not found?):\n${step_output}")
  endif()
endforeach()

# The Python module, where the build has it: installed under GRANITE_PYTHON_DIR and imported from
# there (not from the build tree) by the interpreter it was built for.
if(DEFINED PYTHON AND NOT PYTHON STREQUAL "")
  set(module_dir ${prefix}/${PYTHON_DIR})
  foreach(file granite/__init__.py granite/study.py)
    if(NOT EXISTS ${module_dir}/${file})
      message(FATAL_ERROR "not installed: ${module_dir}/${file}")
    endif()
  endforeach()
  # Lines, not semicolons: a semicolon would split the argument into a CMake list.
  set(check "import granite
assert granite.__file__.startswith('${module_dir}'), granite.__file__
print(granite.version, granite.calibrate(young='5e5kgf/cm2', poisson=0.2, radius='1e-2cm', pressure='5kgf/cm2')['kt_over_kn'])")
  run_step("installed Python module" ${CMAKE_COMMAND} -E env PYTHONPATH=${module_dir} ${PYTHON} -c "${check}")
  if(NOT step_output MATCHES "^${VERSION} 0.888888")
    message(FATAL_ERROR "the installed module printed '${step_output}'")
  endif()
endif()
