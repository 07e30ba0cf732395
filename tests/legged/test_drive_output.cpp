// Drive-level outputs (ControllerSettings::output): the controller's tick as
// commands to joint drives that close their own PD loop. In torque mode the
// commands are the torques exactly; in joint PD mode a stance leg's
// feed-forward is its torque-mode torque, a swing leg's target is in reach
// and its gains are the swing law's mapped to the joints; a lost state
// leaves the drives limp; bad gains are named.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "legged/control/controller.hpp"
#include "legged/model/settings_error.hpp"
#include "mcts/rng.hpp"

namespace {

using namespace legged;

RobotModel quadruped() { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini"); }

ControllerSettings trot_settings(DriveOutput output) {
  ControllerSettings s;
  s.timing.mode = Timing::lockstep;
  s.output = output;
  return s;
}

std::unique_ptr<Controller> trot(const RobotModel& robot, const ControllerSettings& s) {
  auto c = std::make_unique<Controller>(robot, s, fixed_gait_source(FixedGait::named("trot", robot), s));
  c->set_command({0.5, 0.0, 0.0});
  return c;
}

// A measurement of the robot drifting forward with its joints moving a
// little, tick k (the same for every controller fed it).
Measurement drifting(const RobotModel& robot, int k) {
  Measurement m;
  m.time = 0.001 * k;
  m.body = standing_state(robot);
  m.body.position.x() += 0.5 * m.time;
  m.body.velocity.x() = 0.5;
  m.body.angular_velocity = Vec3(0.01, -0.02, 0.0);
  for (int i = 0; i < robot.leg_count(); ++i) {
    m.body.feet(0, i) += 0.5 * m.time;
    m.q[static_cast<std::size_t>(i)] = Vec3(0.0, 0.7, 1.4 + 0.001 * (k % 7));
    m.qdot[static_cast<std::size_t>(i)] = Vec3(0.01 * i, -0.2, 0.3);
  }
  return m;
}

TEST(DriveOutput, NamesAndDefaults) {
  EXPECT_EQ(ControllerSettings{}.output, DriveOutput::torque);
  EXPECT_STREQ(to_string(DriveOutput::torque), "torque");
  EXPECT_STREQ(to_string(DriveOutput::joint_pd), "joint_pd");
  EXPECT_EQ(drive_output_named("joint_pd"), DriveOutput::joint_pd);
  EXPECT_EQ(drive_output_named("torque"), DriveOutput::torque);
  try {
    drive_output_named("position");
    ADD_FAILURE() << "an unknown output was accepted";
  } catch (const SettingsError& e) {
    EXPECT_EQ(e.field(), "ControllerSettings::output");
  }
}

// The derived gains are the swing law's foot stiffness and damping at the
// nominal posture, joint by joint: for the isotropic stock gains
// diag(J^T K J)_j = k |d foot / d q_j|^2, i.e. k r^2 with r the distance
// from the joint's axis to the foot (ab/ad and hip: the hip-to-foot
// distance, 0.30 m standing; knee: the shank, 0.22 m).
TEST(DriveOutput, DerivedJointGainsAreTheFootGainsAtTheNominalPosture) {
  const RobotModel robot = quadruped();
  const LegGains cartesian;  // 500 N/m, 15 N s/m
  const JointPdGains g = nominal_joint_gains(robot, cartesian);
  const double depth = robot.nominal_height - robot.foot_radius;  // hips at the CoM's height
  EXPECT_NEAR(g.swing_kp[0], 500 * depth * depth, 1e-9);
  EXPECT_NEAR(g.swing_kp[1], 500 * depth * depth, 1e-9);
  EXPECT_NEAR(g.swing_kp[2], 500 * robot.lower_length * robot.lower_length, 1e-9);
  EXPECT_NEAR(g.swing_kd[1], 15 * depth * depth, 1e-9);
  EXPECT_NEAR(g.swing_kd[2], 15 * robot.lower_length * robot.lower_length, 1e-9);
  EXPECT_EQ(g.stance_kd, Vec3(0.2 * g.swing_kd));
  // A controller resolves the negative (default) components to them and keeps the others.
  ControllerSettings s = trot_settings(DriveOutput::joint_pd);
  s.joint_gains.swing_kp[2] = 30;
  s.joint_gains.stance_kd = Vec3::Zero();
  const auto c = trot(robot, s);
  const JointPdGains& in_use = c->settings().joint_gains;
  EXPECT_EQ(in_use.swing_kp, Vec3(g.swing_kp[0], g.swing_kp[1], 30));
  EXPECT_EQ(in_use.swing_kd, g.swing_kd);
  EXPECT_EQ(in_use.stance_kd, Vec3::Zero());
}

TEST(DriveOutput, BadJointGainsNameTheField) {
  const RobotModel robot = quadruped();
  auto field = [&](const ControllerSettings& s) {
    try {
      trot(robot, s);
    } catch (const SettingsError& e) {
      return e.field();
    }
    return std::string("no exception");
  };
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  for (const double bad : {nan, inf, 1e9}) {
    ControllerSettings s = trot_settings(DriveOutput::joint_pd);
    s.joint_gains.swing_kp[1] = bad;
    EXPECT_EQ(field(s), "ControllerSettings::joint_gains.swing_kp") << bad;
    s = trot_settings(DriveOutput::joint_pd);
    s.joint_gains.swing_kd[2] = bad;
    EXPECT_EQ(field(s), "ControllerSettings::joint_gains.swing_kd") << bad;
    s = trot_settings(DriveOutput::torque);  // checked in either mode
    s.joint_gains.stance_kd[0] = bad;
    EXPECT_EQ(field(s), "ControllerSettings::joint_gains.stance_kd") << bad;
  }
  ControllerSettings s;
  s.output = static_cast<DriveOutput>(7);
  EXPECT_EQ(field(s), "ControllerSettings::output");
}

TEST(DriveOutput, JointRatesFallBackToZeroAtASingularLeg) {
  const LegKinematics leg{0.22, 0.22, 0.0};
  Vec3 qd = Vec3::Ones();
  EXPECT_FALSE(joint_rates(leg, Vec3(0.0, 0.3, 0.0), Vec3(0.1, 0, 0), qd));  // knee straight
  EXPECT_EQ(qd, Vec3::Zero());
  const Vec3 q(0.1, 0.6, 1.2), v(0.3, -0.1, 0.2);
  ASSERT_TRUE(joint_rates(leg, q, v, qd));
  EXPECT_LT((leg.jacobian(q) * qd - v).norm(), 1e-12);
  // Out of reach: the swing command's target is the nearest posture, its rates zero (a straight leg).
  const JointCommand c = swing_command(leg, Vec3(0.0, 0.0, -0.6), Vec3(0.1, 0, 0), Vec3::Ones(), Vec3::Ones());
  EXPECT_TRUE(c.q_des.allFinite());
  EXPECT_EQ(c.qd_des, Vec3::Zero());
}

// Torque mode: a drive evaluating the commands makes exactly the torques
// the torque entry gives, at any (finite) angles and rates; two
// controllers fed the same ticks, one asked for torques, one for commands.
TEST(DriveOutput, TorqueModeCommandsAreTheTorquesExactly) {
  const RobotModel robot = quadruped();
  const auto s = trot_settings(DriveOutput::torque);
  const auto a = trot(robot, s), b = trot(robot, s);
  mcts::Rng rng(3);
  auto u = [&](double a) { return a * (2 * rng.uniform01() - 1); };
  auto any = [&] { return Vec3(u(3), u(3), u(30)); };
  JointTorques tau{}, made{};
  DriveCommands cmd{};
  int swinging = 0;
  for (int k = 0; k < 700; ++k) {
    const Measurement m = drifting(robot, k);
    a->update(m, tau);
    b->update(m, cmd);
    for (int i = 0; i < robot.leg_count(); ++i) swinging += a->status().mode.stance(i) ? 0 : 1;
    std::array<Vec3, max_legs> q, qd;
    for (std::size_t j = 0; j < q.size(); ++j) {
      q[j] = any();
      qd[j] = any();
    }
    drive_torques(cmd, q, qd, made);
    for (std::size_t j = 0; j < max_legs; ++j) {
      ASSERT_EQ(made[j], tau[j]) << "tick " << k << " leg " << j;
      ASSERT_EQ(cmd[j].kp, Vec3::Zero());
      ASSERT_EQ(cmd[j].kd, Vec3::Zero());
    }
  }
  EXPECT_GT(swinging, 500);  // the swing law was in it, not only stance
  EXPECT_EQ(a->status().mpc_solves, b->status().mpc_solves);
}

// Joint PD mode against torque mode, the same ticks: a landed stance leg's
// feed-forward is the torque-mode torque exactly (kp 0, the stance
// damping); a swing leg has the swing gains, no feed-forward and a target
// in the leg's reach; and the torque entry in joint PD mode is the drive
// law at the measured angles and rates.
TEST(DriveOutput, JointPdStanceFeedsTheTorqueModeTorqueForward) {
  const RobotModel robot = quadruped();
  const auto torque = trot(robot, trot_settings(DriveOutput::torque));
  const auto pd = trot(robot, trot_settings(DriveOutput::joint_pd));
  const auto pd_torques = trot(robot, trot_settings(DriveOutput::joint_pd));
  const JointPdGains& g = pd->settings().joint_gains;
  const LegKinematics leg = LegKinematics::of(robot);
  JointTorques tau{}, tau_pd{}, made{};
  DriveCommands cmd{};
  int stance = 0, swing = 0;
  for (int k = 0; k < 700; ++k) {
    const Measurement m = drifting(robot, k);
    torque->update(m, tau);
    pd->update(m, cmd);
    pd_torques->update(m, tau_pd);
    ASSERT_EQ(pd->status().mode, torque->status().mode) << "tick " << k;
    for (int i = 0; i < robot.leg_count(); ++i) {
      const auto j = static_cast<std::size_t>(i);
      const JointCommand& c = cmd[j];
      if (pd->status().mode.stance(i)) {  // no contacts measured: every foot lands on schedule
        ++stance;
        ASSERT_EQ(c.tau_ff, tau[j]) << "tick " << k << " leg " << i;
        ASSERT_EQ(c.kp, Vec3::Zero());
        ASSERT_EQ(c.kd, g.stance_kd);
      } else {
        ++swing;
        ASSERT_EQ(c.tau_ff, Vec3::Zero());
        ASSERT_EQ(c.kp, g.swing_kp);
        ASSERT_EQ(c.kd, g.swing_kd);
        const double reach = leg.foot(c.q_des).norm();
        ASSERT_LT(reach, robot.upper_length + robot.lower_length) << "tick " << k << " leg " << i;
        ASSERT_GT(c.q_des[2], 0.0);  // the knee bent the robot's way
      }
    }
    drive_torques(cmd, m.q, m.qdot, made, robot.leg_count());
    for (std::size_t j = 0; j < max_legs; ++j) ASSERT_EQ(tau_pd[j], made[j]) << "tick " << k;
  }
  EXPECT_GT(stance, 1000);
  EXPECT_GT(swing, 500);
}

// A lost state (a measurement that is not finite: what the estimator gives
// once lost) leaves the drives limp in both modes: no stiffness, no
// damping, no torque.
// Torques as drive commands: whatever the angles and rates, the drives make
// the torques exactly; legs past the robot's count get zero targets.
TEST(DriveOutput, TorqueCommandsDriveTheirTorquesExactly) {
  mcts::Rng rng(7);
  auto random_vec = [&rng] { return Vec3(6 * rng.uniform01() - 3, 6 * rng.uniform01() - 3, 6 * rng.uniform01() - 3); };
  JointTorques tau{}, back{};
  std::array<Vec3, max_legs> q{}, qd{};
  for (int k = 0; k < 4; ++k) {
    tau[static_cast<std::size_t>(k)] = random_vec();
    q[static_cast<std::size_t>(k)] = random_vec();
    qd[static_cast<std::size_t>(k)] = random_vec();
  }
  DriveCommands c;
  torque_commands(tau, q, qd, c, 4);
  drive_torques(c, q, qd, back, 4);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(back[k], tau[k]);
    EXPECT_TRUE(c[k].kp.isZero() && c[k].kd.isZero());
  }
  for (std::size_t k = 4; k < c.size(); ++k) EXPECT_TRUE(c[k].q_des.isZero() && c[k].qd_des.isZero());
}

TEST(DriveOutput, ALostStateLeavesTheDrivesLimp) {
  const RobotModel robot = quadruped();
  for (DriveOutput output : {DriveOutput::torque, DriveOutput::joint_pd}) {
    const auto c = trot(robot, trot_settings(output));
    DriveCommands cmd{};
    for (int k = 0; k < 100; ++k) c->update(drifting(robot, k), cmd);
    Measurement m = drifting(robot, 100);
    m.q[1].x() = std::nan("");
    JointCommand junk;
    junk.q_des = junk.qd_des = junk.kp = junk.kd = junk.tau_ff = Vec3::Ones();
    cmd.fill(junk);
    c->update(m, cmd);
    EXPECT_EQ(c->status().event.kind, FallbackEvent::measurement_not_finite);
    for (const JointCommand& j : cmd) {
      EXPECT_EQ(j.kp, Vec3::Zero()) << to_string(output);
      EXPECT_EQ(j.kd, Vec3::Zero()) << to_string(output);
      EXPECT_EQ(j.tau_ff, Vec3::Zero()) << to_string(output);
      EXPECT_EQ(j.q_des, Vec3::Zero()) << to_string(output);
      EXPECT_EQ(j.qd_des, Vec3::Zero()) << to_string(output);
    }
    JointTorques tau;
    tau.fill(Vec3::Ones());
    c->update(m, tau);
    for (const Vec3& t : tau) EXPECT_EQ(t, Vec3::Zero()) << to_string(output);
  }
}

}  // namespace
