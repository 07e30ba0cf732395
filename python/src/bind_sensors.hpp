// What the sensor and drive bindings share with the controller's: per-leg
// arrays to numpy and back, and the drives' commands as Python holds them.
#pragma once

#include <array>

#include "common.hpp"
#include "legged/control/io.hpp"

namespace mcts_gait_python {

using LegArray = std::array<legged::Vec3, legged::max_legs>;
// A float array as numpy gives it, converted to C order and double if it is not.
using InArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Per-leg vectors as a (legs, 3) array (a copy).
py::array_t<double> legs_array(const LegArray& v, int legs);
// A (n, 3) array, n <= max_legs, into per-leg vectors (the rest zero); ValueError naming `what` otherwise.
LegArray legs_from(const InArray& a, const char* what);

// A tick's drive commands, for the robot's `legs` legs.
struct PyDrives {
  legged::DriveCommands commands{};
  int legs = 0;
};

}  // namespace mcts_gait_python
