// URDF import: the paper's quadruped from its URDF is quadruped.ini's model;
// masses, centres and inertias compose as rigid bodies do; the supported
// shapes are read in any joint frame; everything else is refused naming the
// joint, link or key.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>
#include <array>

#include "legged/model/leg_kinematics.hpp"
#include "legged/model/robot_model.hpp"
#include "text_file.hpp"

namespace {

using legged::ConfigError;
using legged::RobotModel;

using test_files::read;

// A URDF written from parts: a body and legs of three revolute joints.
struct LegSpec {
  std::string name;
  std::string hip = "0.2 0.1 0";         // ab/ad joint origin in the body
  std::string thigh_origin = "0 0 0";    // hip flexion joint in the ab/ad link
  std::string knee_origin = "0 0 -0.2";  // in the thigh
  std::string foot_origin = "0 0 -0.2";  // fixed foot link in the shank
  std::string axes[3] = {"1 0 0", "0 1 0", "0 1 0"};
  std::string knee_rpy = "0 0 0";
  std::string types[3] = {"revolute", "revolute", "revolute"};
  double thigh_mass = 1.0;  // a point mass 0.1 m below the hip flexion joint
  bool foot = true;
  bool effort = true;
  bool fourth_joint = false;
  int joints = 3;
  std::string knee_range = "";  // "lower upper" (rad) for the knee's limit; empty: -1 1
};

std::string urdf(const std::vector<LegSpec>& legs,
                 const std::string& body_inertial =
                     "<inertial><mass value=\"10\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" "
                     "iyy=\"2\" iyz=\"0\" izz=\"3\"/></inertial>") {
  std::ostringstream u;
  u << "<?xml version=\"1.0\"?>\n<robot name=\"parts\">\n<link name=\"body\">" << body_inertial
    << "<collision><geometry><box size=\"0.5 0.25 0.1\"/></geometry></collision></link>\n";
  for (const auto& l : legs) {
    const std::string n = l.name;
    // Without an effort limit the joints are continuous (URDF requires limits of a revolute joint).
    const std::string limit = l.effort ? "<limit effort=\"30\" lower=\"-1\" upper=\"1\" velocity=\"10\"/>" : "";
    const std::string links[4] = {n + "_hip", n + "_thigh", n + "_shank", n + "_extra"};
    const std::string joints[3] = {n + "_hip_joint", n + "_thigh_joint", n + "_knee_joint"};
    const std::string origins[3] = {"<origin xyz=\"" + l.hip + "\"/>", "<origin xyz=\"" + l.thigh_origin + "\"/>",
                                    "<origin xyz=\"" + l.knee_origin + "\" rpy=\"" + l.knee_rpy + "\"/>"};
    const std::string parents[3] = {"body", links[0], links[1]};
    for (int i = 0; i < l.joints; ++i) {
      u << "<joint name=\"" << joints[i] << "\" type=\"" << (l.effort ? l.types[i] : std::string("continuous")) << "\">"
        << origins[i] << "<parent link=\"" << parents[i] << "\"/><child link=\"" << links[i] << "\"/><axis xyz=\""
        << l.axes[i] << "\"/>";
      if (i == 2 && l.effort && !l.knee_range.empty()) {
        std::istringstream range(l.knee_range);
        std::string lo, hi;
        range >> lo >> hi;
        u << "<limit effort=\"30\" lower=\"" << lo << "\" upper=\"" << hi << "\" velocity=\"10\"/>";
      } else {
        u << limit;
      }
      u << "</joint>\n";
      u << "<link name=\"" << links[i] << "\">";
      if (i == 1 && l.thigh_mass > 0)
        u << "<inertial><origin xyz=\"0 0 -0.1\"/><mass value=\"" << l.thigh_mass
          << "\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial>";
      u << "</link>\n";
    }
    const std::string last = links[l.joints - 1];
    if (l.fourth_joint)
      u << "<joint name=\"" << n << "_ankle\" type=\"revolute\"><parent link=\"" << last << "\"/><child link=\""
        << links[3] << "\"/><axis xyz=\"0 1 0\"/>" << limit << "</joint><link name=\"" << links[3] << "\"/>\n";
    if (l.foot)
      u << "<joint name=\"" << n << "_foot_fixed\" type=\"fixed\"><origin xyz=\"" << l.foot_origin
        << "\"/><parent link=\"" << last << "\"/><child link=\"" << n << "_foot\"/></joint><link name=\"" << n
        << "_foot\"><collision><geometry><sphere radius=\"0.015\"/></geometry></collision></link>\n";
  }
  u << "</robot>\n";
  return u.str();
}

const char* ini = "[body]\nnominal_height = 0.3\n[legs]\nfriction = 0.8\nmax_normal_force = 300\n";

std::vector<LegSpec> two_legs() {
  LegSpec left{.name = "L"}, right{.name = "R"};
  right.hip = "0.2 -0.1 0";
  return {left, right};
}

// The ConfigError `f` throws, with its message in the failure output.
template <class F>
ConfigError refusal(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no ConfigError";
  return ConfigError("", "", "");
}

#ifdef MCTS_GAIT_HAS_URDF

TEST(UrdfImport, ThePapersQuadrupedFromItsUrdfIsQuadrupedIni) {
  const auto ref = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  const auto m = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped_urdf.ini");
  EXPECT_EQ(m.name, "quadruped");  // the URDF's robot name
  EXPECT_NEAR(m.mass, ref.mass, 1e-9);
  EXPECT_LT((m.inertia - ref.inertia).cwiseAbs().maxCoeff(), 1e-9) << m.inertia;
  EXPECT_LT((m.body_size - ref.body_size).norm(), 1e-12);
  EXPECT_EQ(m.nominal_height, ref.nominal_height);
  EXPECT_NEAR(m.upper_length, ref.upper_length, 1e-12);
  EXPECT_NEAR(m.lower_length, ref.lower_length, 1e-12);
  EXPECT_NEAR(m.foot_radius, ref.foot_radius, 1e-12);
  EXPECT_EQ(m.friction, ref.friction);
  EXPECT_EQ(m.max_normal_force, ref.max_normal_force);
  EXPECT_LT((m.max_joint_torque - ref.max_joint_torque).norm(), 1e-12);
  ASSERT_EQ(m.leg_count(), ref.leg_count());
  for (int i = 0; i < m.leg_count(); ++i) {
    const auto& a = m.legs[static_cast<std::size_t>(i)];
    const auto& b = ref.legs[static_cast<std::size_t>(i)];
    EXPECT_EQ(a.name, b.name);
    EXPECT_LT((a.hip - b.hip).norm(), 1e-9) << a.name << ": " << a.hip.transpose();
    // The one difference: the URDF's ab/ad axes sit 0.025 m inboard of the
    // thigh joints (quadruped.ini's run through its hips), outboard +y on
    // the left.
    EXPECT_NEAR(a.abduction_offset, a.hip.y() > 0 ? 0.025 : -0.025, 1e-12) << a.name;
    EXPECT_EQ(b.abduction_offset, 0.0);
  }
  // The same through from_urdf and from_urdf_xml (an INI without `urdf`).
  const std::string rest = "[body]\nnominal_height = 0.32\n[legs]\nfriction = 0.7\nmax_normal_force = 250\n";
  const auto x = RobotModel::from_urdf_xml(read(MCTS_GAIT_CONFIG_DIR "/quadruped.urdf"), rest);
  EXPECT_NEAR(x.mass, ref.mass, 1e-9);
  EXPECT_LT((x.legs[3].hip - ref.legs[3].hip).norm(), 1e-9);
}

TEST(UrdfImport, MassesCentresAndInertiasComposeAsRigidBodies) {
  // Body 10 kg at the origin, diag(1, 2, 3); two thighs of 1 kg, points
  // 0.1 m below hips at (0.2, +-0.1, 0): total 12 kg, CoM (1/30, 0, -1/60).
  const auto m = RobotModel::from_urdf_xml(urdf(two_legs()), ini);
  EXPECT_NEAR(m.mass, 12.0, 1e-12);
  const Eigen::Vector3d com(0.4 / 12, 0, -0.2 / 12);
  EXPECT_LT((m.legs[0].hip - (Eigen::Vector3d(0.2, 0.1, 0) - com)).norm(), 1e-12) << m.legs[0].hip.transpose();
  EXPECT_LT((m.legs[1].hip - (Eigen::Vector3d(0.2, -0.1, 0) - com)).norm(), 1e-12);
  // Parallel axes: the body at -com, the thighs at (0.2, +-0.1, -0.1) - com.
  Eigen::Matrix3d want = Eigen::Vector3d(1, 2, 3).asDiagonal();
  auto point = [&](double mass, const Eigen::Vector3d& r) {
    want += mass * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
  };
  point(10, -com);
  point(1, Eigen::Vector3d(0.2, 0.1, -0.1) - com);
  point(1, Eigen::Vector3d(0.2, -0.1, -0.1) - com);
  EXPECT_LT((m.inertia - want).cwiseAbs().maxCoeff(), 1e-12) << m.inertia;
  EXPECT_NEAR(m.upper_length, 0.2, 1e-12);
  EXPECT_NEAR(m.lower_length, 0.2, 1e-12);
  EXPECT_NEAR(m.foot_radius, 0.015, 1e-12);
  EXPECT_LT((m.body_size - Eigen::Vector3d(0.5, 0.25, 0.1)).norm(), 1e-12);
  EXPECT_LT((m.max_joint_torque - Eigen::Vector3d(30, 30, 30)).norm(), 1e-12);
  EXPECT_EQ(m.legs[0].name, "L");
  EXPECT_EQ(m.legs[1].name, "R");
  EXPECT_EQ(m.friction, 0.8);

  // An inertia given in a frame turned 90 degrees about z swaps ixx and iyy.
  const auto turned = RobotModel::from_urdf_xml(
      urdf(two_legs(),
           "<inertial><origin rpy=\"0 0 1.5707963267948966\"/><mass value=\"10\"/><inertia ixx=\"2\" "
           "ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"3\"/></inertial>"),
      ini);
  EXPECT_LT((turned.inertia - want).cwiseAbs().maxCoeff(), 1e-12) << turned.inertia;
}

TEST(UrdfImport, LegsAreOrderedFrontToBackLeftToRightWhateverTheFileOrder) {
  std::vector<LegSpec> legs;
  for (const auto& [name, hip] : std::vector<std::pair<std::string, std::string>>{
           {"RR", "-0.2 -0.1 0"}, {"FL", "0.2 0.1 0"}, {"RL", "-0.2 0.1 0"}, {"FR", "0.2 -0.1 0"}})
    legs.push_back(LegSpec{.name = name, .hip = hip});
  const auto m = RobotModel::from_urdf_xml(urdf(legs), ini);
  ASSERT_EQ(m.leg_count(), 4);
  EXPECT_EQ(m.legs[0].name, "FL");
  EXPECT_EQ(m.legs[1].name, "FR");
  EXPECT_EQ(m.legs[2].name, "RL");
  EXPECT_EQ(m.legs[3].name, "RR");
}

TEST(UrdfImport, AxesAreReadInTheJointFrameAndAnAbductionOffsetIsFolded) {
  auto legs = two_legs();
  for (auto& l : legs) {
    l.axes[1] = "0 -1 0";                   // the other sign: accepted
    l.knee_rpy = "0 0 1.5707963267948966";  // the knee's frame turned: its x axis is the body's y
    l.axes[2] = "1 0 0";
  }
  legs[0].thigh_origin = "0 0.05 0";  // ab/ad axis 5 cm inboard of the thigh joint
  legs[1].thigh_origin = "0 -0.05 0";
  const auto m = RobotModel::from_urdf_xml(urdf(legs), ini);
  const double com_y = 0;  // symmetric
  EXPECT_NEAR(m.legs[0].hip.y(), 0.15 - com_y, 1e-12);
  EXPECT_NEAR(m.legs[1].hip.y(), -0.15 - com_y, 1e-12);
}

// The joint map from the URDF (RobotModel::joint_map): a joint whose axis
// points against the library's has sign -1, a zero pose whose thigh points
// 30 degrees forward has offsets; and the physical fact: the URDF's own
// kinematics at the robot's angles (map.to_robot of library angles q) put
// the foot where legged::LegKinematics puts it for q.
TEST(UrdfImport, TheJointMapTakesTheUrdfsAxesAndZeros) {
  auto legs = two_legs();
  const double a = 30.0 * 3.14159265358979323846 / 180;
  for (auto& l : legs) {
    l.knee_origin = "0.1 0 -0.17320508075688773";  // the thigh, 0.2 m, 30 deg forward of straight down
    l.axes[2] = "0 -1 0";                          // the knee turns the other way
  }
  const auto m = RobotModel::from_urdf_xml(urdf(legs), ini);
  const auto& map = m.joint_map;
  ASSERT_EQ(map.legs, 2);
  map.validate();
  EXPECT_EQ(m.legs[0].joint_names[2], "L_knee_joint");
  for (const auto& leg : map.joints) {
    if (&leg - &map.joints[0] >= 2) break;
    EXPECT_EQ(leg[0].sign, 1.0);
    EXPECT_EQ(leg[1].sign, 1.0);
    EXPECT_EQ(leg[2].sign, -1.0);
    EXPECT_NEAR(leg[0].offset, 0.0, 1e-12);
    EXPECT_NEAR(leg[1].offset, a, 1e-12);  // the library's hip angle is -30 deg in the URDF's zero pose
    EXPECT_NEAR(leg[2].offset, a, 1e-12);  // its knee +30 deg, read through the flipped axis
  }
  const legged::LegKinematics kin = legged::LegKinematics::of(m);
  auto rx = [](double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitX()).toRotationMatrix(); };
  auto ry = [](double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitY()).toRotationMatrix(); };
  std::array<Eigen::Vector3d, legged::max_legs> q{}, qd{};
  for (auto& v : q) v = Eigen::Vector3d(0.2, 0.6, -1.1);
  for (auto& v : qd) v = Eigen::Vector3d::Zero();
  std::array<double, 6> qr{}, qdr{};
  map.to_robot(q, qd, qr, qdr);
  for (int i = 0; i < 2; ++i) {
    const double* r = &qr[static_cast<std::size_t>(map.joints[static_cast<std::size_t>(i)][0].index)];
    // Leg i's joints are the robot's 3i..3i+2 (the library's order: no joints.order).
    const Eigen::Matrix3d r_thigh = rx(r[0]) * ry(r[1]);
    const Eigen::Matrix3d r_shank = r_thigh * ry(-r[2]);  // about -y
    const Eigen::Vector3d foot =
        r_thigh * Eigen::Vector3d(0.1, 0, -0.17320508075688773) + r_shank * Eigen::Vector3d(0, 0, -0.2);
    EXPECT_LT((foot - kin.foot(q[static_cast<std::size_t>(i)])).norm(), 1e-9)
        << "leg " << i << ": " << foot.transpose();
  }
}

