/// @file
/// The robot: mass, inertia, legs (2 to 6) with hip positions, link lengths,
/// friction and force/torque limits, loaded from an INI file and validated.
/// Adding a robot means adding a file, never code (see README "Robot config").
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "legged/model/joint_map.hpp"
#include "legged/model/legs.hpp"

/// The legged-contact domain: robot model, contact modes, SO(3) rigid-body dynamics, the MPC, the MCTS gait
/// planner, leg kinematics and the controller.
namespace legged {

/// A config error: what() is `"<source>: <key>: <reason>"`; key() names the key.
class ConfigError : public std::runtime_error {
 public:
  /// The error in `source` at `key`, for `reason`.
  ConfigError(const std::string& source, std::string key, std::string reason)
      : std::runtime_error(source + ": " + key + ": " + reason), key_(std::move(key)), reason_(std::move(reason)) {}
  /// The key the error is about.
  [[nodiscard]] const std::string& key() const noexcept { return key_; }
  /// Why its value is refused.
  [[nodiscard]] const std::string& reason() const noexcept { return reason_; }

 private:
  std::string key_;
  std::string reason_;
};

/// The numbers of a config value, separated by white space ("0.1 0.2 0.3"),
/// each a finite number; a ConfigError naming `source` and `key` for a word
/// that is not a number or not finite. The one reader of the robot config's
/// number keys and the simulated sensors' ([sensors]); an empty value gives
/// no numbers (the caller says how many it needs).
std::vector<double> config_numbers(const std::string& source, const std::string& key, const std::string& text);

/// One leg: its name and where its hip is.
struct Leg {
  std::string name;     ///< e.g. "FL"
  Eigen::Vector3d hip;  ///< hip (ab/adduction axis) position in the body frame, m
  /// The robot's names of the leg's joints (ab/ad, hip flexion, knee): the
  /// URDF's, the config's leg<i>.joints, else name + "_abad", "_hip", "_knee".
  std::array<std::string, 3> joint_names;
  /// +1: the knee bends with q2 >= 0 (the foot moves back as it flexes, the
  /// library's default); -1: the other way (q2 <= 0), for a robot whose knee
  /// limits allow only that (leg<i>.knee_direction; the URDF and MJCF imports
  /// read it from the knee's limits). Only the inverse kinematics uses it.
  int knee_direction = 1;
  /// m, along the body's y: where the leg's plane (the foot's, through
  /// `hip`) lies from the ab/ad axis (leg<i>.abduction_offset; the URDF and
  /// MJCF imports read it from the thigh joint's sideways offset, Go1's 8
  /// cm). 0: the ab/ad axis runs through `hip`. The leg kinematics turn the
  /// foot about the true axis, abad_axis().
  double abduction_offset = 0;
  /// A point of the ab/ad axis, body frame: `hip` less the abduction offset
  /// along y (the leg kinematics' origin).
  [[nodiscard]] Eigen::Vector3d abad_axis() const {
    return abduction_offset == 0 ? hip : Eigen::Vector3d(hip.x(), hip.y() - abduction_offset, hip.z());
  }
};

/// The gait's time and length scales. A config may set each ([gait]
/// section); RobotModel::gait_timing() derives what it leaves 0 from the
/// robot by dynamic similarity: times scale with sqrt(l / g) and lengths with
/// l, where l (gait_length()) is the shorter of the leg's horizontal reach at
/// the nominal height and the half-distance between the front and rear hips
/// (the body's support length). The constants are the values the paper's
/// robot runs on, so that examples/config/quadruped.ini (l = 0.3 m) derives
/// exactly them: the tree step and minimum swing of Table I (0.1 s, 0.2 s),
/// and our period, stance time, swing height and foothold clip. See
/// docs/design-notes.md, "Gait timing from the robot".
struct GaitTiming {
  double tree_step = 0;  ///< s, the planner's step (Table I: 0.1); derived: rounded to the MPC grid
  /// s, a swing's shortest duration (Table I: 0.2); derived: 2 tree steps,
  /// or 1 where no leg can swing with the CoM over the other feet
  /// (RobotModel::swing_support_margin() over 1 % of the gait length: the
  /// tripod, a biped).
  double min_swing = 0;
  double period = 0;           ///< s, a fixed gait's period; derived: 5 tree steps (0.5)
  double stance_duration = 0;  ///< s, the T_stance of the foothold rule; derived: 2.5 tree steps (0.25)
  double swing_height = 0;     ///< m, a swing's apex; derived: 0.08 m x l / 0.3 m
  double max_foot_offset = 0;  ///< m, the foothold offset's clip; derived: 0.25 m x l / 0.3 m
  /// s, the time constant of the MPC reference's return from a velocity
  /// surprise to the command (ReferenceSettings::recovery_time); derived: the
  /// period (one stride).
  double recovery_time = 0;
  /// m/s, a velocity error larger than walking's own, i.e.\ a push or a slip
  /// (the reference's recovery deadband, the planner's tree-drop bound);
  /// derived: 0.2 m/s x sqrt(g l / (9.81 m/s^2 x 0.3 m)).
  double surprise_velocity = 0;
  /// The controller's surprise detector's threshold on what the MPC did not
  /// predict (ControllerSettings::surprise_threshold): half the surprise
  /// velocity (measured: walking leaves less than 0.05 m/s unpredicted on
  /// the paper's robot, docs/design-notes.md, "Pushes: the recovery
  /// reference and the surprise detector"). Always derived.
  [[nodiscard]] double surprise_threshold() const noexcept { return 0.5 * surprise_velocity; }

