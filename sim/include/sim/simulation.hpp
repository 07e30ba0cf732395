// The simulation of a legged robot built from a legged::RobotModel: a trunk
// box, 3-DOF legs (hip ab/adduction, hip flexion, knee) with light links,
// sphere feet, torque-controlled hinges, and the terrain features of the
// paper's scenarios (pushes, two treadmills, a slippery patch), in one of two
// physics engines (SimSettings::engine): ODE (ode_physics.cpp, the only code
// that knows ODE) or MuJoCo (mujoco_physics.cpp, the only code that knows
// MuJoCo). The engine seam is sim/src/physics.hpp.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "legged/control/io.hpp"
#include "legged/estimation/sensors.hpp"
#include "legged/model/robot_model.hpp"

namespace sim {

using Vec3 = Eigen::Vector3d;

// A force on the trunk's centre of mass, world frame, over [start, start + duration).
struct Push {
  double start = 1.0;         // s
  double duration = 0.1;      // s
  Vec3 force = Vec3::Zero();  // N
};

// Two belts along world x, split at y = 0: `left` under y > 0, `right` under
// y <= 0. A belt speed is the ground surface's velocity along +x (m/s).
struct Treadmills {
  double left_speed = 0.0;
  double right_speed = 0.0;
};

// A rectangle of the ground (world x, y) with its own friction coefficient.
struct Patch {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  double friction = 0.0;
  [[nodiscard]] bool contains(double x, double y) const { return x >= x_min && x <= x_max && y >= y_min && y <= y_max; }
};

// How the simulated robot differs from the legged::RobotModel the controller
// is given (model error, for robustness tests). The defaults are no error:
// the simulation is the config's robot, bit for bit as without this struct
// (no ODE call is added while a field holds its default).
struct ModelErrorSettings {
  // The simulated total mass (trunk + legs) = this x the config's mass. The
  // legs keep their masses (SimSettings::link_mass and hip_mass, times
  // link_mass_scale); the trunk takes the rest. The trunk's inertia does not
  // follow: inertia_scale sets it. [0.5, 2]
  double mass_scale = 1.0;
  // The trunk's inertia tensor (the config's, about its CoM), scaled per body
  // axis: I_ij x sqrt(s_i s_j) (a diagonal tensor: I_ii x s_i; all three
  // equal: the whole tensor x s). Each in [0.25, 4].
  Vec3 inertia_scale = Vec3::Ones();
  // m, trunk frame: the trunk's true centre of mass, from the point the
  // controller believes it is (the config's trunk frame origin, about which
  // its inertia is taken). The ODE trunk body sits at the true CoM; the box
  // and the hips are where the config puts them about the believed point,
  // which measure() reports (its position and velocity). Pushes act at the
  // true CoM. Within the trunk box (|c_i| <= body size_i / 2).
  Vec3 com_offset = Vec3::Zero();
  // The thigh, shank and hip bodies' masses (link_mass, hip_mass) x this;
  // the total stays mass_scale x the config's (the trunk is lighter). [0.1, 10]
  double link_mass_scale = 1.0;
  // N m s/rad, every joint: viscous friction, tau -= d qdot, explicit (added
  // to the motor torque each step), so at most half the shank's inertia about
  // the knee over dt (1.2 for the quadruped at 1 kHz; stable and not
  // oscillating). >= 0.
  double joint_damping = 0.0;
  // N m, every joint: Coulomb friction, exact static friction (ODE's hinge
  // motor held at zero speed with this as its largest torque: a joint whose
  // other torques stay below it does not move). In [0, the smallest
  // max_joint_torque].
  double joint_friction = 0.0;
  // rad/s, the motors' no-load speed (0: none): a DC motor at its supply
  // voltage. The torque it gives the way it is commanded falls linearly from
  // max_joint_torque at rest to 0 at this speed, tau <= tau_max (1 - qdot /
  // max_speed) for qdot along the command (beyond it the motor brakes, up to
  // the command); against the motion the whole command is there. Implicit
  // (ODE's angular motor, the line its softness), exact at any step and
  // joint inertia: an explicit clamp on the last step's qdot lets a light
  // shank overshoot (full torque adds ~40 rad/s in one ms). 0 or in [1, 1000].
  double motor_max_speed = 0.0;

