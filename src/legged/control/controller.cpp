#include "legged/control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "jobs.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/so3.hpp"
#include "worker.hpp"

namespace legged {
namespace {
constexpr double eps = 1e-6;

bool is_multiple(double a, double b) {
  const double r = a / b;
  return r >= 1 - 1e-9 && std::abs(r - std::round(r)) < 1e-6;
}
bool finite_non_negative(const Vec3& v) { return v.allFinite() && (v.array() >= 0).all(); }
std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}
}  // namespace

const char* to_string(Timing t) {
  switch (t) {
    case Timing::instant: return "instant";
    case Timing::lockstep: return "lockstep";
    case Timing::threaded: return "threaded";
  }
  return "unknown";
}

void TimingSettings::validate() const {
  require(std::isfinite(mpc_latency) && mpc_latency <= 10, "TimingSettings::mpc_latency",
          "must be a finite number of seconds, at most 10 (negative: one MPC period)");
  require(std::isfinite(plan_latency) && plan_latency <= 10, "TimingSettings::plan_latency",
          "must be a finite number of seconds, at most 10 (negative: one period of the gait source)");
  require(std::isfinite(plan_margin) && plan_margin >= 0 && plan_margin <= 10, "TimingSettings::plan_margin",
          "must be a number of seconds in [0, 10]");
  require(worker_cpu >= -1 && worker_cpu < 1024, "TimingSettings::worker_cpu", "must be -1 (none) or a CPU number");
  require(mpc_priority >= 0 && mpc_priority <= 99, "TimingSettings::mpc_priority", "must be 0 (none) to 99");
}

void ControllerSettings::validate() const {
  mpc.validate();
  timing.validate();
  const ReferenceSettings& r = reference;
  require(std::isfinite(r.stance_duration) && r.stance_duration >= 0 && r.stance_duration <= 10,
          "ReferenceSettings::stance_duration", "must be a number of seconds in [0, 10] (0: the robot's)");
  require(std::isfinite(r.raibert_gain) && r.raibert_gain >= 0 && r.raibert_gain <= 1, "ReferenceSettings::raibert_gain",
          "must be a number of seconds in [0, 1]");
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
  require(surprise_detector == SurpriseDetector::prediction || surprise_detector == SurpriseDetector::command,
          "ControllerSettings::surprise_detector", "must be prediction or command");
  require(!reference.surprise, "ReferenceSettings::surprise",
          "is what the controller's detector measures, not a setting: leave it unset (see surprise_detector)");
  require(std::isfinite(hold_max_speed) && hold_max_speed > 0 && hold_max_speed <= 10, "ControllerSettings::hold_max_speed",
          "must be a number of m/s in (0, 10]");
}

ControllerSettings::SurpriseDetector surprise_detector_of(const std::string& name) {
  if (name == "prediction") return ControllerSettings::SurpriseDetector::prediction;
  if (name == "command") return ControllerSettings::SurpriseDetector::command;
  throw SettingsError("ControllerSettings::surprise_detector", "must be prediction or command, got '" + name + "'");
}

std::unique_ptr<GaitSource> fixed_gait_source(const FixedGait& gait, const ControllerSettings& settings) {
  return std::make_unique<FixedGaitSource>(
      gait, settings.mpc.dt,
      static_cast<double>(settings.mpc.steps) * settings.mpc.dt + std::max(gait.period, settings.mpc.dt));
}

struct Controller::Impl {
  struct Swing {
    bool active = false;
    double lift_off = 0;        // s
    SwingTrajectory trajectory; // world frame, foot contact point
    // After a swing: the foot has touched the ground since its stance began.
    // Until it has (a late touchdown), the leg keeps reaching for the ground
    // instead of pushing a force into the air.
    bool landed = true;
  };
  // A job's result waiting for the instant it takes effect.
  template <class Out>
  struct Pending {
    Out out;
    bool waiting = false;  // holds a result not taken up yet
    double take_at = 0;    // controller time it is taken up at
  };