  /// The paper's robot's length and the values it runs on.
  /// @{
  static constexpr double reference_length = 0.3, reference_gravity = 9.81;
  static constexpr double reference_tree_step = 0.1, reference_swing_height = 0.08, reference_foot_offset = 0.25,
                          reference_surprise_velocity = 0.2;
  /// @}
  /// The control MPC's default step (MpcSettings::control()): a derived tree
  /// step is a multiple of it, and so must a configured one be.
  static constexpr double mpc_grid = 0.02;
};

/// A robot as its config describes it (the README's "Robot config").
struct RobotModel {
  std::string name;                  ///< the robot's name
  double mass = 0;                   ///< kg
  Eigen::Matrix3d inertia;           ///< body frame, about the CoM, kg m^2
  Eigen::Vector3d body_size;         ///< trunk box length, width, height, m
  double nominal_height = 0;         ///< CoM height when standing, m
  std::vector<Leg> legs;             ///< the legs, 2 to 6
  double upper_length = 0;           ///< hip-to-knee, m
  double lower_length = 0;           ///< knee-to-foot, m
  double foot_radius = 0.02;         ///< m
  double friction = 0;               ///< Coulomb coefficient mu
  double max_normal_force = 0;       ///< per foot, N
  Eigen::Vector3d max_joint_torque;  ///< hip ab/ad, hip flexion, knee, N m
  /// kg, one leg's links: the hip (between the ab/ad and hip flexion
  /// joints), the thigh and the shank (with the foot), each taken at its
  /// link's middle (legs.link_masses; the MJCF import sets it). Zero (the
  /// default): the legs' own weight is not modelled, and the torque law does
  /// not compensate it (right for light legs). Part of `mass`: the MPC still
  /// treats the whole robot as one rigid body.
  Eigen::Vector3d link_masses = Eigen::Vector3d::Zero();
  double gravity = 9.81;  ///< m/s^2
  GaitTiming timing;      ///< as the config sets it; 0: derived (gait_timing())
  /// The robot's joint order, signs and zeros against the library's (the
  /// config's joints.order and leg<i>.joint_sign / joint_offset, or the
  /// URDF's axes and zero pose; identity when the config gives none).
  JointMap joint_map;

  /// Number of legs.
  [[nodiscard]] int leg_count() const noexcept { return static_cast<int>(legs.size()); }
  /// mass x gravity, N.
  [[nodiscard]] double weight() const noexcept { return mass * gravity; }
  /// The leg's horizontal reach at the nominal height, a straight leg:
  /// sqrt((l1 + l2)^2 - (h - r)^2).
  [[nodiscard]] double horizontal_reach() const noexcept;
  /// The length the gait's scales derive from (GaitTiming): the shorter of
  /// horizontal_reach() and half the hips' spread along the body's x; the
  /// reach alone when the hips are (nearly) side by side (spread < half the
  /// reach: a biped).
  [[nodiscard]] double gait_length() const noexcept;
  /// The reach rule: how far (horizontally) a stance foot or a swing's
  /// target may be from its hip, 0.8 x horizontal_reach() (the planner's
  /// PlannerSettings::max_reach and the controller's max_swing_reach, 0).
  [[nodiscard]] double reach_limit() const noexcept { return 0.8 * horizontal_reach(); }
  /// How far (m) the CoM's ground point stays outside the support of the
  /// other feet, whichever single leg swings, with every foot under its hip:
  /// the smallest over the legs of its distance from the convex hull of the
  /// other hips' (x, y); 0 or less (inside, or on an edge) when some leg
  /// can swing with the CoM over the rest. A quadruped: 0 when its
  /// diagonals cross at the CoM, < 0 otherwise (one of each diagonal's lifts
  /// leaves the CoM inside); the hexapod: -0.125; the tripod: 0.049 (its
  /// side pairs' lines; the front pair's is 0.3 m ahead); a biped: the
  /// smaller hip-to-CoM distance. 0 for fewer than 2 or more than 6 legs.
  /// Over 1 % of gait_length(), every swing tips the body, and the minimum
  /// swing derives as one tree step instead of two (gait_timing()).
  [[nodiscard]] double swing_support_margin() const noexcept;
  /// `timing` with every 0 derived; the tree step on a grid of `grid` s (the
  /// control MPC's step, so that plans and MPC solves share instants).
  [[nodiscard]] GaitTiming gait_timing(double grid = GaitTiming::mpc_grid) const noexcept;

  /// Parse and validate; throws ConfigError naming the key and the reason.
  static RobotModel from_file(const std::string& path);
  /// The same from a config's text (`source` names it in the errors).
  static RobotModel from_string(const std::string& text, const std::string& source = "<string>");
  /// A URDF for what it carries (mass, inertia, hips, link lengths, torque
  /// limits, body size, foot radius, leg names) and an INI for the rest
  /// (body.nominal_height, legs.friction, legs.max_normal_force, and whatever
  /// the URDF lacks). A config may also name its URDF (`urdf = a.urdf`,
  /// relative to the config's directory): from_file then does the same.
  /// Which URDF shapes are supported, and what is refused: README, "URDF
  /// import". Throws ConfigError naming the key (or the URDF's joint/link).
  static RobotModel from_urdf(const std::string& urdf_path, const std::string& ini_path);
  /// The same from a URDF's XML and an INI's text (`source` names them in the errors).
  static RobotModel from_urdf_xml(const std::string& urdf_xml, const std::string& ini_text,
                                  const std::string& source = "<string>");
};

}  // namespace legged
