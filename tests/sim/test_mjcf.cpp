// The MJCF import and the user's own model in MuJoCo (sim::load_robot,
// SimSettings::mjcf): the hand-written quadruped (examples/config/
// mujoco_quadruped.xml) reads as the robot its file describes, stands on the
// ground MuJoCo adds, walks; and a model this library cannot drive is
// refused naming what to change. Skipped in a build without MuJoCo, where a
// config naming an MJCF model is refused saying what to install.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <vector>
#include <unistd.h>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

#include "legged/model/leg_kinematics.hpp"
#include "sim/run.hpp"

namespace {

using legged::Vec3;

const std::string config = MCTS_GAIT_CONFIG_DIR "/mujoco_quadruped.ini";

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `text` with every `from` replaced by `to` (literally).
std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

// A variant of the hand-written model (its XML edited by `edit`) with the
// same INI, in a fresh directory; returns the INI's path.
std::string variant(const std::string& name, const std::function<std::string(std::string)>& edit) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("mcts_gait_mjcf_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "robot.xml") << edit(read(MCTS_GAIT_CONFIG_DIR "/mujoco_quadruped.xml"));
  std::string ini = read(config);
  ini = replace_all(ini, "mjcf = mujoco_quadruped.xml", "mjcf = robot.xml");
  std::ofstream(dir / "robot.ini") << ini;
  return (dir / "robot.ini").string();
}

// The error's text, or "" if it loaded.
std::string refusal(const std::string& ini) {
  try {
    (void)sim::load_robot(ini);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(Mjcf, TheHandWrittenModelReadsAsItsFileDescribesIt) {
  if (!sim::engine_available(sim::Engine::mujoco)) {
    EXPECT_NE(refusal(config).find("libmujoco-dev"), std::string::npos) << refusal(config);
    GTEST_SKIP() << "no MuJoCo in this build";
  }
  const sim::LoadedRobot r = sim::load_robot(config);
  EXPECT_EQ(r.mjcf, MCTS_GAIT_CONFIG_DIR "/mujoco_quadruped.xml");
  const legged::RobotModel& m = r.model;
  EXPECT_EQ(m.name, "handwritten quadruped");
  // 10 kg trunk, per leg 0.5 + 0.8 + 0.18 + 0.02 kg.
  EXPECT_NEAR(m.mass, 16.0, 1e-9);
  EXPECT_NEAR(m.link_masses.x(), 0.5, 1e-9);
  EXPECT_NEAR(m.link_masses.y(), 0.8, 1e-9);
  EXPECT_NEAR(m.link_masses.z(), 0.2, 1e-9);
  ASSERT_EQ(m.leg_count(), 4);
  EXPECT_EQ(m.legs[0].name, "front_left");
  EXPECT_EQ(m.legs[3].name, "rear_right");
  EXPECT_NEAR(m.upper_length, 0.2, 1e-9);
  EXPECT_NEAR(m.lower_length, 0.2, 1e-9);
  EXPECT_NEAR(m.foot_radius, 0.02, 1e-12);
  // Gear 10 times the control ranges.
  EXPECT_NEAR(m.max_joint_torque.x(), 25, 1e-9);
  EXPECT_NEAR(m.max_joint_torque.y(), 30, 1e-9);
  EXPECT_NEAR(m.max_joint_torque.z(), 35, 1e-9);
  // The hips in the foot's plane (the thigh 6 cm beside the ab/ad axis),
  // relative to the CoM, which the legs pull below the trunk's centre by
  // 6 kg x 10 cm... (the legs' own CoMs) over 16 kg.
  // The hips as the file places them (0.48 m apart front to back, 0.28 m
  // side to side, above the CoM), relative to the standing robot's CoM (the
  // next test checks where that is).
  EXPECT_NEAR(m.legs[0].hip.x() - m.legs[2].hip.x(), 0.48, 1e-9);
  EXPECT_NEAR(m.legs[0].hip.y() - m.legs[1].hip.y(), 0.28, 1e-9);
  EXPECT_GT(m.legs[0].hip.z(), 0.01);
  // The mirrored ab/ad axes and the knees about -y are the map's signs.
  EXPECT_EQ(m.joint_map.joints[0][0].sign, 1.0);
  EXPECT_EQ(m.joint_map.joints[1][0].sign, -1.0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(m.joint_map.joints[static_cast<std::size_t>(i)][2].sign, -1.0);
  EXPECT_EQ(m.legs[1].joint_names[0], "front_right_abduction");
}

// MuJoCo simulates the file: its masses (the simulation's total is the
// file's), the robot standing on the floor MuJoCo adds (the file has none),
// the controller's frame at the believed CoM.
TEST(Mjcf, TheUsersModelStandsOnTheFloorTheSimulatorAdds) {
  if (!sim::engine_available(sim::Engine::mujoco)) GTEST_SKIP() << "no MuJoCo in this build";
  const sim::LoadedRobot r = sim::load_robot(config);
  sim::SimSettings settings;
  settings.engine = sim::Engine::mujoco;
  settings.mjcf = r.mjcf;
  sim::Simulation s(r.model, settings, 1.0, -0.5, 0.3);
  EXPECT_NEAR(s.total_mass(), 16.0, 1e-9);
  const auto m = s.measure();
  EXPECT_NEAR(m.body.position.z(), r.model.nominal_height, 1e-9);
  EXPECT_NEAR(m.body.position.x(), 1.0, 1e-9);
  // The controller's body frame sits at the standing robot's centre of mass
  // (not the zero pose's: heavy legs folded under the trunk move it).
  EXPECT_LT((s.center_of_mass() - m.body.position).norm(), 1e-6) << s.center_of_mass().transpose();
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(m.body.feet(2, i), 0.0, 1e-6) << "leg " << i;
  // Unpowered, it sinks onto the floor and folds: a fall, not a plunge through it.
  for (int k = 0; k < 1500 && !s.fallen(); ++k) s.step();
  EXPECT_TRUE(s.fallen());
  EXPECT_GT(s.measure().body.position.z(), 0.02);
  // What only the generated model has is refused naming the field.
  settings.treadmills = sim::Treadmills{0.2, 0.2};
  EXPECT_THROW(sim::Simulation(r.model, settings), sim::SimError);
}

// The model's own IMU (a gyro and an accelerometer on the trunk site "imu",
// turned half a turn about z): found with its mount, it reads the trunk's
// angular velocity in its own axes, and in free fall no specific force
// (standing, g up). A model without the sensors has none.
TEST(Mjcf, TheModelsImuIsReadInItsOwnAxes) {
  if (!sim::engine_available(sim::Engine::mujoco)) GTEST_SKIP() << "no MuJoCo in this build";
  const sim::LoadedRobot r = sim::load_robot(config);
  sim::SimSettings settings;
  settings.engine = sim::Engine::mujoco;
  settings.mjcf = r.mjcf;
  sim::Simulation s(r.model, settings);
  const auto standing = s.measure().q;  // the standing posture's joint angles
  const auto imu = s.imu();
  ASSERT_TRUE(imu.has_value());
  EXPECT_EQ(imu->site, "imu");
  const Eigen::Matrix3d half_turn = Eigen::AngleAxisd(3.14159265358979323846, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_LT((imu->mount.rotation - half_turn).norm(), 1e-9);
  Vec3 gyro, accel;
  // Unpowered it folds and turns: the gyro is the trunk's rate in the IMU's axes.
  for (int k = 0; k < 200; ++k) s.step();
  ASSERT_TRUE(s.read_imu(gyro, accel));
  const Vec3 w = s.measure().body.angular_velocity;
  EXPECT_GT(w.norm(), 1e-3);
  EXPECT_LT((gyro - imu->mount.rotation.transpose() * w).norm(), 1e-9) << gyro.transpose() << " vs " << w.transpose();
  // Come to rest on the floor, however it lies: g up, in the IMU's axes.
  for (int k = 0; k < 3000; ++k) s.step();
  ASSERT_TRUE(s.read_imu(gyro, accel));
  const Vec3 up = imu->mount.rotation.transpose() * s.measure().body.rotation.transpose() * Vec3(0, 0, 9.81);
  EXPECT_LT((accel - up).norm(), 0.3) << accel.transpose() << " vs " << up.transpose();
  // Dropped from 3 m, level and at rest: free fall, no specific force.
  s.set_posture(Vec3(0, 0, 3), Eigen::Matrix3d::Identity(), standing);
  for (int k = 0; k < 20; ++k) s.step();
  ASSERT_TRUE(s.read_imu(gyro, accel));
  EXPECT_LT(accel.norm(), 0.05) << accel.transpose();
  // Without the sensors: no IMU, and the sensors derive it from the true state.
  const auto bare = sim::load_robot(variant(
      "no_imu", [](std::string x) { return replace_all(x, "<accelerometer name=\"imu_accel\" site=\"imu\"/>", ""); }));
  settings.mjcf = bare.mjcf;
  sim::Simulation without(bare.model, settings);
  EXPECT_FALSE(without.imu().has_value());
  EXPECT_FALSE(without.read_imu(gyro, accel));
}

// The legs' kinematics are the file's: the thigh joints sit 6 cm beside the
// ab/ad axes (Leg::abduction_offset), and with the legs abducted the feet
// MuJoCo reports are where the library's kinematics put them, turned about
// the true axis.
TEST(Mjcf, TheFeetAreWhereTheKinematicsPutThem) {
  if (!sim::engine_available(sim::Engine::mujoco)) GTEST_SKIP() << "no MuJoCo in this build";
  const sim::LoadedRobot r = sim::load_robot(config);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(std::abs(r.model.legs[static_cast<std::size_t>(i)].abduction_offset), 0.06, 1e-9) << i;
  EXPECT_GT(r.model.legs[0].abduction_offset, 0.0);  // left legs' planes outboard, +y
  EXPECT_LT(r.model.legs[1].abduction_offset, 0.0);
  sim::SimSettings settings;
  settings.engine = sim::Engine::mujoco;
  settings.mjcf = r.mjcf;
  sim::Simulation s(r.model, settings);
  auto q = s.measure().q;
  for (int i = 0; i < 4; ++i) q[static_cast<std::size_t>(i)].x() += (i % 2 ? -0.3 : 0.3);  // abducted 0.3 rad
  s.set_posture(Vec3(0, 0, 1.0), Eigen::Matrix3d::Identity(), q);
  const auto m = s.measure();
  for (int i = 0; i < 4; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Vec3 predicted = m.body.position + m.body.rotation * (r.model.legs[k].abad_axis() +
                                                                legged::LegKinematics::of(r.model, i).foot(m.q[k]));
    const Vec3 measured = m.body.feet.col(i) + Vec3(0, 0, r.model.foot_radius);
    EXPECT_LT((predicted - measured).norm(), 1e-6)
        << "leg " << i << ": " << predicted.transpose() << " vs " << measured.transpose();
  }
}

// It walks on its own model in MuJoCo (heavy capsule legs, damping,
// armature, friction loss, limits), on the trot and on MCTS gaits, at both
// ends of the speeds the issue asks for (0.5 and 1.5 m/s).
TEST(Mjcf, TheHandWrittenModelWalks) {
  if (!sim::engine_available(sim::Engine::mujoco)) GTEST_SKIP() << "no MuJoCo in this build";
  const sim::LoadedRobot r = sim::load_robot(config);
  for (const double vx : {0.5, 1.5})
    for (const char* gait : {"trot", "mcts"}) {
      sim::RunSettings run;
      run.gait.name = gait;
      run.gait.planner.budget.max_iterations = 50;
      run.gait.planner.search.rollouts_per_node = 1;
      run.command.vx = vx;
      run.duration = 3.0;
      run.sim.engine = sim::Engine::mujoco;
      run.sim.mjcf = r.mjcf;
      const auto result = sim::run(r.model, run);
      ASSERT_FALSE(result.fell) << gait << " at " << vx << " m/s: " << result.fall_reason;
      EXPECT_GT(result.distance, 0.55 * vx * run.duration) << gait << " at " << vx << " m/s";
    }
}

TEST(Mjcf, AModelTheLibraryCannotDriveIsRefusedNamingWhatToChange) {
  if (!sim::engine_available(sim::Engine::mujoco)) GTEST_SKIP() << "no MuJoCo in this build";
  struct Case {
    const char* name;
    std::function<std::string(std::string)> edit;
    std::vector<std::string> says;
  };
  auto replace = [](const std::string& from, const std::string& to) {
    return [from, to](std::string x) { return replace_all(std::move(x), from, to); };
  };
  const std::vector<Case> cases{
      {"servo",
       replace("<motor name=\"m_fl_knee\" joint=\"front_left_knee\" ctrlrange=\"-3.5 3.5\"/>",
               "<position name=\"m_fl_knee\" joint=\"front_left_knee\" kp=\"50\" ctrlrange=\"-3 3\"/>"),
       {"m_fl_knee", "front_left_knee", "position servo", "<motor"}},
      {"no_actuator",
       replace("<motor name=\"m_rr_hip\" joint=\"rear_right_hip\" ctrlrange=\"-3 3\"/>", ""),
       {"rear_right_hip", "has no actuator"}},
      {"no_limit",
       replace("<motor name=\"m_rl_abd\" joint=\"rear_left_abduction\" ctrlrange=\"-2.5 2.5\"/>",
               "<motor name=\"m_rl_abd\" joint=\"rear_left_abduction\" ctrllimited=\"false\"/>"),
       {"m_rl_abd", "no torque limit"}},
      {"no_float", replace("<freejoint name=\"floating_base\"/>", ""), {"freejoint"}},
      {"two_joints",
       replace("<joint name=\"front_left_knee\" class=\"knee\"/>",
               "<joint name=\"front_left_knee\" class=\"knee\"/><joint name=\"front_left_twist\" axis=\"0 0 1\" "
               "range=\"-10 10\"/>"),
       {"front_left_lower", "2 joints"}},
      {"slide",
       replace("<joint name=\"rear_left_knee\" class=\"knee\"/>",
               "<joint name=\"rear_left_knee\" type=\"slide\" axis=\"0 0 1\" range=\"-0.1 0\"/>"),
       {"rear_left_knee", "not a hinge"}},
      {"two_link_leg",
       [&](std::string x) {
         x = replace("<joint name=\"rear_right_knee\" class=\"knee\"/>", "")(x);
         return replace("<motor name=\"m_rr_knee\" joint=\"rear_right_knee\" ctrlrange=\"-3.5 3.5\"/>", "")(x);
       },
       {"rear_right_abduction", "a leg has 3"}},
      {"no_foot",
       replace("<geom name=\"front_right_toe\" type=\"sphere\" pos=\"0 0 -0.2\" size=\"0.02\" mass=\"0.02\"/>",
               "<geom name=\"front_right_toe\" type=\"box\" pos=\"0 0 -0.2\" size=\"0.02 0.02 0.02\" mass=\"0.02\"/>"),
       {"front_right_knee", "foot"}},
      {"bad_xml", replace("</worldbody>", ""), {"MuJoCo does not load it"}},
      // A moving body without mass (every leg's shank and toe): MuJoCo's own refusal, naming the body.
      {"massless",
       [](std::string x) {
         x = replace_all(std::move(x), "size=\"0.015\" mass=\"0.18\"", "size=\"0.015\" mass=\"0\"");
         return replace_all(std::move(x), "size=\"0.02\" mass=\"0.02\"", "size=\"0.02\" mass=\"0\"");
       },
       {"MuJoCo does not load it", "mass", "_lower"}},
  };
  for (const auto& c : cases) {
    const std::string ini = variant(c.name, c.edit);
    const std::string why = refusal(ini);
    std::filesystem::remove_all(std::filesystem::path(ini).parent_path());
    ASSERT_FALSE(why.empty()) << c.name << ": loaded";
    for (const auto& s : c.says) EXPECT_NE(why.find(s), std::string::npos) << c.name << ": " << why;
  }
  // The library itself does not read MJCF, and says so.
  try {
    (void)legged::RobotModel::from_file(config);
    ADD_FAILURE() << "RobotModel read an MJCF config";
  } catch (const legged::ConfigError& e) {
    EXPECT_EQ(e.key(), "mjcf");
  }
}

}  // namespace
