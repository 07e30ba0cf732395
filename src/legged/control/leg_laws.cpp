#include "legged/control/leg_laws.hpp"

#include <Eigen/LU>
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

Vec3 leg_gravity_torques(const LegKinematics& leg, const Vec3& link_masses, const Vec3& q, const Mat3& body_rotation,
                         double gravity) {
  // The knee is the foot of a leg without a shank; the thigh's middle moves
  // at half the knee's Jacobian, the shank's at the mean of the knee's and
  // the foot's. The hip link turns about the ab/ad axis only, through its
  // middle (no torque).
  const LegKinematics thigh{leg.upper_length, 0.0, leg.abduction_offset};
  const Eigen::Matrix3d j_knee = thigh.jacobian(q), j_foot = leg.jacobian(q);
  const Vec3 g = body_rotation.transpose() * Vec3(0, 0, -gravity);
  return -(0.5 * link_masses.y()) * (j_knee.transpose() * g) -
         (0.5 * link_masses.z()) * ((j_knee + j_foot).transpose() * g);
}

JointPdGains nominal_joint_gains(const RobotModel& robot, const LegGains& gains) {
  const LegKinematics leg = robot.legs.empty() ? LegKinematics::of(robot) : LegKinematics::of(robot, 0);
  double hip_z = 0;
  for (const Leg& l : robot.legs) hip_z += l.hip.z();
  if (!robot.legs.empty()) hip_z /= static_cast<double>(robot.legs.size());
  // The foot's centre straight below the hip (in the leg's plane, off the
  // ab/ad axis by its offset), the CoM at the nominal height.
  const Vec3 foot(0, leg.abduction_offset, robot.foot_radius - robot.nominal_height - hip_z);
  Vec3 q;
  leg.inverse(foot, q);  // out of reach: the nearest posture (a straight leg) still maps the gains
  const Eigen::Matrix3d j = leg.jacobian(q);
  JointPdGains g;
  for (int c = 0; c < 3; ++c) {
    // diag(J^T K J)_c = sum_r K_r J_rc^2.
    g.swing_kp[c] = gains.kp.dot(j.col(c).cwiseAbs2());
    g.swing_kd[c] = gains.kd.dot(j.col(c).cwiseAbs2());
  }
  g.stance_kd = 0.2 * g.swing_kd;
  return g;
}

namespace {
// m^-1 v, or zero (false) where m, a leg's Jacobian or near it, is singular.
bool solve_leg(const LegKinematics& leg, const Eigen::Matrix3d& m, const Vec3& v, Vec3& qd) {
  const double l1 = leg.upper_length, l2 = leg.lower_length;
  if (!(std::abs(m.determinant()) >= 0.05 * l1 * l2 * (l1 + l2))) {
    qd.setZero();
    return false;
  }
  qd = m.inverse() * v;
  return true;
}
}  // namespace

bool joint_rates(const LegKinematics& leg, const Vec3& q, const Vec3& v, Vec3& qd) {
  return solve_leg(leg, leg.jacobian(q), v, qd);
}

bool standing_joint_rates(const LegKinematics& leg, const Vec3& hip, double foot_radius, const Vec3& q,
                          const BodyState& body, Vec3& qd) {
  const Mat3& rot = body.rotation;
  const Vec3 omega_world = rot * body.angular_velocity;
  const Vec3 rel = rot * (hip + leg.foot(q));  // CoM to the foot's centre (world)
  const Vec3 z_body = rot.transpose() * Vec3::UnitZ();
  // The shank turns with the ab/ad joint about x, with the hip and the knee
  // about the ab/ad-rotated y axis (body frame, per joint rate).
  Eigen::Matrix3d shank;
  const Vec3 y_leg(0, std::cos(q.x()), std::sin(q.x()));
  shank << Vec3::UnitX(), y_leg, y_leg;
  Eigen::Matrix3d z_cross;
  z_cross << 0, -z_body.z(), z_body.y(), z_body.z(), 0, -z_body.x(), -z_body.y(), z_body.x(), 0;
  const Eigen::Matrix3d m = leg.jacobian(q) + foot_radius * z_cross * shank;
  const Vec3 b =
      rot.transpose() * (foot_radius * omega_world.cross(Vec3::UnitZ()) - body.velocity - omega_world.cross(rel));
  return solve_leg(leg, m, b, qd);
}

JointCommand swing_command(const LegKinematics& leg, const Vec3& foot_target_body,
                           const Vec3& foot_velocity_target_body, const Vec3& kp, const Vec3& kd) {
  JointCommand c;
  leg.inverse(foot_target_body, c.q_des);  // out of reach: the nearest reachable posture
  joint_rates(leg, c.q_des, foot_velocity_target_body, c.qd_des);
  c.kp = kp;
  c.kd = kd;
  c.tau_ff.setZero();
  return c;
}

JointCommand stance_command(const LegKinematics& leg, const Vec3& q, const Mat3& body_rotation,
                            const Vec3& ground_force_world, const Vec3& limit, const Vec3& rates_at_rest,
                            const Vec3& damping) {
  JointCommand c;
  c.q_des = q;
  c.qd_des = rates_at_rest;
  c.kp.setZero();
  c.kd = damping;
  c.tau_ff = stance_torques(leg, q, body_rotation, ground_force_world, limit);
  return c;
}

}  // namespace legged
