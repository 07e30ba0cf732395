# A project that uses mcts_gait exactly as a user would: from an install
# prefix, through find_package.
cmake_minimum_required(VERSION 3.25)
project(mcts_gait_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(mcts_gait 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE mcts_gait::mcts mcts_gait::legged)
target_compile_options(consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
