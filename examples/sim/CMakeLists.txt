# The simulator library (mcts_gait::sim): the simulation in ODE
# (simulation.cpp, the only code that knows ODE) or MuJoCo
# (mujoco_physics.cpp, the only code that knows MuJoCo), the closed-loop
# run, its metrics and its CSV log, shared by `walk`, the closed-loop tests
# and the paper experiments.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)

# MuJoCo (Debian's libmujoco-dev, 2.2.2): optional. Its CMake package names
# /usr/include/libqhull_r among the target's include directories without
# depending on libqhull-dev; a missing directory would fail the generate
# step, so it counts as MuJoCo not found.
find_package(mujoco 2.2 QUIET)
set(MCTS_GAIT_HAS_MUJOCO OFF)
if(mujoco_FOUND AND TARGET mujoco::mujoco)
  set(MCTS_GAIT_HAS_MUJOCO ON)
  get_target_property(_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
  foreach(_dir IN LISTS _mujoco_includes)
    if(NOT EXISTS "${_dir}")
      set(MCTS_GAIT_HAS_MUJOCO OFF)
      set(_mujoco_missing "${_dir}")
    endif()
  endforeach()
endif()
if(MCTS_GAIT_HAS_MUJOCO)
  message(STATUS "mcts_gait: MuJoCo engine on (MuJoCo ${mujoco_VERSION})")
  set(_engine_source mujoco_physics.cpp mjcf_import.cpp)
elseif(_mujoco_missing)
  message(STATUS "mcts_gait: MuJoCo engine off (MuJoCo's package names ${_mujoco_missing}, which is missing: apt-get install libqhull-dev)")
  set(_engine_source mujoco_missing.cpp)
else()
  message(STATUS "mcts_gait: MuJoCo engine off (MuJoCo not found: apt-get install libmujoco-dev libqhull-dev)")
  set(_engine_source mujoco_missing.cpp)
endif()
set(MCTS_GAIT_HAS_MUJOCO ${MCTS_GAIT_HAS_MUJOCO} PARENT_SCOPE)

add_library(mcts_gait_sim STATIC simulation.cpp ${_engine_source} sensors.cpp metrics.cpp run_log.cpp run.cpp)
add_library(mcts_gait::sim ALIAS mcts_gait_sim)
# Position-independent: the Python module (python/) links it into a shared object.
set_target_properties(mcts_gait_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(mcts_gait_sim PUBLIC ${PROJECT_SOURCE_DIR}/examples)
target_link_libraries(mcts_gait_sim PUBLIC mcts_gait::legged PRIVATE PkgConfig::ODE Boost::program_options mcts_gait_warnings)
if(MCTS_GAIT_HAS_MUJOCO)
  target_link_libraries(mcts_gait_sim PRIVATE mujoco::mujoco)
endif()
