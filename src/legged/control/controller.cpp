#include "legged/control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "balance_law.hpp"
#include "command_shaper.hpp"
#include "fallback_policy.hpp"
#include "job_runner.hpp"
#include "jobs.hpp"
#include "schedule_buffer.hpp"
#include "swing_planner.hpp"
#include "torque_law.hpp"
#include "legged/gait/gait_choice.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/so3.hpp"

namespace legged {
namespace {
constexpr double eps = 1e-6;

bool is_multiple(double a, double b) {
  const double r = a / b;
  return r >= 1 - 1e-9 && std::abs(r - std::round(r)) < 1e-6;
}
bool finite_non_negative(const Vec3& v) { return v.allFinite() && (v.array() >= 0).all(); }
// A joint gain: finite and at most `max` (a negative component: derived).
bool joint_gain(const Vec3& v, double max) { return v.allFinite() && (v.array() <= max).all(); }
std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}
}  // namespace

const char* to_string(Timing t) {
  switch (t) {
    case Timing::instant:
      return "instant";
    case Timing::lockstep:
      return "lockstep";
    case Timing::threaded:
      return "threaded";
  }
  return "unknown";
}

const char* to_string(DriveOutput o) {
  switch (o) {
    case DriveOutput::torque:
      return "torque";
    case DriveOutput::joint_pd:
      return "joint_pd";
  }
  return "unknown";
}

DriveOutput drive_output_of(const std::string& name) {
  if (name == "torque") return DriveOutput::torque;
  if (name == "joint_pd") return DriveOutput::joint_pd;
  throw SettingsError("ControllerSettings::output", "must be torque or joint_pd, got '" + name + "'");
}

void TimingSettings::validate() const {
  require(std::isfinite(mpc_latency) && mpc_latency <= 10, "TimingSettings::mpc_latency",
          "must be a finite number of seconds, at most 10 (negative: one MPC period)");
  require(std::isfinite(plan_latency) && plan_latency <= 10, "TimingSettings::plan_latency",
          "must be a finite number of seconds, at most 10 (negative: one period of the gait source)");
  require(std::isfinite(plan_margin) && plan_margin >= 0 && plan_margin <= 10, "TimingSettings::plan_margin",
          "must be a number of seconds in [0, 10]");
  require(mpc_cpu >= -1 && mpc_cpu < 1024, "TimingSettings::mpc_cpu", "must be -1 (none) or a CPU number");
  require(plan_cpu >= -1 && plan_cpu < 1024, "TimingSettings::plan_cpu", "must be -1 (none) or a CPU number");
  require(mpc_priority >= 0 && mpc_priority <= 99, "TimingSettings::mpc_priority", "must be 0 (none) to 99");
  require(plan_priority >= 0 && plan_priority <= 99, "TimingSettings::plan_priority", "must be 0 (none) to 99");
}

