find_package(benchmark REQUIRED)

add_executable(mcts_bench mcts_bench.cpp)
target_link_libraries(mcts_bench PRIVATE mcts_gait::mcts benchmark::benchmark mcts_gait_warnings)

add_executable(mpc_bench mpc_bench.cpp)
target_link_libraries(mpc_bench PRIVATE mcts_gait::legged benchmark::benchmark mcts_gait_warnings)
target_compile_definitions(mpc_bench PRIVATE MCTS_GAIT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")

add_executable(plan_bench plan_bench.cpp)
target_link_libraries(plan_bench PRIVATE mcts_gait::legged Boost::program_options mcts_gait_warnings)
target_include_directories(plan_bench PRIVATE ${PROJECT_SOURCE_DIR}/examples)  # cli.hpp
target_compile_definitions(plan_bench PRIVATE MCTS_GAIT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")

# The paper's closed-loop experiments (sharded; docs/results.md).
add_executable(experiments experiments.cpp)
target_link_libraries(experiments PRIVATE mcts_gait_sim Boost::program_options mcts_gait_warnings)
target_compile_definitions(experiments PRIVATE MCTS_GAIT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")
if(MCTS_GAIT_BUILD_TESTS)
  # Smoke test: the quick sample in two shards, merged, equals the unsharded run
  # (all but the wall-clock columns).
  add_test(NAME bench.experiments.shards_merge_to_the_single_run
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:experiments> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/experiments_smoke
      -P ${CMAKE_CURRENT_SOURCE_DIR}/experiments_smoke.cmake)
  set_tests_properties(bench.experiments.shards_merge_to_the_single_run PROPERTIES TIMEOUT 600)
  add_test(NAME bench.experiments.bad_shard COMMAND experiments run cost-vs-speed --shard 3/2)
  set_tests_properties(bench.experiments.bad_shard PROPERTIES PASS_REGULAR_EXPRESSION "--shard: need 1 <= k <= N")
endif()
