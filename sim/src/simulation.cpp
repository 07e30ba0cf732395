#include "sim/simulation.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>

#include "legged/model/leg_kinematics.hpp"
#include "legged/model/names.hpp"
#include "physics.hpp"

namespace sim {
namespace {
// A number as a reader wants it in a message (6 significant digits, no trailing zeros).
std::string num(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}
}  // namespace

bool ModelErrorSettings::none() const {
  return mass_scale == 1 && inertia_scale == Vec3::Ones() && com_offset == Vec3::Zero() && link_mass_scale == 1 &&
         joint_damping == 0 && joint_friction == 0 && motor_max_speed == 0;
}

std::string ModelErrorSettings::describe() const {
  std::ostringstream out;
  const char* sep = "";
  auto item = [&]() -> std::ostream& {
    out << sep;
    sep = ", ";
    return out;
  };
  auto vec3 = [&](const Vec3& v) { out << '(' << v.x() << ", " << v.y() << ", " << v.z() << ')'; };
  if (mass_scale != 1) item() << "mass x" << mass_scale;
  if (inertia_scale != Vec3::Ones()) {
    item() << "trunk inertia x";
    if (inertia_scale.x() == inertia_scale.y() && inertia_scale.y() == inertia_scale.z())
      out << inertia_scale.x();
    else
      vec3(inertia_scale);
  }
  if (com_offset != Vec3::Zero()) {
    item() << "CoM offset ";
    vec3(com_offset);
    out << " m";
  }
  if (link_mass_scale != 1) item() << "leg link masses x" << link_mass_scale;
  if (joint_damping != 0) item() << "joint damping " << joint_damping << " N m s/rad";
  if (joint_friction != 0) item() << "joint friction " << joint_friction << " N m";
  if (motor_max_speed != 0) item() << "motor no-load speed " << motor_max_speed << " rad/s";
  return out.str();
}

void ModelErrorSettings::validate() const {
  auto in = [](double x, double lo, double hi) { return x >= lo && x <= hi; };  // false for NaN
  if (!in(mass_scale, 0.5, 2)) throw SimError("model_error.mass_scale: must be in [0.5, 2]");
  for (int i = 0; i < 3; ++i)
    if (!in(inertia_scale[i], 0.25, 4)) throw SimError("model_error.inertia_scale: each axis's must be in [0.25, 4]");
  for (int i = 0; i < 3; ++i)
    if (!in(com_offset[i], -1, 1)) throw SimError("model_error.com_offset: must be finite, within the trunk box (m)");
  if (!in(link_mass_scale, 0.1, 10)) throw SimError("model_error.link_mass_scale: must be in [0.1, 10]");
  if (!in(joint_damping, 0, 100)) throw SimError("model_error.joint_damping: must be in [0, 100] N m s/rad");
  if (!in(joint_friction, 0, 1000)) throw SimError("model_error.joint_friction: must be in [0, 1000] N m");
  if (!(motor_max_speed == 0 || in(motor_max_speed, 1, 1000)))
    throw SimError("model_error.motor_max_speed: must be 0 (none) or in [1, 1000] rad/s");
}

void SimSettings::validate(const legged::RobotModel& robot) const {
  const SimSettings& settings = *this;
  if (!(settings.dt > 0 && settings.dt <= 0.01)) throw SimError("dt: must be in (0, 0.01] s");
  if (!(settings.link_mass > 0) || !(settings.hip_mass > 0)) throw SimError("link_mass/hip_mass: must be > 0");
  if (!(settings.contact_stiffness > 0) || !(settings.contact_damping >= 0))
    throw SimError("contact_stiffness/contact_damping: must be > 0 / >= 0");
  if (!(settings.contact_stiffness <= 1e9 && settings.contact_damping <= 1e7))
    throw SimError("contact_stiffness/contact_damping: must be at most 1e9 N/m / 1e7 N s/m");
  if (!(settings.link_mass <= robot.mass && settings.hip_mass <= robot.mass))
    throw SimError("link_mass/hip_mass: must be at most the robot's mass");
  const double weight = robot.weight();
  for (const auto& p : settings.pushes)
    if (!(p.duration > 0 && p.duration <= 3600) || !(std::isfinite(p.start) && p.start >= 0 && p.start <= 3600) ||
        !p.force.allFinite() || !(p.force.norm() <= 100 * weight))
      throw SimError(
          "push: start in [0, 3600] s, duration in (0, 3600] s, force finite and at most 100 times the "
          "robot's weight (" +
          std::to_string(100 * weight) + " N)");
  if (settings.slippery) {
    const auto& s = *settings.slippery;
    if (!(s.x_max > s.x_min && s.y_max > s.y_min && s.friction >= 0 && s.friction <= 5 && std::abs(s.x_min) <= 1e4 &&
          std::abs(s.x_max) <= 1e4 && std::abs(s.y_min) <= 1e4 && std::abs(s.y_max) <= 1e4))
      throw SimError("slippery patch: needs x_min < x_max, y_min < y_max within 10 km, and friction in [0, 5]");
  }
  if (settings.treadmills &&
      !(std::abs(settings.treadmills->left_speed) <= 10 && std::abs(settings.treadmills->right_speed) <= 10))
    throw SimError("treadmill: belt speeds must be finite and within +-10 m/s");

  // The model error: its own ranges, then those of this robot.
  const ModelErrorSettings& e = settings.model_error;
  e.validate();
  const double total = e.mass_scale * robot.mass;
  const detail::LinkMasses links = detail::link_masses(robot, settings);
  const double legs = robot.leg_count() * ((links.upper + links.lower) + links.hip);
  if (!(total - legs > 0.2 * total))
    throw SimError(std::string(e.link_mass_scale != 1 ? "model_error.link_mass_scale"
                               : e.mass_scale != 1    ? "model_error.mass_scale"
                                                      : "link_mass") +
                   ": the legs (" + num(legs) + " kg) leave the trunk less than 20 % of " + num(total) + " kg");
  const Vec3 half_box = robot.body_size / 2;
  if (!(e.com_offset.cwiseAbs().array() <= half_box.array()).all())
    throw SimError("model_error.com_offset: must be within the trunk box, |x| <= " + num(half_box.x()) +
                   ", |y| <= " + num(half_box.y()) + ", |z| <= " + num(half_box.z()) + " m");
  // Explicit damping: d dt over the smallest joint inertia (the shank's about
  // the knee, a rod's m l^2 / 3) at most 1/2.
  const double shank = links.lower * robot.lower_length * robot.lower_length / 3;
  const double max_damping = 0.5 * shank / settings.dt;
  if (!(e.joint_damping <= max_damping))
    throw SimError("model_error.joint_damping: must be in [0, " + num(max_damping) +
                   "] N m s/rad (half the shank's inertia about the knee over dt: applied explicitly)");
  const double weakest = robot.max_joint_torque.minCoeff();
  if (!(e.joint_friction <= weakest))
    throw SimError("model_error.joint_friction: must be in [0, " + num(weakest) +
                   "] N m (the smallest max_joint_torque: a stronger friction would lock the joints)");
}

namespace detail {

LinkMasses link_masses(const legged::RobotModel& robot, const SimSettings& settings) {
  const double s = settings.model_error.link_mass_scale;
  if (robot.link_masses == Vec3::Zero()) return {settings.hip_mass * s, settings.link_mass * s, settings.link_mass * s};
  const Vec3 m = robot.link_masses.cwiseMax(0.01) * s;
  return {m.x(), m.y(), m.z()};
}

TrunkMass simulated_trunk(const legged::RobotModel& robot, const SimSettings& settings, const LinkMasses& links) {
  const ModelErrorSettings& error = settings.model_error;
  TrunkMass t;
  t.mass = error.mass_scale * robot.mass - robot.leg_count() * ((links.upper + links.lower) + links.hip);
  t.inertia = robot.inertia;
  if (error.inertia_scale != Vec3::Ones())
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) t.inertia(i, j) *= std::sqrt(error.inertia_scale[i] * error.inertia_scale[j]);
  return t;
}

std::array<Vec3, legged::max_legs> standing_posture(const legged::RobotModel& r) {
  std::array<Vec3, legged::max_legs> q{};
  for (int i = 0; i < r.leg_count(); ++i) {
    const legged::LegKinematics kin = legged::LegKinematics::of(r, i);  // its knee bent its way
    // The foot's centre a radius above the ground, under the hip (which sits
    // hip.z above the CoM: an imported robot's legs carry its CoM below them).
    const double hip_height = r.nominal_height + r.legs[static_cast<std::size_t>(i)].hip.z();
    const Vec3 foot_center_hip(0, kin.abduction_offset, -(hip_height - r.foot_radius));  // from the ab/ad axis
    if (!kin.inverse(foot_center_hip, q[static_cast<std::size_t>(i)]))
      throw SimError("nominal_height: the feet cannot reach the ground");
  }
  return q;
}

}  // namespace detail

