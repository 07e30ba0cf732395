#include "torque_law.hpp"

namespace legged::detail {

void TorqueLaw::foot_target(const Measurement& m, double t, bool stance, int i, const SwingPlanner& swings,
                            Vec3& target_hip, Vec3& v_body) const {
  const RobotModel& robot = *robot_;
  const Mat3& rot = m.body.rotation;
  const auto k = static_cast<std::size_t>(i);
  const auto& s = swings[i];
  Vec3 center, v;
  if (stance) {
    // Late touchdown: reach down below the touchdown point, at rest.
    center = s.trajectory.target + Vec3(0, 0, robot.foot_radius - touchdown_depth_);
    v.setZero();
  } else {
    const double ts = t - s.lift_off;
    center = s.trajectory.position(ts) + Vec3(0, 0, robot.foot_radius);
    v = s.trajectory.velocity(ts);
  }
  const Vec3 omega_world = rot * m.body.angular_velocity;
  const Vec3 rel = center - m.body.position;
  target_hip = rot.transpose() * rel - robot.legs[k].abad_axis();
  v_body = rot.transpose() * (v - m.body.velocity - omega_world.cross(rel));
}

void TorqueLaw::operator()(const Measurement& m, double t, const ContactMode& executing, const Feet& forces,
                           const SwingPlanner& swings, JointTorques& torques) const {
  const RobotModel& robot = *robot_;
  const Mat3& rot = m.body.rotation;
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool stance = executing.stance(i);
    const LegKinematics& leg = legs_[k];
    if (stance && swings[i].landed) {
      torques[k] = stance_torques(leg, m.q[k], rot, forces.col(i), robot.max_joint_torque);
    } else {
      Vec3 target_hip, v_body;
      foot_target(m, t, stance, i, swings, target_hip, v_body);
      torques[k] = swing_torques(leg, m.q[k], m.qdot[k], target_hip, v_body, gains_, robot.max_joint_torque);
    }
    // Heavy legs (RobotModel::link_masses): their own weight, held by the joints.
    if (heavy_legs_)
      torques[k] = (torques[k] + leg_gravity_torques(leg, robot.link_masses, m.q[k], rot, robot.gravity))
                       .cwiseMax(-robot.max_joint_torque)
                       .cwiseMin(robot.max_joint_torque);
  }
  for (int i = robot.leg_count(); i < max_legs; ++i) torques[static_cast<std::size_t>(i)].setZero();
}

void TorqueLaw::commands(const Measurement& m, double t, const ContactMode& executing, const Feet& forces,
                         const SwingPlanner& swings, DriveCommands& out) const {
  const RobotModel& robot = *robot_;
  const Mat3& rot = m.body.rotation;
  for (int i = 0; i < robot.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool stance = executing.stance(i);
    const LegKinematics& leg = legs_[k];
    if (stance && swings[i].landed) {
      // The rates of the foot (where the joints put it) standing still, rolling on the ground.
      Vec3 at_rest;
      standing_joint_rates(leg, robot.legs[k].abad_axis(), robot.foot_radius, m.q[k], m.body, at_rest);
      out[k] = stance_command(leg, m.q[k], rot, forces.col(i), robot.max_joint_torque, at_rest, joint_.stance_kd);
    } else {
      Vec3 target_hip, v_body;
      foot_target(m, t, stance, i, swings, target_hip, v_body);
      out[k] = swing_command(leg, target_hip, v_body, joint_.swing_kp, joint_.swing_kd);
    }
    if (heavy_legs_) out[k].tau_ff += leg_gravity_torques(leg, robot.link_masses, m.q[k], rot, robot.gravity);
  }
  for (int i = robot.leg_count(); i < max_legs; ++i) out[static_cast<std::size_t>(i)] = JointCommand{};
}

}  // namespace legged::detail
