cmake_minimum_required(VERSION 3.25)

# The version lives in one place, include/mcts/version.hpp.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/include/mcts/version.hpp" _version_header)
foreach(part MAJOR MINOR PATCH)
  string(REGEX MATCH "MCTS_GAIT_VERSION_${part} ([0-9]+)" _ "${_version_header}")
  set(_version_${part} "${CMAKE_MATCH_1}")
endforeach()

project(mcts_gait
  VERSION ${_version_MAJOR}.${_version_MINOR}.${_version_PATCH}
  DESCRIPTION "Monte Carlo Tree Search gait planning for legged robots"
  LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(_top_level OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_top_level ON)
endif()

option(MCTS_GAIT_BUILD_TESTS "Build the tests" ${_top_level})
option(MCTS_GAIT_BUILD_EXAMPLES "Build the examples" ${_top_level})
option(MCTS_GAIT_BUILD_BENCH "Build the benchmarks" ${_top_level})
option(MCTS_GAIT_WERROR "Treat warnings as errors" OFF)
# The simulator library (sim/: ODE, and MuJoCo where found), installed as the
# package's `sim` component.
option(MCTS_GAIT_SIM "Build and install the simulator (mcts_gait::sim; needs ODE)" ON)
# The Python module (python/, pybind11): built where Python's headers and
# pybind11 are found (a message says which is missing otherwise).
option(MCTS_GAIT_PYTHON "Build the Python module (import mcts_gait)" ON)
# -march=native for the library and everything built on it (PUBLIC: the
# installed package passes it on, so a consumer's Eigen objects have the same
# layout and alignment as the library's). Measured on the development VM
# (AVX-512): MPC control solves 2x, MCTS plans 1.3x faster. The binaries then
# run only on CPUs with the build machine's instruction sets: OFF by default
# (packages, portable builds); the `release` preset turns it on.
option(MCTS_GAIT_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)

if(NOT CMAKE_CXX_STANDARD)
  set(CMAKE_CXX_STANDARD 20)
endif()
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Warnings for the project's own targets (not pushed onto consumers).
add_library(mcts_gait_warnings INTERFACE)
target_compile_options(mcts_gait_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${MCTS_GAIT_WERROR}>:-Werror>)
# GCC 12 reports -Wmaybe-uninitialized inside its own avx512fintrin.h when
# Eigen's AVX-512 kernels are inlined (a false positive in the compiler's
# header); the warning stays on in the portable, ASan and TSan builds.
if(MCTS_GAIT_NATIVE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(mcts_gait_warnings INTERFACE -Wno-maybe-uninitialized)
endif()

find_package(Boost 1.74 REQUIRED COMPONENTS graph program_options)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
# URDF import (RobotModel::from_urdf): urdfdom, Debian's liburdfdom-dev, the
# parser ROS itself uses. Optional: without it a config naming a URDF gets an
# error saying what to install.
find_package(urdfdom QUIET)
set(MCTS_GAIT_HAS_URDF ${urdfdom_FOUND})
if(MCTS_GAIT_HAS_URDF)
  message(STATUS "mcts_gait: URDF import on (urdfdom ${urdfdom_VERSION})")
else()
  message(STATUS "mcts_gait: URDF import off (urdfdom not found: apt-get install liburdfdom-dev)")
endif()

# ---- mcts_gait::mcts: the header-only generic search --------------------------
add_library(mcts INTERFACE)
add_library(mcts_gait::mcts ALIAS mcts)
target_include_directories(mcts INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(mcts INTERFACE cxx_std_20)
target_link_libraries(mcts INTERFACE Boost::headers Threads::Threads)
if(MCTS_GAIT_NATIVE)
  target_compile_options(mcts INTERFACE -march=native)
endif()
set_target_properties(mcts PROPERTIES EXPORT_NAME mcts)

# ---- mcts_gait::legged: the legged-contact domain --------------------------------
add_library(legged
  src/legged/model/robot_model.cpp
  src/legged/model/gait_sizing.cpp
  src/legged/model/dynamics.cpp
  src/legged/model/leg_kinematics.cpp
  src/legged/mpc/reference.cpp
  src/legged/mpc/active_set_qp.cpp
  src/legged/mpc/condensed_problem.cpp
  src/legged/mpc/riccati_condensing.cpp
  src/legged/mpc/dense_condensing.cpp
  src/legged/mpc/constraints.cpp
  src/legged/mpc/active_set_backend.cpp
  src/legged/mpc/ceres_backend.cpp
  src/legged/mpc/mpc.cpp
  src/legged/gait/fixed_gait.cpp
  src/legged/gait/gait_domain.cpp
  src/legged/gait/gait_planner.cpp
  src/legged/gait/gait_source.cpp
  src/legged/gait/gait_choice.cpp
  src/legged/control/leg_laws.cpp
  src/legged/control/jobs.cpp
  src/legged/control/controller_event.cpp
  src/legged/control/command_shaper.cpp
  src/legged/control/schedule_buffer.cpp
  src/legged/control/fallback_policy.cpp
  src/legged/control/balance_law.cpp
  src/legged/control/swing_planner.cpp
  src/legged/control/torque_law.cpp
  src/legged/control/controller_settings.cpp
  src/legged/control/controller.cpp
  src/legged/control/controller_jobs.cpp
  src/legged/control/robot_loop.cpp
  src/legged/model/joint_map.cpp
  src/legged/estimation/invariant_ekf.cpp
  src/legged/estimation/state_estimator.cpp
  $<IF:$<BOOL:${MCTS_GAIT_HAS_URDF}>,src/legged/model/urdf_import.cpp,src/legged/model/urdf_unavailable.cpp>)
add_library(mcts_gait::legged ALIAS legged)
target_include_directories(legged PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(legged PUBLIC cxx_std_20)
target_link_libraries(legged PUBLIC mcts_gait::mcts Eigen3::Eigen PRIVATE Boost::program_options Ceres::ceres $<BUILD_INTERFACE:mcts_gait_warnings>)
if(MCTS_GAIT_HAS_URDF)
  target_link_libraries(legged PRIVATE urdfdom::urdfdom_model)
endif()
set_target_properties(legged PROPERTIES EXPORT_NAME legged OUTPUT_NAME mcts_gait_legged POSITION_INDEPENDENT_CODE ON)

# ---- install and package config -----------------------------------------------
install(DIRECTORY include/mcts include/legged DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS mcts legged EXPORT mcts_gaitTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
set(MCTS_GAIT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mcts_gait)
install(EXPORT mcts_gaitTargets NAMESPACE mcts_gait:: DESTINATION ${MCTS_GAIT_CMAKE_DIR})

# ---- mcts_gait::sim: the simulator (sim/), the package's `sim` component ------
# It needs ODE; the examples, tests, benchmarks and the Python module build on it.
if(MCTS_GAIT_SIM)
  add_subdirectory(sim)
elseif(MCTS_GAIT_BUILD_EXAMPLES OR MCTS_GAIT_BUILD_TESTS OR MCTS_GAIT_BUILD_BENCH OR MCTS_GAIT_PYTHON)
  message(FATAL_ERROR "mcts_gait: the examples, tests, benchmarks and the Python module need the simulator: "
    "MCTS_GAIT_SIM=ON, or turn them off (MCTS_GAIT_BUILD_EXAMPLES, _TESTS, _BENCH, MCTS_GAIT_PYTHON)")
endif()
set(MCTS_GAIT_HAS_SIM ${MCTS_GAIT_SIM})

configure_package_config_file(cmake/mcts_gaitConfig.cmake.in
  ${PROJECT_BINARY_DIR}/mcts_gaitConfig.cmake
  INSTALL_DESTINATION ${MCTS_GAIT_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mcts_gaitConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${PROJECT_BINARY_DIR}/mcts_gaitConfig.cmake
  ${PROJECT_BINARY_DIR}/mcts_gaitConfigVersion.cmake
  DESTINATION ${MCTS_GAIT_CMAKE_DIR})

if(MCTS_GAIT_BUILD_TESTS)
  enable_testing()
endif()
if(MCTS_GAIT_BUILD_EXAMPLES OR MCTS_GAIT_BUILD_TESTS OR MCTS_GAIT_BUILD_BENCH OR MCTS_GAIT_PYTHON)
  add_subdirectory(apps)  # walk, robot_info and the option table experiments and plan_bench share
endif()
if(MCTS_GAIT_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
set(MCTS_GAIT_HAS_PYTHON OFF)
if(MCTS_GAIT_PYTHON)
  add_subdirectory(python)  # sets MCTS_GAIT_HAS_PYTHON
else()
  message(STATUS "mcts_gait: Python module off (MCTS_GAIT_PYTHON=OFF)")
endif()
if(MCTS_GAIT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(MCTS_GAIT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
include(cmake/docs.cmake)  # the `docs` target (Doxygen API reference; top-level builds only, not part of `all`)
