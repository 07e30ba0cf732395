find_package(GTest REQUIRED)
include(GoogleTest)

# Tests of include/mcts. The example domains (examples/domains) double as test
# domains, so tests build whether or not the examples do.
function(mcts_gait_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mcts_gait::mcts GTest::gtest GTest::gtest_main mcts_gait_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/examples ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

mcts_gait_test(test_mcts_policies mcts/test_policies.cpp)
mcts_gait_test(test_mcts_search mcts/test_search.cpp)
target_link_libraries(test_mcts_search PRIVATE Boost::graph)
mcts_gait_test(test_mcts_connect_four mcts/test_connect_four.cpp)
mcts_gait_test(test_mcts_scheduling mcts/test_scheduling.cpp)
# Own binary: it replaces global operator new to count allocations.
mcts_gait_test(test_mcts_allocation mcts/test_allocation.cpp)

# A domain that misses a member must fail to compile, and the error must name
# the concept requirement it misses (as fmt's compile-error-test does).
foreach(case missing_rollout missing_apply)
  add_test(NAME mcts.compile_fail.${case}
    COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only
      "-I$<JOIN:$<TARGET_PROPERTY:mcts_gait::mcts,INTERFACE_INCLUDE_DIRECTORIES>,;-I>"
      ${CMAKE_CURRENT_SOURCE_DIR}/mcts/compile_fail/${case}.cpp
    COMMAND_EXPAND_LISTS)
endforeach()
set_tests_properties(mcts.compile_fail.missing_rollout PROPERTIES PASS_REGULAR_EXPRESSION "DomainHasRollout")
set_tests_properties(mcts.compile_fail.missing_apply PROPERTIES PASS_REGULAR_EXPRESSION "DomainHasApply")
# ... and the same file with the member present compiles (so the tests above
# fail for the right reason).
add_test(NAME mcts.compile_fail.control
  COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -DMCTS_GAIT_COMPLETE_DOMAIN
    "-I$<JOIN:$<TARGET_PROPERTY:mcts_gait::mcts,INTERFACE_INCLUDE_DIRECTORIES>,;-I>"
    ${CMAKE_CURRENT_SOURCE_DIR}/mcts/compile_fail/missing_rollout.cpp
  COMMAND_EXPAND_LISTS)

# The package as a user gets it: install into a fresh prefix, then configure,
# build and run a separate project that calls find_package(mcts_gait); with
# the Python module, import it from the prefix alone.
add_test(NAME package.find_package_consumer
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -DCXX_FLAGS=${CMAKE_CXX_FLAGS}
    -DLINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}
    -DGENERATOR=${CMAKE_GENERATOR}
    -DWITH_SIM=${MCTS_GAIT_HAS_SIM}
    -DWITH_MUJOCO=${MCTS_GAIT_HAS_MUJOCO}
    "-DPYTHON=$<$<BOOL:${MCTS_GAIT_HAS_PYTHON}>:${MCTS_GAIT_PYTHON_EXECUTABLE}>"
    -DPYTHON_DIR=${MCTS_GAIT_PYTHON_INSTALL_DIR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
set_tests_properties(package.find_package_consumer PROPERTIES TIMEOUT 300)

# Tests of include/legged.
function(legged_test name)
  mcts_gait_test(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mcts_gait::legged)
  target_compile_definitions(${name} PRIVATE MCTS_GAIT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")
endfunction()
legged_test(test_legged_robot_model legged/test_robot_model.cpp)
legged_test(test_legged_urdf_import legged/test_urdf_import.cpp)
if(MCTS_GAIT_HAS_URDF)
  target_compile_definitions(test_legged_urdf_import PRIVATE MCTS_GAIT_HAS_URDF)
endif()
legged_test(test_legged_contact legged/test_contact.cpp)
legged_test(test_legged_so3 legged/test_so3.cpp)
legged_test(test_legged_dynamics legged/test_dynamics.cpp)
legged_test(test_legged_mpc legged/test_mpc.cpp)
legged_test(test_legged_reference legged/test_reference.cpp)
legged_test(test_legged_gait_planner legged/test_gait_planner.cpp)
legged_test(test_legged_leg_kinematics legged/test_leg_kinematics.cpp)
legged_test(test_legged_leg_laws legged/test_leg_laws.cpp)
legged_test(test_legged_active_set_qp legged/test_active_set_qp.cpp)
legged_test(test_legged_condensed_problem legged/test_condensed_problem.cpp)
# The controller's parts (private headers in src/legged/control), each without a simulator.
legged_test(test_legged_controller_parts legged/test_controller_parts.cpp)
target_include_directories(test_legged_controller_parts PRIVATE ${PROJECT_SOURCE_DIR}/src/legged/control)
legged_test(test_legged_robot_loop legged/test_robot_loop.cpp)
legged_test(test_legged_state_estimator legged/test_state_estimator.cpp)
legged_test(test_legged_invariant_ekf legged/test_invariant_ekf.cpp)
legged_test(test_legged_joint_map legged/test_joint_map.cpp)
legged_test(test_legged_names legged/test_names.cpp)
legged_test(test_legged_drive_output legged/test_drive_output.cpp)
# Own binary: it replaces operator new and malloc to count allocations.
legged_test(test_legged_controller_allocation legged/test_controller_allocation.cpp)

# The simulator (sim/): the engines, the sensors and the closed loop.
function(sim_test name)
  legged_test(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mcts_gait_sim)
endfunction()
sim_test(test_sim_simulation sim/test_simulation.cpp)
sim_test(test_sim_closed_loop sim/test_closed_loop.cpp)
sim_test(test_sim_realtime sim/test_realtime.cpp)
sim_test(test_sim_metrics sim/test_metrics.cpp)
sim_test(test_sim_sensors sim/test_sensors.cpp)
sim_test(test_sim_config_fuzz sim/test_config_fuzz.cpp)
sim_test(test_sim_mjcf sim/test_mjcf.cpp)

# docs/architecture.md names every part of the tree, and each path it names exists.
add_test(NAME docs.architecture_paths COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/docs_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.architecture_paths PROPERTIES PASS_REGULAR_EXPRESSION "docs_test: ok")