// A knee whose limits lie below the library's zero (as Go1's [-2.8, -0.9])
// bends the other way: knee_direction -1, and the standing posture's inverse
// kinematics lands inside the limits. Through a flipped axis the same range
// is the library's default direction; the config's key wins over the guess.
TEST(UrdfImport, TheKneesDirectionComesFromItsLimits) {
  auto legs = two_legs();
  for (auto& l : legs) l.knee_range = "-2.8 -0.9";
  const auto m = RobotModel::from_urdf_xml(urdf(legs), ini);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(m.legs[static_cast<std::size_t>(i)].knee_direction, -1) << i;
    Eigen::Vector3d q;
    ASSERT_TRUE(legged::LegKinematics::of(m, i).inverse(Eigen::Vector3d(0.02, 0, -0.3), q));
    const double reading = m.joint_map.joints[static_cast<std::size_t>(i)][2].sign * q[2] +
                           m.joint_map.joints[static_cast<std::size_t>(i)][2].offset;
    EXPECT_GE(reading, -2.8);
    EXPECT_LE(reading, -0.9);
  }
  for (auto& l : legs) l.axes[2] = "0 -1 0";
  EXPECT_EQ(RobotModel::from_urdf_xml(urdf(legs), ini).legs[0].knee_direction, 1);
  for (auto& l : legs) l.axes[2] = "0 1 0";
  const auto told = RobotModel::from_urdf_xml(urdf(legs), std::string(ini) + "[leg0]\nknee_direction = 1\n");
  EXPECT_EQ(told.legs[0].knee_direction, 1);
  EXPECT_EQ(told.legs[1].knee_direction, -1);
  const auto e = refusal(
      [&] { (void)RobotModel::from_urdf_xml(urdf(legs), std::string(ini) + "[leg1]\nknee_direction = 0.5\n"); });
  EXPECT_EQ(e.key(), "leg1.knee_direction");
  EXPECT_NE(std::string(e.what()).find("must be 1"), std::string::npos) << e.what();
}

