/// @file
/// What a robot (or a simulator) and the controller exchange each tick: the
/// measurement in, the joint torques (or the drives' commands: a joint PD
/// target with a feed-forward torque) out. Plain values, no dependency on
/// the planner, the MPC or the search.
#pragma once

#include <array>
#include <span>
#include <string>

#include "legged/model/joint_map.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/state.hpp"

namespace legged {

using JointTorques = std::array<Vec3, max_legs>;  ///< per leg: hip ab/ad, hip flexion, knee (N m)

/// What one leg's three joint drives are told (hip ab/ad, hip flexion, knee;
/// library order and signs, legged::LegKinematics' angles): a drive that
/// runs its own PD loop makes, at its own rate and from its own encoder,
/// tau = kp (q_des - q) + kd (qd_des - qd) + tau_ff (drive_torque()), then
/// saturates at its limit. Zero gains make it a torque command: tau = tau_ff.
struct JointCommand {
  Vec3 q_des = Vec3::Zero();   ///< rad, the angles the PD pulls towards
  Vec3 qd_des = Vec3::Zero();  ///< rad/s, the rates the PD damps towards
  Vec3 kp = Vec3::Zero();      ///< N m/rad, the stiffness per joint (>= 0)
  Vec3 kd = Vec3::Zero();      ///< N m s/rad, the damping per joint (>= 0)
  Vec3 tau_ff = Vec3::Zero();  ///< N m, the feed-forward torque
};
/// Per leg (RobotModel::legs order; legs past the robot's count: all zero).
using DriveCommands = std::array<JointCommand, max_legs>;

/// What a drive makes of its command at joint angles q and rates qd:
/// kp (q_des - q) + kd (qd_des - qd) + tau_ff, per joint, before the drive's
/// own saturation. The one definition the simulator's drives and a robot's
/// driver share. With kp = kd = 0 it is tau_ff exactly, whatever (finite) q
/// and qd are.
inline Vec3 drive_torque(const JointCommand& c, const Vec3& q, const Vec3& qd) {
  return c.kp.cwiseProduct(c.q_des - q) + c.kd.cwiseProduct(c.qd_des - qd) + c.tau_ff;
}

/// drive_torque() of every leg: the torques the drives make at angles q and
/// rates qd (legs past `legs` get zero).
inline void drive_torques(const DriveCommands& c, const std::array<Vec3, max_legs>& q,
                          const std::array<Vec3, max_legs>& qd, JointTorques& tau, int legs = max_legs) {
  for (std::size_t k = 0; k < tau.size(); ++k)
    tau[k] = static_cast<int>(k) < legs ? drive_torque(c[k], q[k], qd[k]) : Vec3(Vec3::Zero());
}

/// The commands that make exactly `tau` whatever the angles and rates: a
/// torque command per joint (q_des = q, qd_des = qd, zero gains, tau_ff =
/// tau; legs past `legs` get zero targets). drive_torques() of them is `tau`.
inline void torque_commands(const JointTorques& tau, const std::array<Vec3, max_legs>& q,
                            const std::array<Vec3, max_legs>& qd, DriveCommands& c, int legs = max_legs) {
  for (std::size_t k = 0; k < c.size(); ++k) {
    const bool leg = static_cast<int>(k) < legs;
    c[k].q_des = leg ? q[k] : Vec3(Vec3::Zero());
    c[k].qd_des = leg ? qd[k] : Vec3(Vec3::Zero());
    c[k].kp.setZero();
    c[k].kd.setZero();
    c[k].tau_ff = tau[k];
  }
}

/// One robot joint's drive command in the robot's own sign and zero (see
/// JointMap): what a driver sends to the drive numbered JointMap's index.
struct RobotJointCommand {
  double q_des = 0;   ///< rad, the robot's reading the PD pulls towards
  double qd_des = 0;  ///< rad/s
  double kp = 0;      ///< N m/rad
  double kd = 0;      ///< N m s/rad
  double tau_ff = 0;  ///< N m, in the robot's direction
};

/// The commands into the robot's joint order, signs and zeros (3 x
/// map.legs entries, `out[index]`): q_des = sign q_des + offset, qd_des and
/// tau_ff times the sign, the gains as they are, so that the robot's drive
/// law on its own readings makes sign x the library's drive torque.
/// Throws SettingsError (JointMap's) when `out` has another size.
inline void to_robot(const JointMap& map, const DriveCommands& c, std::span<RobotJointCommand> out) {
  if (out.size() != static_cast<std::size_t>(3 * map.legs))
    throw SettingsError("to_robot: drive commands", "needs " + std::to_string(3 * map.legs) +
                                                        " entries (3 a leg), got " + std::to_string(out.size()));
  for (int i = 0; i < map.legs; ++i)
    for (int j = 0; j < 3; ++j) {
      const MappedJoint& m = map.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const JointCommand& l = c[static_cast<std::size_t>(i)];
      out[static_cast<std::size_t>(m.index)] = {m.sign * l.q_des[j] + m.offset, m.sign * l.qd_des[j], l.kp[j], l.kd[j],
                                                m.sign * l.tau_ff[j]};
    }
}

/// What the controller is told each tick. Whatever fills it (the simulator's
/// true state here, a state estimator on a robot) is the only thing that
/// knows where it comes from.
struct Measurement {
  /// max_legs zero vectors (the default of q and qdot).
  static std::array<Vec3, max_legs> zero_vectors() {
    std::array<Vec3, max_legs> a;
    a.fill(Vec3::Zero());
    return a;
  }

  double time = 0;  ///< s
  BodyState body;   ///< trunk; body.feet = foot contact points (world)
  /// Zero, not left to Eigen's default constructor (which leaves a Vec3
  /// uninitialised: a measurement filled for fewer legs than max_legs, or
  /// without rates, was read as NaN).
  std::array<Vec3, max_legs> q = zero_vectors();     ///< joint angles
  std::array<Vec3, max_legs> qdot = zero_vectors();  ///< joint rates
  /// Foot touches the ground, when has_contact. Used for one thing only: a
  /// leg whose stance has begun but whose foot has not touched down yet keeps
  /// reaching down (ControllerSettings::touchdown_depth) rather than pushing
  /// its force into the air. A real robot takes it from its contact
  /// estimator; without one (has_contact false) every foot is taken to land
  /// on schedule.
  std::array<bool, max_legs> contact{};
  bool has_contact = false;  ///< `contact` holds measured contacts
};

}  // namespace legged
