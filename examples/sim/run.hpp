// One closed-loop run: the ODE robot driven by legged::Controller at 1 kHz,
// with a CSV log and the figures the `walk` example prints. Shared by the
// `walk` executable, the closed-loop tests and the paper experiments.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <iosfwd>
#include <string>
#include <vector>

#include "legged/control/controller.hpp"
#include "sim/simulation.hpp"

namespace sim {

// Which gait source drives the controller: a fixed gait by name, the MCTS
// planner, or a source of the caller's own (`custom`, which wins).
struct GaitChoice {
  std::string name = "mcts";         // "mcts" or one of legged::FixedGait::names()
  double period = 0.5;               // s, a fixed gait's period
  legged::PlannerSettings planner;   // "mcts"
  std::function<std::unique_ptr<legged::GaitSource>(const legged::RobotModel&, const legged::ControllerSettings&)> custom;

  // Throws legged::SettingsError naming the field: an unknown name, a bad
  // period, bad planner settings (all checked whichever gait is chosen).
  void validate() const;
};

// The source `choice` names; throws std::invalid_argument (naming the
// known gaits) for an unknown name.
std::unique_ptr<legged::GaitSource> make_gait_source(const legged::RobotModel& robot, const GaitChoice& choice,
                                                     const legged::ControllerSettings& controller);

struct RunSettings {
  legged::ControllerSettings controller;
  GaitChoice gait;
  SimSettings sim;
  legged::VelocityCommand command;
  double duration = 5.0;           // s of simulated time
  double x = 0, y = 0, yaw = 0;    // start pose
  std::string log_path;            // CSV, one row per ms; empty = no log
  std::ostream* progress = nullptr;  // a line per `progress_every` s of simulated time, if set
  double progress_every = 1.0;
  bool stop_on_fall = true;        // end the run at the first fall
  // Start of the window the means are taken over (s); negative: min(1 s, T/2).
  double measure_from = -1;

  // Throws legged::SettingsError naming the field (RunSettings::duration,
  // ::command, ...); the controller, planner and simulator check their own.
  void validate() const;
};

struct RunResult {
  bool fell = false;
  std::string fall_reason;
  double sim_time = 0;             // s simulated
  double wall_time = 0;            // s
  double realtime = 0;             // sim_time / wall_time
  double distance = 0;             // m, horizontal, start to end
  // Mean velocity (displacement / time) over the settled part of the run,
  // [measure_from, T] (default min(1 s, T/2)), in the heading frame of the command, against the
  // command: |v_mean - v_cmd| (m/s); the mean forward speed alone.
  double speed_error = 0;
  double mean_forward_speed = 0;
  double mean_yaw_rate = 0;        // rad/s over the settled part
  double height_error_max = 0;     // m, max |trunk z - nominal| over the settled part
  double mean_mpc_cost = 0;        // mean J~ of the MPC solves over the settled part
  std::vector<double> plan_times;  // s, per plan
  std::vector<double> plan_solves; // MPC solves per plan
  std::vector<double> mpc_times;   // s, per MPC solve
  std::array<int, legged::max_legs> lift_offs{};  // per leg, over the whole run
  std::uint64_t mpc_failures = 0, plan_failures = 0, events = 0;
  std::vector<std::string> event_log;  // "t: what", the first 100
  std::vector<legged::ContactMode> modes;  // the mode executed at each MPC solve (every 0.02 s)
};

// The period of the executed contact pattern over the last `window` seconds
// of `modes` (sampled every `dt`): the smallest P (in samples, up to
// max_period) with modes[t] == modes[t - P] over the window, or 0 if none.
int limit_cycle_period(const std::vector<legged::ContactMode>& modes, double dt, double window, double max_period);

RunResult run(const legged::RobotModel& robot, const RunSettings& settings);

double median(std::vector<double> v);
// The last line `walk` prints.
std::string summary_line(const RunResult& r);

}  // namespace sim
