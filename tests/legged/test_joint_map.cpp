// The joint map (legged::JointMap): a robot's own order, signs and zeros
// against the library's, both ways, and its errors.
#include <gtest/gtest.h>

#include <vector>

#include "legged/control/io.hpp"
#include "legged/model/joint_map.hpp"
#include "legged/model/settings_error.hpp"

namespace {

using namespace legged;

// A robot that lists its knees first, then its hips, legs in reverse, with
// flipped signs on every other joint and offsets.
JointMap scrambled(int legs) {
  JointMap m;
  m.legs = legs;
  for (int i = 0; i < legs; ++i)
    for (int j = 0; j < 3; ++j) {
      const int leg = legs - 1 - i;
      m.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = {
          (2 - j) * legs + leg, (i + j) % 2 ? -1.0 : 1.0, 0.1 * (j + 1) - 0.05 * i};
    }
  return m;
}

TEST(JointMap, ARobotsOwnOrderSignsAndZerosGoBothWays) {
  const int legs = 4;
  const JointMap map = scrambled(legs);
  map.validate();
  std::array<Vec3, max_legs> q{}, qd{};
  for (int i = 0; i < legs; ++i) {
    q[static_cast<std::size_t>(i)] = Vec3(0.1 * i, 0.7 + 0.01 * i, -1.4 - 0.02 * i);
    qd[static_cast<std::size_t>(i)] = Vec3(1.0 + i, -2.0, 3.0 * i);
  }
  std::vector<double> qr(12), qdr(12);
  map.to_robot(q, qd, qr, qdr);
  // Leg 0's knee is the robot's joint 0 * 4 + 3, sign +1 (0 + 2 even), offset 0.3.
  EXPECT_DOUBLE_EQ(qr[3], q[0].z() + 0.3);
  // Leg 0's hip flexion: robot joint 4 + 3 = 7, sign -1, offset 0.2.
  EXPECT_DOUBLE_EQ(qr[7], -q[0].y() + 0.2);
  EXPECT_DOUBLE_EQ(qdr[7], -qd[0].y());
  std::array<Vec3, max_legs> back{}, back_d{};
  map.to_library(qr, qdr, back, back_d);
  for (int i = 0; i < legs; ++i) {
    EXPECT_LT((back[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(i)]).norm(), 1e-15);
    EXPECT_LT((back_d[static_cast<std::size_t>(i)] - qd[static_cast<std::size_t>(i)]).norm(), 1e-15);
  }
  // Torques: the robot's sign, no offset.
  JointTorques tau{};
  tau[0] = Vec3(1, 2, 3);
  std::vector<double> tr(12);
  map.to_robot(tau, tr);
  EXPECT_DOUBLE_EQ(tr[3], 3.0);
  EXPECT_DOUBLE_EQ(tr[7], -2.0);
  // The identity changes nothing.
  const JointMap id = JointMap::identity(legs);
  id.validate();
  id.to_robot(q, qd, qr, qdr);
  EXPECT_DOUBLE_EQ(qr[4], q[1].y());
}

TEST(JointMap, BadMapsNameTheField) {
  JointMap m = JointMap::identity(4);
  m.joints[1][2].index = 0;  // robot joint 0 twice
  try {
    m.validate();
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_EQ(e.field(), "JointMap::joints[1][2].index");
  }
  m = JointMap::identity(4);
  m.joints[0][1].sign = 0.5;
  EXPECT_THROW(m.validate(), SettingsError);
  m = JointMap::identity(4);
  m.joints[3][0].index = 12;
  EXPECT_THROW(m.validate(), SettingsError);
  std::vector<double> short_array(11);
  std::array<Vec3, max_legs> q{}, qd{};
  EXPECT_THROW(JointMap::identity(4).to_library(short_array, short_array, q, qd), SettingsError);
}

// Drive commands in the robot's convention: its drive law on its own
// readings makes sign x the library's drive torque, in its own order.
TEST(JointMap, DriveCommandsGoToTheRobotsDrives) {
  const int legs = 3;
  const JointMap map = scrambled(legs);
  DriveCommands c{};
  std::array<Vec3, max_legs> q{}, qd{};
  for (int i = 0; i < legs; ++i) {
    const auto k = static_cast<std::size_t>(i);
    c[k] = {Vec3(0.1, 0.8 - 0.1 * i, -1.5), Vec3(0.5, -1.0, 2.0 * i), Vec3(30, 40, 20 + i), Vec3(1, 2, 0.5),
            Vec3(-3, 4, 1.5 * i)};
    q[k] = Vec3(0.05 * i, 0.7, -1.3);
    qd[k] = Vec3(0.2, 0.1 * i, -0.4);
  }
  std::vector<RobotJointCommand> out(9);
  to_robot(map, c, out);
  std::vector<double> qr(9), qdr(9);
  map.to_robot(q, qd, qr, qdr);
  for (int i = 0; i < legs; ++i)
    for (int j = 0; j < 3; ++j) {
      const MappedJoint& m = map.joints[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      const RobotJointCommand& r = out[static_cast<std::size_t>(m.index)];
      const double robot_tau = r.kp * (r.q_des - qr[static_cast<std::size_t>(m.index)]) +
                               r.kd * (r.qd_des - qdr[static_cast<std::size_t>(m.index)]) + r.tau_ff;
      EXPECT_NEAR(robot_tau,
                  m.sign * drive_torque(c[static_cast<std::size_t>(i)], q[static_cast<std::size_t>(i)],
                                        qd[static_cast<std::size_t>(i)])[j],
                  1e-9)
          << "leg " << i << " joint " << j;
      EXPECT_GE(r.kp, 0);
    }
  std::vector<RobotJointCommand> short_out(8);
  EXPECT_THROW(to_robot(map, c, short_out), SettingsError);
}

}  // namespace
