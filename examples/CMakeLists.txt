# Their command lines: options::Parser (apps/options/parser.hpp), as every program's.
add_executable(connect_four connect_four.cpp)
target_link_libraries(connect_four PRIVATE mcts_gait::mcts mcts_gait_options mcts_gait_warnings)
target_include_directories(connect_four PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(scheduling scheduling.cpp)
target_link_libraries(scheduling PRIVATE mcts_gait::mcts mcts_gait_options mcts_gait_warnings)
target_include_directories(scheduling PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# A robot's main() on the library's robot loop (a stand-in robot: no physics).
add_executable(robot_main robot_main.cpp)
target_link_libraries(robot_main PRIVATE mcts_gait::legged mcts_gait_options mcts_gait_warnings)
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
  add_test(NAME examples.scheduling.help COMMAND scheduling --help)
  set_tests_properties(examples.scheduling.help PROPERTIES PASS_REGULAR_EXPRESSION "--jobs")
  add_test(NAME examples.scheduling.bad_jobs COMMAND scheduling --jobs 99)
  set_tests_properties(examples.scheduling.bad_jobs PROPERTIES WILL_FAIL TRUE)
endif()