LoadedRobot load_robot(const std::string& config_path) {
  std::ifstream in(config_path);
  if (!in) throw legged::ConfigError(config_path, "<file>", "cannot be opened");
  std::string line, rest, mjcf;
  bool top = true;  // before the first [section]: where the file's own keys are
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line[first] == '[') top = false;
    if (top && first != std::string::npos && line.compare(first, 4, "mjcf") == 0) {
      const auto eq = line.find('=', first + 4);
      if (eq != std::string::npos && line.find_first_not_of(" \t", first + 4) == eq) {
        std::string value = line.substr(eq + 1);
        if (const auto hash = value.find('#'); hash != std::string::npos) value.resize(hash);
        const auto b = value.find_first_not_of(" \t\r"), e = value.find_last_not_of(" \t\r");
        value = b == std::string::npos ? std::string() : value.substr(b, e - b + 1);
        if (value.empty()) throw legged::ConfigError(config_path, "mjcf", "empty (expected the path of an MJCF file)");
        if (!mjcf.empty()) throw legged::ConfigError(config_path, "mjcf", "given more than once");
        const auto slash = config_path.find_last_of('/');
        mjcf = value.front() == '/' || slash == std::string::npos ? value : config_path.substr(0, slash + 1) + value;
        rest += "\n";  // the line numbers stay
        continue;
      }
    }
    rest += line + "\n";
  }
  if (mjcf.empty()) return {legged::RobotModel::from_file(config_path), {}};
  return {detail::robot_from_mjcf(mjcf, rest, config_path), mjcf};
}

