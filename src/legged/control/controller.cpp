#include "legged/control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "legged/model/settings_error.hpp"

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

void ControllerSettings::validate() const {
  mpc.validate();
  const ReferenceSettings& r = reference;
  require(std::isfinite(r.stance_duration) && r.stance_duration >= 0 && r.stance_duration <= 10,
          "ReferenceSettings::stance_duration", "must be a number of seconds in [0, 10]");
  require(std::isfinite(r.raibert_gain) && r.raibert_gain >= 0 && r.raibert_gain <= 1, "ReferenceSettings::raibert_gain",
          "must be a number of seconds in [0, 1]");
  require(std::isfinite(r.max_foot_offset) && r.max_foot_offset >= 0 && r.max_foot_offset <= 10,
          "ReferenceSettings::max_foot_offset", "must be a number of metres in [0, 10]");
  require(std::isfinite(r.ground_height) && std::abs(r.ground_height) <= 1e3, "ReferenceSettings::ground_height",
          "must be a finite number of metres within +-1000");
  require(std::isfinite(swing_height) && swing_height >= 0 && swing_height <= 1, "ControllerSettings::swing_height",
          "must be a number of metres in [0, 1]");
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
}

std::unique_ptr<GaitSource> fixed_gait_source(const FixedGait& gait, const ControllerSettings& settings) {
  return std::make_unique<FixedGaitSource>(gait, settings.mpc.dt,
                                           static_cast<double>(settings.mpc.steps) * settings.mpc.dt + gait.period);
}

Controller::Controller(const RobotModel& robot, ControllerSettings settings, std::unique_ptr<GaitSource> gait)
    : robot_(robot),
      settings_((settings.validate(), std::move(settings))),
      gait_(std::move(gait)),
      leg_(LegKinematics::of(robot)),
      mpc_(robot, settings_.mpc) {
  require(gait_ != nullptr, "Controller::gait", "a gait source is needed");
  const double dt = settings_.mpc.dt, mpc_horizon = static_cast<double>(settings_.mpc.steps) * dt;
  require(std::isfinite(gait_->period()) && is_multiple(gait_->period(), dt), "GaitSource::period",
          "must be a multiple of the MPC's dt (" + seconds(dt) + "), got " + seconds(gait_->period()));
  require(gait_->horizon() + eps >= gait_->period() + mpc_horizon, "GaitSource::horizon",
          "a schedule must cover one period of the source (" + seconds(gait_->period()) + ") plus the MPC horizon (" +
              seconds(mpc_horizon) + "), got " + seconds(gait_->horizon()));
  modes_.resize(static_cast<std::size_t>(settings_.mpc.steps));
  clock_ = SwingClock::standing(robot_.leg_count());
  executing_ = ContactMode::all_stance(robot_.leg_count());
  status_.mode = executing_;
}

Controller::~Controller() = default;

void Controller::set_command(const VelocityCommand& command) {
  if (!std::isfinite(command.vx) || !std::isfinite(command.vy) || !std::isfinite(command.yaw_rate))
    throw std::invalid_argument("Controller::set_command: vx, vy and yaw_rate must be finite");
  command_ = command;
}

ContactMode Controller::scheduled_mode(double t) const {
  const int n = robot_.leg_count();
  if (status_.safe_stance) return ContactMode::all_stance(n);
  const double k = std::floor((t - schedule_start_) / schedule_.dt + eps);
  if (k >= 0 && k < static_cast<double>(schedule_.modes.size())) return schedule_.modes[static_cast<std::size_t>(k)];
  return ContactMode::all_stance(n);  // past the end of the schedule (or none yet): stand
}

double Controller::schedule_end() const { return schedule_start_ + schedule_.duration(); }

void Controller::enter_safe_stance(double t, const std::string& why) {
  status_.safe_stance = true;
  safe_until_ = t + settings_.safe_stance_time;
  status_.event = why + "; safe stance for " + seconds(settings_.safe_stance_time);
}

void Controller::update(const Measurement& m, JointTorques& torques) {
  status_.solved = status_.planned = false;
  status_.event.clear();
  if (!started_) {
    started_ = true;
    start_time_ = m.time;
  }
  if (!measurement_usable(m, torques)) return;
  const double t = m.time - start_time_;
  if (t + eps >= static_cast<double>(ticks_mpc_) * settings_.mpc.dt) mpc_cycle(m, t);
  status_.mode = executing_;
  status_.forces = forces_;
  torques_for(m, torques);
}

