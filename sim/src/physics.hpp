// The engine seam of the simulator (private to mcts_gait::sim): what a
// physics engine must do for sim::Simulation, and what every engine shares
// (the robot, its joint map, the drive torques, time and the fall flag).
// Simulation checks the settings and the map, converts torques and encoder
// readings through the map and reports the pushes; an engine builds its
// world from the RobotModel and steps it. ode_physics.cpp holds ODE's
// (the only code that knows ODE), mujoco_physics.cpp MuJoCo's (the only code
// that knows MuJoCo).
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>

#include "legged/control/io.hpp"
#include "legged/model/joint_map.hpp"
#include "legged/model/robot_model.hpp"
#include "sim/simulation.hpp"

namespace sim::detail {

class Physics {
 public:
  Physics(const legged::RobotModel& robot, const SimSettings& settings, const legged::JointMap& map)
      : robot(robot), settings(settings), map(map) {}
  virtual ~Physics() = default;
  Physics(const Physics&) = delete;
  Physics& operator=(const Physics&) = delete;

  // Advance settings.dt with drive_torques (the robot's order and signs,
  // clamped) and the pushes active at `time`; then time += dt, and set the
  // fall flag (fall()) for a body other than a foot on the ground, a trunk
  // tipped over 60 degrees or a state that is not finite.
  virtual void step() = 0;
  // Joint j (0 ab/ad, 1 hip, 2 knee) of leg `leg`: its angle about the
  // robot's axis less the map's zero offset, and its rate.
  virtual void joint(int leg, int j, double& angle, double& rate) const = 0;
  // The trunk frame's pose and velocity (the config's CoM: the frame the
  // controller believes in), the feet's ground points and contacts, into m
  // (Simulation adds the joints).
  virtual void measure_body(legged::Measurement& m) const = 0;
  // Trunk frame at p with rotation r, the library's joint angles q per leg, at rest.
  virtual void place(const Vec3& p, const Eigen::Matrix3d& r, const std::array<Vec3, legged::max_legs>& q) = 0;
  virtual double total_mass() const = 0;
  // The whole robot's centre of mass (world, m).
  virtual Vec3 center_of_mass() const = 0;
  // The model's own IMU (Simulation::imu(), read_imu()); false where it has none.
  virtual bool imu(ModelImu& /*out*/) const { return false; }
  virtual bool read_imu(Vec3& /*gyro*/, Vec3& /*accel*/) const { return false; }

  // The pushes' force at the present time (world, N).
  [[nodiscard]] Vec3 push_force() const {
    Vec3 f = Vec3::Zero();
    for (const auto& p : settings.pushes)
      if (time >= p.start && time < p.start + p.duration) f += p.force;
    return f;
  }
  // The first fall's reason sticks.
  void fall(std::string why) {
    if (fallen) return;
    fallen = true;
    fall_reason = std::move(why);
  }

  legged::RobotModel robot;
  SimSettings settings;
  legged::JointMap map;
  std::array<double, 3 * legged::max_legs> drive_torques{};  // robot order
  legged::JointTorques torques{};                            // library order
  double time = 0;
  bool fallen = false;
  std::string fall_reason;
};

// The simulated legs' masses (kg): the robot's (RobotModel::link_masses)
// where it gives them (at least 10 g each), else SimSettings::hip_mass and
// link_mass; times model_error.link_mass_scale.
struct LinkMasses {
  double hip = 0, upper = 0, lower = 0;
};
LinkMasses link_masses(const legged::RobotModel& robot, const SimSettings& settings);

// The simulated trunk: the robot's mass times model_error.mass_scale less the
// legs' (link_masses), and the config's inertia scaled per body axis by
// model_error.inertia_scale (I_ij x sqrt(s_i s_j)). Both engines build it.
struct TrunkMass {
  double mass = 0;
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};
TrunkMass simulated_trunk(const legged::RobotModel& robot, const SimSettings& settings, const LinkMasses& links);

// The library's joint angles of the robot standing on its feet under the
// hips at its nominal height; throws SimError if the legs cannot reach.
std::array<Vec3, legged::max_legs> standing_posture(const legged::RobotModel& robot);

// The engines. make_mujoco throws SimError in a build without MuJoCo.
std::unique_ptr<Physics> make_ode(const legged::RobotModel& robot, const SimSettings& settings,
                                  const legged::JointMap& map, double x, double y, double yaw);
std::unique_ptr<Physics> make_mujoco(const legged::RobotModel& robot, const SimSettings& settings,
                                     const legged::JointMap& map, double x, double y, double yaw);
// The MJCF import (mjcf_import.cpp): the RobotModel of the MJCF file at
// `mjcf_path` and the config text `ini_text` (without its mjcf key).
// Throws ConfigError or SimError naming what is wrong; in a build without
// MuJoCo, SimError saying what to install.
legged::RobotModel robot_from_mjcf(const std::string& mjcf_path, const std::string& ini_text,
                                   const std::string& source);

}  // namespace sim::detail
