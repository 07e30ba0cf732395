// The torque law (private to the controller): the joint torques of one
// tick. A stance leg that has landed makes its commanded ground force
// (tau = -J^T R^T f, scaled down as a whole where a joint saturates, so the
// force keeps its direction); a swing leg tracks its swing with a PD law on
// the foot; a stance leg whose foot has not touched yet (a late touchdown)
// reaches, at rest, touchdown_depth below its touchdown point. Legs past the
// robot's count get zero. A robot with heavy legs (RobotModel::link_masses)
// adds, in either phase, the torques that hold its links against gravity
// (leg_gravity_torques), clamped to the limits.
//
// The same law as drive commands (DriveOutput::joint_pd, commands()): a
// landed stance leg's feed-forward is its stance torque, with the stance
// damping on the rates of a foot at rest; a swing or late-touchdown leg's
// PD target is the inverse kinematics of the point its foot PD pulls to,
// with the joint gains.
#pragma once

#include <array>

#include "legged/control/io.hpp"
#include "legged/control/leg_laws.hpp"
#include "legged/model/contact.hpp"
#include "legged/model/leg_kinematics.hpp"
#include "legged/model/robot_model.hpp"
#include "swing_planner.hpp"

namespace legged::detail {

class TorqueLaw {
 public:
  // With the joint gains derived from `gains` (nominal_joint_gains()).
  TorqueLaw(const RobotModel& robot, const LegGains& gains, double touchdown_depth)
      : TorqueLaw(robot, gains, touchdown_depth, nominal_joint_gains(robot, gains)) {}
  // `joint`: resolved gains (no negative component).
  TorqueLaw(const RobotModel& robot, const LegGains& gains, double touchdown_depth, const JointPdGains& joint)
      : robot_(&robot),
        gains_(gains),
        joint_(joint),
        touchdown_depth_(touchdown_depth),
        heavy_legs_(robot.link_masses != Vec3::Zero()) {
    for (int i = 0; i < robot.leg_count(); ++i) legs_[static_cast<std::size_t>(i)] = LegKinematics::of(robot, i);
  }

  // The torques at controller time t for the measurement, the mode being
  // executed, the stance forces (world, N) and the swings.
  void operator()(const Measurement& m, double t, const ContactMode& executing, const Feet& forces,
                  const SwingPlanner& swings, JointTorques& torques) const;
  // The same law as joint PD commands (see this file's description).
  void commands(const Measurement& m, double t, const ContactMode& executing, const Feet& forces,
                const SwingPlanner& swings, DriveCommands& out) const;

  // Leg i's kinematics, as the law uses them (its ab/ad offset and knee direction).
  [[nodiscard]] const LegKinematics& kinematics(int i = 0) const noexcept { return legs_[static_cast<std::size_t>(i)]; }

 private:
  // Where a swinging (or late-touchdown) leg i's foot PD pulls to and at
  // what velocity, hip frame / body axes, relative to the moving body.
  void foot_target(const Measurement& m, double t, bool stance, int i, const SwingPlanner& swings, Vec3& target_hip,
                   Vec3& v_body) const;

  const RobotModel* robot_;
  std::array<LegKinematics, max_legs> legs_{};  // each leg's own (ab/ad offset, knee direction)
  LegGains gains_;
  JointPdGains joint_;
  double touchdown_depth_;
  bool heavy_legs_;  // RobotModel::link_masses set: their weight is compensated
};

}  // namespace legged::detail
