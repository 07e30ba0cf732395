find_package(benchmark REQUIRED)

add_executable(mcts_bench mcts_bench.cpp)
target_link_libraries(mcts_bench PRIVATE mcts_gait::mcts benchmark::benchmark mcts_gait_warnings)
