// One closed-loop run: the ODE robot driven by legged::Controller at 1 kHz.
// The loop is here; what it measures is sim/metrics.hpp, what it logs
// sim/run_log.hpp. Shared by the `walk` executable, the closed-loop tests
// and the paper experiments.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <iosfwd>
#include <string>
#include <vector>

#include "legged/control/controller.hpp"
#include "legged/gait/gait_choice.hpp"
#include "sim/metrics.hpp"
#include "sim/run_log.hpp"
#include "sim/sensors.hpp"
#include "sim/simulation.hpp"

namespace sim {

struct RunSettings {
  // Lockstep by default: each computation takes effect one period after its
  // input, in simulated time, whatever this machine's speed (deterministic).
  // Timing::threaded runs the simulation on the wall clock with the jobs on
  // their own threads (walk --timing wall); instant, computation for free.
  legged::ControllerSettings controller = [] {
    legged::ControllerSettings c;
    c.timing.mode = legged::Timing::lockstep;
    return c;
  }();
  legged::GaitChoice gait;
  SimSettings sim;
  legged::VelocityCommand command;
  // A command that changes: every `every` s (0: never) a new one drawn
  // uniformly, seeded, forward in [vx_min, vx_max], sideways and turning
  // within +-vy_max, +-yaw_rate_max (the test of a changing
  // command; the first `command` holds until the first change).
  struct CommandChanges {
    double every = 0;
    double vx_min = -0.5, vx_max = 1.5, vy_max = 0.5, yaw_rate_max = 1.0;
    std::uint64_t seed = 1;
  };
  CommandChanges command_changes;
  double duration = 5.0;             // s of simulated time
  double x = 0, y = 0, yaw = 0;      // start pose
  std::string log_path;              // CSV, one row per ms; empty = no log
  std::ostream* progress = nullptr;  // a line per `progress_every` s of simulated time, if set
  double progress_every = 1.0;
  bool stop_on_fall = true;  // end the run at the first fall
  // Timing::threaded: the CPU the loop (simulator and torque tick) is pinned
  // to (-1: none); controller.timing.mpc_cpu and plan_cpu pin the jobs.
  int loop_cpu = -1;
  // Timing::threaded: the loop's SCHED_FIFO priority (0: the default
  // scheduler), and its memory locked (mlockall), so that neither other
  // processes nor page faults delay a tick. Best effort (needs privilege).
  int loop_priority = 0;
  // Timing::threaded: the loop busy-waits between ticks and counts the gaps
  // of that do-nothing loop (RobotLoopSettings::probe): the machine's
  // hiccups beside the ticks' wall and CPU times (RunResult::loop).
  bool probe = true;
  // Start of the window the means are taken over (s); negative: min(1 s, T/2).
  double measure_from = -1;
  // What the controller is fed: the simulator's true state (truth), or its
  // own estimate from simulated sensors (estimated: `sensors` read the
  // truth, the controller's estimator, with `estimator`'s settings and the
  // sensors' IMU mount, makes the measurement inside the tick).
  enum class State { truth, estimated };
  State state = State::truth;
  SensorSettings sensors = SensorSettings::datasheet();
  legged::LegKinematicEstimatorSettings estimator;

  // Throws legged::SettingsError naming the field (RunSettings::duration,
  // ::command, ...); the controller, planner and simulator check their own.
  void validate() const;
};

// "truth" or "estimated"; throws legged::SettingsError naming RunSettings::state for anything else.
RunSettings::State state_named(const std::string& name);
const char* to_string(RunSettings::State s);

// Steps the simulation at its dt, the controller once a step; logs (when
// log_path is set), records the figures and prints progress.
RunResult run(const legged::RobotModel& robot, const RunSettings& settings);

}  // namespace sim
