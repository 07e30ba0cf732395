// The ODE simulation: the robot it builds is the config's (mass, joint
// conventions shared with legged::LegKinematics), and its terrain features
// act as physics says (belts carry a standing robot, a frictionless patch
// lets a pushed robot slide, a push moves it).
#include <gtest/gtest.h>

#include <vector>

#include <sstream>

#include <fstream>

#include "legged/model/leg_kinematics.hpp"
#include "sim/run.hpp"
#include "sim/simulation.hpp"

namespace {

using legged::RobotModel;
using legged::Vec3;

RobotModel load(const char* name) { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR "/") + name); }

TEST(Simulation, TotalMassIsTheConfigs) {
  for (const char* name : {"quadruped.ini", "tripod.ini"}) {
    const auto robot = load(name);
    sim::Simulation s(robot, {});
    EXPECT_NEAR(s.total_mass(), robot.mass, 1e-9) << name;
  }
}

TEST(Simulation, JointAnglesAndFeetFollowTheKinematicsConventions) {
  const auto robot = load("quadruped.ini");
  sim::Simulation s(robot, {});
  const legged::LegKinematics kin = legged::LegKinematics::of(robot);
  std::array<Vec3, legged::max_legs> q{};
  q[0] = Vec3(0.1, 0.4, 0.9);
  q[1] = Vec3(-0.2, -0.3, 1.2);
  q[2] = Vec3(0.05, 0.7, 0.3);
  q[3] = Vec3(0.3, -0.1, 0.6);
  const Vec3 p(0.2, -0.1, 1.5);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix() *
                            Eigen::AngleAxisd(0.1, Vec3::UnitX()).toRotationMatrix();
  s.set_posture(p, r, q);
  const auto m = s.measure();
  for (int i = 0; i < 4; ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_LT((m.q[k] - q[k]).norm(), 1e-9) << "leg " << i;
    // The foot contact point: hip + R FK(q) - r z.
    const Vec3 expected = p + r * (robot.legs[k].hip + kin.foot(q[k])) - Vec3(0, 0, robot.foot_radius);
    EXPECT_LT((m.body.feet.col(i) - expected).norm(), 1e-9) << "leg " << i;
  }
  EXPECT_LT((m.body.position - p).norm(), 1e-12);
  EXPECT_LT((m.body.rotation - r).norm(), 1e-12);
}

TEST(Simulation, PositiveTorqueTurnsTheJointPositively) {
  // In free fall (no contact), a torque on one joint speeds that joint up in
  // its own direction; the sign convention is the one the torque law uses.
  const auto robot = load("quadruped.ini");
  for (int joint = 0; joint < 3; ++joint)
    for (double sign : {1.0, -1.0}) {
      sim::Simulation s(robot, {});
      std::array<Vec3, legged::max_legs> q{};
      q.fill(Vec3(0, 0.3, 0.6));
      s.set_posture(Vec3(0, 0, 3.0), Eigen::Matrix3d::Identity(), q);
      legged::JointTorques tau;
      tau.fill(Vec3::Zero());  // Eigen leaves a default-constructed vector uninitialised
      tau[2][joint] = 2.0 * sign;
      s.set_torques(tau);
      for (int k = 0; k < 20; ++k) s.step();
      EXPECT_GT(sign * s.measure().qdot[2][joint], 1.0) << "joint " << joint << " sign " << sign;
      EXPECT_FALSE(s.fallen());
    }
}

