// Robot configs: the shipped ones load with the paper's numbers; every bad
// value is an error that names its key.
#include <gtest/gtest.h>

#include <array>

#include <cctype>
#include <cmath>
#include <utility>
#include <vector>

#include "legged/gait/gait_planner.hpp"
#include "legged/model/robot_model.hpp"

namespace {

using legged::ConfigError;
using legged::RobotModel;

const std::string good = R"(
name = test
[body]
mass = 19.0
inertia = 0.09 0.60 0.67
size = 0.6 0.2 0.1
nominal_height = 0.32
[legs]
count = 4
upper_length = 0.22
lower_length = 0.22
friction = 0.7
max_normal_force = 250
max_joint_torque = 40 40 40
[leg0]
hip = 0.3 0.1 0.0
[leg1]
hip = 0.3 -0.1 0.0
[leg2]
hip = -0.3 0.1 0.0
[leg3]
hip = -0.3 -0.1 0.0
)";

// `text` with every occurrence of `from` replaced by `to`. (std::regex is
// avoided: GCC 12 under ASan reports a false -Wmaybe-uninitialized in it.)
std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

// `text` with each (from, to) replaced everywhere, in order.
std::string replace_each(std::string text, const std::vector<std::pair<std::string, std::string>>& edits) {
  for (const auto& [from, to] : edits) text = replace_all(std::move(text), from, to);
  return text;
}

// `good` with its first line that starts with `key =` replaced by `line`
// (removed when `line` is empty).
std::string edit(const std::string& key, const std::string& line) {
  std::string out = good;
  const std::size_t at = out.find("\n" + key + " =");
  EXPECT_NE(at, std::string::npos) << "no line '" << key << " =' to edit";
  if (at == std::string::npos) return out;
  const std::size_t end = out.find('\n', at + 1);
  out.replace(at + 1, end - at - 1, line);
  return out;
}

