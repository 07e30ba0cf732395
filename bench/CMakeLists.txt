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
