// The CSV log of a closed-loop run: one row per tick, columns by name
// (run_log_columns() lists them; tools/ reads them by name).
#pragma once

#include <fstream>
#include <string>
#include <vector>

#include "legged/control/controller.hpp"
#include "legged/control/io.hpp"

namespace sim {

// The columns of a log for a robot of `legs` legs, in order; with
// `estimate`, the controller's estimate after them (est_x, est_y, est_z,
// est_vx, est_vy, est_vz, est_roll, est_pitch, est_yaw, est_fault).
std::vector<std::string> run_log_columns(int legs, bool estimate = false);

class RunLog {
 public:
  // Opens `path` and writes the header; throws std::runtime_error if it cannot.
  RunLog(const std::string& path, int legs, bool estimate = false);
  // One row: the measurement given to the controller, its status after the
  // tick, the command it tracks, the push on the trunk (world, N), the wall
  // time the tick took (s); in a log with the estimate's columns, the
  // measurement the controller acted on (its estimate).
  void write(const legged::Measurement& m, const legged::ControllerStatus& st, const legged::VelocityCommand& tracked,
             const legged::Vec3& push, double tick, const legged::Measurement* estimate = nullptr);

 private:
  std::ofstream out_;
  int legs_;
  bool estimate_;
};

struct RunSettings;
struct RunResult;
// run.json beside a log: the robot's geometry and the run's scenario (gait,
// timing, command, pushes, treadmills, slippery patch), for tools/replay.
void write_run_description(const std::string& path, const legged::RobotModel& robot, const RunSettings& run);
// events.txt beside a log: the run's events, a line each, and its fall's
// reason last if it fell. Throws std::runtime_error if it cannot write.
void write_events(const std::string& path, const RunResult& result);

}  // namespace sim