TEST(RobotModel, ShippedQuadrupedHasThePapersNumbers) {
  const auto m = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  EXPECT_EQ(m.name, "quadruped");
  EXPECT_DOUBLE_EQ(m.mass, 19.0);
  EXPECT_DOUBLE_EQ(m.inertia(0, 0), 0.09);
  EXPECT_DOUBLE_EQ(m.inertia(1, 1), 0.60);
  EXPECT_DOUBLE_EQ(m.inertia(2, 2), 0.67);
  EXPECT_DOUBLE_EQ(m.inertia(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(m.friction, 0.7);
  ASSERT_EQ(m.leg_count(), 4);
  EXPECT_EQ(m.legs[0].name, "FL");
  // Hips on the corners of the 0.6 m x 0.2 m trunk.
  for (const auto& leg : m.legs) {
    EXPECT_DOUBLE_EQ(std::abs(leg.hip.x()), m.body_size.x() / 2);
    EXPECT_DOUBLE_EQ(std::abs(leg.hip.y()), m.body_size.y() / 2);
  }
  EXPECT_NEAR(m.weight(), 186.39, 1e-9);
}

TEST(RobotModel, ShippedTripodHasTwoFrontLegsAndARearCentreLeg) {
  const auto m = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/tripod.ini");
  ASSERT_EQ(m.leg_count(), 3);
  EXPECT_GT(m.legs[0].hip.x(), 0);
  EXPECT_GT(m.legs[1].hip.x(), 0);
  EXPECT_LT(m.legs[2].hip.x(), 0);
  EXPECT_DOUBLE_EQ(m.legs[2].hip.y(), 0.0);
  EXPECT_EQ(m.legs[2].name, "RC");
}

TEST(RobotModel, FullInertiaWithProducts) {
  const auto m = RobotModel::from_string(edit("inertia", "inertia = 0.09 0.60 0.67 0.01 0.0 -0.02"));
  EXPECT_DOUBLE_EQ(m.inertia(0, 1), 0.01);
  EXPECT_DOUBLE_EQ(m.inertia(1, 0), 0.01);
  EXPECT_DOUBLE_EQ(m.inertia(1, 2), -0.02);
}

TEST(RobotModel, LegCountFromTwoToSix) {
  std::string two = edit("count", "count = 2");
  two = two.substr(0, two.find("[leg2]"));
  EXPECT_EQ(RobotModel::from_string(two).leg_count(), 2);
  std::string six = edit("count", "count = 6") + "[leg4]\nhip = 0 0.1 0\n[leg5]\nhip = 0 -0.1 0\n";
  EXPECT_EQ(RobotModel::from_string(six).leg_count(), 6);
}

struct Bad {
  std::string what;
  std::string text;
  std::string key;     // the key the message must name
  std::string reason;  // a word of the reason
};

class BadConfig : public ::testing::TestWithParam<Bad> {};

TEST_P(BadConfig, NamesTheKeyAndTheReason) {
  const Bad& b = GetParam();
  try {
    (void)RobotModel::from_string(b.text, "bad.ini");
    FAIL() << b.what << ": accepted";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.key(), b.key) << msg;
    EXPECT_NE(msg.find("bad.ini: " + b.key + ":"), std::string::npos) << msg;
    EXPECT_NE(msg.find(b.reason), std::string::npos) << msg;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Files, BadConfig,
    ::testing::Values(
        Bad{"missing mass", edit("mass", ""), "body.mass", "missing"},
        Bad{"unknown key", good + "[body]\ncolour = red\n", "body.colour", "unknown key"},
        Bad{"unknown section key", good + "[leg0]\nknee = 1\n", "leg0.knee", "unknown key"},
        Bad{"mass not a number", edit("mass", "mass = heavy"), "body.mass", "not a number"},
        Bad{"mass with junk", edit("mass", "mass = 19kg"), "body.mass", "not a number"},
        Bad{"zero mass", edit("mass", "mass = 0"), "body.mass", "> 0"},
        Bad{"negative mass", edit("mass", "mass = -19"), "body.mass", "> 0"},
        Bad{"two masses", edit("mass", "mass = 19 20"), "body.mass", "one number"},
        Bad{"inertia not PD", edit("inertia", "inertia = 0.09 -0.6 0.67"), "body.inertia", "positive definite"},
        Bad{"inertia impossible", edit("inertia", "inertia = 0.01 0.01 0.67"), "body.inertia", "triangle"},
        Bad{"inertia wrong length", edit("inertia", "inertia = 0.09 0.6"), "body.inertia", "3 (ixx iyy izz) or 6"},
        Bad{"inertia nan", edit("inertia", "inertia = 0.09 nan 0.67"), "body.inertia", "not finite"},
        Bad{"too few legs", edit("count", "count = 1"), "legs.count", "2 to 6"},
        Bad{"too many legs", edit("count", "count = 7"), "legs.count", "2 to 6"},
        Bad{"fractional legs", edit("count", "count = 3.5"), "legs.count", "whole number"},
        Bad{"hip beyond count", edit("count", "count = 3"), "leg3.hip", "legs.count is 3"},
        Bad{"hip missing", edit("count", "count = 5"), "leg4.hip", "missing"},
        Bad{"hip two numbers", edit("hip", "hip = 0.3 0.1"), "leg0.hip", "3 numbers"},
        Bad{"mu zero", edit("friction", "friction = 0"), "legs.friction", "> 0"},
        Bad{"mu negative", edit("friction", "friction = -0.7"), "legs.friction", "> 0"},
        Bad{"max force zero", edit("max_normal_force", "max_normal_force = 0"), "legs.max_normal_force", "> 0"},
        Bad{"torque negative", edit("max_joint_torque", "max_joint_torque = 40 -1 40"), "legs.max_joint_torque", "> 0"},
        Bad{"link zero", edit("upper_length", "upper_length = 0"), "legs.upper_length", "> 0"},
        Bad{"height unreachable", edit("nominal_height", "nominal_height = 0.5"), "body.nominal_height",
            "stretched leg"},
        Bad{"size missing", edit("size", ""), "body.size", "missing"},
        Bad{"key twice", good + "[body]\nmass = 20\n", "body.mass", "more than once"},
        Bad{"tree step off the MPC grid", good + "[gait]\ntree_step = 0.05\n", "gait.tree_step", "multiple"},
        Bad{"tree step negative", good + "[gait]\ntree_step = -0.1\n", "gait.tree_step", "> 0"},
        Bad{"swing higher than the leg", good + "[gait]\nswing_height = 0.5\n", "gait.swing_height", "leg's length"},
        Bad{"period too long", good + "[gait]\nperiod = 60\n", "gait.period", "must be in"},
        Bad{"joint sign not +-1", good + "[leg0]\njoint_sign = 1 0.5 1\n", "leg0.joint_sign", "1 or -1"},
        Bad{"joint sign two values", good + "[leg1]\njoint_sign = 1 -1\n", "leg1.joint_sign", "3 numbers"},
        Bad{"joint offset huge", good + "[leg2]\njoint_offset = 0 7 0\n", "leg2.joint_offset", "2 pi"},
        Bad{"joint names two", good + "[leg0]\njoints = a b\n", "leg0.joints", "3 joint names"},
        Bad{"joint name twice", good + "[leg0]\njoints = a b c\n[leg1]\njoints = d e a\n", "leg1.joints", "twice"},
        Bad{"order too short", good + "[joints]\norder = leg0_abad leg0_hip\n", "joints.order", "12 joint names"},
        Bad{"order unknown joint",
            good + "[joints]\norder = leg0_abad leg0_hip leg0_knee leg1_abad leg1_hip leg1_knee leg2_abad leg2_hip "
                   "leg2_knee leg3_abad leg3_hip elbow\n",
            "joints.order", "'elbow' is not a joint"},
        Bad{"order repeats",
            good + "[joints]\norder = leg0_abad leg0_hip leg0_knee leg1_abad leg1_hip leg1_knee leg2_abad leg2_hip "
                   "leg2_knee leg3_abad leg3_hip leg0_hip\n",
            "joints.order", "listed twice"},
        Bad{"joint keys beyond count",
            replace_all(edit("count", "count = 3"), "[leg3]\nhip = -0.3 -0.1 0.0\n", "") +
                "[leg3]\njoint_sign = 1 1 1\n",
            "leg3.joint_sign", "legs.count is 3"}),
    [](const ::testing::TestParamInfo<Bad>& info) {
      std::string n = info.param.what;
      for (char& c : n)
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      return n;
    });

// Every field of `t` is `want`'s.
void expect_timing(const legged::GaitTiming& t, const legged::GaitTiming& want) {
  EXPECT_NEAR(t.tree_step, want.tree_step, 1e-12);
  EXPECT_NEAR(t.min_swing, want.min_swing, 1e-12);
  EXPECT_NEAR(t.period, want.period, 1e-12);
  EXPECT_NEAR(t.stance_duration, want.stance_duration, 1e-12);
  EXPECT_NEAR(t.swing_height, want.swing_height, 1e-12);
  EXPECT_NEAR(t.max_foot_offset, want.max_foot_offset, 1e-12);
  EXPECT_NEAR(t.recovery_time, want.recovery_time, 1e-12);
  EXPECT_NEAR(t.surprise_velocity, want.surprise_velocity, 1e-12);
}

// The gait's scales (RobotModel::gait_timing()): the paper's robot derives
// Table I's tree step and minimum swing and the values it was tuned on.
TEST(GaitTiming, ThePapersRobotDerivesTableI) {
  const auto m = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  EXPECT_NEAR(m.gait_length(), 0.3, 1e-12);  // half the hips' spread; the reach is 0.322 m
  expect_timing(m.gait_timing(), {.tree_step = 0.1,
                                  .min_swing = 0.2,
                                  .period = 0.5,
                                  .stance_duration = 0.25,
                                  .swing_height = 0.08,
                                  .max_foot_offset = 0.25,
                                  .recovery_time = 0.5,
                                  .surprise_velocity = 0.2});
}

// Dynamic similarity: a robot 4 times the size walks on times twice as long
// and lengths 4 times as long; on 4 g its times are the paper robot's again.
TEST(GaitTiming, TimesScaleWithTheSquareRootOfLengthOverGravity) {
  const std::string big = replace_each(good, {{"size = 0.6 0.2 0.1", "size = 2.4 0.8 0.4"},
                                              {"nominal_height = 0.32", "nominal_height = 1.28"},
                                              {"upper_length = 0.22", "upper_length = 0.88"},
                                              {"lower_length = 0.22", "lower_length = 0.88"},
                                              {"hip = 0.3 ", "hip = 1.2 "},
                                              {"hip = -0.3 ", "hip = -1.2 "},
                                              {" 0.1 0.0", " 0.4 0.0"},
                                              {" -0.1 0.0", " -0.4 0.0"},
                                              {"max_normal_force = 250", "max_normal_force = 1000"}});
  const auto m = RobotModel::from_string(big + "[legs]\nfoot_radius = 0.08\n");
  EXPECT_NEAR(m.gait_length(), 1.2, 1e-12);
  expect_timing(m.gait_timing(), {.tree_step = 0.2,
                                  .min_swing = 0.4,
                                  .period = 1.0,
                                  .stance_duration = 0.5,
                                  .swing_height = 0.32,
                                  .max_foot_offset = 1.0,
                                  .recovery_time = 1.0,
                                  .surprise_velocity = 0.4});
  const auto heavy = RobotModel::from_string(big + "[legs]\nfoot_radius = 0.08\n[world]\ngravity = 39.24\n");
  EXPECT_NEAR(heavy.gait_timing().tree_step, 0.1, 1e-12);
  // Velocities as sqrt(g l): the surprise velocity (the planner's tree-drop
  // bound), 0.2 m/s on the paper's robot, twice that on the big one, 4 times
  // on 4 g.
  const auto bound = [](const RobotModel& r) {
    return legged::PlannerSettings{}.for_robot(r).reuse_max_velocity_error;
  };
  EXPECT_NEAR(bound(RobotModel::from_string(good)), 0.2, 1e-12);
  EXPECT_NEAR(bound(m), 0.4, 1e-12);
  EXPECT_NEAR(bound(heavy), 0.8, 1e-12);
  EXPECT_NEAR(heavy.gait_timing().surprise_velocity, 0.8, 1e-12);
  legged::PlannerSettings off;
  off.reuse_max_velocity_error = -1;
  EXPECT_EQ(off.for_robot(m).reuse_max_velocity_error, -1);  // off stays off
  // On the MPC's grid: 0.1 x sqrt(0.19 / 0.3) = 0.0796 s is 4 steps of 0.02 s.
  const std::string small = replace_each(good, {{"hip = 0.3 ", "hip = 0.19 "}, {"hip = -0.3 ", "hip = -0.19 "}});
  EXPECT_NEAR(RobotModel::from_string(small).gait_timing().tree_step, 0.08, 1e-12);
  EXPECT_NEAR(RobotModel::from_string(small).gait_timing(0.01).tree_step, 0.08, 1e-12);
  EXPECT_NEAR(RobotModel::from_string(small).gait_timing(0.0).tree_step, 0.1 * std::sqrt(0.19 / 0.3), 1e-12);
}

// Legs side by side (a biped): no support length along x, the reach rules.
TEST(GaitTiming, ABipedScalesWithItsReach) {
  std::string two = edit("count", "count = 2");
  two = two.substr(0, two.find("[leg0]")) + "[leg0]\nhip = 0 0.1 0\n[leg1]\nhip = 0 -0.1 0\n";
  const auto m = RobotModel::from_string(two);
  EXPECT_NEAR(m.gait_length(), m.horizontal_reach(), 1e-12);
  EXPECT_NEAR(m.horizontal_reach(), std::sqrt(0.44 * 0.44 - 0.30 * 0.30), 1e-12);
}

// The swing support margin (RobotModel::swing_support_margin()): how far the
// CoM's ground point stays outside the other feet whichever leg swings.
// Over 1 % of the gait length, every swing tips the body and the minimum
// swing derives as one tree step; elsewhere two (Table I's 0.2 s).
TEST(GaitTiming, EverySwingTippingTheBodyShortensTheMinimumSwing) {
  // The tripod: FL lifted leaves FR (0.3, -0.1) and RC (-0.3, 0), a line
  // 0.03 / sqrt(0.37) m from the CoM; RC lifted, the front pair 0.3 m ahead.
  const auto tripod = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/tripod.ini");
  EXPECT_NEAR(tripod.swing_support_margin(), 0.03 / std::sqrt(0.37), 1e-12);
  EXPECT_NEAR(tripod.gait_timing().min_swing, 0.1, 1e-12);
  EXPECT_NEAR(tripod.gait_timing().tree_step, 0.1, 1e-12);
  // A tripod with its single leg in front: the same by symmetry.
  const auto mirrored = RobotModel::from_string(
      replace_each(good, {{"count = 4", "count = 3"},
                          {"[leg2]\nhip = -0.3 0.1 0.0\n[leg3]\nhip = -0.3 -0.1 0.0\n", ""},
                          {"[leg0]\nhip = 0.3 0.1 0.0\n[leg1]\nhip = 0.3 -0.1 0.0\n",
                           "[leg0]\nhip = 0.3 0.0 0.0\n[leg1]\nhip = -0.3 0.1 0.0\n[leg2]\nhip = -0.3 -0.1 0.0\n"}}));
  ASSERT_EQ(mirrored.leg_count(), 3);
  EXPECT_NEAR(mirrored.swing_support_margin(), 0.03 / std::sqrt(0.37), 1e-12);
  EXPECT_NEAR(mirrored.gait_timing().min_swing, 0.1, 1e-12);
  // The quadruped: a leg lifted leaves a triangle whose diagonal passes
  // through the CoM: on the edge, Table I's two tree steps.
  const auto quadruped = RobotModel::from_string(good);
  EXPECT_EQ(quadruped.swing_support_margin(), 0.0) << "on the edge, rounding aside";
  EXPECT_FALSE(std::signbit(quadruped.swing_support_margin()));
  EXPECT_NEAR(quadruped.gait_timing().min_swing, 0.2, 1e-12);
  // Its hips 2 cm forward of the CoM: the rear legs' swings tip it, a front
  // leg lifted leaves the CoM inside the triangle, 0.004 / sqrt(0.4) m from
  // its FR-RL diagonal (the margin is minus that depth).
  const auto forward =
      RobotModel::from_string(replace_each(good, {{"hip = 0.3 ", "hip = 0.32 "}, {"hip = -0.3 ", "hip = -0.28 "}}));
  EXPECT_NEAR(forward.swing_support_margin(), -0.004 / std::sqrt(0.4), 1e-12);
  EXPECT_NEAR(forward.gait_timing().min_swing, 0.2, 1e-12);
  // The hexapod: five feet around the CoM whichever leg lifts; a middle leg
  // lifted leaves its side's edge 0.125 m out, the nearest.
  const auto hexapod = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/hexapod.ini");
  EXPECT_NEAR(hexapod.swing_support_margin(), -0.125, 1e-12);
  EXPECT_NEAR(hexapod.gait_timing().min_swing, 2 * hexapod.gait_timing().tree_step, 1e-12);
  // A biped stands on the other foot, 0.1 m to the side.
  std::string two = edit("count", "count = 2");
  two = two.substr(0, two.find("[leg0]")) + "[leg0]\nhip = 0 0.1 0\n[leg1]\nhip = 0 -0.1 0\n";
  const auto biped = RobotModel::from_string(two);
  EXPECT_NEAR(biped.swing_support_margin(), 0.1, 1e-12);
  EXPECT_NEAR(biped.gait_timing().min_swing, biped.gait_timing().tree_step, 1e-12);
  // What the config sets is kept.
  auto with_swing = tripod;
  with_swing.timing.min_swing = 0.2;
  EXPECT_NEAR(with_swing.gait_timing().min_swing, 0.2, 1e-12);
}

// What a config sets is kept; what it leaves derives, the minimum swing in
// tree steps of the step it set.
TEST(GaitTiming, AConfigSetsWhatItGives) {
  const auto m = RobotModel::from_string(good + "[gait]\ntree_step = 0.06\nswing_height = 0.05\n");
  // The foothold clip derives from the length, not the step.
  expect_timing(m.gait_timing(), {.tree_step = 0.06,
                                  .min_swing = 0.12,
                                  .period = 0.3,
                                  .stance_duration = 0.15,
                                  .swing_height = 0.05,
                                  .max_foot_offset = 0.25,
                                  .recovery_time = 0.3,
                                  .surprise_velocity = 0.2});
}

// The joint map a config gives (README, "Robot config"): names per leg,
// signs and zeros in the library's order, the robot's order by name.
TEST(RobotModel, TheJointMapIsTheConfigs) {
  const auto plain = RobotModel::from_string(good);
  EXPECT_EQ(plain.joint_map.legs, 4);
  for (int r = 0; r < 12; ++r) EXPECT_EQ(plain.joint_map.library_joint(r), (std::array<int, 2>{r / 3, r % 3}));
  EXPECT_EQ(plain.legs[1].joint_names[2], "leg1_knee");
  const auto m = RobotModel::from_string(
      good +
      "[leg0]\njoints = fl_a fl_h fl_k\njoint_sign = -1 1 -1\njoint_offset = 0.1 -0.2 0.3\n"
      "[joints]\norder = leg1_abad leg1_hip leg1_knee fl_a fl_h fl_k leg3_abad leg3_hip leg3_knee leg2_abad "
      "leg2_hip leg2_knee\n");
  EXPECT_EQ(m.legs[0].joint_names[1], "fl_h");
  const auto& fl = m.joint_map.joints[0];
  EXPECT_EQ(fl[0].index, 3);
  EXPECT_EQ(fl[2].index, 5);
  EXPECT_EQ(fl[0].sign, -1.0);
  EXPECT_EQ(fl[1].sign, 1.0);
  EXPECT_EQ(fl[2].offset, 0.3);
  EXPECT_EQ(m.joint_map.joints[1][0].index, 0);
  EXPECT_EQ(m.joint_map.joints[2][1].index, 10);
  EXPECT_EQ(m.joint_map.joints[3][2].index, 8);
  EXPECT_EQ(m.joint_map.joints[3][2].sign, 1.0);
  m.joint_map.validate();
}

TEST(RobotModel, TwoLegsAtOneHip) {
  const std::string text = replace_all(good, "hip = 0.3 -0.1 0.0", "hip = 0.3 0.1 0.0");
  try {
    (void)RobotModel::from_string(text, "bad.ini");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "leg1.hip");
    EXPECT_NE(std::string(e.what()).find("same position"), std::string::npos) << e.what();
  }
}

TEST(RobotModel, MissingFileIsNamed) {
  try {
    (void)RobotModel::from_file("/nonexistent/robot.ini");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.ini"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot be opened"), std::string::npos);
  }
}

}  // namespace

// The one reader of a config's numbers: white space between, each finite;
// a word that is not is refused naming the source, the key and the word.
TEST(ConfigNumbers, ReadsFiniteNumbersAndNamesABadWord) {
  EXPECT_EQ(legged::config_numbers("robot.ini", "body.size", " 0.5  0.2\t1e-1 "), (std::vector<double>{0.5, 0.2, 0.1}));
  EXPECT_TRUE(legged::config_numbers("robot.ini", "body.size", "").empty());
  for (const auto& [text, reason] :
       {std::pair{"0.5 x 0.1", "'x' is not a number"}, std::pair{"0.5 0.2abc", "'0.2abc' is not a number"},
        std::pair{"inf 1", "'inf' is not finite"}}) {
    try {
      (void)legged::config_numbers("robot.ini", "body.size", text);
      FAIL() << text;
    } catch (const legged::ConfigError& e) {
      EXPECT_EQ(e.key(), "body.size");
      EXPECT_EQ(e.reason(), reason);
      EXPECT_EQ(std::string(e.what()), std::string("robot.ini: body.size: ") + reason);
    }
  }
}