void ControllerSettings::validate() const {
  mpc.validate();
  timing.validate();
  const ReferenceSettings& r = reference;
  require(std::isfinite(r.stance_duration) && r.stance_duration >= 0 && r.stance_duration <= 10,
          "ReferenceSettings::stance_duration", "must be a number of seconds in [0, 10] (0: the robot's)");
  require(std::isfinite(r.raibert_gain) && r.raibert_gain >= 0 && r.raibert_gain <= 1,
          "ReferenceSettings::raibert_gain", "must be a number of seconds in [0, 1]");
  require(std::isfinite(r.recovery_time) && r.recovery_time <= 10, "ReferenceSettings::recovery_time",
          "must be a number of seconds <= 10 (0: the robot's, negative: at once)");
  require(std::isfinite(r.recovery_deadband) && r.recovery_deadband >= 0 && r.recovery_deadband <= 10,
          "ReferenceSettings::recovery_deadband", "must be a number of m/s in [0, 10] (0: the robot's)");
  require(std::isfinite(r.max_foot_offset) && r.max_foot_offset >= 0 && r.max_foot_offset <= 10,
          "ReferenceSettings::max_foot_offset", "must be a number of metres in [0, 10] (0: the robot's)");
  require(std::isfinite(r.ground_height) && std::abs(r.ground_height) <= 1e3, "ReferenceSettings::ground_height",
          "must be a finite number of metres within +-1000");
  require(std::isfinite(swing_height) && swing_height >= 0 && swing_height <= 1, "ControllerSettings::swing_height",
          "must be a number of metres in [0, 1] (0: the robot's)");
  require(std::isfinite(max_swing_reach) && max_swing_reach <= 10, "ControllerSettings::max_swing_reach",
          "must be a finite number of metres, at most 10 (0: the robot's, negative: no limit)");
  require(std::isfinite(touchdown_depth) && touchdown_depth <= 0.2, "ControllerSettings::touchdown_depth",
          "must be a finite number of metres, at most 0.2 (negative: off)");
  require(finite_non_negative(gains.kp) && finite_non_negative(gains.kd), "ControllerSettings::gains",
          "kp and kd must be finite and >= 0");
  require(output == DriveOutput::torque || output == DriveOutput::joint_pd, "ControllerSettings::output",
          "must be torque or joint_pd");
  require(joint_gain(joint_gains.swing_kp, 1e4), "ControllerSettings::joint_gains.swing_kp",
          "must be finite, at most 1e4 N m/rad per joint (negative: from the swing gains)");
  require(joint_gain(joint_gains.swing_kd, 1e3), "ControllerSettings::joint_gains.swing_kd",
          "must be finite, at most 1e3 N m s/rad per joint (negative: from the swing gains)");
  require(joint_gain(joint_gains.stance_kd, 1e3), "ControllerSettings::joint_gains.stance_kd",
          "must be finite, at most 1e3 N m s/rad per joint (negative: a fifth of the derived swing damping)");
  require(max_mpc_failures >= 0, "ControllerSettings::max_mpc_failures", "must be >= 0");
  require(std::isfinite(safe_stance_time) && safe_stance_time > 0 && safe_stance_time <= 3600,
          "ControllerSettings::safe_stance_time", "must be a number of seconds in (0, 3600]");
  require(std::isfinite(max_acceleration) && max_acceleration > 0, "ControllerSettings::max_acceleration",
          "must be a finite number of m/s^2 > 0");
  require(std::isfinite(max_yaw_acceleration) && max_yaw_acceleration > 0, "ControllerSettings::max_yaw_acceleration",
          "must be a finite number of rad/s^2 > 0");
  require(std::isfinite(hold_gain) && hold_gain >= 0 && hold_gain <= 100, "ControllerSettings::hold_gain",
          "must be a number in [0, 100] 1/s (0: no station keeping)");
  require(std::isfinite(surprise_threshold) && surprise_threshold >= 0 && surprise_threshold <= 10,
          "ControllerSettings::surprise_threshold", "must be a number of m/s in [0, 10] (0: the robot's)");
  require(std::isfinite(surprise_sigmas) && surprise_sigmas >= 0 && surprise_sigmas <= 100,
          "ControllerSettings::surprise_sigmas", "must be a number in [0, 100]");
  require(std::isfinite(surprise_bias_time) && surprise_bias_time >= 0 && surprise_bias_time <= 1000,
          "ControllerSettings::surprise_bias_time", "must be a number of seconds in [0, 1000] (0: off)");
  require(surprise_detector == SurpriseDetector::prediction || surprise_detector == SurpriseDetector::command,
          "ControllerSettings::surprise_detector", "must be prediction or command");
  require(!reference.surprise, "ReferenceSettings::surprise",
          "is what the controller's detector measures, not a setting: leave it unset (see surprise_detector)");
  require(std::isfinite(trim_time) && trim_time >= 0 && trim_time <= 1000, "ControllerSettings::trim_time",
          "must be a number of seconds in [0, 1000] (0: off)");
  require(std::isfinite(trim_max_speed) && trim_max_speed >= 0 && trim_max_speed <= 10,
          "ControllerSettings::trim_max_speed", "must be a number of m/s in [0, 10]");
  require(std::isfinite(hold_max_speed) && hold_max_speed > 0 && hold_max_speed <= 10,
          "ControllerSettings::hold_max_speed", "must be a number of m/s in (0, 10]");
}

