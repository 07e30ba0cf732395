// Prints the model a robot config gives (an INI, or an INI naming a URDF or an MJCF model):
// what the planner, the MPC and the simulator will use. For checking an
// imported URDF before walking it.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>

#include "legged/gait/gait_planner.hpp"
#include "legged/model/robot_model.hpp"
#include "options/options.hpp"
#include "sim/simulation.hpp"

int main(int argc, char** argv) {
  std::string robot_path, urdf_path;
  options::Parser cli("robot_info",
                      "robot_info: the robot model a config gives (mass, inertia, legs, limits)\n"
                      "Usage: robot_info --robot CONFIG.ini | --urdf ROBOT.urdf --robot REST.ini");
  auto robot_option = options::value(
      "robot", robot_path,
      "robot config (INI; may name a URDF with `urdf = FILE` or an MJCF model with `mjcf = FILE`); required");
  auto urdf_option = options::value("urdf", urdf_path, "a URDF to read with --robot as the INI of what it lacks");
  robot_option.show = urdf_option.show = nullptr;  // no default to show
  cli.add(std::move(robot_option));
  cli.add(std::move(urdf_option));
  if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;
  if (robot_path.empty()) {
    std::cerr << "robot_info: --robot is required\n";
    cli.print_help(std::cerr);
    return 2;
  }
  legged::RobotModel m;
  try {
    // sim::load_robot: a config naming an MJCF model reads it through MuJoCo.
    m = !urdf_path.empty() ? legged::RobotModel::from_urdf(urdf_path, robot_path) : sim::load_robot(robot_path).model;
  } catch (const std::exception& e) {
    std::cerr << "robot_info: " << e.what() << "\n";
    return 2;
  }
  const Eigen::IOFormat row(6, Eigen::DontAlignCols, " ", " ", "", "", "", "");
  auto clean = [](auto x) { return x.unaryExpr([](double v) { return std::abs(v) < 1e-12 ? 0.0 : v; }).eval(); };
  std::cout << std::setprecision(6) << "name: " << m.name << "\n"
            << "mass: " << m.mass << " kg (weight " << m.weight() << " N)\n"
            << "inertia about the CoM, body frame (kg m^2):\n"
            << clean(m.inertia) << "\n"
            << "trunk box: " << m.body_size.transpose().format(row) << " m\n"
            << "standing CoM height: " << m.nominal_height << " m\n"
            << "links: upper " << m.upper_length << " m, lower " << m.lower_length << " m, foot radius "
            << m.foot_radius << " m\n"
            << "friction: " << m.friction << ", max normal force " << m.max_normal_force << " N per foot ("
            << m.max_normal_force / m.weight() << " weights)\n"
            << "joint torque limits (ab/ad, hip, knee): " << m.max_joint_torque.transpose().format(row) << " N m\n"
            << "gravity: " << m.gravity << " m/s^2\n"
            << m.leg_count() << " legs (hips relative to the CoM, body frame, m):\n";
  // Columns as wide as the longest leg name (an imported robot's may be long).
  std::size_t width = 7;
  for (const auto& leg : m.legs) width = std::max(width, leg.name.size());
  const int name_width = static_cast<int>(width) + 1;
  for (const auto& leg : m.legs) {
    std::cout << "  " << std::setw(name_width) << std::left << leg.name << clean(leg.hip.transpose()).format(row);
    if (leg.abduction_offset != 0)
      std::cout << "  (the leg's plane " << leg.abduction_offset << " m from its ab/ad axis along y)";
    std::cout << "\n";
  }
  // The joint map: each library joint's robot index, name, sign and offset.
  std::cout << "joints (the robot's index, name, sign, zero offset in rad; q_robot = sign q + offset):\n";
  for (int i = 0; i < m.leg_count(); ++i)
    for (int j = 0; j < 3; ++j) {
      const auto& mj = m.joint_map.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      std::cout << "  " << std::setw(name_width) << std::left << m.legs[static_cast<std::size_t>(i)].name
                << std::setw(6)
                << (j == 0   ? "abad"
                    : j == 1 ? "hip"
                             : "knee")
                << std::right << std::setw(3) << mj.index << "  " << std::left << std::setw(20)
                << m.legs[static_cast<std::size_t>(i)].joint_names[static_cast<std::size_t>(j)] << std::right
                << (mj.sign > 0 ? " +1" : " -1") << "  " << mj.offset;
      if (j == 2)
        std::cout << (m.legs[static_cast<std::size_t>(i)].knee_direction < 0 ? "  (bends q <= 0)" : "  (bends q >= 0)");
      std::cout << "\n";
    }
  // The gait's scales: set in [gait], or derived (RobotModel::gait_timing()).
  const legged::GaitTiming t = m.gait_timing();
  auto from = [](double set) { return set > 0 ? " (config)" : ""; };
  std::cout << std::right << "gait length: " << m.gait_length() << " m (horizontal reach " << m.horizontal_reach()
            << " m)\n"
            << "swing support margin: " << m.swing_support_margin()
            << " m (how far the CoM stays outside the other feet whichever leg swings; over 1 % of the gait length, "
               "every swing tips the body and the minimum swing derives as one tree step, not two)\n"
            << "gait timing: tree step " << t.tree_step << " s" << from(m.timing.tree_step) << ", min swing "
            << t.min_swing << " s" << from(m.timing.min_swing) << ", fixed-gait period " << t.period << " s"
            << from(m.timing.period) << ", stance duration " << t.stance_duration << " s"
            << from(m.timing.stance_duration) << ", swing height " << t.swing_height << " m"
            << from(m.timing.swing_height) << ", max foot offset " << t.max_foot_offset << " m"
            << from(m.timing.max_foot_offset) << ", recovery time " << t.recovery_time << " s"
            << from(m.timing.recovery_time) << ", surprise velocity " << t.surprise_velocity << " m/s"
            << from(m.timing.surprise_velocity) << "\n";
  const legged::PlannerSettings p = legged::PlannerSettings{}.for_robot(m);
  std::cout << "planner: reach rule " << m.reach_limit() << " m, tree dropped on a velocity surprise over "
            << p.reuse_max_velocity_error << " m/s\n";
  std::cout << "controller: surprise threshold " << t.surprise_threshold()
            << " m/s (what the MPC did not predict beyond it is a surprise; ControllerSettings::surprise_threshold), "
               "friction pyramid "
            << legged::MpcProblemSettings{}.friction_fraction * m.friction << " x f_z (mu " << m.friction
            << " inside the cone)\n";
  return 0;
}
