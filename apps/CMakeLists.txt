# The programs a user runs (walk, robot_info) and the one table of
# command-line options they, experiments and plan_bench share
# (options/options.hpp: each option defined once).
add_library(mcts_gait_options STATIC options/parser.cpp options/options.cpp)
target_include_directories(mcts_gait_options PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mcts_gait_options PUBLIC mcts_gait_sim Boost::program_options PRIVATE mcts_gait_warnings)
target_compile_definitions(mcts_gait_options PRIVATE MCTS_GAIT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/examples/config")

add_executable(walk walk.cpp)
target_link_libraries(walk PRIVATE mcts_gait_options mcts_gait_warnings)

add_executable(robot_info robot_info.cpp)
target_link_libraries(robot_info PRIVATE mcts_gait_options mcts_gait_warnings)

if(MCTS_GAIT_BUILD_TESTS)
  set(_config ${PROJECT_SOURCE_DIR}/examples/config)
  add_test(NAME apps.robot_info.help COMMAND robot_info --help)
  set_tests_properties(apps.robot_info.help PROPERTIES PASS_REGULAR_EXPRESSION "--urdf")
  # The quadruped from its URDF: the paper's 19 kg and its hips.
  add_test(NAME apps.robot_info.urdf COMMAND robot_info --robot ${_config}/quadruped_urdf.ini)
  set_tests_properties(apps.robot_info.urdf PROPERTIES PASS_REGULAR_EXPRESSION "mass: 19 kg.*FL +0.3 0.1 ")
  if(MCTS_GAIT_HAS_MUJOCO)
    # The hand-written MJCF quadruped, read through MuJoCo: 16 kg, the right legs' mirrored ab/ad axes.
    add_test(NAME apps.robot_info.mjcf COMMAND robot_info --robot ${_config}/mujoco_quadruped.ini)
    set_tests_properties(apps.robot_info.mjcf PROPERTIES PASS_REGULAR_EXPRESSION "mass: 16 kg.*front_right abad +3  front_right_abduction -1")
  endif()
  add_test(NAME apps.robot_info.bad_urdf COMMAND robot_info --urdf /nonexistent.urdf
    --robot ${_config}/quadruped_urdf.ini)
  set_tests_properties(apps.robot_info.bad_urdf PROPERTIES WILL_FAIL TRUE)
  # walk: --help lists the options; each bad value is an error naming the option (exit 2).
  add_test(NAME apps.walk.help COMMAND walk --help)
  set_tests_properties(apps.walk.help PROPERTIES PASS_REGULAR_EXPRESSION "--treadmill-left")
  foreach(bad "gait;gallop;--gait: .*unknown gait 'gallop'" "vx;nan;--vx" "duration;-1;--duration"
              "push;1:0.1:x:0;--push" "push;1:0:10:0;--push" "slippery;1:0:0:1;--slippery"
              "plan-horizon;3;--plan-horizon: .*MPC horizon" "plan-horizon;11;--plan-horizon: .*1..10"
              "threads;0;--threads" "threads;300;--threads" "plan-rollouts;0;--plan-rollouts"
              "plan-deadline;-1;--plan-deadline" "raibert-gain;-1;--raibert-gain"
              "touchdown-depth;nan;--touchdown-depth" "reuse-max-error;nan;--reuse-max-error"
              "contact-cost;-1;--contact-cost" "gait-period;-1;--gait-period" "plan-dt;0.03;--plan-dt: .*multiple" "yaw-rate;9;--yaw-rate"
              "mpc-solver;osqp;--mpc-solver: unknown MPC solver" "plan-mpc-solver;x;--plan-mpc-solver"
              "plan-iterations;0;--plan-iterations: .*budget.max_iterations" "plan-iterations;100001;--plan-iterations"
              "plan-iterations;-1;--plan-iterations: '-1' is not a whole number" "seed;x;--seed"
              "treadmill-left;20;--treadmill-left/--treadmill-right"
              "robot;/nonexistent.ini;nonexistent")
    list(GET bad 0 option)
    list(GET bad 1 value)
    list(GET bad 2 expect)
    add_test(NAME apps.walk.bad_${option}_${value} COMMAND walk --${option} ${value} --duration 0.1 -q)
    set_tests_properties(apps.walk.bad_${option}_${value} PROPERTIES
      PASS_REGULAR_EXPRESSION "${expect}" WILL_FAIL FALSE)
  endforeach()
  # The replay page of a short run in headless Chromium, for three robots:
  # drawn, moving, no console error (skipped where Chromium is absent).
  add_test(NAME tools.replay_in_chromium
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/replay_test.py $<TARGET_FILE:walk>
      ${PROJECT_SOURCE_DIR}/tools/replay.py ${_config} ${CMAKE_CURRENT_BINARY_DIR}/replay_test)
  set_tests_properties(tools.replay_in_chromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  # No option value ends walk on a signal (each refused naming the option, or run).
  add_test(NAME apps.walk.options_fuzz
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/walk_options_fuzz.py $<TARGET_FILE:walk>
      ${CMAKE_CURRENT_BINARY_DIR}/walk_fuzz)
  set_tests_properties(apps.walk.options_fuzz PROPERTIES TIMEOUT 600)
  # Fed its own estimate (datasheet sensors, the stock estimator): walks 3 s
  # at 0.5 m/s without a fall, the estimate's velocity within 0.03 m/s RMS of
  # the truth, its drift under 2 % of the path.
  add_test(NAME apps.walk.estimated COMMAND walk --state estimated --vx 0.5 --duration 3 --seed 1 -q)
  set_tests_properties(apps.walk.estimated PROPERTIES
    PASS_REGULAR_EXPRESSION "estimator: velocity RMSE 0\\.0[0-2][0-9] m/s .* \\(([01]\\.[0-9]) % of the path\\).*falls 0")
  # A short stand: exits 0 and prints the summary line last.
  add_test(NAME apps.walk.stand COMMAND walk --gait stand --vx 0 --duration 0.5 -q)
  set_tests_properties(apps.walk.stand PROPERTIES PASS_REGULAR_EXPRESSION "distance [0-9.]+ m  speed error .* realtime [0-9.]+")
endif()