  // Every field at its default (the simulation is the config's robot).
  [[nodiscard]] bool none() const;
  // The fields not at their default, for a reader of a run's output:
  // "mass x1.2, CoM offset (0.03, 0.02, 0) m" ("" for none()).
  [[nodiscard]] std::string describe() const;
  // Throws SimError naming the field ("model_error.mass_scale: must be in
  // [0.5, 2]"), the ranges above that do not depend on the robot;
  // SimSettings::validate() checks the rest.
  void validate() const;
};

// The physics engine a Simulation runs in.
enum class Engine {
  ode,     // the Open Dynamics Engine (the default; every figure before issue 24)
  mujoco,  // MuJoCo (a build that found libmujoco-dev; see docs/mujoco-notes.md)
};
// "ode" or "mujoco"; throws SimError naming `engine` for anything else.
Engine engine_named(const std::string& name);
const char* to_string(Engine e);
// This build has the engine (MuJoCo: found at configure time).
bool engine_available(Engine e);

struct SimSettings {
  Engine engine = Engine::ode;  // which physics engine steps the robot
  // The user's own MJCF model (engine mujoco): MuJoCo simulates that file
  // (its masses, joints, limits, damping, armature, friction loss, contacts)
  // instead of the model generated from the RobotModel, which must be the
  // one load_robot read from it. Empty: the generated model.
  std::string mjcf;
  double dt = 0.001;               // s (1 kHz)
  double link_mass = 0.15;         // kg per thigh and per shank; the trunk gets the rest of the config's mass
  double hip_mass = 0.1;           // kg, the small body between the ab/ad and flexion hinges
  double contact_stiffness = 1e5;  // N/m, ground contact (ODE's ERP/CFM are set from these)
  double contact_damping = 1e3;    // N s/m
  std::vector<Push> pushes;
  std::optional<Treadmills> treadmills;
  std::optional<Patch> slippery;
  ModelErrorSettings model_error;  // the simulated robot against the config (none by default)

  // Throws SimError naming the field for a value the simulation cannot run
  // with this robot (ranges: belts within +-10 m/s, pushes up to 100 times
  // the robot's weight, the patch within 10 km, friction in [0, 5], the
  // model error's ranges, ...).
  void validate(const legged::RobotModel& robot) const;
};

// A robot config as the simulator reads it. One that names an MJCF model
// (`mjcf = robot.xml`, relative to the config's directory) is read through
// MuJoCo: the RobotModel from the model (mass, inertia, hips, links, torque
// limits, joint names, signs and zeros: mjcf_import.cpp), the config for
// the rest (body.nominal_height, legs.friction, legs.max_normal_force, ...),
// and `mjcf` names the file for SimSettings::mjcf. Any other config:
// legged::RobotModel::from_file, `mjcf` empty. Throws legged::ConfigError
// or SimError naming the key, file, body, joint or actuator at fault.
struct LoadedRobot {
  legged::RobotModel model;
  std::string mjcf;  // the MJCF file, or empty
};
LoadedRobot load_robot(const std::string& config_path);

// Thrown for settings the simulation cannot run (names the field).
class SimError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace detail {
class Physics;
}

// A model's own IMU: a MuJoCo model's gyro and accelerometer on one site of
// the trunk, and where it sits.
struct ModelImu {
  std::string site;        // the site's name
  legged::ImuMount mount;  // in the controller's body frame (from the believed CoM)
};

class Simulation {
 public:
  // The robot standing at (x, y) with heading `yaw`, trunk at its nominal
  // height, feet on the ground under the hips.
  Simulation(const legged::RobotModel& robot, const SimSettings& settings, double x = 0, double y = 0, double yaw = 0);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  // Joint torques (hip ab/ad, hip flexion, knee per leg), applied from the
  // next step on; clamped to the config's limits. The library's joints:
  // the robot's map (RobotModel::joint_map) takes them to the drives.
  void set_torques(const legged::JointTorques& tau);
  // The same in the robot's own joint order and signs (3 x legs values), as
  // a robot's drives take them; clamped to the limits, non-finite -> 0.
  void set_drive_torques(std::span<const double> tau);
  // The joint encoders in the robot's own order, signs and zeros (3 x legs
  // each): what a robot's driver reads before its joint map.
  void read_encoders(std::span<double> q, std::span<double> qdot) const;
  // Advance one dt.
  void step();

  [[nodiscard]] double time() const noexcept;
  // The true state (the paper's controller uses it; a real robot would put
  // an estimator here): trunk pose and velocity, foot contact points, joint
  // angles and rates, which feet touch the ground.
  [[nodiscard]] legged::Measurement measure() const;
  // Some body other than a foot has touched the ground (sticky), or the
  // trunk has tipped over.
  [[nodiscard]] bool fallen() const noexcept;
  [[nodiscard]] const std::string& fall_reason() const noexcept;
  // Joint angles the simulation reads for a posture it was set to (tests).
  void set_posture(const Vec3& trunk_position, const Eigen::Matrix3d& trunk_rotation,
                   const std::array<Vec3, legged::max_legs>& q);
  // Mass of all bodies (trunk + links), kg: the config's mass x model_error.mass_scale.
  [[nodiscard]] double total_mass() const;
  // The whole robot's centre of mass now (world, m): trunk and links.
  [[nodiscard]] Vec3 center_of_mass() const;
  // Trunk's applied external force this step (the active pushes), world, N.
  [[nodiscard]] Vec3 push_force() const;
  // The engine it runs in.
  [[nodiscard]] Engine engine() const noexcept;
  // The model's own IMU, where it has one (a user's MJCF with a <gyro> and
  // an <accelerometer> on one site of the trunk body); else nullopt, and
  // simulated sensors derive the IMU from the true state.
  [[nodiscard]] std::optional<ModelImu> imu() const;
  // That IMU's reading now, noise-free, in its own axes: angular velocity
  // (rad/s) and specific force (m/s^2, +g up at rest); false where the model
  // has none. Allocates nothing.
  bool read_imu(Vec3& gyro, Vec3& accel) const;

 private:
  std::unique_ptr<detail::Physics> impl_;
};

}  // namespace sim
