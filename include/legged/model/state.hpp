/// @file
/// Plain value types passed between the legged components: the rigid body's
/// state with its feet, the MPC input, and the user's velocity command.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "legged/model/robot_model.hpp"

namespace legged {

using Vec3 = Eigen::Vector3d;                               ///< a 3-vector of doubles
using Mat3 = Eigen::Matrix3d;                               ///< a 3 x 3 matrix of doubles
using Feet = Eigen::Matrix<double, 3, max_legs>;            ///< column i = leg i, world frame
using FootVelocities = Eigen::Matrix<double, 2, max_legs>;  ///< column i = leg i's (x, y) velocity, world frame

/// Single-rigid-body state: CoM position and velocity (world), orientation
/// (body to world), angular velocity (body frame), foot positions (world).
struct BodyState {
  Vec3 position = Vec3::Zero();          ///< CoM position (world)
  Vec3 velocity = Vec3::Zero();          ///< CoM velocity (world)
  Mat3 rotation = Mat3::Identity();      ///< orientation, body to world
  Vec3 angular_velocity = Vec3::Zero();  ///< body frame
  Feet feet = Feet::Zero();              ///< foot positions (world), column i = leg i

  /// Whether every entry is finite (no NaN, no inf).
  [[nodiscard]] bool finite() const {
    return position.allFinite() && velocity.allFinite() && rotation.allFinite() && angular_velocity.allFinite() &&
           feet.allFinite();
  }
};

/// Input of one step: ground reaction forces (world) and horizontal foot
/// velocities (world); a swing leg carries no force, a stance foot does not move.
struct BodyInput {
  Feet forces = Feet::Zero();                               ///< ground reaction forces (world), column i = leg i
  FootVelocities foot_velocities = FootVelocities::Zero();  ///< horizontal foot velocities (world), column i = leg i
};

/// What the user asks for: forward and lateral speed in the heading frame
/// (m/s) and yaw rate (rad/s).
struct VelocityCommand {
  double vx = 0.0;        ///< forward speed, m/s
  double vy = 0.0;        ///< lateral speed, m/s
  double yaw_rate = 0.0;  ///< rad/s
  /// Equal in every field.
  friend bool operator==(const VelocityCommand&, const VelocityCommand&) = default;
};

/// The robot standing still at its nominal height, feet under the hips.
BodyState standing_state(const RobotModel& robot, const Vec3& at = Vec3::Zero(), double yaw = 0.0);

}  // namespace legged