ControllerSettings::SurpriseDetector surprise_detector_of(const std::string& name) {
  if (name == "prediction") return ControllerSettings::SurpriseDetector::prediction;
  if (name == "command") return ControllerSettings::SurpriseDetector::command;
  throw SettingsError("ControllerSettings::surprise_detector", "must be prediction or command, got '" + name + "'");
}

std::unique_ptr<GaitSource> fixed_gait_source(const FixedGait& gait, const ControllerSettings& settings) {
  return make_fixed_gait_source(gait, settings.mpc);
}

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

  // The settings with what is "the robot's" (0) taken from it.
  static ControllerSettings resolved(const RobotModel& r, ControllerSettings s) {
    const GaitTiming t = r.gait_timing(s.mpc.dt);
    if (s.swing_height == 0) s.swing_height = t.swing_height;
    if (s.reference.stance_duration == 0) s.reference.stance_duration = t.stance_duration;
    if (s.reference.max_foot_offset == 0) s.reference.max_foot_offset = t.max_foot_offset;
    if (s.reference.recovery_time == 0) s.reference.recovery_time = t.recovery_time;
    if (s.reference.recovery_deadband == 0) s.reference.recovery_deadband = t.surprise_velocity;
    if (s.surprise_threshold == 0) s.surprise_threshold = t.surprise_threshold();
    if (s.max_swing_reach == 0) s.max_swing_reach = r.reach_limit();
    const JointPdGains derived = nominal_joint_gains(r, s.gains);
    for (int j = 0; j < 3; ++j) {
      if (s.joint_gains.swing_kp[j] < 0) s.joint_gains.swing_kp[j] = derived.swing_kp[j];
      if (s.joint_gains.swing_kd[j] < 0) s.joint_gains.swing_kd[j] = derived.swing_kd[j];
      if (s.joint_gains.stance_kd[j] < 0) s.joint_gains.stance_kd[j] = derived.stance_kd[j];
    }
    return s;
  }

  // The source, checked against the MPC it feeds.
  static GaitSource& checked_source(GaitSource* g, const ControllerSettings& s) {
    require(g != nullptr, "Controller::gait", "a gait source is needed");
    const double dt = s.mpc.dt, mpc_horizon = static_cast<double>(s.mpc.steps) * dt;
    require(std::isfinite(g->period()) && is_multiple(g->period(), dt), "GaitSource::period",
            "must be a multiple of the MPC's dt (" + seconds(dt) + "), got " + seconds(g->period()));
    require(g->horizon() + eps >= g->period() + mpc_horizon, "GaitSource::horizon",
            "a schedule must cover one period of the source (" + seconds(g->period()) + ") plus the MPC horizon (" +
                seconds(mpc_horizon) + "), got " + seconds(g->horizon()));
    return *g;
  }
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

  Impl(const RobotModel& r, ControllerSettings s, std::unique_ptr<GaitSource> g)
      : robot(r),
        settings(resolved(r, (s.validate(), std::move(s)))),
        gait(std::move(g)),
        dt(settings.mpc.dt),
        shaper({settings.max_acceleration, settings.max_yaw_acceleration, settings.hold_gain, settings.hold_max_speed,
                settings.trim_time, settings.trim_max_speed}),
        schedules(robot.leg_count()),
        fallback(settings.max_mpc_failures, settings.safe_stance_time),
        balance(robot, settings.reference.ground_height),
        swings(robot, {dt, settings.mpc.steps, settings.swing_height, settings.max_swing_reach,
                       settings.reference.ground_height, settings.touchdown_depth}),
        torque_law(robot, settings.gains, settings.touchdown_depth, settings.joint_gains),
        mpc_job(robot, settings),
        plan_job(robot, checked_source(gait.get(), settings), settings.timing.before_plan),
        mpc_runner(mpc_mode(settings.timing), settings.timing.measured,
                   [this](const detail::MpcInput& in, detail::MpcOutput& out, std::stop_token) { mpc_job(in, out); },
                   {settings.timing.mpc_cpu, settings.timing.mpc_priority, std::chrono::microseconds(200)}),
        plan_runner(plan_mode(settings.timing, *gait), settings.timing.measured,
                    [this](const detail::PlanInput& in, detail::PlanOutput& out, std::stop_token stop) {
                      plan_job(in, out, stop);
                    },
                    {settings.timing.plan_cpu, settings.timing.plan_priority, std::chrono::microseconds(1000)}) {
    const TimingSettings& tm = settings.timing;
    if (tm.mode != Timing::instant) {
      mpc_latency = tm.mpc_latency < 0 ? dt : tm.mpc_latency;
      plan_latency = gait->answers_at_once() ? 0.0 : tm.plan_latency < 0 ? gait->period() : tm.plan_latency;
    }
    estimator = std::make_unique<LegKinematicEstimator>(robot, LegKinematicEstimatorSettings{});
    mpc_in.modes.resize(static_cast<std::size_t>(settings.mpc.steps));
    clock = SwingClock::standing(robot.leg_count());
    executing = ContactMode::all_stance(robot.leg_count());
    status.mode = executing;
  }
  ~Impl() {
    // The threads go before the jobs and the source they call.
    plan_runner.stop();
    mpc_runner.stop();
  }

  // ---- the tick -------------------------------------------------------------

  // The tick's output, either way round (ControllerSettings::output).
  void update(const Measurement& m, JointTorques& torques) {
    if (!tick(m)) {
      // Nothing sensible can be computed from a NaN state: no torque at all.
      for (auto& tau : torques) tau.setZero();
      return;
    }
    const double t = m.time - start_time;
    if (settings.output == DriveOutput::torque) {
      torque_law(m, t, executing, forces, swings, torques);
      return;
    }
    torque_law.commands(m, t, executing, forces, swings, law_commands);
    drive_torques(law_commands, m.q, m.qdot, torques, robot.leg_count());
  }

  void update(const Measurement& m, DriveCommands& commands) {
    if (!tick(m)) {
      // No stiffness, no damping, no torque: the drives go limp.
      commands.fill(JointCommand{});
      return;
    }
    const double t = m.time - start_time;
    if (settings.output == DriveOutput::joint_pd) {
      torque_law.commands(m, t, executing, forces, swings, commands);
      return;
    }
    torque_law(m, t, executing, forces, swings, law_torques);
    for (std::size_t k = 0; k < commands.size(); ++k) {
      JointCommand& c = commands[k];
      const bool leg = static_cast<int>(k) < robot.leg_count();
      c.q_des = leg ? m.q[k] : Vec3(Vec3::Zero());
      c.qd_des = leg ? m.qdot[k] : Vec3(Vec3::Zero());
      c.kp.setZero();
      c.kd.setZero();
      c.tau_ff = law_torques[k];
    }
  }

  // Everything of the tick but the torque law; false (the status says why)
  // when the measurement cannot be used.
  bool tick(const Measurement& m) {
    status.solved = status.planned = false;
    status.event.clear();
    status.estimator_fault = EstimatorFault::none;
    if (!started) {
      started = true;
      start_time = m.time;
    }
    if (!measurement_usable(m)) return false;
    const double t = m.time - start_time;
    mpc_runner.collect(t);
    if (plan_runner.collect(t)) offer_plan();
    const bool cycle = t + eps >= static_cast<double>(mpc_cycles) * dt;
    if (cycle) {
      account_clock(t);
      if (mpc_cycles > 0) {
        shaper.trim(m.body, dt, surprise.squaredNorm() > 0);
        shaper.ramp(dt);
      }
      if (fallback.leave_if_over(t, status.event)) schedules.clear();
    }
    if (plan_runner.due(t)) take_plan(t);
    bool stepped = false;
    if (mpc_runner.due(t)) {
      take_mpc(m, t);
      stepped = true;
    }
    if (cycle) {
      start_plan_if_due(m, t);
      stepped = start_mpc(m, t) || stepped;
      // No new solution at this step (late, skipped): the last good one's next step.
      if (!stepped) step_last_good(m, t);
      ++mpc_cycles;
    }
    if (balance.active()) balance.forces(m.body, executing, forces);
    swings.note_contacts(executing, m.contact, m.has_contact);
    status.mode = executing;
    status.forces = forces;
    status.safe_stance = fallback.safe_stance();
    return true;
  }

  bool measurement_usable(const Measurement& m) {
    bool finite = m.body.finite() && std::isfinite(m.time);
    for (int i = 0; i < robot.leg_count(); ++i)
      finite =
          finite && m.q[static_cast<std::size_t>(i)].allFinite() && m.qdot[static_cast<std::size_t>(i)].allFinite();
    if (finite) return true;
    status.event.kind = FallbackEvent::measurement_not_finite;
    return false;
  }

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

  // What the jobs' predictions apply over [from, to): the last usable
  // solution's steps there (only those: the snapshot crosses to another
  // core, and every cache line of it costs the tick).
  void fill_applied(detail::AppliedInputs& a, double from, double to) const {
    const MpcSolution& good = fallback.good();
    const double good_effect = fallback.good_effect();
    a.valid = fallback.has_good() && !good.inputs.empty();
    a.dt = dt;
    a.modes.clear();
    a.inputs.clear();
    if (!a.valid) return;
    const double last = static_cast<double>(good.inputs.size() - 1);
    const auto first = static_cast<std::size_t>(std::clamp(std::floor((from - good_effect) / dt + eps), 0.0, last));
    const auto end = static_cast<std::size_t>(std::clamp(std::ceil((to - good_effect) / dt - eps), 0.0, last)) + 1;
    a.t_from = good_effect + static_cast<double>(first) * dt;
    for (std::size_t k = first; k < std::max(end, first + 1); ++k) {
      a.modes.push_back(good.modes[k]);
      a.inputs.push_back(good.inputs[k]);
    }
  }

  // ---- the plan job -----------------------------------------------------------

  void start_plan_if_due(const Measurement& m, double t) {
    if (fallback.safe_stance()) return;
    const long k = std::lround(std::floor(t / gait->period() + eps));
    if (k <= plan_index) return;
    if (plan_runner.busy()) {  // the last plan is still computing or waiting to take effect
      ++status.skipped_plans;
      return;
    }
    plan_index = k;
    plan_in.t_input = t;
    plan_in.t_effect = t + plan_latency;
    plan_in.state = m.body;
    plan_in.clock = clock;
    plan_in.command = shaper.held(shaper.ahead(plan_latency), m.body);
    plan_in.reference = settings.reference;
    if (mpc_job.detects_surprise())
      plan_in.reference.surprise =
          surprise * std::exp(-std::max(plan_in.t_effect - surprise_time, 0.0) / settings.reference.recovery_time);
    fill_applied(plan_in.applied, plan_in.t_input, plan_in.t_effect);
    swings.forecast(m.body, plan_in.t_effect, plan_in.feet);
    plan_in.deadline = std::chrono::steady_clock::time_point::max();
    const bool threaded = plan_runner.mode() == detail::RunMode::threaded;
    if (threaded)
      plan_in.deadline = std::chrono::steady_clock::now() +
                         std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                             std::chrono::duration<double>(std::max(plan_latency - settings.timing.plan_margin, 0.0)));
    if (!plan_runner.start(plan_in, t)) {
      ++status.skipped_plans;
      return;
    }
    if (threaded) return;
    offer_plan();
    if (plan_runner.due(t)) take_plan(t);
  }

  // A plan computed and waiting for its instant: its schedule counts from then on.
  void offer_plan() {
    detail::PlanOutput& p = plan_runner.result();
    if (p.outcome.ok) schedules.offer(p.schedule, p.t_effect);
  }

  void take_plan(double t) {
    const detail::PlanOutput& p = plan_runner.result();
    plan_runner.taken();
    status.planned = true;
    status.plans += 1;
    status.plan_time = p.compute;
    status.plan_cost = p.outcome.cost;
    status.plan_stats = p.outcome.stats;
    status.plan_timing = {p.t_input, p.t_effect, t, p.compute};
    if (t > p.t_effect + eps) ++status.late_plans;
    if (schedules.has_next()) {  // offered: a usable plan
      schedules.adopt();
      return;
    }
    status.plan_failures += 1;
    status.event.clear();
    status.event.kind = FallbackEvent::plan_failed;
    status.event.cause = p.outcome.ok ? EventCause::plan_empty : EventCause::plan_error;
    if (!p.outcome.ok) status.event.set_detail(p.outcome.error);
  }

  // ---- the MPC job ------------------------------------------------------------

  // True when a solution was taken up (instant).
  bool start_mpc(const Measurement& m, double t) {
    if (mpc_runner.busy()) {
      ++status.skipped_mpc;
      return false;
    }
    mpc_in.t_input = t;
    mpc_in.t_effect = t + mpc_latency;
    mpc_in.state = m.body;
    for (std::size_t k = 0; k < mpc_in.modes.size(); ++k)
      mpc_in.modes[k] = scheduled_mode(mpc_in.t_effect + static_cast<double>(k) * dt);
    // Standing because no schedule covers now (safe stance, a gait source
    // that failed past its last plan's end, none yet): the MPC is asked to
    // stand still, not to move the body over feet that cannot step (measured:
    // standing under a 0.5 m/s reference after the planner failed, the
    // robot leaned on and fell within 0.8 s).
    const bool moving = scheduled(mpc_in.t_effect);
    mpc_in.tracked = moving ? shaper.ahead(mpc_latency) : VelocityCommand{};
    mpc_in.command = moving ? shaper.held(mpc_in.tracked, m.body) : VelocityCommand{};
    fill_applied(mpc_in.applied, mpc_in.t_input, mpc_in.t_effect);
    swings.forecast(m.body, mpc_in.t_effect, mpc_in.feet);
    if (!mpc_runner.start(mpc_in, t)) {
      ++status.skipped_mpc;
      return false;
    }
    if (!mpc_runner.due(t)) return false;  // threaded, or lockstep: later
    take_mpc(m, t);
    return true;
  }

  void take_mpc(const Measurement& m, double t) {
    std::swap(active, mpc_runner.result());
    mpc_runner.taken();
    if (active.error.empty()) {
      surprise = active.reference.surprise;
      surprise_time = active.t_effect;
      status.surprise = surprise;
    }
    const MpcSolution& sol = active.solution;
    const int n = robot.leg_count();
    status.solved = true;
    status.mpc_solves += 1;
    status.mpc_status = sol.status;
    status.mpc_iterations = sol.iterations;
    status.mpc_time = active.compute;
    status.mpc_timing = {active.t_input, active.t_effect, t, active.compute};
    if (t > active.t_effect + eps) ++status.late_mpc;
    // Steps of it already past (a late solution is used for the rest of its horizon).
    const auto k0 = static_cast<std::size_t>(std::max(0.0, std::floor((t - active.t_effect) / dt + eps)));
    const ContactMode now =
        fallback.safe_stance() || k0 >= active.modes.size() ? ContactMode::all_stance(n) : active.modes[k0];
    const bool usable = active.error.empty() && sol.usable() && k0 < sol.inputs.size();
    if (usable) {
      balance.release();
      status.mpc_cost = sol.cost;
      forces = sol.inputs[k0].forces;
      fallback.succeeded(sol, active.t_effect);
    } else {
      // Failed: bridge with the last good solution, then stand.
      status.mpc_failures += 1;
      const detail::MpcFailure why = active.error.empty()
                                         ? detail::MpcFailure{EventCause::mpc_failed, sol.status, sol.message}
                                         : detail::MpcFailure{EventCause::mpc_threw, sol.status, active.error};
      if (fallback.failed(t, why, status.event) == detail::FallbackPolicy::Action::bridge) {
        const MpcSolution& good = fallback.good();
        const double age = std::round((t - fallback.good_effect()) / dt);
        const auto k = static_cast<std::size_t>(std::clamp(age, 0.0, static_cast<double>(good.inputs.size() - 1)));
        forces = good.inputs[k].forces;
        share_weight(now);
      } else {
        balance.hold(m.body);
      }
    }
    execute(m, t, now);
    aim_swings(t, active.error.empty() && sol.usable() ? &sol : nullptr, active.t_effect);
  }

  // No solution taken up at this step: the last good one's step for now.
  void step_last_good(const Measurement& m, double t) {
    const int n = robot.leg_count();
    const double k = fallback.good_step(t, dt);
    if (k < 0) {  // none yet: balance on every leg until the first solution
      if (!balance.active()) balance.hold(m.body);
      return;
    }
    const MpcSolution& good = fallback.good();
    if (k >= static_cast<double>(good.inputs.size())) {
      fallback.enter_safe_stance(t, {EventCause::no_solution, MpcStatus::solver_failed, {}}, status.event);
      execute(m, t, ContactMode::all_stance(n));
      if (!balance.active()) balance.hold(m.body);
      return;
    }
    const auto i = static_cast<std::size_t>(k);
    const ContactMode now = fallback.safe_stance() ? ContactMode::all_stance(n) : good.modes[i];
    forces = good.inputs[i].forces;
    if (fallback.safe_stance()) share_weight(now);
    execute(m, t, now);
    aim_swings(t, &good, fallback.good_effect());
  }

  // A leg in the air carries nothing; the stance legs share the weight
  // where nothing else covers them.
  void share_weight(const ContactMode& now) {
    int down = 0;
    for (int i = 0; i < robot.leg_count(); ++i) down += now.stance(i) ? 1 : 0;
    for (int i = 0; i < robot.leg_count(); ++i) {
      if (!now.stance(i))
        forces.col(i).setZero();
      else if (forces.col(i).isZero() && down > 0)
        forces.col(i) = Vec3(0, 0, robot.weight() / down);
    }
  }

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

