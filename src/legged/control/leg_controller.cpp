#include "legged/control/leg_controller.hpp"

#include <algorithm>
#include <cmath>

namespace legged {
namespace {
// Minimum-jerk blend s(u) = 10u^3 - 15u^4 + 6u^5 on [0, 1] and its derivative.
double blend(double u) { return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)); }
double blend_rate(double u) { return 30.0 * u * u * (1.0 - u) * (1.0 - u); }

Vec3 clamp(const Vec3& tau, const Vec3& limit) { return tau.cwiseMax(-limit).cwiseMin(limit); }

// tau scaled by one factor so that every joint is within its limit: the foot
// force J^-T tau keeps its direction (and so stays inside the friction
// cone), only its size shrinks.
Vec3 scale_into(const Vec3& tau, const Vec3& limit) {
  double s = 1.0;
  for (int j = 0; j < 3; ++j)
    if (std::abs(tau[j]) > limit[j]) s = std::min(s, limit[j] / std::abs(tau[j]));
  return s * tau;
}
}  // namespace

Vec3 SwingTrajectory::position(double t) const {
  const double u = std::clamp(t / duration, 0.0, 1.0);
  Vec3 p = start + (target - start) * blend(u);
  const double top = std::max(start.z(), target.z()) + height;
  p.z() = u < 0.5 ? start.z() + (top - start.z()) * blend(2 * u) : top + (target.z() - top) * blend(2 * u - 1);
  return p;
}

Vec3 SwingTrajectory::velocity(double t) const {
  if (t <= 0 || t >= duration) return Vec3::Zero();
  const double u = t / duration;
  Vec3 v = (target - start) * blend_rate(u) / duration;
  const double top = std::max(start.z(), target.z()) + height;
  v.z() = u < 0.5 ? (top - start.z()) * blend_rate(2 * u) * 2 / duration
                  : (target.z() - top) * blend_rate(2 * u - 1) * 2 / duration;
  return v;
}

Vec3 stance_torques(const LegKinematics& leg, const Vec3& q, const Mat3& body_rotation, const Vec3& ground_force_world,
                    const Vec3& limit) {
  const Vec3 foot_force_body = -(body_rotation.transpose() * ground_force_world);
  return scale_into(leg.jacobian(q).transpose() * foot_force_body, limit);
}

Vec3 swing_torques(const LegKinematics& leg, const Vec3& q, const Vec3& qdot, const Vec3& foot_target_body,
                   const Vec3& foot_velocity_target_body, const LegGains& gains, const Vec3& limit) {
  const Eigen::Matrix3d j = leg.jacobian(q);
  const Vec3 p = leg.foot(q);
  const Vec3 v = j * qdot;
  const Vec3 force = gains.kp.cwiseProduct(foot_target_body - p) + gains.kd.cwiseProduct(foot_velocity_target_body - v);
  return clamp(j.transpose() * force, limit);
}

}  // namespace legged
