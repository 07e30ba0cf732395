add_executable(connect_four connect_four.cpp)
target_link_libraries(connect_four PRIVATE mcts_gait::mcts Boost::program_options mcts_gait_warnings)
target_include_directories(connect_four PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(scheduling scheduling.cpp)
target_link_libraries(scheduling PRIVATE mcts_gait::mcts Boost::program_options mcts_gait_warnings)
target_include_directories(scheduling PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