Controller::Controller(const RobotModel& robot, ControllerSettings settings, std::unique_ptr<GaitSource> gait)
    : impl_(std::make_unique<Impl>(robot, std::move(settings), std::move(gait))) {}
Controller::~Controller() = default;

void Controller::set_command(const VelocityCommand& command) {
  if (!std::isfinite(command.vx) || !std::isfinite(command.vy) || !std::isfinite(command.yaw_rate))
    throw std::invalid_argument("Controller::set_command: vx, vy and yaw_rate must be finite");
  impl_->shaper.set(command);
}
const VelocityCommand& Controller::command() const noexcept { return impl_->shaper.command(); }
const VelocityCommand& Controller::tracked_command() const noexcept { return impl_->shaper.tracked(); }
void Controller::update(const Measurement& m, JointTorques& torques) { impl_->update(m, torques); }
void Controller::update(const Measurement& m, DriveCommands& commands) { impl_->update(m, commands); }
void Controller::update(const SensorReadings& readings, JointTorques& torques) {
  Impl& d = *impl_;
  d.estimator_status = d.estimator->update(readings, d.executing, d.estimate);
  d.update(d.estimate, torques);
  d.status.estimator_fault = d.estimator_status.fault;
}
void Controller::update(const SensorReadings& readings, DriveCommands& commands) {
  Impl& d = *impl_;
  d.estimator_status = d.estimator->update(readings, d.executing, d.estimate);
  d.update(d.estimate, commands);
  d.status.estimator_fault = d.estimator_status.fault;
}
void Controller::set_estimator(std::unique_ptr<StateEstimator> estimator) {
  if (!estimator) throw std::invalid_argument("Controller::set_estimator: a state estimator is needed");
  impl_->estimator = std::move(estimator);
}
void Controller::reset_estimate(const BodyState& initial, double time) { impl_->estimator->reset(initial, time); }
const Measurement& Controller::estimate() const noexcept { return impl_->estimate; }
const EstimatorStatus& Controller::estimator_status() const noexcept { return impl_->estimator_status; }
const ControllerStatus& Controller::status() const noexcept { return impl_->status; }
const RobotModel& Controller::robot() const noexcept { return impl_->robot; }
const ControllerSettings& Controller::settings() const noexcept { return impl_->settings; }
const MpcSolution& Controller::mpc_solution() const noexcept { return impl_->active.solution; }

}  // namespace legged
