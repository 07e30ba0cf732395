#include "legged/model/leg_kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace legged {
namespace {
// The foot in the leg plane (before ab/adduction): x forward, z down (< 0).
Eigen::Vector3d planar(double l1, double l2, double d, double q1, double q2) {
  return {-l1 * std::sin(q1) - l2 * std::sin(q1 + q2), d, -l1 * std::cos(q1) - l2 * std::cos(q1 + q2)};
}
Eigen::Matrix3d rot_x(double a) {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return r;
}
}  // namespace

Eigen::Vector3d LegKinematics::foot(const Eigen::Vector3d& q) const {
  return rot_x(q[0]) * planar(upper_length, lower_length, abduction_offset, q[1], q[2]);
}

Eigen::Matrix3d LegKinematics::jacobian(const Eigen::Vector3d& q) const {
  const double l1 = upper_length, l2 = lower_length;
  const double c1 = std::cos(q[1]), s1 = std::sin(q[1]), c12 = std::cos(q[1] + q[2]), s12 = std::sin(q[1] + q[2]);
  const Eigen::Matrix3d r = rot_x(q[0]);
  Eigen::Matrix3d j;
  j.col(0) = Eigen::Vector3d::UnitX().cross(foot(q));
  j.col(1) = r * Eigen::Vector3d(-l1 * c1 - l2 * c12, 0.0, l1 * s1 + l2 * s12);
  j.col(2) = r * Eigen::Vector3d(-l2 * c12, 0.0, l2 * s12);
  return j;
}

bool LegKinematics::inverse(const Eigen::Vector3d& p, Eigen::Vector3d& q) const {
  const double l1 = upper_length, l2 = lower_length, d = abduction_offset;
  bool ok = true;
  // Ab/adduction: (y, z) is (d, z') turned by q0, with z' < 0 the leg plane's depth.
  double r2 = p.y() * p.y() + p.z() * p.z() - d * d;
  if (r2 <= 1e-12) {
    ok = false;
    r2 = 1e-12;
  }
  const double zp = -std::sqrt(r2);
  q[0] = std::atan2(p.z(), p.y()) - std::atan2(zp, d);
  q[0] = std::remainder(q[0], 2 * std::numbers::pi);
  // Planar two-link: knee from the law of cosines, then the hip.
  const double x = p.x();
  double c2 = (x * x + zp * zp - l1 * l1 - l2 * l2) / (2 * l1 * l2);
  if (c2 > 1.0 || c2 < -1.0) {
    ok = false;
    c2 = std::clamp(c2, -1.0, 1.0);
  }
  q[2] = knee_direction < 0 ? -std::acos(c2) : std::acos(c2);
  q[1] = std::atan2(-x, -zp) - std::atan2(l2 * std::sin(q[2]), l1 + l2 * std::cos(q[2]));
  return ok;
}

}  // namespace legged
