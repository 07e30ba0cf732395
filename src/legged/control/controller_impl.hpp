// The controller's state and its tick's steps (private to the controller):
// Controller::Impl, one of each part of the controller and the timing that
// ties them. controller.cpp holds the tick and the public calls,
// controller_jobs.cpp the hand-off of the plan and MPC jobs (asked for at
// their instants, taken up when due, the fallback when a solve fails).
#pragma once

#include <memory>

#include "balance_law.hpp"
#include "command_shaper.hpp"
#include "controller_settings.hpp"
#include "fallback_policy.hpp"
#include "grid.hpp"
#include "job_runner.hpp"
#include "jobs.hpp"
#include "schedule_buffer.hpp"
#include "swing_planner.hpp"
#include "torque_law.hpp"
#include "legged/control/controller.hpp"
#include "legged/gait/gait_choice.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/so3.hpp"

namespace legged {

// The controller is wiring: the parts below are each their own type in
// src/legged/control, with unit tests of their own (tests/legged).
//   CommandShaper   the user's command, rate limited, plus station keeping
//   JobRunner       where the MPC and plan jobs run, when their results take effect
//   ScheduleBuffer  the schedule followed and the plan waiting for its instant
//   FallbackPolicy  the last good solution, then the safe stance; the events
//   BalanceLaw      the stance forces without an MPC solution
//   SwingPlanner    the swings, their targets and the feet's forecast
//   TorqueLaw       the joint torques of a tick (or the drives' commands)
struct Controller::Impl {
  using MpcRunner = detail::JobRunner<detail::MpcInput, detail::MpcOutput>;
  using PlanRunner = detail::JobRunner<detail::PlanInput, detail::PlanOutput>;

  RobotModel robot;
  ControllerSettings settings;
  std::unique_ptr<GaitSource> gait;
  double dt, mpc_latency = 0, plan_latency = 0;
  detail::CommandShaper shaper;
  detail::ScheduleBuffer schedules;
  detail::FallbackPolicy fallback;
  detail::BalanceLaw balance;
  detail::SwingPlanner swings;
  detail::TorqueLaw torque_law;
  detail::MpcJob mpc_job;
  detail::PlanJob plan_job;
  // After the jobs and the source they call: their threads go first.
  MpcRunner mpc_runner;
  PlanRunner plan_runner;
  detail::MpcInput mpc_in;
  detail::PlanInput plan_in;

  detail::MpcOutput active;  // the MPC solution taken up last (possibly failed)
  // The MPC job's last surprise (ControllerSettings::surprise_detector) and
  // the instant it is for: the plan job's reference decays it on.
  Eigen::Vector2d surprise = Eigen::Vector2d::Zero();
  double surprise_time = 0;

  // Timing on the controller's own clock (the measurement's time).
  bool started = false;
  double start_time = 0;
  long mpc_cycles = 0;   // MPC periods begun (its grid index)
  long plan_index = -1;  // index of the last question on the source's period
  SwingClock clock;      // executed contact and air times, up to clock_time
  double clock_time = 0;
  ContactMode executing;
  Feet forces = Feet::Zero();  // stance forces held until the next MPC step
  ControllerStatus status;
  JointTorques law_torques{};    // the torque law's, for drive commands in torque mode
  DriveCommands law_commands{};  // the drive commands, for torques in joint PD mode
  // The tick fed sensor readings: the estimator and what it made of them.
  std::unique_ptr<StateEstimator> estimator;
  Measurement estimate;
  EstimatorStatus estimator_status;

  static constexpr double eps = 1e-6;  // s: instants closer than this are the same

  static detail::RunMode mpc_mode(const TimingSettings& t) {
    return t.mode == Timing::threaded  ? detail::RunMode::threaded
           : t.mode == Timing::instant ? detail::RunMode::immediate
                                       : detail::RunMode::lockstep;
  }
  // A source that answers at once is asked inside the tick and taken up at once.
  static detail::RunMode plan_mode(const TimingSettings& t, const GaitSource& g) {
    if (t.mode == Timing::instant || g.answers_at_once()) return detail::RunMode::immediate;
    return mpc_mode(t);
  }
  Impl(const RobotModel& r, ControllerSettings s, std::unique_ptr<GaitSource> g);
  ~Impl() {
    // The threads go before the jobs and the source they call.
    plan_runner.stop();
    mpc_runner.stop();
  }

  // The tick's output, either way round (ControllerSettings::output).
  void update(const Measurement& m, JointTorques& torques);

  void update(const Measurement& m, DriveCommands& commands);

  // Everything of the tick but the torque law; false (the status says why)
  // when the measurement cannot be used.
  bool tick(const Measurement& m);

  bool measurement_usable(const Measurement& m);

  // The contact clock up to t: the mode executed since it was last moved on.
  void account_clock(double t) {
    if (t > clock_time || mpc_cycles == 0) clock = clock.after(executing, std::max(t - clock_time, 0.0));
    clock_time = std::max(clock_time, t);
  }

  // The mode scheduled for t (a safe stance stands).
  [[nodiscard]] ContactMode scheduled_mode(double t) const {
    return fallback.safe_stance() ? ContactMode::all_stance(robot.leg_count()) : schedules.mode_at(t);
  }

  // A schedule covers t: past its end (and in a safe stance) the robot stands.
  [[nodiscard]] bool scheduled(double t) const { return !fallback.safe_stance() && schedules.covers(t); }

  void start_plan_if_due(const Measurement& m, double t);

  // A plan computed and waiting for its instant: its schedule counts from then on.
  void offer_plan() {
    detail::PlanOutput& p = plan_runner.result();
    if (p.outcome.ok) schedules.offer(p.schedule, p.t_effect);
  }

  void take_plan(double t);

  // True when a solution was taken up (instant).
  bool start_mpc(const Measurement& m, double t);

  void take_mpc(const Measurement& m, double t);

  // No solution taken up at this step: the last good one's step for now.
  void step_last_good(const Measurement& m, double t);

  // From t on the robot executes `next`: swings start and end.
  void execute(const Measurement& m, double t, const ContactMode& next) {
    account_clock(t);
    swings.execute(m.body, t, next);
    executing = next;
  }

  // Swing targets from the solution computed for `effect` (or, without one,
  // the last reference's footholds), up to the end of the schedules.
  void aim_swings(double t, const MpcSolution* sol, double effect) {
    swings.aim(t, schedules.end(), sol, effect, active.reference, [this](double at) { return scheduled_mode(at); });
  }
};

}  // namespace legged
