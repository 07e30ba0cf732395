// The simulation, in each engine this build has (ODE, MuJoCo): the robot it
// builds is the config's (mass, joint conventions shared with
// legged::LegKinematics), and its terrain features act as physics says
// (belts carry a standing robot, a frictionless patch lets a pushed robot
// slide, a push moves it). What depends on the engine's own contact model
// (ODE's spring-damper) is tested on that engine.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <vector>

#include "legged/model/leg_kinematics.hpp"
#include "sim/run.hpp"
#include "sim/simulation.hpp"

namespace {

using legged::RobotModel;
using legged::Vec3;

RobotModel load(const char* name) { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR "/") + name); }

// The tests of what every engine must do, run on each engine this build has.
class Engine : public ::testing::TestWithParam<sim::Engine> {
 protected:
  [[nodiscard]] sim::SimSettings base() const {
    sim::SimSettings s;
    s.engine = GetParam();
    return s;
  }
};
using EngineModelError = Engine;

std::vector<sim::Engine> engines() {
  std::vector<sim::Engine> e{sim::Engine::ode};
  if (sim::engine_available(sim::Engine::mujoco)) e.push_back(sim::Engine::mujoco);
  return e;
}
std::string engine_name(const ::testing::TestParamInfo<sim::Engine>& info) { return sim::to_string(info.param); }

TEST_P(Engine, TotalMassIsTheConfigs) {
  for (const char* name : {"quadruped.ini", "tripod.ini"}) {
    const auto robot = load(name);
    sim::Simulation s(robot, base());
    EXPECT_NEAR(s.total_mass(), robot.mass, 1e-9) << name;
  }
}