// The robot's own joints (its config's map): the encoders read a posture
// set in the library's angles in the robot's order, signs and zeros, and a
// positive drive torque turns the robot's joint its own positive way.
TEST(Simulation, EncodersAndDrivesAreTheRobotsOwnJoints) {
  const std::string extra =
      "\n[joints]\norder = RR_knee RR_hip RR_abad RL_knee RL_hip RL_abad FR_knee FR_hip FR_abad FL_knee FL_hip FL_abad\n"
      "[leg0]\njoint_sign = -1 -1 -1\njoint_offset = 0.2 0.3 -0.4\n[leg3]\njoint_sign = 1 -1 1\n";
  std::ifstream in(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  std::stringstream text;
  text << in.rdbuf();
  const auto robot = RobotModel::from_string(text.str() + extra);
  sim::Simulation s(robot, {});
  std::array<Vec3, legged::max_legs> q{};
  for (int i = 0; i < 4; ++i) q[static_cast<std::size_t>(i)] = Vec3(0.1 * (i + 1), 0.4 - 0.1 * i, 0.9 + 0.05 * i);
  s.set_posture(Vec3(0, 0, 1.5), Eigen::Matrix3d::Identity(), q);
  std::vector<double> enc(12), rate(12);
  s.read_encoders(enc, rate);
  // FL (leg 0) is the robot's joints 11 (ab/ad), 10 (hip), 9 (knee), all flipped and offset.
  EXPECT_NEAR(enc[11], -0.1 + 0.2, 1e-9);
  EXPECT_NEAR(enc[10], -0.4 + 0.3, 1e-9);
  EXPECT_NEAR(enc[9], -0.9 - 0.4, 1e-9);
  // RR (leg 3): joints 2, 1, 0; the hip flipped.
  EXPECT_NEAR(enc[2], 0.4, 1e-9);
  EXPECT_NEAR(enc[1], -0.1, 1e-9);
  EXPECT_NEAR(enc[0], 1.05, 1e-9);
  // The truth in the library's angles, through the map.
  const auto m = s.measure();
  for (int i = 0; i < 4; ++i) EXPECT_LT((m.q[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(i)]).norm(), 1e-9);
  // In free fall a positive drive torque on FL's knee (robot joint 9,
  // flipped) turns it positively as the robot counts: the library's knee
  // closes the other way.
  std::vector<double> tau(12, 0.0);
  tau[9] = 2.0;
  s.set_drive_torques(tau);
  for (int k = 0; k < 20; ++k) s.step();
  s.read_encoders(enc, rate);
  EXPECT_GT(rate[9], 1.0);
  EXPECT_LT(s.measure().qdot[0][2], -1.0);
  EXPECT_THROW(s.set_drive_torques(std::vector<double>(11, 0.0)), sim::SimError);
}

TEST(Simulation, StandingStartIsOnTheGround) {
  const auto robot = load("quadruped.ini");
  sim::Simulation s(robot, {}, 1.0, 2.0, 0.5);
  const auto m = s.measure();
  EXPECT_NEAR(m.body.position.z(), robot.nominal_height, 1e-12);
  EXPECT_NEAR(legged::yaw_of(m.body.rotation), 0.5, 1e-12);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(m.body.feet(2, i), 0.0, 1e-9);
}

TEST(Simulation, WithoutTorquesTheRobotCollapsesAndThatIsAFall) {
  const auto robot = load("quadruped.ini");
  sim::Simulation s(robot, {});
  for (int k = 0; k < 2000 && !s.fallen(); ++k) s.step();
  EXPECT_TRUE(s.fallen());
  EXPECT_NE(s.fall_reason().find("touched the ground"), std::string::npos) << s.fall_reason();
}

TEST(Simulation, BadSettingsNameTheField) {
  const auto robot = load("quadruped.ini");
  sim::SimSettings bad;
  bad.dt = 0;
  EXPECT_THROW(
      {
        try {
          sim::Simulation s(robot, bad);
        } catch (const sim::SimError& e) {
          EXPECT_NE(std::string(e.what()).find("dt"), std::string::npos);
          throw;
        }
      },
      sim::SimError);
  sim::SimSettings heavy;
  heavy.link_mass = 5;  // 4 legs x 10.1 kg > 19 kg
  EXPECT_THROW(sim::Simulation(robot, heavy), sim::SimError);
  sim::SimSettings patch;
  patch.slippery = sim::Patch{1, 0, 0, 1, 0};
  EXPECT_THROW(sim::Simulation(robot, patch), sim::SimError);
}

// A belt moves what stands on it: the stance feet of a standing robot
// (the stand gait's MPC forces) travel with their belt, each at its own
// speed, while the controller keeps the trunk still.
TEST(Simulation, TreadmillBeltsCarryTheFeetOnThem) {
  const auto robot = load("quadruped.ini");
  sim::SimSettings settings;
  settings.treadmills = sim::Treadmills{0.2, -0.1};
  sim::Simulation s(robot, settings);
  legged::ControllerSettings cs;
  cs.timing.mode = legged::Timing::instant;  // the belts' physics, not the controller's latency
  legged::Controller c(robot, cs, legged::fixed_gait_source(legged::FixedGait::named("stand", robot), cs));
  legged::JointTorques tau{};
  const auto start = s.measure();
  for (int k = 0; k < 400; ++k) {
    c.update(s.measure(), tau);
    s.set_torques(tau);
    s.step();
  }
  const auto end = s.measure();
  ASSERT_FALSE(s.fallen()) << s.fall_reason();
  for (int i = 0; i < 4; ++i) {
    const double belt = robot.legs[static_cast<std::size_t>(i)].hip.y() > 0 ? 0.2 : -0.1;
    EXPECT_NEAR((end.body.feet(0, i) - start.body.feet(0, i)) / 0.4, belt, 0.02) << "leg " << i;
  }
}

// A sideways push on a standing robot: with friction the feet hold; on a
// frictionless patch under all feet the robot slides much further.
TEST(Simulation, SlipperyPatchLetsAPushedRobotSlide) {
  const auto robot = load("quadruped.ini");
  auto drift = [&](bool slippery) {
    sim::RunSettings run;
    run.controller.timing.mode = legged::Timing::instant;  // the patch's physics, not the controller's latency
    run.gait.name = "stand";
    run.duration = 1.5;
    run.sim.pushes.push_back({0.5, 0.2, Vec3(0, 60, 0)});
    if (slippery) run.sim.slippery = sim::Patch{-1, 1, -1, 1, 0.0};
    run.stop_on_fall = false;
    const auto r = sim::run(robot, run);
    return r.distance;
  };
  const double held = drift(false), slid = drift(true);
  EXPECT_LT(held, 0.05);
  EXPECT_GT(slid, 2 * held + 0.03);
}

}  // namespace