  RobotModel robot;
  ControllerSettings settings;
  std::unique_ptr<GaitSource> gait;
  LegKinematics leg;
  double dt, mpc_latency, plan_latency;
  VelocityCommand command, tracked;
  bool holding = false;     // station keeping: anchor set
  Vec3 hold_at = Vec3::Zero();

  detail::MpcJob mpc_job;
  detail::PlanJob plan_job;
  std::optional<detail::Worker<detail::MpcInput, detail::MpcOutput>> mpc_worker;
  std::optional<detail::Worker<detail::PlanInput, detail::PlanOutput>> plan_worker;
  detail::MpcInput mpc_in;
  detail::PlanInput plan_in;
  Pending<detail::MpcOutput> mpc_pending;
  Pending<detail::PlanOutput> plan_pending;
  bool mpc_running = false, plan_running = false;  // threaded: posted, output not taken yet
  bool plan_inline = false;  // the source answers inside the tick, at once

  detail::MpcOutput active;     // the MPC solution taken up last (possibly failed)
  MpcSolution good;             // the last usable one
  double good_effect = 0;
  bool have_good = false;
  int failures_in_a_row = 0;
  // The MPC job's last surprise (ControllerSettings::surprise_detector) and
  // the instant it is for: the plan job's reference decays it on.
  Eigen::Vector2d surprise = Eigen::Vector2d::Zero();
  double surprise_time = 0;

