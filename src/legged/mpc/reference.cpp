#include "legged/mpc/reference.hpp"

#include <algorithm>
#include <cmath>

namespace legged {

double yaw_of(const Mat3& r) { return std::atan2(r(1, 0), r(0, 0)); }

void make_reference(const RobotModel& robot, const BodyState& state, const VelocityCommand& cmd, double dt, int steps,
                    const ReferenceSettings& settings, Reference& out) {
  out.dt = dt;
  out.command = cmd;
  out.steps.resize(static_cast<std::size_t>(steps + 1));
  const double yaw0 = yaw_of(state.rotation);
  Vec3 p(state.position.x(), state.position.y(), settings.ground_height + robot.nominal_height);
  const Vec3 v_cmd0 = Eigen::AngleAxisd(yaw0, Vec3::UnitZ()).toRotationMatrix() * Vec3(cmd.vx, cmd.vy, 0.0);
  const Eigen::Vector2d error0 = state.velocity.head<2>() - v_cmd0.head<2>();
  const bool derive = !(settings.stance_duration > 0 && settings.max_foot_offset > 0 && settings.recovery_time != 0 &&
                        settings.recovery_deadband > 0);
  const GaitTiming timing = derive ? robot.gait_timing() : GaitTiming{};
  const double stance = settings.stance_duration > 0 ? settings.stance_duration : timing.stance_duration;
  const double max_offset = settings.max_foot_offset > 0 ? settings.max_foot_offset : timing.max_foot_offset;
  const double tau = settings.recovery_time != 0 ? settings.recovery_time : timing.recovery_time;
  const double deadband = settings.recovery_deadband > 0 ? settings.recovery_deadband : timing.surprise_velocity;
  // The part of the velocity error beyond the deadband (a push, not the
  // stride's own swing): what the reference lets decay. At most the error
  // whose Raibert offset the clip still lets through (2 m/s for the paper's
  // robot): beyond it the footholds cannot follow, and an absurd
  // measurement (1e200 m/s) gives a bounded reference. Zero when the
  // recovery is off (tau < 0): the paper's reference.
  const double e0 = error0.norm(), most = largest_followed_error(max_offset, stance);
  Eigen::Vector2d surprise = Eigen::Vector2d::Zero();
  if (tau > 0 && settings.surprise) {
    const double n = std::hypot(settings.surprise->x(), settings.surprise->y());
    if (std::isfinite(n) && n > 0) surprise = *settings.surprise * (std::min(n, most) / n);
  } else if (tau > 0 && e0 > deadband && std::isfinite(e0)) {
    surprise = error0 * (std::min(e0 - deadband, most) / e0);
  }
  out.surprise = surprise;
  for (int k = 0; k <= steps; ++k) {
    const double yaw = yaw0 + cmd.yaw_rate * dt * k;
    const Mat3 rz = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    StepReference& s = out.steps[static_cast<std::size_t>(k)];
    s.rotation = rz;
    s.velocity = rz * Vec3(cmd.vx, cmd.vy, 0.0);
    s.angular_velocity = Vec3(0, 0, cmd.yaw_rate);
    s.position = p;
    // The surprise decays in the reference's velocity. Raibert: half the
    // stance length ahead at that velocity, plus k times the velocity error
    // (the decaying surprise, and the rest of the present error, which only
    // the first steps can act on).
    const Eigen::Vector2d error =
        tau > 0 ? Eigen::Vector2d(surprise * std::exp(-k * dt / tau)) : Eigen::Vector2d::Zero();
    s.velocity.head<2>() += error;
    Eigen::Vector2d offset =
        s.velocity.head<2>() * stance * 0.5 + settings.raibert_gain * (error + (error0 - surprise));
    if (offset.norm() > max_offset) offset *= max_offset / offset.norm();
    s.foot_offset = offset;
    for (int i = 0; i < robot.leg_count(); ++i) {
      const Vec3 hip = p + rz * robot.legs[static_cast<std::size_t>(i)].hip;
      s.feet.col(i) = Vec3(hip.x() + offset.x(), hip.y() + offset.y(), settings.ground_height);
    }
    // Integrate with the mid-step heading, exact for constant speed and turn rate to O(dt^2).
    const double yaw_mid = yaw + 0.5 * cmd.yaw_rate * dt;
    p += Eigen::AngleAxisd(yaw_mid, Vec3::UnitZ()).toRotationMatrix() * Vec3(cmd.vx, cmd.vy, 0.0) * dt;
    // The decaying error's exact integral over the step.
    if (tau > 0) p.head<2>() += surprise * tau * (std::exp(-k * dt / tau) - std::exp(-(k + 1) * dt / tau));
  }
}

Reference make_reference(const RobotModel& robot, const BodyState& state, const VelocityCommand& cmd, double dt,
                         int steps, const ReferenceSettings& settings) {
  Reference r;
  make_reference(robot, state, cmd, dt, steps, settings, r);
  return r;
}

}  // namespace legged
