/// @file
/// Kinematics of a 3-DOF leg (hip ab/adduction about the body x axis, hip
/// flexion and knee about the rotated y axis): forward kinematics, analytic
/// inverse kinematics and the Jacobian, in the hip frame (body axes, origin at
/// the hip).
///
/// Angles: q0 ab/adduction, a rotation about the body x axis; q1 hip flexion
/// and q2 knee, rotations about the leg plane's y axis (q2 >= 0: the foot moves
/// back as the knee flexes; a leg whose knee bends the other way has
/// knee_direction -1). At q = 0 the leg hangs straight down.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "legged/model/robot_model.hpp"

namespace legged {

/// The link lengths of a 3-DOF leg, and its kinematics in the hip frame.
struct LegKinematics {
  double upper_length = 0.22;   ///< hip to knee, m
  double lower_length = 0.22;   ///< knee to foot, m
  double abduction_offset = 0;  ///< m along the ab/ad axis' y to the leg plane (0: the plane holds the ab/ad axis)
  int knee_direction = 1;       ///< +1: inverse() bends the knee to q2 >= 0; -1: to q2 <= 0 (Leg::knee_direction)

  /// The legs of `robot`: their link lengths, no ab/ad offset, the default
  /// knee direction (of(robot, i) is leg i's own).
  static LegKinematics of(const RobotModel& robot) { return {robot.upper_length, robot.lower_length, 0.0, 1}; }
  /// Leg `i` of `robot`: its link lengths, ab/ad offset and knee direction,
  /// in the frame at Leg::abad_axis() (body axes).
  static LegKinematics of(const RobotModel& robot, int i) {
    const Leg& leg = robot.legs.at(static_cast<std::size_t>(i));
    return {robot.upper_length, robot.lower_length, leg.abduction_offset, leg.knee_direction};
  }

  /// Foot position in the hip frame.
  [[nodiscard]] Eigen::Vector3d foot(const Eigen::Vector3d& q) const;
  /// d foot / d q (columns: q0, q1, q2).
  [[nodiscard]] Eigen::Matrix3d jacobian(const Eigen::Vector3d& q) const;
  /// Joint angles that put the foot at `p` (hip frame), knee with q2 >= 0
  /// (q2 <= 0 where knee_direction is -1) and
  /// the foot below the hip in the leg plane (a target above the hip turns the
  /// plane over, |q0| > pi/2). False, with q the nearest reachable posture,
  /// when p is out of reach. Joint limits are not applied here.
  bool inverse(const Eigen::Vector3d& p, Eigen::Vector3d& q) const;
};

}  // namespace legged