bool Controller::measurement_usable(const Measurement& m, JointTorques& torques) {
  bool finite = m.body.finite() && std::isfinite(m.time);
  for (int i = 0; i < robot_.leg_count(); ++i)
    finite = finite && m.q[static_cast<std::size_t>(i)].allFinite() && m.qdot[static_cast<std::size_t>(i)].allFinite();
  if (finite) return true;
  // Nothing sensible can be computed from a NaN state: no torque at all.
  for (auto& tau : torques) tau.setZero();
  status_.event = "measurement not finite: zero torques";
  return false;
}

// Every mpc.dt: the clock and the command move on, the gait source is asked
// when its period has come, swings start and end, the MPC solves, the swing
// feet are aimed at the MPC's footholds.
void Controller::mpc_cycle(const Measurement& m, double t) {
  advance_contact_clock();
  ramp_command();
  update_safe_stance(t);
  replan_if_due(m, t);
  const ContactMode next = scheduled_mode(t);
  start_and_end_swings(m, t, next);
  solve_mpc(m, t);
  aim_swings(t);
  executing_ = next;
  ++ticks_mpc_;
}

// The contact clock at t: the mode executed over the last MPC step.
void Controller::advance_contact_clock() {
  if (ticks_mpc_ > 0) clock_ = clock_.after(executing_, settings_.mpc.dt);
}

void Controller::ramp_command() {
  if (ticks_mpc_ == 0) return;
  const double dt = settings_.mpc.dt;
  auto approach = [dt](double& x, double target, double rate) { x += std::clamp(target - x, -rate * dt, rate * dt); };
  approach(tracked_.vx, command_.vx, settings_.max_acceleration);
  approach(tracked_.vy, command_.vy, settings_.max_acceleration);
  approach(tracked_.yaw_rate, command_.yaw_rate, settings_.max_yaw_acceleration);
}

void Controller::update_safe_stance(double t) {
  if (!status_.safe_stance || t + eps < safe_until_) return;
  status_.safe_stance = false;
  status_.event = "leaving safe stance";
  schedule_.modes.clear();
}

void Controller::replan_if_due(const Measurement& m, double t) {
  if (status_.safe_stance) return;
  const long k = std::lround(std::floor(t / gait_->period() + eps));
  if (k <= plan_index_) return;
  plan_index_ = k;
  request_.time = t;
  request_.state = m.body;
  request_.clock = clock_;
  request_.command = tracked_;
  request_.reference = settings_.reference;
  GaitOutcome outcome;
  try {
    outcome = gait_->plan(request_, answer_);
  } catch (const std::exception& e) {
    outcome.ok = false;
    outcome.error = e.what();
  }
  status_.planned = true;
  status_.plans += 1;
  status_.plan_time = std::chrono::duration<double>(outcome.stats.time).count();
  status_.plan_cost = outcome.cost;
  status_.plan_stats = outcome.stats;
  if (outcome.ok && !answer_.modes.empty() && answer_.dt > 0) {
    std::swap(schedule_, answer_);
    schedule_start_ = t;
    return;
  }
  status_.plan_failures += 1;
  status_.event = "plan failed (" + (outcome.ok ? std::string("an empty schedule") : outcome.error) +
                  "): following the rest of the last plan";
}

void Controller::start_and_end_swings(const Measurement& m, double t, const ContactMode& next) {
  for (int i = 0; i < robot_.leg_count(); ++i) {
    auto& s = swing_[static_cast<std::size_t>(i)];
    if (!next.stance(i) && !s.active) {
      s.active = true;
      s.lift_off = t;
      s.trajectory.start = m.body.feet.col(i);
      s.trajectory.target = m.body.feet.col(i);
      s.trajectory.height = settings_.swing_height;
      s.landed = false;
    } else if (next.stance(i)) {
      s.active = false;
    }
  }
}