TEST(UrdfImport, LinksAreJointToJointDistancesWhateverTheirBendOrZero) {
  auto legs = two_legs();
  for (auto& l : legs) l.foot_origin = "-0.05 0 -0.25";
  legs[0].knee_origin = "0.1 0.03 -0.2";  // the knee ahead of the hip and beside it, outboard
  legs[1].knee_origin = "0.1 -0.03 -0.2";
  const auto m = RobotModel::from_urdf_xml(urdf(legs), ini);
  EXPECT_NEAR(m.upper_length, std::sqrt(0.1 * 0.1 + 0.2 * 0.2), 1e-12);
  EXPECT_NEAR(m.lower_length, std::sqrt(0.05 * 0.05 + 0.25 * 0.25), 1e-12);
  // The leg plane is the foot's: the hip moves 3 cm out with the shank.
  EXPECT_NEAR(m.legs[0].hip.y() - m.legs[1].hip.y(), 0.26, 1e-12);
}

TEST(UrdfImport, ShapesItCannotDriveAreRefusedNamingTheJointOrLink) {
  auto with = [](auto change) {
    auto legs = two_legs();
    change(legs[1]);
    return urdf(legs);
  };
  struct Case {
    std::string what, urdf, key, reason;
  };
  const std::vector<Case> cases{
      {"prismatic knee", with([](LegSpec& l) { l.types[2] = "prismatic"; }), "joint R_knee_joint", "not revolute"},
      {"two joints", with([](LegSpec& l) { l.joints = 2; }), "joint R_hip_joint", "2 actuated joints"},
      {"four joints", with([](LegSpec& l) { l.fourth_joint = true; }), "joint R_ankle", "fourth actuated joint"},
      {"ab/ad about y", with([](LegSpec& l) { l.axes[0] = "0 1 0"; }), "joint R_hip_joint", "x axis"},
      {"knee about z", with([](LegSpec& l) { l.axes[2] = "0 0 1"; }), "joint R_knee_joint", "y axis"},
      {"no foot", with([](LegSpec& l) { l.foot = false; }), "joint R_knee_joint", "no foot"},
      {"one thigh longer (the knee ahead of the hip)", with([](LegSpec& l) { l.knee_origin = "0.1 0 -0.2"; }),
       "joint R_knee_joint", "different lengths"},
      {"longer shank", with([](LegSpec& l) { l.foot_origin = "0 0 -0.25"; }), "joint R_knee_joint",
       "different lengths"},
      {"thigh joint far from ab/ad", with([](LegSpec& l) { l.thigh_origin = "0 -0.25 0"; }), "joint R_thigh_joint",
       "more than the thigh's length"},
      {"not XML", "<robot name=\"x\"><link name=\"a\">", "<urdf>", "could not parse"},
      {"no limits on a revolute joint",
       "<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" "
       "type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>",
       "<urdf>", "does not specify limits"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    const auto e = refusal([&] { (void)RobotModel::from_urdf_xml(c.urdf, ini); });
    EXPECT_EQ(e.key(), c.key) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.reason), std::string::npos) << e.what();
  }
}

