// What the MuJoCo engine and the MJCF import share (private to
// mcts_gait::sim, MuJoCo builds only): loading a user's model, finding its
// trunk, its legs' torque motors and feet. mjcf_import.cpp.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <string>

#include "legged/model/robot_model.hpp"

namespace sim::detail {

// MuJoCo's error and warning handlers: an error message and abort (instead
// of waiting for a key and exiting), warnings read from mjData::warning.
void install_handlers();

// The user's MJCF file, with a ground plane of friction `friction` added
// when its world has none (it includes the file from a scene written beside
// it, in memory). Throws SimError naming the file with MuJoCo's message.
mjModel* load_model_file(const std::string& path, double friction);

// The robot's trunk: the body with a free joint (child of the world) with the
// most joints below it; throws SimError naming the file if there is none.
int free_trunk(const mjModel* m, const std::string& path);

// The torque motor on a hinge: its actuator, gear and torque limit (the
// gear times the control range's larger end, or the force range, 0 when
// neither is limited). Throws SimError naming the actuator or the joint and
// what to change: a position or velocity servo, another actuator kind, no
// actuator, or two.
struct Drive {
  int actuator = -1;
  double gear = 1;
  double limit = 0;  // N m
};
Drive torque_drive(const mjModel* m, int joint, const std::string& path);

// The foot below a knee: the sphere geom in the knee's body or below it
// farthest from the knee's anchor (-1 if none), with its radius.
struct Foot {
  int geom = -1;
  double radius = 0;
};
Foot foot_below(const mjModel* m, int knee_joint);

// The model's robot (from its trunk down) as URDF text: links with their
// inertials and sphere/box geoms, hinges as revolute (limited) or continuous
// joints with the torque motors' limits as efforts, welded bodies as fixed
// joints; the frames and zero pose MuJoCo compiled. Throws SimError naming
// a body or joint the URDF form cannot carry (a slide or ball joint, two
// joints in a body, a hinge without a name or with a nonzero ref).
std::string urdf_of(const mjModel* m, int trunk, const std::string& path);

// The robot's CoM and its composite inertia about it, in the trunk body's
// frame, with the trunk at the origin and the legs in the simulator's
// standing posture for `robot` (standing_posture(), through its joint map).
// Heavy legs folded under the trunk move the CoM from where the zero pose
// (legs straight down) puts it: Go1's by 1 cm back and 1 cm up.
struct MassAtPose {
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};
MassAtPose standing_mass(const mjModel* m, int trunk, const legged::RobotModel& robot);
// The robot's CoM in the trunk body's frame in the model's zero pose (every
// hinge at 0): the origin the URDF form of the model gives the RobotModel.
Eigen::Vector3d zero_pose_com(const mjModel* m, int trunk);

}  // namespace sim::detail
