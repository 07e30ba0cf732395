# The simulator library (mcts_gait::sim, installed as the package's `sim`
# component): the simulation (src/simulation.cpp) in ODE (src/ode_physics.cpp,
# the only code that knows ODE) or MuJoCo (src/mujoco_physics.cpp, the only
# code that knows MuJoCo), the MJCF import, the simulated sensors, the closed-loop run, its
# metrics and its CSV log. Public headers in include/sim, the engine seam and
# MuJoCo's helpers private in src/.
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
  set(_engine_source src/mujoco_physics.cpp src/mjcf_import.cpp)
elseif(_mujoco_missing)
  message(STATUS "mcts_gait: MuJoCo engine off (MuJoCo's package names ${_mujoco_missing}, which is missing: apt-get install libqhull-dev)")
  set(_engine_source src/mujoco_missing.cpp)
else()
  message(STATUS "mcts_gait: MuJoCo engine off (MuJoCo not found: apt-get install libmujoco-dev libqhull-dev)")
  set(_engine_source src/mujoco_missing.cpp)
endif()
set(MCTS_GAIT_HAS_MUJOCO ${MCTS_GAIT_HAS_MUJOCO} PARENT_SCOPE)

add_library(mcts_gait_sim STATIC src/simulation.cpp src/ode_physics.cpp ${_engine_source} src/sensors.cpp src/metrics.cpp src/run_log.cpp src/run.cpp)
add_library(mcts_gait::sim ALIAS mcts_gait_sim)
# Position-independent: the Python module (python/) links it into a shared object.
set_target_properties(mcts_gait_sim PROPERTIES EXPORT_NAME sim OUTPUT_NAME mcts_gait_sim POSITION_INDEPENDENT_CODE ON)
target_include_directories(mcts_gait_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mcts_gait_sim PUBLIC mcts_gait::legged
  PRIVATE PkgConfig::ODE Boost::program_options $<BUILD_INTERFACE:mcts_gait_warnings>)
if(MCTS_GAIT_HAS_MUJOCO)
  target_link_libraries(mcts_gait_sim PRIVATE mujoco::mujoco)
endif()

# Installed beside the core package, in an export set of its own that the
# package config loads when the `sim` component is asked for.
install(DIRECTORY include/sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS mcts_gait_sim EXPORT mcts_gaitSimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT mcts_gaitSimTargets NAMESPACE mcts_gait:: DESTINATION ${MCTS_GAIT_CMAKE_DIR})
