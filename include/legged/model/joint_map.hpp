/// @file
/// The joint map: how a robot's own joints (its order, its signs, its
/// zeros) correspond to the library's (per leg, in RobotModel::legs order:
/// hip ab/adduction, hip flexion, knee; angles as legged::LegKinematics
/// defines them). For each library joint the map names the robot's joint
/// index, a sign and a zero offset:
///
///     q_robot = sign * q_library + offset,  qdot_robot = sign * qdot_library,
///     tau_robot = sign * tau_library.
///
/// A RobotModel carries its robot's map (RobotModel::joint_map: from the
/// config's [joints] section and legs' joint_sign / joint_offset keys, or
/// from a URDF's joint axes and zero pose); the simulator builds its hinges
/// by it. A robot's driver reads its encoders in its own order into a flat array,
/// the map turns them into the library's angles, and the controller's
/// torques back into the drives' order and signs.
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>

#include "legged/model/legs.hpp"

namespace legged {

/// One library joint's place on the robot.
struct MappedJoint {
  int index = 0;      ///< the robot's joint index (0 .. 3 x legs - 1)
  double sign = 1;    ///< +1 or -1: the robot's positive direction against the library's
  double offset = 0;  ///< rad: the robot's reading when the library's angle is zero
};

/// The map for a robot of `legs` legs (see this file's description).
struct JointMap {
  int legs = 0;                                               ///< legs mapped
  std::array<std::array<MappedJoint, 3>, max_legs> joints{};  ///< [leg][ab/ad, hip, knee]

  /// The library's own order, signs and zeros: robot index 3 x leg + joint.
  static JointMap identity(int legs);
  /// Throws SettingsError naming the field (JointMap::joints[leg][joint].index, ...):
  /// each robot index 0 .. 3 x legs - 1 used once, signs +-1, offsets finite.
  void validate() const;

  /// Robot-order angles and rates (3 x legs each) into the library's.
  void to_library(std::span<const double> q_robot, std::span<const double> qdot_robot,
                  std::array<Eigen::Vector3d, max_legs>& q, std::array<Eigen::Vector3d, max_legs>& qdot) const;
  /// Library angles and rates into the robot's order (3 x legs each).
  void to_robot(const std::array<Eigen::Vector3d, max_legs>& q, const std::array<Eigen::Vector3d, max_legs>& qdot,
                std::span<double> q_robot, std::span<double> qdot_robot) const;
  /// The controller's torques into the robot's order and signs (3 x legs).
  void to_robot(const std::array<Eigen::Vector3d, max_legs>& tau, std::span<double> tau_robot) const;
  /// The library joint (leg, joint 0..2) robot joint `index` is; {-1, -1} if none.
  [[nodiscard]] std::array<int, 2> library_joint(int index) const noexcept;
};

}  // namespace legged