void Controller::solve_mpc(const Measurement& m, double t) {
  const auto steps = static_cast<std::size_t>(settings_.mpc.steps);
  for (std::size_t k = 0; k < steps; ++k) modes_[k] = scheduled_mode(t + static_cast<double>(k) * settings_.mpc.dt);
  const VelocityCommand cmd = status_.safe_stance ? VelocityCommand{} : tracked_;
  make_reference(robot_, m.body, cmd, settings_.mpc.dt, settings_.mpc.steps, settings_.reference, reference_);
  // The last solution one step on seeds a solver that takes a start (the
  // QP ignores it).
  const WarmStart warm{have_solution_ ? &solution_ : nullptr, 1};
  mpc_.solve(m.body, modes_, reference_, warm, solution_);
  status_.solved = true;
  status_.mpc_solves += 1;
  status_.mpc_status = solution_.status;
  status_.mpc_iterations = solution_.iterations;
  status_.mpc_time = std::chrono::duration<double>(solution_.solve_time).count();
  const ContactMode now = modes_[0];
  if (solution_.usable()) {
    status_.mpc_cost = solution_.cost;
    forces_ = solution_.inputs[0].forces;
    good_ = solution_;
    good_age_ = 0;
    have_solution_ = true;
    failures_in_a_row_ = 0;
    return;
  }
  // Failed: bridge with the last good solution, then stand.
  status_.mpc_failures += 1;
  ++failures_in_a_row_;
  ++good_age_;
  const std::string why = std::string("MPC ") + to_string(solution_.status) + " (" + solution_.message + ")";
  have_solution_ = false;  // do not warm start from a failed solve
  if (!good_.inputs.empty() && failures_in_a_row_ <= settings_.max_mpc_failures) {
    const auto k = std::min(static_cast<std::size_t>(good_age_), good_.inputs.size() - 1);
    forces_ = good_.inputs[k].forces;
    status_.event = why + ": using the last good solution";
  } else {
    forces_.setZero();
    if (!status_.safe_stance) enter_safe_stance(t, why);
    else status_.event = why + ": static stance forces";
  }
  // A leg the schedule has in the air carries nothing; the stance legs share
  // the weight when no good solution covers them.
  int down = 0;
  for (int i = 0; i < robot_.leg_count(); ++i) down += now.stance(i) ? 1 : 0;
  for (int i = 0; i < robot_.leg_count(); ++i) {
    if (!now.stance(i)) forces_.col(i).setZero();
    else if (forces_.col(i).isZero() && down > 0) forces_.col(i) = Vec3(0, 0, robot_.weight() / down);
  }
}

// Swing targets: the MPC's foot at the planned touchdown (or at its
// horizon's end), on the ground; the swing lasts until that touchdown (at
// the latest the end of the schedule, past which the robot stands).
void Controller::aim_swings(double t) {
  const double dt = settings_.mpc.dt;
  const int last = std::max(1, static_cast<int>(std::ceil((schedule_end() - t) / dt - eps)));
  for (int i = 0; i < robot_.leg_count(); ++i) {
    auto& s = swing_[static_cast<std::size_t>(i)];
    if (!s.active) continue;
    int k = 1;
    while (k <= last && !scheduled_mode(t + k * dt).stance(i)) ++k;  // at `last` the schedule has ended: stance
    s.trajectory.duration = std::max(t + k * dt - s.lift_off, 2 * dt);
    const auto kk = static_cast<std::size_t>(std::min(k, settings_.mpc.steps));
    Vec3 target = (solution_.usable() ? solution_.states[kk].feet.col(i) : reference_.steps[kk].feet.col(i));
    target.z() = settings_.reference.ground_height;
    s.trajectory.target = target;
  }
}

void Controller::torques_for(const Measurement& m, JointTorques& torques) {
  const double t = m.time - start_time_;
  const Mat3& rot = m.body.rotation;
  const Vec3 omega_world = rot * m.body.angular_velocity;
  for (int i = 0; i < robot_.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    auto& s = swing_[k];
    Vec3 center, v;
    if (executing_.stance(i)) {
      if (!m.has_contact || m.contact[k] || settings_.touchdown_depth < 0) s.landed = true;
      if (s.landed) {
        torques[k] = stance_torques(leg_, m.q[k], rot, forces_.col(i), robot_.max_joint_torque);
        continue;
      }
      // Late touchdown: reach down below the touchdown point, at rest.
      center = s.trajectory.target + Vec3(0, 0, robot_.foot_radius - settings_.touchdown_depth);
      v.setZero();
    } else {
      const double ts = t - s.lift_off;
      center = s.trajectory.position(ts) + Vec3(0, 0, robot_.foot_radius);
      v = s.trajectory.velocity(ts);
    }
    const Vec3 rel = center - m.body.position;
    const Vec3 target_hip = rot.transpose() * rel - robot_.legs[k].hip;
    const Vec3 v_body = rot.transpose() * (v - m.body.velocity - omega_world.cross(rel));
    torques[k] = swing_torques(leg_, m.q[k], m.qdot[k], target_hip, v_body, settings_.gains, robot_.max_joint_torque);
  }
  for (int i = robot_.leg_count(); i < max_legs; ++i) torques[static_cast<std::size_t>(i)].setZero();
}

}  // namespace legged
