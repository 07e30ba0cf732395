#include "legged/model/joint_map.hpp"

#include <cmath>
#include <string>

#include "legged/model/settings_error.hpp"

namespace legged {
using Vec3 = Eigen::Vector3d;
namespace {
std::string field(int leg, int joint, const char* member) {
  return "JointMap::joints[" + std::to_string(leg) + "][" + std::to_string(joint) + "]." + member;
}
void require_size(std::span<const double> s, int legs, const char* what) {
  if (s.size() != static_cast<std::size_t>(3 * legs))
    throw SettingsError(std::string("JointMap::") + what,
                        "needs " + std::to_string(3 * legs) + " values (3 a leg), got " + std::to_string(s.size()));
}
}  // namespace

JointMap JointMap::identity(int legs) {
  JointMap m;
  m.legs = legs;
  for (int i = 0; i < legs && i < max_legs; ++i)
    for (int j = 0; j < 3; ++j)
      m.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = {3 * i + j, 1.0, 0.0};
  return m;
}

void JointMap::validate() const {
  require(legs >= 1 && legs <= max_legs, "JointMap::legs", "must be 1.." + std::to_string(max_legs));
  std::array<int, 3 * max_legs> used{};
  for (int i = 0; i < legs; ++i)
    for (int j = 0; j < 3; ++j) {
      const MappedJoint& m = joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      if (m.index < 0 || m.index >= 3 * legs)
        throw SettingsError(field(i, j, "index"),
                            "must be 0.." + std::to_string(3 * legs - 1) + ", got " + std::to_string(m.index));
      if (used[static_cast<std::size_t>(m.index)]++)
        throw SettingsError(field(i, j, "index"), "robot joint " + std::to_string(m.index) + " is mapped twice");
      if (m.sign != 1.0 && m.sign != -1.0) throw SettingsError(field(i, j, "sign"), "must be +1 or -1");
      if (!std::isfinite(m.offset) || std::abs(m.offset) > 100)
        throw SettingsError(field(i, j, "offset"), "must be a finite angle within +-100 rad");
    }
}

void JointMap::to_library(std::span<const double> q_robot, std::span<const double> qdot_robot,
                          std::array<Vec3, max_legs>& q, std::array<Vec3, max_legs>& qdot) const {
  require_size(q_robot, legs, "to_library: q_robot");
  require_size(qdot_robot, legs, "to_library: qdot_robot");
  for (int i = 0; i < legs; ++i)
    for (int j = 0; j < 3; ++j) {
      const MappedJoint& m = joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const auto k = static_cast<std::size_t>(m.index);
      q[static_cast<std::size_t>(i)][j] = m.sign * (q_robot[k] - m.offset);
      qdot[static_cast<std::size_t>(i)][j] = m.sign * qdot_robot[k];
    }
}

void JointMap::to_robot(const std::array<Vec3, max_legs>& q, const std::array<Vec3, max_legs>& qdot,
                        std::span<double> q_robot, std::span<double> qdot_robot) const {
  require_size(q_robot, legs, "to_robot: q_robot");
  require_size(qdot_robot, legs, "to_robot: qdot_robot");
  for (int i = 0; i < legs; ++i)
    for (int j = 0; j < 3; ++j) {
      const MappedJoint& m = joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const auto k = static_cast<std::size_t>(m.index);
      q_robot[k] = m.sign * q[static_cast<std::size_t>(i)][j] + m.offset;
      qdot_robot[k] = m.sign * qdot[static_cast<std::size_t>(i)][j];
    }
}

void JointMap::to_robot(const std::array<Vec3, max_legs>& tau, std::span<double> tau_robot) const {
  require_size(tau_robot, legs, "to_robot: tau_robot");
  for (int i = 0; i < legs; ++i)
    for (int j = 0; j < 3; ++j) {
      const MappedJoint& m = joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      tau_robot[static_cast<std::size_t>(m.index)] = m.sign * tau[static_cast<std::size_t>(i)][j];
    }
}

std::array<int, 2> JointMap::library_joint(int index) const noexcept {
  for (int i = 0; i < legs && i < max_legs; ++i)
    for (int j = 0; j < 3; ++j)
      if (joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)].index == index) return {i, j};
  return {-1, -1};
}

}  // namespace legged
