// The robot: RobotModel (from an INI, a URDF or a string), its legs and gait
// timing, contact modes, the velocity command; sim.load_robot (a config that
// may name an MJCF model).
#include "common.hpp"
#include "legged/model/contact.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"
#include "sim/simulation.hpp"

namespace mcts_gait_python {

void bind_model(py::module_& m) {
  using legged::ContactMode;
  using legged::GaitTiming;
  using legged::Leg;
  using legged::RobotModel;

  py::class_<ContactMode>(m, "ContactMode",
                          "Which legs are in stance: leg i down where bit i of `bits` is set. str(): a '1' per leg in "
                          "stance, '0' in the air, leg 0 first (\"1001\").")
      .def(py::init<std::uint8_t, int>(), py::arg("bits"), py::arg("legs"),
           "Bit i of `bits` set: leg i in stance; `legs` 1..6 (ValueError otherwise, or for bits beyond it).")
      .def_static("parse", &ContactMode::parse, py::arg("text"),
                  "From `text`, a string of '0' and '1', leg 0 first (ValueError otherwise).")
      .def_static("all_stance", &ContactMode::all_stance, py::arg("legs"), "Every one of `legs` legs down.")
      .def("stance", &ContactMode::stance, py::arg("leg"), "Whether leg `leg` is in stance.")
      .def_property_readonly("legs", &ContactMode::legs, "The robot's leg count.")
      .def_property_readonly("bits", &ContactMode::bits, "Bit i set: leg i in stance.")
      .def_property_readonly("stance_count", &ContactMode::stance_count, "Legs in stance.")
      .def("__str__", &ContactMode::str)
      .def("__repr__", [](const ContactMode& c) { return "ContactMode.parse('" + c.str() + "')"; })
      .def("__eq__", [](const ContactMode& a, const ContactMode& b) { return a == b; })
      .def("__hash__", [](const ContactMode& c) { return c.bits() * 8 + c.legs(); });

  Struct<legged::VelocityCommand>(m, "VelocityCommand",
                                  "What the robot is asked for, in its heading frame (the body's yaw).")
      .field("vx", &legged::VelocityCommand::vx, "forward speed, m/s")
      .field("vy", &legged::VelocityCommand::vy, "lateral speed (to the left), m/s")
      .field("yaw_rate", &legged::VelocityCommand::yaw_rate, "turn rate, rad/s (counter-clockwise seen from above)")
      .finish()
      .def("__eq__", [](const legged::VelocityCommand& a, const legged::VelocityCommand& b) { return a == b; });

  py::class_<Leg>(m, "Leg", "One leg of a RobotModel.")
      .def_readonly("name", &Leg::name, "e.g. \"FL\"")
      .def_readonly("hip", &Leg::hip, "the hip (ab/ad axis) in the body frame, m, shape (3,)")
      .def_readonly("joint_names", &Leg::joint_names, "ab/ad, hip flexion and knee joint names")
      .def_readonly("knee_direction", &Leg::knee_direction, "+1 or -1: which way the knee bends")
      .def_readonly("abduction_offset", &Leg::abduction_offset, "m, the ab/ad axis' offset from the hip sideways")
      .def("__repr__", [](const Leg& l) { return "<Leg " + l.name + ">"; });

  py::class_<GaitTiming>(m, "GaitTiming", "A robot's gait scales (RobotModel.gait_timing()), s and m.")
      .def_readonly("tree_step", &GaitTiming::tree_step, "s, the planner's step")
      .def_readonly("min_swing", &GaitTiming::min_swing, "s, a swing's shortest duration")
      .def_readonly("period", &GaitTiming::period, "s, a fixed gait's period")
      .def_readonly("stance_duration", &GaitTiming::stance_duration, "s, T_stance of the foothold rule")
      .def_readonly("swing_height", &GaitTiming::swing_height, "m, a swing's apex")
      .def_readonly("max_foot_offset", &GaitTiming::max_foot_offset, "m, the foothold offset's clip")
      .def_readonly("recovery_time", &GaitTiming::recovery_time, "s, the reference's velocity recovery")
      .def_readonly("surprise_velocity", &GaitTiming::surprise_velocity, "m/s, the tree reuse's velocity gate");

  py::class_<RobotModel>(m, "RobotModel",
                         "A robot: trunk, legs, limits and gait timing, validated. Build it with from_file, "
                         "from_string or from_urdf (ConfigError naming the key otherwise). A copy in C++: "
                         "changing it does not change a controller built from it.")
      .def_static(
          "from_file", &RobotModel::from_file, py::arg("path"),
          "The INI config at `path` (which may name a URDF: `urdf = robot.urdf`). Raises ConfigError naming the key.")
      .def_static("from_string", &RobotModel::from_string, py::arg("text"), py::arg("source") = "<string>",
                  "An INI config's text; `source` names it in the errors.")
      .def_static(
          "from_urdf", &RobotModel::from_urdf, py::arg("urdf_path"), py::arg("ini_path"),
          "The URDF at `urdf_path` for what it carries (masses, inertia, hips, links, torque limits) and the INI at "
          "`ini_path` for the rest. Raises ConfigError naming the key or the URDF element.")
      .def_static(
          "from_urdf_xml", &RobotModel::from_urdf_xml, py::arg("urdf_xml"), py::arg("ini_text"),
          py::arg("source") = "<string>",
          "from_urdf from the texts: `urdf_xml` the URDF, `ini_text` the INI; `source` names them in the errors.")
      .def_readonly("name", &RobotModel::name, "the robot's name")
      .def_readonly("mass", &RobotModel::mass, "kg")
      .def_readonly("inertia", &RobotModel::inertia, "kg m^2, body frame about the CoM, shape (3, 3)")
      .def_readonly("body_size", &RobotModel::body_size, "m, the trunk box's length, width, height, shape (3,)")
      .def_readonly("nominal_height", &RobotModel::nominal_height, "m, the CoM's height standing")
      .def_readonly("legs", &RobotModel::legs, "the legs (2 to 6), a list of Leg")
      .def_readonly("upper_length", &RobotModel::upper_length, "m, hip to knee")
      .def_readonly("lower_length", &RobotModel::lower_length, "m, knee to foot")
      .def_readonly("foot_radius", &RobotModel::foot_radius, "m")
      .def_readonly("friction", &RobotModel::friction, "the Coulomb coefficient mu")
      .def_readonly("max_normal_force", &RobotModel::max_normal_force, "N per foot")
      .def_readonly("max_joint_torque", &RobotModel::max_joint_torque, "N m: ab/ad, hip flexion, knee, shape (3,)")
      .def_readonly("gravity", &RobotModel::gravity, "m/s^2")
      .def_readonly("joint_map", &RobotModel::joint_map, "the robot's JointMap: its joints' order, signs and zeros")
      .def_property_readonly("leg_count", &RobotModel::leg_count, "number of legs")
      .def_property_readonly("weight", &RobotModel::weight, "mass x gravity, N")
      .def("horizontal_reach", &RobotModel::horizontal_reach,
           "m, a straight leg's horizontal reach at the nominal height")
      .def("gait_timing", &RobotModel::gait_timing, py::arg("grid") = GaitTiming::mpc_grid,
           "The gait timing with what the config leaves out derived, the tree step on a grid of `grid` s.")
      .def("__repr__", [](const RobotModel& r) {
        return "<RobotModel " + r.name + ": " + std::to_string(r.leg_count()) + " legs, " +
               py::repr(py::float_(r.mass)).cast<std::string>() + " kg>";
      });

  py::class_<sim::LoadedRobot>(m, "LoadedRobot", "A config as the simulator reads it (load_robot).")
      .def_readonly("model", &sim::LoadedRobot::model, "the RobotModel")
      .def_readonly("mjcf", &sim::LoadedRobot::mjcf, "the MJCF model the config names (MuJoCo simulates it), or ''");
  m.def("load_robot", &sim::load_robot, py::arg("config_path"),
        "The robot config at `config_path` as `walk --robot` reads it: RobotModel.from_file, or, for a config naming "
        "an MJCF model "
        "(`mjcf = robot.xml`), the model read through MuJoCo. Raises ConfigError or SimError naming the key.");
}

}  // namespace mcts_gait_python
