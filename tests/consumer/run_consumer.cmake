# Run by ctest: install the build tree into a fresh prefix, then configure,
# build and run tests/consumer against it.
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "consumer test: ${what} failed (${rc}):\n${err}")
  endif()
endfunction()

run_step("install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
run_step("configure" ${CMAKE_COMMAND} -S "${SOURCE_DIR}/tests/consumer" -B "${WORK_DIR}/build" -G "${GENERATOR}"
  "-DCMAKE_PREFIX_PATH=${prefix}" "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}"
  "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${LINKER_FLAGS}" "-DWITH_SIM=${WITH_SIM}")
run_step("build" ${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run_step("run" "${WORK_DIR}/build/consumer")
# The simulator from the package: the MJCF quadruped imported and simulated
# in MuJoCo where the package has it, the INI quadruped in ODE, either way.
if(WITH_SIM)
  run_step("run sim (ODE)" "${WORK_DIR}/build/consumer_sim" "${SOURCE_DIR}/examples/config/quadruped.ini")
  if(WITH_MUJOCO)
    run_step("run sim (MJCF, MuJoCo)" "${WORK_DIR}/build/consumer_sim" "${SOURCE_DIR}/examples/config/mujoco_quadruped.ini")
  endif()
endif()

# The Python package from the prefix (PYTHONPATH the prefix's alone, run
# outside the build tree): imports and walks a short stand.
if(PYTHON)
  run_step("python import" ${CMAKE_COMMAND} -E chdir "${WORK_DIR}" ${CMAKE_COMMAND} -E env "PYTHONPATH=${prefix}/${PYTHON_DIR}"
    ${PYTHON} "${SOURCE_DIR}/tests/consumer/consumer.py" "${prefix}" "${SOURCE_DIR}/examples/config/quadruped.ini")
endif()
