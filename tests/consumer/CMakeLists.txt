# A project that uses mcts_gait exactly as a user would: from an install
# prefix, through find_package.
cmake_minimum_required(VERSION 3.25)
project(mcts_gait_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

# WITH_SIM: the package was built with its simulator; ask for the component.
option(WITH_SIM "Build the consumer of the sim component" OFF)
if(WITH_SIM)
  find_package(mcts_gait 0.1 REQUIRED COMPONENTS sim)
else()
  find_package(mcts_gait 0.1 REQUIRED)
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE mcts_gait::mcts mcts_gait::legged)
target_compile_options(consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)

if(WITH_SIM)
  add_executable(consumer_sim sim_main.cpp)
  target_link_libraries(consumer_sim PRIVATE mcts_gait::sim)
  target_compile_options(consumer_sim PRIVATE -Wall -Wextra -Wpedantic -Werror)
endif()
