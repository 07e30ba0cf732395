#include "command_shaper.hpp"

#include <algorithm>
#include <cmath>

#include "legged/mpc/reference.hpp"

namespace legged::detail {

namespace {
// (x, y) of the world frame in the body's heading frame (yaw only).
Eigen::Vector2d in_heading(const Mat3& rotation, double x, double y) {
  const double yaw = yaw_of(rotation), cy = std::cos(yaw), sy = std::sin(yaw);
  return {cy * x + sy * y, -sy * x + cy * y};
}
}  // namespace

void CommandShaper::ramp(double dt) {
  auto approach = [dt](double& x, double target, double rate) { x += std::clamp(target - x, -rate * dt, rate * dt); };
  approach(tracked_.vx, command_.vx, limits_.max_acceleration);
  approach(tracked_.vy, command_.vy, limits_.max_acceleration);
  approach(tracked_.yaw_rate, command_.yaw_rate, limits_.max_yaw_acceleration);
}

VelocityCommand CommandShaper::ahead(double ahead) const {
  VelocityCommand c = tracked_;
  if (!(ahead > 0)) return c;
  auto approach = [ahead](double& x, double target, double rate) {
    x += std::clamp(target - x, -rate * ahead, rate * ahead);
  };
  approach(c.vx, command_.vx, limits_.max_acceleration);
  approach(c.vy, command_.vy, limits_.max_acceleration);
  approach(c.yaw_rate, command_.yaw_rate, limits_.max_yaw_acceleration);
  return c;
}

void CommandShaper::trim(const BodyState& body, double dt, bool hold) {
  if (!(limits_.trim_time > 0)) return;
  if (!(tracked_ == command_) || hold || holding_ || !body.finite()) return;
  const Eigen::Vector2d v = in_heading(body.rotation, body.velocity.x(), body.velocity.y());
  trim_ += (v - Eigen::Vector2d(tracked_.vx, tracked_.vy)) * (dt / limits_.trim_time);
  const double n = trim_.norm();
  if (n > limits_.trim_max_speed) trim_ *= limits_.trim_max_speed / n;
}

VelocityCommand CommandShaper::held(VelocityCommand c, const BodyState& body) {
  if (!holding_) {  // (the trim is zero while it is off)
    c.vx -= trim_.x();
    c.vy -= trim_.y();
  }
  if (!(limits_.hold_gain > 0)) return c;
  const bool still = command_.vx == 0 && command_.vy == 0 && tracked_.vx == 0 && tracked_.vy == 0;
  if (!still) {
    holding_ = false;
    return c;
  }
  if (!holding_) {
    holding_ = true;
    hold_at_ = body.position;
  }
  const Eigen::Vector2d e =
      in_heading(body.rotation, hold_at_.x() - body.position.x(), hold_at_.y() - body.position.y());
  double vx = limits_.hold_gain * e.x(), vy = limits_.hold_gain * e.y();
  const double speed = std::hypot(vx, vy);
  if (speed > limits_.hold_max_speed) {
    vx *= limits_.hold_max_speed / speed;
    vy *= limits_.hold_max_speed / speed;
  }
  c.vx += vx;
  c.vy += vy;
  return c;
}

}  // namespace legged::detail
