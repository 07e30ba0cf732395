add_executable(connect_four connect_four.cpp)
target_link_libraries(connect_four PRIVATE mcts_gait::mcts Boost::program_options mcts_gait_warnings)
target_include_directories(connect_four PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(scheduling scheduling.cpp)
target_link_libraries(scheduling PRIVATE mcts_gait::mcts Boost::program_options mcts_gait_warnings)
target_include_directories(scheduling PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(walk walk.cpp)
target_link_libraries(walk PRIVATE mcts_gait_options mcts_gait_warnings)

add_executable(robot_info robot_info.cpp)
target_link_libraries(robot_info PRIVATE mcts_gait::legged mcts_gait::sim Boost::program_options mcts_gait_warnings)
target_include_directories(robot_info PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# A robot's main() on the library's robot loop (a stand-in robot: no physics).
add_executable(robot_main robot_main.cpp)
target_link_libraries(robot_main PRIVATE mcts_gait::legged Boost::program_options mcts_gait_warnings)
target_include_directories(robot_main PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(robot_main PRIVATE MCTS_GAIT_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
if(MCTS_GAIT_BUILD_TESTS)
  # Half a second of the loop: every tick run, the controller's jobs ran on their threads.
  add_test(NAME examples.robot_main.runs COMMAND robot_main --duration 0.5)
  set_tests_properties(examples.robot_main.runs PROPERTIES
    PASS_REGULAR_EXPRESSION "ticks 500  overruns [0-9]+  update p50/p99/max [0-9]+/[0-9]+/[0-9]+ us.*mpc solves [1-9]")
  add_test(NAME examples.robot_main.bad_rate COMMAND robot_main --rate 0)
  set_tests_properties(examples.robot_main.bad_rate PROPERTIES PASS_REGULAR_EXPRESSION "--rate: must be > 0")
endif()

# The executables answer --help and name a bad option.
if(MCTS_GAIT_BUILD_TESTS)
  add_test(NAME examples.connect_four.help COMMAND connect_four --help)
  set_tests_properties(examples.connect_four.help PROPERTIES PASS_REGULAR_EXPRESSION "--iterations")
  add_test(NAME examples.connect_four.bad_opponent COMMAND connect_four --opponent foo)
  set_tests_properties(examples.connect_four.bad_opponent PROPERTIES WILL_FAIL TRUE)
  add_test(NAME examples.connect_four.plays COMMAND connect_four --iterations 200 --seed 3)
  set_tests_properties(examples.connect_four.plays PROPERTIES PASS_REGULAR_EXPRESSION "wins|draw")
  add_test(NAME examples.robot_info.help COMMAND robot_info --help)
  set_tests_properties(examples.robot_info.help PROPERTIES PASS_REGULAR_EXPRESSION "--urdf")
  # The quadruped from its URDF: the paper's 19 kg and its hips.
  add_test(NAME examples.robot_info.urdf COMMAND robot_info --robot ${CMAKE_CURRENT_SOURCE_DIR}/config/quadruped_urdf.ini)
  set_tests_properties(examples.robot_info.urdf PROPERTIES PASS_REGULAR_EXPRESSION "mass: 19 kg.*FL +0.3 0.1 ")
  if(MCTS_GAIT_HAS_MUJOCO)
    # The hand-written MJCF quadruped, read through MuJoCo: 16 kg, the right legs' mirrored ab/ad axes.
    add_test(NAME examples.robot_info.mjcf COMMAND robot_info --robot ${CMAKE_CURRENT_SOURCE_DIR}/config/mujoco_quadruped.ini)
    set_tests_properties(examples.robot_info.mjcf PROPERTIES PASS_REGULAR_EXPRESSION "mass: 16 kg.*front_right abad +3  front_right_abduction -1")
  endif()
  add_test(NAME examples.robot_info.bad_urdf COMMAND robot_info --urdf /nonexistent.urdf
    --robot ${CMAKE_CURRENT_SOURCE_DIR}/config/quadruped_urdf.ini)
  set_tests_properties(examples.robot_info.bad_urdf PROPERTIES WILL_FAIL TRUE)
  add_test(NAME examples.scheduling.help COMMAND scheduling --help)
  set_tests_properties(examples.scheduling.help PROPERTIES PASS_REGULAR_EXPRESSION "--jobs")
  add_test(NAME examples.scheduling.bad_jobs COMMAND scheduling --jobs 99)
  set_tests_properties(examples.scheduling.bad_jobs PROPERTIES WILL_FAIL TRUE)
  # walk: --help lists the options; each bad value is an error naming the option (exit 2).
  add_test(NAME examples.walk.help COMMAND walk --help)
  set_tests_properties(examples.walk.help PROPERTIES PASS_REGULAR_EXPRESSION "--treadmill-left")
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
    add_test(NAME examples.walk.bad_${option}_${value} COMMAND walk --${option} ${value} --duration 0.1 -q)
    set_tests_properties(examples.walk.bad_${option}_${value} PROPERTIES
      PASS_REGULAR_EXPRESSION "${expect}" WILL_FAIL FALSE)
  endforeach()
  # The replay page of a short run in headless Chromium, for three robots:
  # drawn, moving, no console error (skipped where Chromium is absent).
  add_test(NAME tools.replay_in_chromium
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/replay_test.py $<TARGET_FILE:walk>
      ${PROJECT_SOURCE_DIR}/tools/replay.py ${CMAKE_CURRENT_SOURCE_DIR}/config ${CMAKE_CURRENT_BINARY_DIR}/replay_test)
  set_tests_properties(tools.replay_in_chromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
  # No option value ends walk on a signal (each refused naming the option, or run).
  add_test(NAME examples.walk.options_fuzz
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/walk_options_fuzz.py $<TARGET_FILE:walk>
      ${CMAKE_CURRENT_BINARY_DIR}/walk_fuzz)
  set_tests_properties(examples.walk.options_fuzz PROPERTIES TIMEOUT 600)
  # Fed its own estimate (datasheet sensors, the stock estimator): walks 3 s
  # at 0.5 m/s without a fall, the estimate's velocity within 0.03 m/s RMS of
  # the truth, its drift under 2 % of the path.
  add_test(NAME examples.walk.estimated COMMAND walk --state estimated --vx 0.5 --duration 3 --seed 1 -q)
  set_tests_properties(examples.walk.estimated PROPERTIES
    PASS_REGULAR_EXPRESSION "estimator: velocity RMSE 0\\.0[0-2][0-9] m/s .* \\(([01]\\.[0-9]) % of the path\\).*falls 0")
  # A short stand: exits 0 and prints the summary line last.
  add_test(NAME examples.walk.stand COMMAND walk --gait stand --vx 0 --duration 0.5 -q)
  set_tests_properties(examples.walk.stand PROPERTIES PASS_REGULAR_EXPRESSION "distance [0-9.]+ m  speed error .* realtime [0-9.]+")
endif()