namespace {
constexpr legged::EnumNames<Engine, 2, SimError> engine_names("engine",
                                                              {{{Engine::ode, "ode"}, {Engine::mujoco, "mujoco"}}});
}  // namespace

Engine engine_named(const std::string& name) { return engine_names.parse(name); }
const char* to_string(Engine e) { return engine_names.name(e); }

Simulation::Simulation(const legged::RobotModel& robot, const SimSettings& settings, double x, double y, double yaw) {
  settings.validate(robot);
  if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(yaw) && std::abs(x) <= 1e4 && std::abs(y) <= 1e4))
    throw SimError("start pose: must be finite, within 10 km of the origin");
  // A model built by hand, without a config, has no map: the library's own.
  const int n = robot.leg_count();
  const legged::JointMap map = robot.joint_map.legs == 0 ? legged::JointMap::identity(n) : robot.joint_map;
  if (map.legs != n)
    throw SimError("joint_map: maps " + std::to_string(map.legs) + " legs, the robot has " + std::to_string(n));
  try {
    map.validate();
  } catch (const std::exception& e) {
    throw SimError(std::string("joint_map: ") + e.what());
  }
  impl_ = settings.engine == Engine::mujoco ? detail::make_mujoco(robot, settings, map, x, y, yaw)
                                            : detail::make_ode(robot, settings, map, x, y, yaw);
}

