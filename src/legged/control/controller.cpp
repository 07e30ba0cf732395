#include "legged/control/controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace legged {
namespace {
constexpr double eps = 1e-6;

bool is_multiple(double a, double b) {
  const double r = a / b;
  return r >= 1 - 1e-9 && std::abs(r - std::round(r)) < 1e-6;
}
}  // namespace

Controller::Controller(const RobotModel& robot, ControllerSettings settings)
    : robot_(robot),
      settings_(std::move(settings)),
      leg_(LegKinematics::of(robot)),
      mpc_(robot, settings_.mpc) {
  if (!(settings_.mpc.dt > 0) || settings_.mpc.steps < 1)
    throw std::invalid_argument("ControllerSettings.mpc: dt must be > 0 and steps >= 1");
  if (!(settings_.swing_height >= 0)) throw std::invalid_argument("ControllerSettings.swing_height: must be >= 0");
  if (!std::isfinite(settings_.touchdown_depth))
    throw std::invalid_argument("ControllerSettings.touchdown_depth: must be a finite number of metres");
  if (!(settings_.max_acceleration > 0) || !(settings_.max_yaw_acceleration > 0))
    throw std::invalid_argument("ControllerSettings.max_acceleration/max_yaw_acceleration: must be > 0");
  if (settings_.max_mpc_failures < 0) throw std::invalid_argument("ControllerSettings.max_mpc_failures: must be >= 0");
  if (settings_.gait == "mcts") {
    if (!is_multiple(settings_.planner.dt, settings_.mpc.dt))
      throw std::invalid_argument("ControllerSettings.planner.dt: must be a multiple of mpc.dt (" +
                                  std::to_string(settings_.mpc.dt) + " s)");
    if (settings_.planner.horizon * settings_.planner.dt + eps <
        settings_.planner.dt + settings_.mpc.steps * settings_.mpc.dt)
      throw std::invalid_argument(
          "ControllerSettings.planner.horizon: a plan must cover one replanning period plus the MPC horizon");
    planner_ = std::make_unique<GaitPlanner>(robot_, settings_.planner);
  } else {
    if (!(settings_.gait_period > 0)) throw std::invalid_argument("ControllerSettings.gait_period: must be > 0");
    fixed_ = FixedGait::named(settings_.gait, robot_, settings_.gait_period);  // throws for an unknown name
  }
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
  if (fixed_) return fixed_->mode_at(t + eps);
  const double k = std::floor((t - plan_start_) / settings_.planner.dt + eps);
  if (k >= 0 && k < static_cast<double>(plan_modes_.size())) return plan_modes_[static_cast<std::size_t>(k)];
  return ContactMode::all_stance(n);  // past the end of the plan (or none yet): stand
}

void Controller::enter_safe_stance(const Measurement& m, const std::string& why) {
  status_.safe_stance = true;
  safe_until_ = m.time - start_time_ + 1.0;
  status_.event = why + "; safe stance for 1 s";
}

void Controller::replan(const Measurement& m) {
  const double t = m.time - start_time_;
  try {
    planner_->plan_into(m.body, clock_, tracked_, settings_.reference, plan_);
    const Plan& plan = plan_;
    status_.plans += 1;
    status_.plan_time = std::chrono::duration<double>(plan.stats.time).count();
    status_.plan_cost = plan.cost;
    status_.plan_stats = plan.stats;
    if (!std::isfinite(plan.cost) || plan.cost >= settings_.planner.failed_solve_cost ||
        plan.schedule.modes.empty())
      throw std::runtime_error("no sequence with a successful MPC solve");
    plan_modes_ = plan.schedule.modes;
    plan_start_ = t;
  } catch (const std::exception& e) {
    status_.plan_failures += 1;
    status_.event = std::string("plan failed (") + e.what() + "): following the rest of the last plan";
  }
  status_.planned = true;
}

void Controller::solve_mpc(const Measurement& m) {
  const double t = m.time - start_time_;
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
    if (!status_.safe_stance) enter_safe_stance(m, why);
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

void Controller::update(const Measurement& m, JointTorques& torques) {
  status_.solved = status_.planned = false;
  status_.event.clear();
  const int n = robot_.leg_count();
  if (!started_) {
    started_ = true;
    start_time_ = m.time;
  }
  bool finite = m.body.finite() && std::isfinite(m.time);
  for (int i = 0; i < n; ++i)
    finite = finite && m.q[static_cast<std::size_t>(i)].allFinite() && m.qdot[static_cast<std::size_t>(i)].allFinite();
  if (!finite) {
    // Nothing sensible can be computed from a NaN state: no torque at all.
    for (auto& tau : torques) tau.setZero();
    status_.event = "measurement not finite: zero torques";
    return;
  }
  const double t = m.time - start_time_;
  const double dt = settings_.mpc.dt;
  if (t + eps >= static_cast<double>(ticks_mpc_) * dt) {
    // The contact clock at t: the mode executed over the last MPC step.
    if (ticks_mpc_ > 0) clock_ = clock_.after(executing_, dt);
    auto approach = [dt](double& x, double target, double rate) {
      x += std::clamp(target - x, -rate * dt, rate * dt);
    };
    if (ticks_mpc_ > 0) {
      approach(tracked_.vx, command_.vx, settings_.max_acceleration);
      approach(tracked_.vy, command_.vy, settings_.max_acceleration);
      approach(tracked_.yaw_rate, command_.yaw_rate, settings_.max_yaw_acceleration);
    }
    if (status_.safe_stance && t + eps >= safe_until_) {
      status_.safe_stance = false;
      status_.event = "leaving safe stance";
      plan_modes_.clear();
    }
    if (planner_ && !status_.safe_stance) {
      const long k = std::lround(std::floor(t / settings_.planner.dt + eps));
      if (k > plan_index_) {
        plan_index_ = k;
        replan(m);
      }
    }
    const ContactMode next = scheduled_mode(t);
    for (int i = 0; i < n; ++i) {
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
    solve_mpc(m);
    // Swing targets: the MPC's foot at the planned touchdown (or at its
    // horizon's end), on the ground; the swing lasts until that touchdown.
    for (int i = 0; i < n; ++i) {
      auto& s = swing_[static_cast<std::size_t>(i)];
      if (!s.active) continue;
      int k = 1;
      const int look = std::max(settings_.mpc.steps, 50);
      while (k < look && !scheduled_mode(t + k * dt).stance(i)) ++k;
      s.trajectory.duration = std::max(t + k * dt - s.lift_off, 2 * dt);
      const auto kk = static_cast<std::size_t>(std::min(k, settings_.mpc.steps));
      Vec3 target = (solution_.usable() ? solution_.states[kk].feet.col(i) : reference_.steps[kk].feet.col(i));
      target.z() = settings_.reference.ground_height;
      s.trajectory.target = target;
    }
    executing_ = next;
    ++ticks_mpc_;
  }
  status_.mode = executing_;
  status_.forces = forces_;
  torques_for(m, torques);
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
