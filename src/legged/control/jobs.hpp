// The controller's MPC and plan jobs (private): each a function of a
// snapshot, run inline or on a worker thread (legged/control/controller.hpp).
#pragma once

#include <array>
#include <chrono>
#include <functional>
#include <stop_token>
#include <string>
#include <vector>

#include "legged/control/controller.hpp"
#include "legged/model/dynamics.hpp"

namespace legged::detail {

// What the torque job applies from t_from on, on the MPC's grid, as far as
// the snapshot knows: the last usable MPC solution's modes and inputs.
struct AppliedInputs {
  bool valid = false;
  double t_from = 0;
  double dt = 0.02;
  std::vector<ContactMode> modes;
  std::vector<BodyInput> inputs;
};

// The body (and, if given, the contact clock) from `from` to `to` under
// `applied` (the mode and input of the step each instant falls in; before
// or past the solution, its first or last step; none: standing on every
// leg with the weight shared), by the rigid-body model in steps of at most
// 5 ms that do not straddle the grid.
void predict(const SrbDynamics& dynamics, const AppliedInputs& applied, double from, double to, BodyState& body,
             SwingClock* clock);

// Where the torque job will have put each foot at the instant a result
// takes effect: a swinging foot on its swing trajectory, a standing foot
// where it stands. (The rigid-body model would move a swing foot by the
// MPC's planned foot velocity instead, which is not what the swing law does.)
struct FootForecast {
  std::array<bool, max_legs> known{};
  Feet at = Feet::Zero();
  void apply(BodyState& body, int legs) const {
    for (int i = 0; i < legs; ++i)
      if (known[static_cast<std::size_t>(i)]) body.feet.col(i) = at.col(i);
  }
};

struct MpcInput {
  double t_input = 0, t_effect = 0;
  BodyState state;                 // measured at t_input
  std::vector<ContactMode> modes;  // from t_effect on
  VelocityCommand command;         // the command the reference follows
  // The ramped command alone (before station keeping and the velocity
  // trim): the detector holds while it changes between solves.
  VelocityCommand tracked;
  AppliedInputs applied;
  FootForecast feet;
};

struct MpcOutput {
  double t_input = 0, t_effect = 0;
  MpcSolution solution;            // for the state predicted to t_effect
  std::vector<ContactMode> modes;  // the modes it was asked to solve for
  Reference reference;             // the references it tracked
  std::string error;               // what the job threw, if it threw
  double compute = 0;              // s, wall
};

class MpcJob {
 public:
  MpcJob(const RobotModel& robot, const ControllerSettings& settings);
  void operator()(const MpcInput& in, MpcOutput& out);
  // True when it measures surprises (ControllerSettings::surprise_detector
  // is prediction and the recovery is on). Fixed at construction.
  [[nodiscard]] bool detects_surprise() const noexcept { return detect_; }

 private:
  void update_surprise(const BodyState& x, double t, const VelocityCommand& command);

  RobotModel robot_;
  SrbDynamics dynamics_;
  MpcSettings mpc_settings_;
  ReferenceSettings reference_;
  std::function<void()> hook_;
  Mpc mpc_;
  MpcSolution last_;  // the last usable solution: the next solve's warm start
  double last_effect_ = 0;
  bool have_last_ = false;
  // The velocity surprise (world x, y) at surprise_time_: the sum of what
  // each solution's prediction missed at the next one's start, decaying.
  Eigen::Vector2d surprise_ = Eigen::Vector2d::Zero();
  double surprise_time_ = 0;
  bool detect_ = false;
  double threshold_ = 0;
  // The miss every solve makes (world x, y), a running mean over
  // bias_time_ (ControllerSettings::surprise_bias_time; 0: none).
  Eigen::Vector2d bias_ = Eigen::Vector2d::Zero();
  double bias_time_ = 0;
  // The mean square of the misses beyond the usual one (m^2/s^2 per
  // solve, over bias_time_): walking's own spread, which the threshold
  // rises above (sigmas_ standard deviations of the decaying sum).
  double spread_ = 0;
  // ControllerSettings::surprise_holds_on_command_change, and the command
  // of the last solve.
  bool hold_on_command_change_ = true;
  double sigmas_ = 4.0;
  VelocityCommand last_command_;
};

struct PlanInput {
  double t_input = 0, t_effect = 0;
  BodyState state;   // measured at t_input
  SwingClock clock;  // executed until t_input
  VelocityCommand command;
  ReferenceSettings reference;
  AppliedInputs applied;
  FootForecast feet;
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
};

struct PlanOutput {
  double t_input = 0, t_effect = 0;
  ContactSchedule schedule;  // from t_effect on
  GaitOutcome outcome;
  double compute = 0;  // s, wall
};

class PlanJob {
 public:
  PlanJob(const RobotModel& robot, GaitSource& source, std::function<void()> hook);
  void operator()(const PlanInput& in, PlanOutput& out, std::stop_token stop);

 private:
  SrbDynamics dynamics_;
  GaitSource& source_;
  std::function<void()> hook_;
  GaitRequest request_;
};

}  // namespace legged::detail
