// sim::run as the bindings call it: the GIL released while the robot walks,
// its progress lines (RunSettings::progress set) written to Python's
// sys.stdout, so that a notebook or a captured stdout shows them.
#pragma once

#include "common.hpp"
#include "sim/run.hpp"

namespace mcts_gait_python {

sim::RunResult run_released(const legged::RobotModel& robot, sim::RunSettings settings);

}  // namespace mcts_gait_python
