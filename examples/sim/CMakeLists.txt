# The simulator library (mcts_gait::sim): the ODE simulation (the only code
# that knows ODE), the closed-loop run, its metrics and its CSV log, shared
# by `walk`, the closed-loop tests and the paper experiments.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)

add_library(mcts_gait_sim STATIC simulation.cpp sensors.cpp metrics.cpp run_log.cpp run.cpp)
add_library(mcts_gait::sim ALIAS mcts_gait_sim)
target_include_directories(mcts_gait_sim PUBLIC ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(mcts_gait_sim PUBLIC mcts_gait::legged PRIVATE PkgConfig::ODE Boost::program_options mcts_gait_warnings)
