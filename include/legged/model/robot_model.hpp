// The robot: mass, inertia, legs (2 to 6) with hip positions, link lengths,
// friction and force/torque limits, loaded from an INI file and validated.
// Adding a robot means adding a file, never code (see README "Robot config").
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace legged {

inline constexpr int min_legs = 2;
inline constexpr int max_legs = 6;

// A config error: what() is "<source>: <key>: <reason>"; key() names the key.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& source, std::string key, std::string reason)
      : std::runtime_error(source + ": " + key + ": " + reason), key_(std::move(key)), reason_(std::move(reason)) {}
  [[nodiscard]] const std::string& key() const noexcept { return key_; }
  [[nodiscard]] const std::string& reason() const noexcept { return reason_; }

 private:
  std::string key_;
  std::string reason_;
};

struct Leg {
  std::string name;            // e.g. "FL"
  Eigen::Vector3d hip;         // hip (ab/adduction axis) position in the body frame, m
};

struct RobotModel {
  std::string name;
  double mass = 0;                          // kg
  Eigen::Matrix3d inertia;                  // body frame, about the CoM, kg m^2
  Eigen::Vector3d body_size;                // trunk box length, width, height, m
  double nominal_height = 0;                // CoM height when standing, m
  std::vector<Leg> legs;
  double upper_length = 0;                  // hip-to-knee, m
  double lower_length = 0;                  // knee-to-foot, m
  double foot_radius = 0.02;                // m
  double friction = 0;                      // Coulomb coefficient mu
  double max_normal_force = 0;              // per foot, N
  Eigen::Vector3d max_joint_torque;         // hip ab/ad, hip flexion, knee, N m
  double gravity = 9.81;                    // m/s^2

  [[nodiscard]] int leg_count() const noexcept { return static_cast<int>(legs.size()); }
  [[nodiscard]] double weight() const noexcept { return mass * gravity; }

  // Parse and validate; throws ConfigError naming the key and the reason.
  static RobotModel from_file(const std::string& path);
  static RobotModel from_string(const std::string& text, const std::string& source = "<string>");
  // A URDF for what it carries (mass, inertia, hips, link lengths, torque
  // limits, body size, foot radius, leg names) and an INI for the rest
  // (body.nominal_height, legs.friction, legs.max_normal_force, and whatever
  // the URDF lacks). A config may also name its URDF (`urdf = a.urdf`,
  // relative to the config's directory): from_file then does the same.
  // Which URDF shapes are supported, and what is refused: README, "URDF
  // import". Throws ConfigError naming the key (or the URDF's joint/link).
  static RobotModel from_urdf(const std::string& urdf_path, const std::string& ini_path);
  static RobotModel from_urdf_xml(const std::string& urdf_xml, const std::string& ini_text,
                                  const std::string& source = "<string>");
};

}  // namespace legged
