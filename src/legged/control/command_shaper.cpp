#include "command_shaper.hpp"

#include <algorithm>
#include <cmath>

namespace legged::detail {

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
  const bool steady = tracked_.vx == command_.vx && tracked_.vy == command_.vy && tracked_.yaw_rate == command_.yaw_rate;
  if (!steady || hold || holding_ || !body.finite()) return;
  const Mat3& r = body.rotation;
  const double yaw = std::atan2(r(1, 0), r(0, 0)), cy = std::cos(yaw), sy = std::sin(yaw);
  const Eigen::Vector2d v(cy * body.velocity.x() + sy * body.velocity.y(), -sy * body.velocity.x() + cy * body.velocity.y());
  trim_ += (v - Eigen::Vector2d(tracked_.vx, tracked_.vy)) * (dt / limits_.trim_time);
  const double n = trim_.norm();
  if (n > limits_.trim_max_speed) trim_ *= limits_.trim_max_speed / n;
}

VelocityCommand CommandShaper::held(VelocityCommand c, const BodyState& body) {
  if (limits_.trim_time > 0 && !holding_) {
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
  const Mat3& r = body.rotation;
  const double yaw = std::atan2(r(1, 0), r(0, 0)), cy = std::cos(yaw), sy = std::sin(yaw);
  const double ex = hold_at_.x() - body.position.x(), ey = hold_at_.y() - body.position.y();
  double vx = limits_.hold_gain * (cy * ex + sy * ey), vy = limits_.hold_gain * (-sy * ex + cy * ey);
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
