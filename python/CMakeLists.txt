# The Python module, `import mcts_gait` (pybind11): the package directory
# mcts_gait/ in this build directory (PYTHONPATH=<build>/python) and, installed,
# in <prefix>/lib/python3/dist-packages (Debian's layout). Off, with the
# reason printed, where Python's headers or pybind11 are missing (the top
# level's MCTS_GAIT_HAS_PYTHON then stays OFF).
#
# Debian's interpreter (/usr/bin/python3) is the one looked for first: apt's
# numpy, pytest and matplotlib are installed for it, while a python3 earlier
# on PATH (pyenv, a venv) may have none of them. Set Python3_EXECUTABLE to
# build for another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.9 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(NOT Python3_FOUND)
  message(STATUS "mcts_gait: Python module off (no Python 3 interpreter with its headers: apt-get install python3-dev)")
  return()
endif()
if(NOT pybind11_FOUND)
  message(STATUS "mcts_gait: Python module off (pybind11 not found: apt-get install pybind11-dev)")
  return()
endif()
message(STATUS "mcts_gait: Python module on (Python ${Python3_VERSION} at ${Python3_EXECUTABLE}, pybind11 ${pybind11_VERSION})")
set(MCTS_GAIT_HAS_PYTHON ON PARENT_SCOPE)
set(MCTS_GAIT_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)  # tests/: the install test imports with it

set(_package_dir ${CMAKE_CURRENT_BINARY_DIR}/mcts_gait)
# NO_EXTRAS: no link-time optimisation (the libraries it links are not built
# for it) and no stripping (backtraces in a debugger keep their names).
pybind11_add_module(mcts_gait_python MODULE NO_EXTRAS
  src/module.cpp src/bind_model.cpp src/bind_settings.cpp src/bind_run.cpp src/bind_control.cpp
  src/bind_planning.cpp src/bind_search.cpp src/bind_sensors.cpp src/bind_sensors.hpp src/run_python.hpp)
target_link_libraries(mcts_gait_python PRIVATE mcts_gait::legged mcts_gait::sim mcts_gait_warnings)
set_target_properties(mcts_gait_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${_package_dir})

# The package's Python files beside the compiled module, copied at every build.
set(_python_files __init__.py)
foreach(_file IN LISTS _python_files)
  add_custom_command(TARGET mcts_gait_python POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/mcts_gait/${_file} ${_package_dir}/${_file}
    VERBATIM)
endforeach()

set(MCTS_GAIT_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
  "Where `cmake --install` puts the mcts_gait Python package, relative to the prefix")
install(TARGETS mcts_gait_python LIBRARY DESTINATION ${MCTS_GAIT_PYTHON_INSTALL_DIR}/mcts_gait)
foreach(_file IN LISTS _python_files)
  install(FILES mcts_gait/${_file} DESTINATION ${MCTS_GAIT_PYTHON_INSTALL_DIR}/mcts_gait)
endforeach()

if(MCTS_GAIT_BUILD_TESTS)
  set(_walk "")
  if(TARGET walk)
    set(_walk "$<TARGET_FILE:walk>")  # the lockstep test compares a run with walk's
  endif()
  # pytest, one test file a ctest entry (they run in parallel).
  file(GLOB _python_tests CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(_test IN LISTS _python_tests)
    string(REGEX REPLACE "\\.py$" "" _name "${_test}")
    add_test(NAME python.${_name}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests/${_test})
    set_tests_properties(python.${_name} PROPERTIES
      ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};MCTS_GAIT_CONFIG_DIR=${PROJECT_SOURCE_DIR}/examples/config;MCTS_GAIT_WALK=${_walk}"
      TIMEOUT 600)
  endforeach()
  # The example walks a second and draws its gait diagram.
  add_test(NAME python.example_walk_quadruped
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/examples/walk_quadruped.py --duration 1
      --out ${CMAKE_CURRENT_BINARY_DIR}/example_walk)
  set_tests_properties(python.example_walk_quadruped PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}"
    PASS_REGULAR_EXPRESSION "falls 0.*gait diagram: .*gait.png" TIMEOUT 300)
endif()