TEST_P(Engine, JointAnglesAndFeetFollowTheKinematicsConventions) {
  // And the quadruped with its ab/ad axes 3 cm inboard of its hips
  // (Leg::abduction_offset, as quadruped.urdf's): the generated model turns
  // each leg about its true axis, as the kinematics do.
  std::ifstream file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  std::string offset_ini((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  for (int i = 0; i < 4; ++i)
    offset_ini += "\n[leg" + std::to_string(i) + "]\nabduction_offset = " + (i % 2 ? "-0.03" : "0.03") + "\n";
  for (int variant = 0; variant < 2; ++variant) {
    SCOPED_TRACE(variant ? "ab/ad offset 0.03 m" : "quadruped.ini");
    const auto robot = variant ? RobotModel::from_string(offset_ini) : load("quadruped.ini");
    if (variant) {
      ASSERT_EQ(robot.legs[1].abduction_offset, -0.03);
    }
    sim::Simulation s(robot, base());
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
      // The foot contact point: the ab/ad axis + R FK(q) - r z.
      const legged::LegKinematics kin = legged::LegKinematics::of(robot, i);
      const Vec3 expected = p + r * (robot.legs[k].abad_axis() + kin.foot(q[k])) - Vec3(0, 0, robot.foot_radius);
      EXPECT_LT((m.body.feet.col(i) - expected).norm(), 1e-9) << "leg " << i;
    }
    EXPECT_LT((m.body.position - p).norm(), 1e-12);
    EXPECT_LT((m.body.rotation - r).norm(), 1e-12);
  }
}

TEST_P(Engine, PositiveTorqueTurnsTheJointPositively) {
  // In free fall (no contact), a torque on one joint speeds that joint up in
  // its own direction; the sign convention is the one the torque law uses.
  const auto robot = load("quadruped.ini");
  for (int joint = 0; joint < 3; ++joint)
    for (double sign : {1.0, -1.0}) {
      sim::Simulation s(robot, base());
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
TEST_P(Engine, EncodersAndDrivesAreTheRobotsOwnJoints) {
  const std::string extra =
      "\n[joints]\norder = RR_knee RR_hip RR_abad RL_knee RL_hip RL_abad FR_knee FR_hip FR_abad FL_knee FL_hip "
      "FL_abad\n"
      "[leg0]\njoint_sign = -1 -1 -1\njoint_offset = 0.2 0.3 -0.4\n[leg3]\njoint_sign = 1 -1 1\n";
  std::ifstream in(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  std::stringstream text;
  text << in.rdbuf();
  const auto robot = RobotModel::from_string(text.str() + extra);
  sim::Simulation s(robot, base());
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
  for (int i = 0; i < 4; ++i)
    EXPECT_LT((m.q[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(i)]).norm(), 1e-9);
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

TEST_P(Engine, StandingStartIsOnTheGround) {
  const auto robot = load("quadruped.ini");
  sim::Simulation s(robot, base(), 1.0, 2.0, 0.5);
  const auto m = s.measure();
  EXPECT_NEAR(m.body.position.z(), robot.nominal_height, 1e-12);
  EXPECT_NEAR(legged::yaw_of(m.body.rotation), 0.5, 1e-12);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(m.body.feet(2, i), 0.0, 1e-9);
}

TEST_P(Engine, WithoutTorquesTheRobotCollapsesAndThatIsAFall) {
  const auto robot = load("quadruped.ini");
  sim::Simulation s(robot, base());
  for (int k = 0; k < 2000 && !s.fallen(); ++k) s.step();
  EXPECT_TRUE(s.fallen());
  EXPECT_NE(s.fall_reason().find("touched the ground"), std::string::npos) << s.fall_reason();
}

// The measured velocity is the believed frame's rate of change (the
// controller's frame, not the engine's body): a trunk thrown spinning, its
// true CoM off the frame's origin, in free fall.
TEST_P(EngineModelError, TheMeasuredVelocityIsTheFramesRateOfChange) {
  const auto robot = load("quadruped.ini");
  sim::SimSettings settings = base();
  settings.model_error.com_offset = Vec3(0.05, -0.03, 0.02);
  sim::Simulation s(robot, settings);
  std::array<Vec3, legged::max_legs> q{};
  q.fill(Vec3(0.1, 0.5, 0.8));
  s.set_posture(Vec3(0, 0, 3.0), Eigen::Matrix3d::Identity(), q);
  legged::JointTorques tau = legged::Measurement::zero_vectors();
  tau[0] = Vec3(3, 3, 3);  // the legs' reaction sets the trunk turning
  s.set_torques(tau);
  for (int k = 0; k < 50; ++k) s.step();
  s.set_torques(legged::Measurement::zero_vectors());
  const double dt = sim::SimSettings{}.dt;
  for (int k = 0; k < 5; ++k) {
    const auto a = s.measure();
    s.step();
    const auto b = s.measure();
    ASSERT_GT(a.body.angular_velocity.norm(), 0.3);
    // Central estimates of the rates over one step (semi-implicit Euler: the new velocity moves the frame).
    const Vec3 v = (b.body.position - a.body.position) / dt;
    EXPECT_LT((v - b.body.velocity).norm(), 1e-3 * std::max(1.0, v.norm())) << "step " << k;
    const Eigen::Matrix3d turn = a.body.rotation.transpose() * b.body.rotation;
    const Eigen::AngleAxisd aa(turn);
    const Vec3 w = aa.axis() * aa.angle() / dt;  // body frame
    EXPECT_LT((w - b.body.angular_velocity).norm(), 1e-2 * w.norm()) << "step " << k;
  }
}

// An engine this build lacks, or a model error it cannot simulate, is a
// SimError that names the field.
TEST(Simulation, AnEngineRefusesWhatItCannotSimulate) {
  const auto robot = load("quadruped.ini");
  sim::SimSettings settings;
  settings.engine = sim::Engine::mujoco;
  if (!sim::engine_available(sim::Engine::mujoco)) {
    try {
      sim::Simulation s(robot, settings);
      ADD_FAILURE() << "a build without MuJoCo made a MuJoCo simulation";
    } catch (const sim::SimError& e) {
      EXPECT_NE(std::string(e.what()).find("libmujoco-dev"), std::string::npos) << e.what();
    }
    return;
  }
  settings.model_error.motor_max_speed = 10;
  try {
    sim::Simulation s(robot, settings);
    ADD_FAILURE() << "the motors' torque-speed limit was accepted on MuJoCo";
  } catch (const sim::SimError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("model_error.motor_max_speed:", 0), 0u) << e.what();
  }
  EXPECT_EQ(sim::engine_named("mujoco"), sim::Engine::mujoco);
  EXPECT_THROW(sim::engine_named("bullet"), sim::SimError);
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

// The model error (sim::ModelErrorSettings): the simulated robot differs from the
// config the controller is given, as physics says.

TEST_P(EngineModelError, TotalMassIsTheScaledConfigs) {
  const auto robot = load("quadruped.ini");
  for (double scale : {0.8, 1.2})
    for (double links : {1.0, 3.0}) {
      sim::SimSettings settings = base();
      settings.model_error.mass_scale = scale;
      settings.model_error.link_mass_scale = links;
      sim::Simulation s(robot, settings);
      EXPECT_NEAR(s.total_mass(), scale * robot.mass, 1e-9) << scale << " " << links;
    }
}

// With the true CoM elsewhere the controller is still told where the
// config's trunk frame is: the same pose, the same feet, the same joint
// angles as without; and in free fall (no torques, no contact) every point
// falls at g, the reported origin as the trunk body's own CoM.
TEST_P(EngineModelError, ComOffsetReportsTheBelievedFrame) {
  const auto robot = load("quadruped.ini");
  sim::SimSettings offset = base();
  offset.model_error.com_offset = Vec3(0.05, -0.03, 0.02);
  sim::Simulation a(robot, base(), 1.0, 2.0, 0.5), b(robot, offset, 1.0, 2.0, 0.5);
  auto same = [](const legged::Measurement& x, const legged::Measurement& y, double tol, const char* what) {
    EXPECT_LT((x.body.position - y.body.position).norm(), tol) << what;
    EXPECT_LT((x.body.velocity - y.body.velocity).norm(), tol) << what;
    EXPECT_LT((x.body.rotation - y.body.rotation).norm(), tol) << what;
    EXPECT_LT((x.body.feet - y.body.feet).norm(), tol) << what;
    for (std::size_t k = 0; k < 4; ++k) EXPECT_LT((x.q[k] - y.q[k]).norm(), tol) << what << " leg " << k;
  };
  same(a.measure(), b.measure(), 1e-12, "standing start");
  EXPECT_NEAR(b.measure().body.position.z(), robot.nominal_height, 1e-12);

  std::array<Vec3, legged::max_legs> q{};
  q.fill(Vec3(0.1, 0.5, 0.8));
  const Vec3 p(0.3, -0.2, 3.0);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.4, Vec3::UnitZ()).toRotationMatrix() *
                            Eigen::AngleAxisd(0.2, Vec3::UnitY()).toRotationMatrix();
  a.set_posture(p, r, q);
  b.set_posture(p, r, q);
  same(a.measure(), b.measure(), 1e-12, "posture");
  EXPECT_LT((b.measure().body.position - p).norm(), 1e-12);
  for (int k = 0; k < 300; ++k) {
    a.step();
    b.step();
  }
  same(a.measure(), b.measure(), 1e-9, "free fall");
  EXPECT_NEAR(b.measure().body.velocity.z(), -robot.gravity * 0.3, 1e-9);
  EXPECT_LT(b.measure().body.angular_velocity.norm(), 1e-9);
}

// Joint friction above the gravity torques makes the unpowered robot a
// table (exact static friction: no joint creeps). Standing on the soft
// contact (k per foot), it sinks by its weight over 4 k, the scaled mass's
// weight; a true CoM c ahead of the believed one moves m_trunk g c / L of
// the load onto the front feet (L the hips' spacing), which sink deeper: the
// trunk pitches nose down by m_trunk g c / (L^2 k) more than without.
TEST(ModelErrorSettings, ALockedRobotSinksAndTiltsAsItsTrueMassSays) {
  const auto robot = load("quadruped.ini");
  struct Stand {
    double sink, pitch, joint_rate;
  };
  auto stand = [&](double mass_scale, double com_x) {
    sim::SimSettings settings;
    settings.model_error.joint_friction = 30;
    settings.model_error.mass_scale = mass_scale;
    settings.model_error.com_offset = Vec3(com_x, 0, 0);
    sim::Simulation s(robot, settings);
    for (int k = 0; k < 500; ++k) s.step();
    EXPECT_FALSE(s.fallen()) << s.fall_reason();
    const auto m = s.measure();
    double rate = 0;
    for (std::size_t k = 0; k < 4; ++k) rate = std::max(rate, m.qdot[k].cwiseAbs().maxCoeff());
    return Stand{robot.nominal_height - m.body.position.z(), sim::roll_pitch_yaw(m.body.rotation).y(), rate};
  };
  const double k = sim::SimSettings{}.contact_stiffness;
  const double trunk_mass = robot.mass - 4 * (2 * sim::SimSettings{}.link_mass + sim::SimSettings{}.hip_mass);
  const Stand plain = stand(1.0, 0.0), heavy = stand(1.2, 0.0), forward = stand(1.0, 0.1);
  EXPECT_LT(plain.joint_rate, 1e-6);
  EXPECT_NEAR(plain.sink, robot.weight() / (4 * k), 0.05 * robot.weight() / (4 * k));
  EXPECT_NEAR(heavy.sink, 1.2 * robot.weight() / (4 * k), 0.05 * robot.weight() / (4 * k));
  const double hips = 0.6;  // front to rear
  const double tilt = trunk_mass * robot.gravity * 0.1 / (hips * hips * k);
  EXPECT_NEAR(forward.pitch - plain.pitch, tilt, 0.15 * tilt);
}

// Free fall (no gravity torques at the joints): a torque below the joint
// friction leaves the joint still, one above it turns the joint.
// ODE's friction is exact (the joint stays still); MuJoCo's friction loss is
// a soft constraint, under which a joint creeps: there it turns at under a
// tenth of the rate it has without friction.
TEST_P(EngineModelError, JointFrictionHoldsATorqueBelowIt) {
  const auto robot = load("quadruped.ini");
  double free_rate = 0;
  for (double torque : {0.0, 1.5, 2.5}) {
    const double friction = torque == 0 ? 0.0 : 2.0;
    if (torque == 0) torque = 1.5;
    sim::SimSettings settings = base();
    settings.model_error.joint_friction = friction;
    sim::Simulation s(robot, settings);
    std::array<Vec3, legged::max_legs> q{};
    q.fill(Vec3(0, 0.3, 0.6));
    s.set_posture(Vec3(0, 0, 3.0), Eigen::Matrix3d::Identity(), q);
    legged::JointTorques tau = legged::Measurement::zero_vectors();  // (JointTorques{} leaves Eigen vectors unset)
    tau[1] = Vec3(torque, torque, torque);
    s.set_torques(tau);
    for (int k = 0; k < 100; ++k) s.step();
    const auto m = s.measure();
    if (friction == 0) {
      free_rate = m.qdot[1].minCoeff();
      EXPECT_GT(free_rate, 5.0);
    } else if (torque < 2.0 && GetParam() == sim::Engine::ode) {
      EXPECT_LT((m.q[1] - q[1]).norm(), 1e-6);
      EXPECT_LT(m.qdot[1].norm(), 1e-6);
    } else if (torque < 2.0) {
      EXPECT_LT(m.qdot[1].norm(), 0.1 * free_rate);
    } else {
      EXPECT_GT(m.qdot[1].minCoeff(), 0.5);
    }
  }
}

// A knee spun up in free fall, then left alone: with viscous damping its
// rate dies away (time constant ~ its inertia / d, 0.05 s here); without,
// it keeps turning.
TEST_P(EngineModelError, JointDampingSlowsASpinningJoint) {
  const auto robot = load("quadruped.ini");
  auto spin = [&](double damping) {
    sim::SimSettings settings = base();
    settings.model_error.joint_damping = damping;
    sim::Simulation s(robot, settings);
    std::array<Vec3, legged::max_legs> q{};
    q.fill(Vec3(0, 0.3, 0.6));
    s.set_posture(Vec3(0, 0, 3.0), Eigen::Matrix3d::Identity(), q);
    legged::JointTorques tau = legged::Measurement::zero_vectors();
    tau[0][2] = 1.0;
    s.set_torques(tau);
    for (int k = 0; k < 30; ++k) s.step();
    const double spun = s.measure().qdot[0][2];
    s.set_torques(legged::Measurement::zero_vectors());
    for (int k = 0; k < 300; ++k) s.step();
    return s.measure().qdot[0][2] / spun;
  };
  EXPECT_GT(spin(0.0), 0.5);
  const double left = spin(0.05);
  EXPECT_GT(left, 0.0);
  EXPECT_LT(left, 0.05);
}

// The motors' torque-speed line: a knee driven at full torque in free fall
// speeds up to the no-load speed and no further (the torque there is 0);
// without the limit it passes it. Against a joint friction f (a constant
// load while it turns) it settles where the line gives f: max_speed (1 - f /
// tau_max), half the no-load speed for f = tau_max / 2.
TEST(ModelErrorSettings, MotorsFollowTheirTorqueSpeedLine) {
  const auto robot = load("quadruped.ini");
  const double tau_max = robot.max_joint_torque[2];
  auto drive = [&](double max_speed, double friction) {
    sim::SimSettings settings;
    settings.model_error.motor_max_speed = max_speed;
    settings.model_error.joint_friction = friction;
    sim::Simulation s(robot, settings);
    std::array<Vec3, legged::max_legs> q{};
    q.fill(Vec3(0, 0.3, 0.6));
    s.set_posture(Vec3(0, 0, 5.0), Eigen::Matrix3d::Identity(), q);
    legged::JointTorques tau = legged::Measurement::zero_vectors();
    tau[0][2] = tau_max;
    s.set_torques(tau);
    std::vector<double> rates;
    for (int k = 0; k < 400; ++k) {
      s.step();
      rates.push_back(s.measure().qdot[0][2]);
    }
    return rates;
  };
  const auto free = drive(0.0, 0.0), limited = drive(10.0, 0.0), loaded = drive(10.0, tau_max / 2);
  EXPECT_GT(*std::max_element(free.begin(), free.end()), 20.0);
  EXPECT_LT(*std::max_element(limited.begin(), limited.end()), 10.05);
  EXPECT_GT(limited.back(), 9.9);
  // Near the no-load speed the torque is ~0: the rate no longer grows.
  EXPECT_LT(std::abs(limited.back() - limited[limited.size() - 11]), 0.01);
  for (std::size_t k = loaded.size() - 100; k < loaded.size(); ++k) EXPECT_NEAR(loaded[k], 5.0, 0.01) << k;
}

// A torque on a hip ab/ad joint in free fall rolls the trunk the other way;
// a trunk of twice the roll inertia rolls about half as fast.
TEST_P(EngineModelError, InertiaScaleSlowsTheTrunksReaction) {
  const auto robot = load("quadruped.ini");
  auto roll_rate = [&](const Vec3& scale) {
    sim::SimSettings settings = base();
    settings.model_error.inertia_scale = scale;
    sim::Simulation s(robot, settings);
    std::array<Vec3, legged::max_legs> q{};
    q.fill(Vec3(0, 0.3, 0.6));
    s.set_posture(Vec3(0, 0, 3.0), Eigen::Matrix3d::Identity(), q);
    legged::JointTorques tau = legged::Measurement::zero_vectors();
    tau[0][0] = 2.0;
    s.set_torques(tau);
    for (int k = 0; k < 20; ++k) s.step();
    return s.measure().body.angular_velocity.x();
  };
  const double plain = roll_rate(Vec3::Ones()), heavy = roll_rate(Vec3(2, 1, 1));
  EXPECT_LT(plain, 0.0);
  EXPECT_GT(plain / heavy, 1.5);
  EXPECT_LT(plain / heavy, 2.05);
}

TEST(ModelErrorSettings, BadValuesNameTheField) {
  const auto robot = load("quadruped.ini");
  const std::vector<std::pair<std::string, std::function<void(sim::SimSettings&)>>> bad{
      {"model_error.mass_scale", [](sim::SimSettings& s) { s.model_error.mass_scale = 2.5; }},
      {"model_error.mass_scale", [](sim::SimSettings& s) { s.model_error.mass_scale = std::nan(""); }},
      {"model_error.mass_scale",
       [](sim::SimSettings& s) {  // legs 4 x 2.1 kg of 9.5 kg
         s.model_error.mass_scale = 0.5;
         s.link_mass = 1.0;
       }},
      {"model_error.inertia_scale", [](sim::SimSettings& s) { s.model_error.inertia_scale = Vec3(1, 0.1, 1); }},
      {"model_error.com_offset",
       [](sim::SimSettings& s) { s.model_error.com_offset = Vec3(0.31, 0, 0); }},  // outside the box
      {"model_error.com_offset", [](sim::SimSettings& s) { s.model_error.com_offset = Vec3(0, std::nan(""), 0); }},
      {"model_error.link_mass_scale", [](sim::SimSettings& s) { s.model_error.link_mass_scale = 0; }},
      {"model_error.link_mass_scale",
       [](sim::SimSettings& s) { s.model_error.link_mass_scale = 10; }},  // legs 16 of 19 kg
      {"model_error.joint_damping", [](sim::SimSettings& s) { s.model_error.joint_damping = -0.1; }},
      {"model_error.joint_damping",
       [](sim::SimSettings& s) { s.model_error.joint_damping = 2; }},  // unstable explicitly
      {"model_error.joint_friction", [](sim::SimSettings& s) { s.model_error.joint_friction = 41; }},
      {"model_error.motor_max_speed", [](sim::SimSettings& s) { s.model_error.motor_max_speed = 0.5; }},
      {"model_error.motor_max_speed", [](sim::SimSettings& s) { s.model_error.motor_max_speed = -1; }},
  };
  for (const auto& [field, make] : bad) {
    sim::SimSettings settings;
    make(settings);
    try {
      settings.validate(robot);
      ADD_FAILURE() << field << ": accepted";
    } catch (const sim::SimError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  }
  sim::ModelErrorSettings e;
  EXPECT_TRUE(e.none());
  EXPECT_EQ(e.describe(), "");
  e.mass_scale = 1.2;
  e.com_offset = Vec3(0.03, 0.02, 0);
  EXPECT_FALSE(e.none());
  EXPECT_EQ(e.describe(), "mass x1.2, CoM offset (0.03, 0.02, 0) m");
}

// A belt moves what stands on it: the stance feet of a standing robot
// (the stand gait's MPC forces) travel with their belt, each at its own
// speed, while the controller keeps the trunk still.
TEST_P(Engine, TreadmillBeltsCarryTheFeetOnThem) {
  const auto robot = load("quadruped.ini");
  sim::SimSettings settings = base();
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
// frictionless patch under all feet the robot slides much further (its legs
// splay, and it falls). In MuJoCo the fallen robot's flailing legs on the
// frictionless ground make its state diverge within half a second (MuJoCo
// resets it, which the simulation reports as a fall): there the slide is
// measured up to the fall.
TEST_P(Engine, SlipperyPatchLetsAPushedRobotSlide) {
  const auto robot = load("quadruped.ini");
  auto drift = [&](bool slippery) {
    sim::RunSettings run;
    run.sim.engine = GetParam();
    run.controller.timing.mode = legged::Timing::instant;  // the patch's physics, not the controller's latency
    run.gait.name = "stand";
    run.duration = 1.5;
    run.sim.pushes.push_back({0.5, 0.2, Vec3(0, 60, 0)});
    if (slippery) run.sim.slippery = sim::Patch{-1, 1, -1, 1, 0.0};
    run.stop_on_fall = GetParam() == sim::Engine::mujoco;
    const auto r = sim::run(robot, run);
    return r.distance;
  };
  const double held = drift(false), slid = drift(true);
  EXPECT_LT(held, 0.05);
  EXPECT_GT(slid, GetParam() == sim::Engine::mujoco ? held + 0.05 : 2 * held + 0.03);
}

INSTANTIATE_TEST_SUITE_P(Simulation, Engine, ::testing::ValuesIn(engines()), engine_name);
INSTANTIATE_TEST_SUITE_P(ModelErrorSettings, EngineModelError, ::testing::ValuesIn(engines()), engine_name);

}  // namespace