TEST(UrdfImport, ARobotWithoutMassIsRefused) {
  auto legs = two_legs();
  for (auto& l : legs) l.thigh_mass = 0;
  const auto e = refusal([&] { (void)RobotModel::from_urdf_xml(urdf(legs, ""), ini); });
  EXPECT_EQ(e.key(), "body.mass") << e.what();
}

TEST(UrdfImport, TheConfigGivesOnlyWhatTheUrdfLacks) {
  const std::string u = urdf(two_legs());
  // A key both give: refused, naming it.
  auto e = refusal([&] { (void)RobotModel::from_urdf_xml(u, std::string(ini) + "[body]\nmass = 12\n"); });
  EXPECT_EQ(e.key(), "body.mass") << e.what();
  // (URDF text: the source names it, the message says "the model"; a URDF file is named by its path.)
  EXPECT_NE(std::string(e.what()).find("is given by the model (12"), std::string::npos) << e.what();
  // A key only the config can give: missing, named.
  e = refusal([&] { (void)RobotModel::from_urdf_xml(u, "[legs]\nfriction = 0.8\nmax_normal_force = 300\n"); });
  EXPECT_EQ(e.key(), "body.nominal_height") << e.what();
  // No effort limits in the URDF: the config must give them, and may.
  auto legs = two_legs();
  for (auto& l : legs) l.effort = false;
  e = refusal([&] { (void)RobotModel::from_urdf_xml(urdf(legs), ini); });
  EXPECT_EQ(e.key(), "legs.max_joint_torque") << e.what();
  const auto m = RobotModel::from_urdf_xml(urdf(legs), std::string(ini) + "max_joint_torque = 5 6 7\n");
  EXPECT_EQ(m.max_joint_torque, Eigen::Vector3d(5, 6, 7));
  // A URDF value out of the physical ranges: refused, and said to come from the URDF.
  e = refusal([&] {
    (void)RobotModel::from_urdf_xml(
        urdf(two_legs(),
             "<inertial><mass value=\"1e6\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"2\" iyz=\"0\" "
             "izz=\"3\"/></inertial>"),
        ini);
  });
  EXPECT_EQ(e.key(), "body.mass") << e.what();
  EXPECT_NE(std::string(e.what()).find("comes from the URDF"), std::string::npos) << e.what();
  // Seven legs.
  std::vector<LegSpec> seven;
  for (int i = 0; i < 7; ++i)
    seven.push_back(LegSpec{.name = "L" + std::to_string(i), .hip = std::to_string(0.3 - 0.1 * i) + " 0.1 0"});
  e = refusal([&] { (void)RobotModel::from_urdf_xml(urdf(seven), ini); });
  EXPECT_EQ(e.key(), "legs.count") << e.what();
  // A config naming a URDF that is not there.
  e = refusal([&] { (void)RobotModel::from_string("urdf = /nonexistent/robot.urdf\n" + std::string(ini)); });
  EXPECT_EQ(e.key(), "urdf") << e.what();
}

#else

TEST(UrdfImport, WithoutUrdfdomAConfigNamingAUrdfSaysWhatToInstall) {
  const auto e = refusal([] { (void)RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped_urdf.ini"); });
  EXPECT_EQ(e.key(), "urdf");
  EXPECT_NE(std::string(e.what()).find("liburdfdom-dev"), std::string::npos) << e.what();
}

#endif

}  // namespace