Simulation::~Simulation() = default;

void Simulation::set_torques(const legged::JointTorques& tau) {
  auto& s = *impl_;
  const Vec3& lim = s.robot.max_joint_torque;
  for (int i = 0; i < s.robot.leg_count(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    s.torques[k] = tau[k].allFinite() ? Vec3(tau[k].cwiseMax(-lim).cwiseMin(lim)) : Vec3::Zero();
  }
  s.map.to_robot(s.torques, std::span(s.drive_torques.data(), static_cast<std::size_t>(3 * s.robot.leg_count())));
}

void Simulation::set_drive_torques(std::span<const double> tau) {
  auto& s = *impl_;
  const int n = s.robot.leg_count();
  if (tau.size() != static_cast<std::size_t>(3 * n))
    throw SimError("set_drive_torques: needs " + std::to_string(3 * n) + " torques (the robot's joints), got " +
                   std::to_string(tau.size()));
  for (int r = 0; r < 3 * n; ++r) {
    const auto [i, j] = s.map.library_joint(r);
    const double lim = s.robot.max_joint_torque[j];
    const double t = tau[static_cast<std::size_t>(r)];
    s.drive_torques[static_cast<std::size_t>(r)] = std::isfinite(t) ? std::clamp(t, -lim, lim) : 0.0;
    s.torques[static_cast<std::size_t>(i)][j] =
        s.map.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].sign *
        s.drive_torques[static_cast<std::size_t>(r)];
  }
}

void Simulation::read_encoders(std::span<double> q, std::span<double> qdot) const {
  const auto& s = *impl_;
  const int n = s.robot.leg_count();
  if (q.size() != static_cast<std::size_t>(3 * n) || qdot.size() != static_cast<std::size_t>(3 * n))
    throw SimError("read_encoders: needs room for " + std::to_string(3 * n) + " angles and rates (the robot's joints)");
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 3; ++j) {
      const auto& m = s.map.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const auto r = static_cast<std::size_t>(m.index);
      double angle = 0, rate = 0;
      s.joint(i, j, angle, rate);
      // A zero offset is not added: x + 0 would turn an angle of -0 into +0.
      q[r] = m.offset == 0 ? angle : angle + m.offset;
      qdot[r] = rate;
    }
}

void Simulation::step() { impl_->step(); }

double Simulation::time() const noexcept { return impl_->time; }
bool Simulation::fallen() const noexcept { return impl_->fallen; }
const std::string& Simulation::fall_reason() const noexcept { return impl_->fall_reason; }
Engine Simulation::engine() const noexcept { return impl_->settings.engine; }
std::optional<ModelImu> Simulation::imu() const {
  ModelImu out;
  if (!impl_->imu(out)) return std::nullopt;
  return out;
}
bool Simulation::read_imu(Vec3& gyro, Vec3& accel) const { return impl_->read_imu(gyro, accel); }

Vec3 Simulation::push_force() const { return impl_->push_force(); }

legged::Measurement Simulation::measure() const {
  const auto& s = *impl_;
  legged::Measurement m;
  m.time = s.time;
  s.measure_body(m);
  // The joints as the robot's encoders read them, turned into the
  // library's angles by the robot's map.
  std::array<double, 3 * legged::max_legs> q{}, qdot{};
  const auto joints = static_cast<std::size_t>(3 * s.robot.leg_count());
  read_encoders(std::span(q.data(), joints), std::span(qdot.data(), joints));
  s.map.to_library(std::span<const double>(q.data(), joints), std::span<const double>(qdot.data(), joints), m.q,
                   m.qdot);
  return m;
}

void Simulation::set_posture(const Vec3& trunk_position, const Eigen::Matrix3d& trunk_rotation,
                             const std::array<Vec3, legged::max_legs>& q) {
  impl_->place(trunk_position, trunk_rotation, q);
}

double Simulation::total_mass() const { return impl_->total_mass(); }
Vec3 Simulation::center_of_mass() const { return impl_->center_of_mass(); }

}  // namespace sim