  // Timing on the controller's own clock (the measurement's time).
  bool started = false;
  double start_time = 0;
  long mpc_cycles = 0;          // MPC periods begun (its grid index)
  long plan_index = -1;         // index of the last question on the source's period
  // The schedule being followed, from schedule_start on.
  ContactSchedule schedule;
  double schedule_start = 0;
  SwingClock clock;             // executed contact and air times, up to clock_time
  double clock_time = 0;
  ContactMode executing;
  std::array<Swing, max_legs> swing{};
  Feet forces = Feet::Zero();   // stance forces held until the next MPC step
  double safe_until = 0;        // safe stance lasts until then (controller time)
  ControllerStatus status;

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
    return s;
  }

  Impl(const RobotModel& r, ControllerSettings s, std::unique_ptr<GaitSource> g)
      : robot(r),
        settings(resolved(r, (s.validate(), std::move(s)))),
        gait(std::move(g)),
        leg(LegKinematics::of(r)),
        dt(settings.mpc.dt),
        mpc_latency(0),
        plan_latency(0),
        mpc_job(robot, settings),
        plan_job(robot, checked_source(gait.get()), settings.timing.before_plan) {
    const double mpc_horizon = static_cast<double>(settings.mpc.steps) * dt;
    require(std::isfinite(gait->period()) && is_multiple(gait->period(), dt), "GaitSource::period",
            "must be a multiple of the MPC's dt (" + seconds(dt) + "), got " + seconds(gait->period()));
    require(gait->horizon() + eps >= gait->period() + mpc_horizon, "GaitSource::horizon",
            "a schedule must cover one period of the source (" + seconds(gait->period()) + ") plus the MPC horizon (" +
                seconds(mpc_horizon) + "), got " + seconds(gait->horizon()));
    const TimingSettings& tm = settings.timing;
    plan_inline = tm.mode == Timing::instant || gait->answers_at_once();
    if (tm.mode != Timing::instant) {
      mpc_latency = tm.mpc_latency < 0 ? dt : tm.mpc_latency;
      plan_latency = gait->answers_at_once() ? 0.0 : tm.plan_latency < 0 ? gait->period() : tm.plan_latency;
    }
    mpc_in.modes.resize(static_cast<std::size_t>(settings.mpc.steps));
    clock = SwingClock::standing(robot.leg_count());
    executing = ContactMode::all_stance(robot.leg_count());
    status.mode = executing;
    if (tm.mode == Timing::threaded && !plan_inline)
      plan_worker.emplace(
          [this](const detail::PlanInput& in, detail::PlanOutput& out, std::stop_token stop) { plan_job(in, out, stop); },
          tm.worker_cpu, std::chrono::microseconds(1000));
    if (tm.mode == Timing::threaded) {
      mpc_worker.emplace([this](const detail::MpcInput& in, detail::MpcOutput& out, std::stop_token) { mpc_job(in, out); },
                         tm.worker_cpu, std::chrono::microseconds(200), tm.mpc_priority);
    }
  }
  ~Impl() {
    // The threads go before the jobs and the source they call.
    plan_worker.reset();
    mpc_worker.reset();
  }

  static GaitSource& checked_source(GaitSource* g) {
    require(g != nullptr, "Controller::gait", "a gait source is needed");
    return *g;
  }

  // ---- the tick -------------------------------------------------------------

  void update(const Measurement& m, JointTorques& torques) {
    status.solved = status.planned = false;
    status.event.clear();
    if (!started) {
      started = true;
      start_time = m.time;
    }
    if (!measurement_usable(m, torques)) return;
    const double t = m.time - start_time;
    collect_from_threads(t);
    const bool cycle = t + eps >= static_cast<double>(mpc_cycles) * dt;
    if (cycle) {
      account_clock(t);
      ramp_command();
      update_safe_stance(t);
    }
    if (plan_pending.waiting && t + eps >= plan_pending.take_at) take_plan(t);
    bool stepped = false;
    if (mpc_pending.waiting && t + eps >= mpc_pending.take_at) {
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
    status.mode = executing;
    status.forces = forces;
    torques_for(m, torques);
  }

  bool measurement_usable(const Measurement& m, JointTorques& torques) {
    bool finite = m.body.finite() && std::isfinite(m.time);
    for (int i = 0; i < robot.leg_count(); ++i)
      finite = finite && m.q[static_cast<std::size_t>(i)].allFinite() && m.qdot[static_cast<std::size_t>(i)].allFinite();
    if (finite) return true;
    // Nothing sensible can be computed from a NaN state: no torque at all.
    for (auto& tau : torques) tau.setZero();
    status.event = "measurement not finite: zero torques";
    return false;
  }

  // Threaded: finished results into the pending slots (never waits).
  void collect_from_threads(double t) {
    if (mpc_worker && mpc_running && mpc_worker->try_take(mpc_pending.out)) {
      mpc_running = false;
      mpc_pending.waiting = true;
      mpc_pending.take_at = std::max(mpc_pending.out.t_effect, t);
    }
    if (plan_worker && plan_running && plan_worker->try_take(plan_pending.out)) {
      plan_running = false;
      plan_pending.waiting = true;
      plan_pending.take_at = std::max(plan_pending.out.t_effect, t);
    }
  }

  // The contact clock up to t: the mode executed since it was last moved on.
  void account_clock(double t) {
    if (t > clock_time || mpc_cycles == 0) clock = clock.after(executing, std::max(t - clock_time, 0.0));
    clock_time = std::max(clock_time, t);
  }

  // The tracked command at `ahead` seconds from now, ramped on towards the
  // user's as the controller will (what a job's result will be tracking).
  [[nodiscard]] VelocityCommand command_ahead(double ahead) const {
    VelocityCommand c = tracked;
    if (!(ahead > 0)) return c;
    auto approach = [ahead](double& x, double target, double rate) {
      x += std::clamp(target - x, -rate * ahead, rate * ahead);
    };
    approach(c.vx, command.vx, settings.max_acceleration);
    approach(c.vy, command.vy, settings.max_acceleration);
    approach(c.yaw_rate, command.yaw_rate, settings.max_yaw_acceleration);
    return c;
  }

  // The command plus the station-keeping correction from the measured body.
  [[nodiscard]] VelocityCommand held(VelocityCommand c, const Measurement& m) {
    if (!(settings.hold_gain > 0)) return c;
    const bool still = command.vx == 0 && command.vy == 0 && tracked.vx == 0 && tracked.vy == 0;
    if (!still) {
      holding = false;
      return c;
    }
    if (!holding) {
      holding = true;
      hold_at = m.body.position;
    }
    const Mat3& r = m.body.rotation;
    const double yaw = std::atan2(r(1, 0), r(0, 0)), cy = std::cos(yaw), sy = std::sin(yaw);
    const double ex = hold_at.x() - m.body.position.x(), ey = hold_at.y() - m.body.position.y();
    double vx = settings.hold_gain * (cy * ex + sy * ey), vy = settings.hold_gain * (-sy * ex + cy * ey);
    const double speed = std::hypot(vx, vy);
    if (speed > settings.hold_max_speed) {
      vx *= settings.hold_max_speed / speed;
      vy *= settings.hold_max_speed / speed;
    }
    c.vx += vx;
    c.vy += vy;
    return c;
  }

  void ramp_command() {
    if (mpc_cycles == 0) return;
    auto approach = [this](double& x, double target, double rate) { x += std::clamp(target - x, -rate * dt, rate * dt); };
    approach(tracked.vx, command.vx, settings.max_acceleration);
    approach(tracked.vy, command.vy, settings.max_acceleration);
    approach(tracked.yaw_rate, command.yaw_rate, settings.max_yaw_acceleration);
  }

  void update_safe_stance(double t) {
    if (!status.safe_stance || t + eps < safe_until) return;
    status.safe_stance = false;
    status.event = "leaving safe stance";
    schedule.modes.clear();
  }

  void enter_safe_stance(double t, const std::string& why) {
    status.safe_stance = true;
    safe_until = t + settings.safe_stance_time;
    status.event = why + "; safe stance for " + seconds(settings.safe_stance_time);
  }

  // The mode scheduled for t: by the plan that will be in effect then (a
  // plan computed and waiting for its instant counts from that instant on:
  // the MPC solves that will execute it must follow it, or the robot would
  // execute one plan's steps on another plan's contact clock).
  [[nodiscard]] ContactMode scheduled_mode(double t) const {
    const int n = robot.leg_count();
    if (status.safe_stance) return ContactMode::all_stance(n);
    const detail::PlanOutput& p = plan_pending.out;
    const bool next_plan = plan_pending.waiting && p.outcome.ok && !p.schedule.modes.empty() && p.schedule.dt > 0 &&
                           t + eps >= p.t_effect;
    const ContactSchedule& s = next_plan ? p.schedule : schedule;
    const double start = next_plan ? p.t_effect : schedule_start;
    const double k = std::floor((t - start) / s.dt + eps);
    if (k >= 0 && k < static_cast<double>(s.modes.size())) return s.modes[static_cast<std::size_t>(k)];
    return ContactMode::all_stance(n);  // past the end of the schedule (or none yet): stand
  }

  // A schedule (the one in effect at t, or a plan waiting for its instant)
  // covers t: past its end the robot stands.
  [[nodiscard]] bool scheduled(double t) const {
    if (status.safe_stance) return false;
    const detail::PlanOutput& p = plan_pending.out;
    if (plan_pending.waiting && p.outcome.ok && !p.schedule.modes.empty() && t + eps >= p.t_effect)
      return t < p.t_effect + p.schedule.duration() - eps;
    return !schedule.modes.empty() && t + eps >= schedule_start && t < schedule_start + schedule.duration() - eps;
  }

  // Each foot at `at`: on its swing trajectory, or where it stands.
  void forecast_feet(const Measurement& m, double at, detail::FootForecast& f) const {
    for (int i = 0; i < robot.leg_count(); ++i) {
      const auto& s = swing[static_cast<std::size_t>(i)];
      f.known[static_cast<std::size_t>(i)] = true;
      f.at.col(i) = s.active ? s.trajectory.position(at - s.lift_off) : Vec3(m.body.feet.col(i));
    }
  }

  // What the jobs' predictions apply over [from, to): the last usable
  // solution's steps there (only those: the snapshot crosses to another
  // core, and every cache line of it costs the tick).
  void fill_applied(detail::AppliedInputs& a, double from, double to) const {
    a.valid = have_good && !good.inputs.empty();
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
    if (status.safe_stance) return;
    const long k = std::lround(std::floor(t / gait->period() + eps));
    if (k <= plan_index) return;
    if (plan_running || plan_pending.waiting) {  // the last plan is still computing or waiting to take effect
      ++status.skipped_plans;
      return;
    }
    plan_index = k;
    plan_in.t_input = t;
    plan_in.t_effect = t + plan_latency;
    plan_in.state = m.body;
    plan_in.clock = clock;
    plan_in.command = held(command_ahead(plan_latency), m);
    plan_in.reference = settings.reference;
    if (mpc_job.detects_surprise())
      plan_in.reference.surprise =
          surprise * std::exp(-std::max(plan_in.t_effect - surprise_time, 0.0) / settings.reference.recovery_time);
    fill_applied(plan_in.applied, plan_in.t_input, plan_in.t_effect);
    forecast_feet(m, plan_in.t_effect, plan_in.feet);
    plan_in.deadline = std::chrono::steady_clock::time_point::max();
    if (plan_worker) {
      plan_in.deadline = std::chrono::steady_clock::now() +
                         std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                             std::chrono::duration<double>(std::max(plan_latency - settings.timing.plan_margin, 0.0)));
      if (plan_worker->try_post(plan_in)) plan_running = true;
      else ++status.skipped_plans;
      return;
    }
    plan_job(plan_in, plan_pending.out, std::stop_token{});
    plan_pending.waiting = true;
    plan_pending.take_at = plan_inline ? t : take_at(plan_in.t_effect, t, plan_pending.out.compute);
    if (t + eps >= plan_pending.take_at) take_plan(t);
  }

  // Inline jobs: when a result takes effect.
  [[nodiscard]] double take_at(double effect, double t, double compute) const {
    if (settings.timing.mode == Timing::instant) return t;
    return settings.timing.measured ? std::max(effect, t + compute) : effect;
  }

  void take_plan(double t) {
    detail::PlanOutput& p = plan_pending.out;
    plan_pending.waiting = false;
    status.planned = true;
    status.plans += 1;
    status.plan_time = p.compute;
    status.plan_cost = p.outcome.cost;
    status.plan_stats = p.outcome.stats;
    status.plan_timing = {p.t_input, p.t_effect, t, p.compute};
    if (t > p.t_effect + eps) ++status.late_plans;
    if (p.outcome.ok && !p.schedule.modes.empty() && p.schedule.dt > 0) {
      std::swap(schedule, p.schedule);
      schedule_start = p.t_effect;
      return;
    }
    status.plan_failures += 1;
    status.event = "plan failed (" + (p.outcome.ok ? std::string("an empty schedule") : p.outcome.error) +
                   "): following the rest of the last plan";
  }

  // ---- the MPC job ------------------------------------------------------------

  // True when a solution was taken up (instant).
  bool start_mpc(const Measurement& m, double t) {
    if (mpc_running || mpc_pending.waiting) {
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
    mpc_in.command = scheduled(mpc_in.t_effect) ? held(command_ahead(mpc_latency), m) : VelocityCommand{};
    fill_applied(mpc_in.applied, mpc_in.t_input, mpc_in.t_effect);
    forecast_feet(m, mpc_in.t_effect, mpc_in.feet);
    if (settings.timing.mode == Timing::threaded) {
      if (mpc_worker->try_post(mpc_in)) mpc_running = true;
      else ++status.skipped_mpc;
      return false;
    }
    mpc_job(mpc_in, mpc_pending.out);
    mpc_pending.waiting = true;
    mpc_pending.take_at = take_at(mpc_in.t_effect, t, mpc_pending.out.compute);
    if (t + eps < mpc_pending.take_at) return false;
    take_mpc(m, t);
    return true;
  }

  void take_mpc(const Measurement& m, double t) {
    std::swap(active, mpc_pending.out);
    mpc_pending.waiting = false;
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
    const ContactMode now = status.safe_stance || k0 >= active.modes.size() ? ContactMode::all_stance(n) : active.modes[k0];
    if (active.error.empty() && sol.usable() && k0 < sol.inputs.size()) {
      balancing = false;
      status.mpc_cost = sol.cost;
      forces = sol.inputs[k0].forces;
      good = sol;
      good_effect = active.t_effect;
      have_good = true;
      failures_in_a_row = 0;
    } else {
      // Failed: bridge with the last good solution, then stand.
      status.mpc_failures += 1;
      ++failures_in_a_row;
      const std::string why = active.error.empty()
                                  ? std::string("MPC ") + to_string(sol.status) + " (" + sol.message + ")"
                                  : "MPC job threw (" + active.error + ")";
      if (have_good && !good.inputs.empty() && failures_in_a_row <= settings.max_mpc_failures) {
        const double age = std::round((t - good_effect) / dt);
        const auto k = static_cast<std::size_t>(std::clamp(age, 0.0, static_cast<double>(good.inputs.size() - 1)));
        forces = good.inputs[k].forces;
        status.event = why + ": using the last good solution";
        share_weight(now);
      } else {
        if (!status.safe_stance) enter_safe_stance(t, why);
        else status.event = why + ": balancing without the MPC";
        start_balancing(m);
      }
    }
    execute(m, t, now);
    aim_swings(t, active.error.empty() && sol.usable() ? &sol : nullptr, active.t_effect, active.reference);
  }

  // No solution taken up at this step: the last good one's step for now.
  void step_last_good(const Measurement& m, double t) {
    const int n = robot.leg_count();
    const double k = have_good ? std::floor((t - good_effect) / dt + eps) : -1;
    if (k < 0) {  // none yet: balance on every leg until the first solution
      if (!balancing) start_balancing(m);
      return;
    }
    if (k >= static_cast<double>(good.inputs.size())) {
      if (!status.safe_stance) enter_safe_stance(t, "no MPC solution covers now");
      execute(m, t, ContactMode::all_stance(n));
      if (!balancing) start_balancing(m);
      return;
    }
    const auto i = static_cast<std::size_t>(k);
    const ContactMode now = status.safe_stance ? ContactMode::all_stance(n) : good.modes[i];
    forces = good.inputs[i].forces;
    if (status.safe_stance) share_weight(now);
    execute(m, t, now);
    aim_swings(t, &good, good_effect, active.reference);
  }

  // ---- the balance law: no MPC solution to follow ---------------------------
  // The stance feet's forces for the body wrench of a PD on the pose held
  // (where balancing began, at the nominal height, level) and on zero
  // velocity: the least-norm forces for that wrench, each clipped into its
  // friction pyramid and force limit. Every tick, bounded work, no heap.
  bool balancing = false;
  Vec3 hold_position = Vec3::Zero();
  Mat3 hold_rotation = Mat3::Identity();

  void start_balancing(const Measurement& m) {
    balancing = true;
    hold_position = Vec3(m.body.position.x(), m.body.position.y(), settings.reference.ground_height + robot.nominal_height);
    hold_rotation = Eigen::AngleAxisd(yaw_of(m.body.rotation), Vec3::UnitZ()).toRotationMatrix();
  }

  void balance_forces(const Measurement& m) {
    constexpr double kp = 100, kd = 20;  // 1/s^2, 1/s: critically damped, ~0.2 s
    const BodyState& b = m.body;
    const double mg = robot.weight();
    Vec3 f = robot.mass * (Vec3(0, 0, robot.gravity) + kp * (hold_position - b.position) - kd * b.velocity);
    const Vec3 omega_world = b.rotation * b.angular_velocity;
    const Vec3 rot_error = b.rotation * so3::log(b.rotation.transpose() * hold_rotation);
    const Mat3 inertia_world = b.rotation * robot.inertia * b.rotation.transpose();
    Vec3 tau = inertia_world * (kp * rot_error - kd * omega_world);
    // An absurd state must not ask for absurd forces.
    if (!f.allFinite() || !tau.allFinite()) {
      f = Vec3(0, 0, mg);
      tau.setZero();
    }
    f = f.cwiseMax(Vec3(-mg, -mg, 0)).cwiseMin(Vec3(mg, mg, 2 * mg));
    tau = tau.cwiseMax(Vec3::Constant(-mg)).cwiseMin(Vec3::Constant(mg));
    distribute(b, f, tau, forces);
  }

  // A leg in the air carries nothing; the stance legs share the weight
  // where nothing else covers them.
  void share_weight(const ContactMode& now) {
    int down = 0;
    for (int i = 0; i < robot.leg_count(); ++i) down += now.stance(i) ? 1 : 0;
    for (int i = 0; i < robot.leg_count(); ++i) {
      if (!now.stance(i)) forces.col(i).setZero();
      else if (forces.col(i).isZero() && down > 0) forces.col(i) = Vec3(0, 0, robot.weight() / down);
    }
  }

  // From t on the robot executes `next`: swings start and end.
  void execute(const Measurement& m, double t, const ContactMode& next) {
    account_clock(t);
    for (int i = 0; i < robot.leg_count(); ++i) {
      auto& s = swing[static_cast<std::size_t>(i)];
      if (!next.stance(i) && !s.active) {
        s.active = true;
        s.lift_off = t;
        s.trajectory.start = m.body.feet.col(i);
        s.trajectory.target = m.body.feet.col(i);
        s.trajectory.height = settings.swing_height;
        s.landed = false;
      } else if (next.stance(i)) {
        s.active = false;
      }
    }
    executing = next;
  }

  // Swing targets: the solution's foot at the planned touchdown (or at its
  // horizon's end), on the ground; the swing lasts until that touchdown (at
  // the latest the end of the schedule, past which the robot stands).
  void aim_swings(double t, const MpcSolution* sol, double effect, const Reference& ref) {
    const detail::PlanOutput& p = plan_pending.out;
    const double end = plan_pending.waiting && p.outcome.ok ? p.t_effect + p.schedule.duration()
                                                            : schedule_start + schedule.duration();
    const int last = std::max(1, static_cast<int>(std::ceil((end - t) / dt - eps)));
    const double base = std::max(0.0, std::round((t - effect) / dt));
    for (int i = 0; i < robot.leg_count(); ++i) {
      auto& s = swing[static_cast<std::size_t>(i)];
      if (!s.active) continue;
      int k = 1;
      while (k <= last && !scheduled_mode(t + k * dt).stance(i)) ++k;  // at `last` the schedule has ended: stance
      s.trajectory.duration = std::max(t + k * dt - s.lift_off, 2 * dt);
      const auto kk = static_cast<std::size_t>(std::min(base + k, static_cast<double>(settings.mpc.steps)));
      Vec3 target;
      if (sol) {
        const BodyState& td = sol->states[std::min(kk, sol->states.size() - 1)];
        target = td.feet.col(i);
        if (settings.max_swing_reach > 0) {
          // Within reach of the hip where the MPC has the body at touchdown.
          const Vec3 hip = td.position + td.rotation * robot.legs[static_cast<std::size_t>(i)].hip;
          const Eigen::Vector2d off = target.head<2>() - hip.head<2>();
          if (off.norm() > settings.max_swing_reach) target.head<2>() = hip.head<2>() + off * (settings.max_swing_reach / off.norm());
        }
      } else if (!ref.steps.empty()) {
        target = ref.steps[std::min(kk, ref.steps.size() - 1)].feet.col(i);
      } else {
        target = s.trajectory.target;
      }
      target.z() = settings.reference.ground_height;
      s.trajectory.target = target;
    }
  }

  // ---- the torque law ---------------------------------------------------------

  // Least-norm stance forces for the wrench (f, tau) about the CoM into
  // `out`, each clipped into its pyramid and limit.
  void distribute(const BodyState& b, const Vec3& f, const Vec3& tau, Feet& out) const {
    Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 3 * max_legs> A(6, 3 * robot.leg_count());
    A.setZero();
    int n = 0;
    std::array<int, max_legs> legs{};
    for (int i = 0; i < robot.leg_count(); ++i) {
      if (!executing.stance(i)) continue;
      A.block<3, 3>(0, 3 * n).setIdentity();
      A.block<3, 3>(3, 3 * n) = so3::hat(Vec3(b.feet.col(i) - b.position));
      legs[static_cast<std::size_t>(n++)] = i;
    }
    out.setZero();
    if (n == 0) return;
    Eigen::Matrix<double, 6, 1> w;
    w << f, tau;
    const auto An = A.leftCols(3 * n);
    const Eigen::Matrix<double, 6, 6> AAt = An * An.transpose() + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 6, 1> y = AAt.ldlt().solve(w);
    for (int j = 0; j < n; ++j) {
      const int leg = legs[static_cast<std::size_t>(j)];
      Vec3 fi = An.block<6, 3>(0, 3 * j).transpose() * y;
      fi.z() = std::clamp(fi.z(), 0.0, robot.max_normal_force);
      const double tangential = fi.head<2>().norm(), limit = robot.friction * fi.z();
      if (tangential > limit) fi.head<2>() *= limit / tangential;
      out.col(leg) = fi;
    }
  }

  void torques_for(const Measurement& m, JointTorques& torques) {
    if (balancing) {
      balance_forces(m);
      status.forces = forces;
    }
    const double t = m.time - start_time;
    const Mat3& rot = m.body.rotation;
    const Vec3 omega_world = rot * m.body.angular_velocity;
    for (int i = 0; i < robot.leg_count(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      auto& s = swing[k];
      Vec3 center, v;
      if (executing.stance(i)) {
        if (!m.has_contact || m.contact[k] || settings.touchdown_depth < 0) s.landed = true;
        if (s.landed) {
          torques[k] = stance_torques(leg, m.q[k], rot, forces.col(i), robot.max_joint_torque);
          continue;
        }
        // Late touchdown: reach down below the touchdown point, at rest.
        center = s.trajectory.target + Vec3(0, 0, robot.foot_radius - settings.touchdown_depth);
        v.setZero();
      } else {
        const double ts = t - s.lift_off;
        center = s.trajectory.position(ts) + Vec3(0, 0, robot.foot_radius);
        v = s.trajectory.velocity(ts);
      }
      const Vec3 rel = center - m.body.position;
      const Vec3 target_hip = rot.transpose() * rel - robot.legs[k].hip;
      const Vec3 v_body = rot.transpose() * (v - m.body.velocity - omega_world.cross(rel));
      torques[k] = swing_torques(leg, m.q[k], m.qdot[k], target_hip, v_body, settings.gains, robot.max_joint_torque);
    }
    for (int i = robot.leg_count(); i < max_legs; ++i) torques[static_cast<std::size_t>(i)].setZero();
  }
};

Controller::Controller(const RobotModel& robot, ControllerSettings settings, std::unique_ptr<GaitSource> gait)
    : impl_(std::make_unique<Impl>(robot, std::move(settings), std::move(gait))) {}
Controller::~Controller() = default;

void Controller::set_command(const VelocityCommand& command) {
  if (!std::isfinite(command.vx) || !std::isfinite(command.vy) || !std::isfinite(command.yaw_rate))
    throw std::invalid_argument("Controller::set_command: vx, vy and yaw_rate must be finite");
  impl_->command = command;
}
const VelocityCommand& Controller::command() const noexcept { return impl_->command; }
const VelocityCommand& Controller::tracked_command() const noexcept { return impl_->tracked; }
void Controller::update(const Measurement& m, JointTorques& torques) { impl_->update(m, torques); }
const ControllerStatus& Controller::status() const noexcept { return impl_->status; }
const RobotModel& Controller::robot() const noexcept { return impl_->robot; }
const ControllerSettings& Controller::settings() const noexcept { return impl_->settings; }
const MpcSolution& Controller::mpc_solution() const noexcept { return impl_->active.solution; }

}  // namespace legged
