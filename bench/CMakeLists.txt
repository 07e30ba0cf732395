find_package(benchmark REQUIRED)

add_executable(mcts_bench mcts_bench.cpp)
target_link_libraries(mcts_bench PRIVATE mcts_gait::mcts benchmark::benchmark mcts_gait_warnings)

add_executable(mpc_bench mpc_bench.cpp)
target_link_libraries(mpc_bench PRIVATE mcts_gait::legged benchmark::benchmark mcts_gait_warnings)
target_compile_definitions(mpc_bench PRIVATE MCTS_GAIT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")

add_executable(tick_bench tick_bench.cpp)
target_link_libraries(tick_bench PRIVATE mcts_gait::legged benchmark::benchmark mcts_gait_warnings)
target_compile_definitions(tick_bench PRIVATE MCTS_GAIT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")

add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE mcts_gait::sim benchmark::benchmark mcts_gait_warnings)
target_compile_definitions(sim_bench PRIVATE MCTS_GAIT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")

add_executable(plan_bench plan_bench.cpp)
target_link_libraries(plan_bench PRIVATE mcts_gait_options mcts_gait_warnings)
if(MCTS_GAIT_BUILD_TESTS)
  # The planner on the Ceres backend, against the same cases on the QP.
  add_test(NAME bench.plan_bench.ceres_against_the_qp
    COMMAND plan_bench --mpc-solver ceres --cases 5 --horizon 3 --csv ${CMAKE_CURRENT_BINARY_DIR}/ceres_smoke.csv)
  set_tests_properties(bench.plan_bench.ceres_against_the_qp PROPERTIES
    PASS_REGULAR_EXPRESSION "ceres/qp: plan cost .* mean [0-9.]+  plan time median [0-9.]+x" TIMEOUT 300)
endif()
# The MIQP baseline needs Bonmin (coinor-libbonmin-dev); without it plan_bench
# says so and runs the rest.
find_package(PkgConfig REQUIRED)
pkg_check_modules(BONMIN IMPORTED_TARGET bonmin)
if(BONMIN_FOUND)
  add_library(miqp_baseline STATIC miqp.cpp)
  target_link_libraries(miqp_baseline PUBLIC mcts_gait::legged PRIVATE PkgConfig::BONMIN mcts_gait_warnings)
  target_include_directories(miqp_baseline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  # Bonmin's and Ipopt's headers are not -Wpedantic clean.
  target_compile_options(miqp_baseline PRIVATE -Wno-pedantic -Wno-unused-parameter)
  target_link_libraries(plan_bench PRIVATE miqp_baseline)
  target_compile_definitions(plan_bench PRIVATE MCTS_GAIT_HAVE_BONMIN=1)
  if(MCTS_GAIT_BUILD_TESTS)
    # The MIQP and the enumeration agree on the same problem (2 cases, horizon 3).
    add_test(NAME bench.plan_bench.miqp_equals_enumeration
      COMMAND plan_bench --horizon 3 --cases 2 --miqp --csv ${CMAKE_CURRENT_BINARY_DIR}/miqp_smoke.csv)
    set_tests_properties(bench.plan_bench.miqp_equals_enumeration PROPERTIES
      PASS_REGULAR_EXPRESSION "equal to the enumeration optimum in 2 of 2" TIMEOUT 300)
  endif()
else()
  message(STATUS "mcts_gait: Bonmin not found (pkg-config bonmin): plan_bench without the MIQP baseline")
endif()

# The paper's closed-loop experiments (sharded; docs/results.md, "Experiments").
add_executable(experiments experiments.cpp)
target_link_libraries(experiments PRIVATE mcts_gait_options mcts_gait_warnings)
if(MCTS_GAIT_BUILD_TESTS)
  # Smoke test: the quick sample in two shards, merged, equals the unsharded run
  # (all but the wall-clock columns).
  add_test(NAME bench.experiments.shards_merge_to_the_single_run
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:experiments> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/experiments_smoke
      -P ${CMAKE_CURRENT_SOURCE_DIR}/experiments_smoke.cmake)
  set_tests_properties(bench.experiments.shards_merge_to_the_single_run PROPERTIES TIMEOUT 600)
  add_test(NAME bench.experiments.bad_shard COMMAND experiments run cost-vs-speed --shard 3/2)
  set_tests_properties(bench.experiments.bad_shard PROPERTIES PASS_REGULAR_EXPRESSION "--shard: need 1 <= k <= N")
  add_test(NAME bench.experiments.bad_levels COMMAND experiments run push-robustness --levels 0.5:100,x)
  set_tests_properties(bench.experiments.bad_levels PROPERTIES PASS_REGULAR_EXPRESSION "--levels: '0.5:100,x': 'x' is not a number")
  add_test(NAME bench.experiments.bad_friction_fraction COMMAND experiments run push-robustness --friction-fraction 1.5)
  set_tests_properties(bench.experiments.bad_friction_fraction PROPERTIES PASS_REGULAR_EXPRESSION "--friction-fraction: .*must be a number in \\(0, 1\\]")
  # Each bad value is an error naming the option (the closed loop's ranges
  # are the library's). --case 99999: a value accepted by mistake fails at once.
  foreach(bad "plan-iterations;0;--plan-iterations: .*budget.max_iterations" "contact-cost;2e6;--contact-cost"
              "hold-gain;200;--hold-gain" "raibert-gain;2;--raibert-gain" "recovery-time;11;--recovery-time"
              "surprise;x;--surprise" "surprise-threshold;11;--surprise-threshold" "swing-reach;11;--swing-reach"
              "reuse-max-error;inf;--reuse-max-error" "mpc-latency;nan;--mpc-latency" "plan-latency;20000;--plan-latency"
              "timing;wall;--timing: 'wall'" "seeds;0;--seeds" "trials;0;--trials" "case;x;--case: 'x'")
    list(GET bad 0 option)
    list(GET bad 1 value)
    list(GET bad 2 expect)
    add_test(NAME bench.experiments.bad_${option}_${value}
      COMMAND experiments run tripod --${option} ${value} --case 99999 --csv ${CMAKE_CURRENT_BINARY_DIR}/bad_option.csv)
    set_tests_properties(bench.experiments.bad_${option}_${value} PROPERTIES PASS_REGULAR_EXPRESSION "${expect}")
  endforeach()
  # plan_bench: the same for its options, under their new spellings and the old.
  foreach(bad "iterations;0;--plan-iterations: .*budget.max_iterations" "plan-iterations;100001;--plan-iterations"
              "horizon;11;--plan-horizon: .*1..10" "plan-rollouts;0;--plan-rollouts" "stable;-1;--plan-stable"
              "mpc-solver;osqp;--plan-mpc-solver: unknown MPC solver" "threads;0;--threads"
              "min-stance-legs;5;--min-stance-legs" "expansion-batch;65;--plan-expansion-batch"
              "expansion-limits;200000;--expansion-limits")
    list(GET bad 0 option)
    list(GET bad 1 value)
    list(GET bad 2 expect)
    add_test(NAME bench.plan_bench.bad_${option}_${value}
      COMMAND plan_bench --${option} ${value} --cases 1 --csv ${CMAKE_CURRENT_BINARY_DIR}/bad_option.csv)
    set_tests_properties(bench.plan_bench.bad_${option}_${value} PROPERTIES PASS_REGULAR_EXPRESSION "${expect}")
  endforeach()
  # No option value ends plan_bench or experiments on a signal (each refused naming the option, or run).
  foreach(program plan_bench experiments)
    add_test(NAME bench.${program}.options_fuzz
      COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/walk_options_fuzz.py $<TARGET_FILE:${program}>
        ${CMAKE_CURRENT_BINARY_DIR}/${program}_fuzz)
    set_tests_properties(bench.${program}.options_fuzz PROPERTIES TIMEOUT 600)
  endforeach()
  # walk, experiments and plan_bench: a shared option is spelt and described the same in each.
  if(TARGET walk)
    add_test(NAME tools.options_one_table
      COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/options_help_test.py $<TARGET_FILE:walk>
        $<TARGET_FILE:experiments> $<TARGET_FILE:plan_bench>)
  endif()
endif()

# Recorded MPC problems and their optima, re-solved by this build (a solver
# change keeps its answers: docs/results.md, "MPC").
add_executable(mpc_exactness mpc_exactness.cpp)
target_link_libraries(mpc_exactness PRIVATE mcts_gait::legged mcts_gait_options mcts_gait_warnings)
target_compile_definitions(mpc_exactness PRIVATE MCTS_GAIT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")
if(MCTS_GAIT_BUILD_TESTS)
  # Ten problems per robot recorded, then re-solved by the same build: equal to the bit
  # (--tolerance 0); a bad value names its option.
  add_test(NAME bench.mpc_exactness.record COMMAND mpc_exactness record ${CMAKE_CURRENT_BINARY_DIR}/exactness.txt --per-robot 2)
  add_test(NAME bench.mpc_exactness.check COMMAND mpc_exactness check ${CMAKE_CURRENT_BINARY_DIR}/exactness.txt --tolerance 0)
  set_tests_properties(bench.mpc_exactness.check PROPERTIES DEPENDS bench.mpc_exactness.record
    PASS_REGULAR_EXPRESSION "problems 20 .*status differs 0.*beyond 0e\\+00: 0")
  add_test(NAME bench.mpc_exactness.bad_per_robot COMMAND mpc_exactness record x.txt --per-robot many)
  set_tests_properties(bench.mpc_exactness.bad_per_robot PROPERTIES PASS_REGULAR_EXPRESSION "--per-robot: ")
endif()
