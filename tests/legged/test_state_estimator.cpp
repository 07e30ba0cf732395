// The stock state estimator (legged::LegKinematicEstimator), with each of
// its two filters (the complementary one and the invariant EKF), on sensor
// readings made here from a known motion: an IMU at the CoM, joint angles by
// inverse kinematics of feet that stand still (or slip) on the ground.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "legged/estimation/state_estimator.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/so3.hpp"

namespace {

using namespace legged;

// Point feet: the motions below keep each foot's centre where it stands
// (a round foot would roll, which the estimator models).
RobotModel quadruped() {
  RobotModel r = RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini");
  r.foot_radius = 0;
  return r;
}

double roll_of(const Mat3& r) { return std::atan2(r(2, 1), r(2, 2)); }
double pitch_of(const Mat3& r) { return std::asin(std::clamp(-r(2, 0), -1.0, 1.0)); }

// A trunk moving at a constant velocity and turning at a constant rate
// (world frame), its feet where they stand (or, for `slip`, moving), and
// the readings a perfect IMU and perfect encoders give of it.
struct Motion {
  RobotModel robot;
  LegKinematics leg = LegKinematics::of(robot);
  BodyState start = standing_state(robot);
  Vec3 velocity = Vec3::Zero();
  Vec3 omega_body = Vec3::Zero();
  Feet foot_velocity = Feet::Zero();  // world, per foot (non-zero: slipping)

  BodyState at(double t) const {
    BodyState b = start;
    b.position += velocity * t;
    b.velocity = velocity;
    b.rotation = start.rotation * so3::exp(omega_body * t);
    b.angular_velocity = omega_body;
    b.feet = start.feet + foot_velocity * t;
    return b;
  }
  SensorReadings readings(double t) const {
    const BodyState b = at(t);
    SensorReadings r;
    r.time = r.imu.time = r.joints.time = r.feet.time = t;
    r.imu.gyro = omega_body;
    // Constant world velocity: the specific force is gravity's reaction.
    r.imu.accel = b.rotation.transpose() * Vec3(0, 0, robot.gravity);
    const Vec3 omega_world = b.rotation * omega_body;
    for (int i = 0; i < robot.leg_count(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Vec3 center = b.feet.col(i) + Vec3(0, 0, robot.foot_radius);
      const Vec3 in_hip = b.rotation.transpose() * (center - b.position) - robot.legs[k].hip;
      Vec3 q;
      EXPECT_TRUE(leg.inverse(in_hip, q)) << "leg " << i << " out of reach at t " << t;
      r.joints.q[k] = q;
      // d/dt of the foot in the body frame: R^T (v_foot - v - w x (f - p)).
      const Vec3 rate =
          b.rotation.transpose() * (Vec3(foot_velocity.col(i)) - velocity - omega_world.cross(center - b.position));
      r.joints.qdot[k] = leg.jacobian(q).inverse() * rate;
    }
    return r;
  }
};

// Each test runs with both filters.
class StateEstimator : public ::testing::TestWithParam<EstimatorFilter> {
 protected:
  static LegKinematicEstimatorSettings settings() {
    LegKinematicEstimatorSettings s;
    s.filter = GetParam();
    return s;
  }
};

TEST_P(StateEstimator, ConvergesFromAWrongInitialState) {
  Motion motion{quadruped()};
  LegKinematicEstimator est(motion.robot, settings());
  BodyState wrong = motion.start;
  wrong.position += Vec3(0.05, -0.03, 0.04);
  wrong.velocity = Vec3(0.3, -0.2, 0.1);
  wrong.rotation = Eigen::AngleAxisd(0.1, Vec3::UnitX()) * Eigen::AngleAxisd(-0.08, Vec3::UnitY());
  est.reset(wrong, 0.0);
  Measurement m;
  const ContactMode all = ContactMode::all_stance(4);
  for (int k = 1; k <= 3000; ++k) est.update(motion.readings(1e-3 * k), all, m);
  const BodyState truth = motion.at(3.0);
  EXPECT_LT((m.body.velocity - truth.velocity).norm(), 0.01);
  EXPECT_LT(std::abs(m.body.position.z() - truth.position.z()), 0.005);
  EXPECT_LT(std::abs(roll_of(m.body.rotation)), 0.5 * M_PI / 180);
  EXPECT_LT(std::abs(pitch_of(m.body.rotation)), 0.5 * M_PI / 180);
  EXPECT_EQ(est.update(motion.readings(3.001), all, m).fault, EstimatorFault::none);
  // The feet are where the legs put them.
  for (int i = 0; i < 4; ++i) EXPECT_LT(std::abs(m.body.feet(2, i)), 0.01);
}

TEST_P(StateEstimator, TracksAWalkingVelocityAndATurn) {
  Motion motion{quadruped()};
  motion.velocity = Vec3(0.4, 0.1, 0);
  motion.omega_body = Vec3(0, 0, 0.3);
  LegKinematicEstimator est(motion.robot, settings());
  est.reset(motion.start, 0.0);
  Measurement m;
  for (int k = 1; k <= 300; ++k) est.update(motion.readings(1e-3 * k), ContactMode::all_stance(4), m);
  const BodyState truth = motion.at(0.3);
  EXPECT_LT((m.body.velocity - truth.velocity).norm(), 0.01);
  EXPECT_LT((m.body.position - truth.position).norm(), 0.005);
  EXPECT_LT(so3::log(m.body.rotation.transpose() * truth.rotation).norm(), 1e-3);
  EXPECT_LT((m.body.angular_velocity - truth.angular_velocity).norm(), 1e-4);  // the gyro bias estimate stays small
}

// One foot slides at 1 m/s while the trunk walks at 0.4 m/s on the others.
double velocity_error_with_a_slipping_foot(EstimatorFilter filter, double slip_speed, bool& flagged) {
  Motion motion{quadruped()};
  motion.velocity = Vec3(0.4, 0, 0);
  motion.foot_velocity.col(0) = Vec3(1.0, 0, 0);
  LegKinematicEstimatorSettings s;
  s.filter = filter;
  s.slip_speed = slip_speed;
  LegKinematicEstimator est(motion.robot, s);
  est.reset(motion.start, 0.0);
  Measurement m;
  flagged = false;
  for (int k = 1; k <= 150; ++k)
    flagged = est.update(motion.readings(1e-3 * k), ContactMode::all_stance(4), m).slipping[0] || flagged;
  return (m.body.velocity - motion.velocity).norm();
}

TEST_P(StateEstimator, ASlippingStanceFootDoesNotDragTheVelocity) {
  bool flagged = false;
  EXPECT_LT(velocity_error_with_a_slipping_foot(GetParam(), 0.3, flagged), 0.03);
  EXPECT_TRUE(flagged);
  // The same foot believed: the estimate is dragged (what the gate prevents).
  EXPECT_GT(velocity_error_with_a_slipping_foot(GetParam(), 100.0, flagged), 0.1);
  EXPECT_FALSE(flagged);
}

TEST_P(StateEstimator, FeetInTheAirAreNotBelieved) {
  // Leg 0 moves through the air at 1 m/s, scheduled in swing: not a slip, no drag.
  Motion motion{quadruped()};
  motion.velocity = Vec3(0.4, 0, 0);
  motion.foot_velocity.col(0) = Vec3(1.0, 0, 0);
  LegKinematicEstimator est(motion.robot, settings());
  est.reset(motion.start, 0.0);
  Measurement m;
  EstimatorStatus st;
  for (int k = 1; k <= 150; ++k) st = est.update(motion.readings(1e-3 * k), ContactMode::parse("0111"), m);
  EXPECT_LT((m.body.velocity - motion.velocity).norm(), 0.01);
  EXPECT_FALSE(st.trusted[0]);
  EXPECT_FALSE(st.slipping[0]);
  EXPECT_TRUE(st.trusted[1] && st.trusted[2] && st.trusted[3]);
}

TEST_P(StateEstimator, BadOrStalePacketsAreNamedFaultsAndTheEstimateCoasts) {
  Motion motion{quadruped()};
  LegKinematicEstimatorSettings s = settings();
  s.stale_time = 0.01;
  s.lost_time = 0.05;
  LegKinematicEstimator est(motion.robot, s);
  est.reset(motion.start, 0.0);
  Measurement m;
  const ContactMode all = ContactMode::all_stance(4);
  int k = 1;
  for (; k <= 100; ++k) est.update(motion.readings(1e-3 * k), all, m);
  // A NaN gyro: named, and the measurement stays usable.
  SensorReadings r = motion.readings(1e-3 * k++);
  r.imu.gyro.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(est.update(r, all, m).fault, EstimatorFault::imu_not_finite);
  EXPECT_TRUE(m.body.finite());
  EXPECT_EQ(est.update(motion.readings(1e-3 * k++), all, m).fault, EstimatorFault::none);
  // NaN joints: named, the last good angles passed on.
  r = motion.readings(1e-3 * k++);
  const Vec3 good = m.q[1];
  r.joints.q[1].y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(est.update(r, all, m).fault, EstimatorFault::encoders_not_finite);
  EXPECT_EQ(m.q[1], good);
  EXPECT_TRUE(m.body.finite());
  // The feet hold where they stand (the EKF keeps them: a bad packet is not a lift-off).
  for (int i = 0; i < 4; ++i) {
    EXPECT_LT((m.body.feet.col(i) - motion.start.feet.col(i)).norm(), 0.01) << "foot " << i;
    if (GetParam() == EstimatorFilter::invariant_ekf) {
      EXPECT_TRUE(est.invariant_ekf().standing(i)) << "foot " << i;
    }
  }
  // An IMU whose timestamp stops: stale after stale_time, lost after lost_time.
  const double frozen = 1e-3 * k;
  EstimatorFault last = EstimatorFault::none;
  bool was_stale = false;
  for (int i = 0; i < 80; ++i, ++k) {
    r = motion.readings(1e-3 * k);
    r.imu.time = frozen;
    last = est.update(r, all, m).fault;
    was_stale = was_stale || last == EstimatorFault::imu_stale;
  }
  EXPECT_TRUE(was_stale);
  EXPECT_EQ(last, EstimatorFault::lost);
  EXPECT_FALSE(m.body.finite());  // given up: the controller's own fallback takes over
  EXPECT_STREQ(to_string(EstimatorFault::lost), "lost");
  // Fresh samples again: recovered.
  for (int i = 0; i < 5; ++i, ++k) last = est.update(motion.readings(1e-3 * k), all, m).fault;
  EXPECT_EQ(last, EstimatorFault::none);
  EXPECT_TRUE(m.body.finite());
}

// An IMU away from the CoM feels the trunk's turning: a = a_com + w' x r +
// w x (w x r). A trunk rocking in roll about its still CoM (0.1 rad at
// 2 Hz: w' up to 16 rad/s^2, 1.3 m/s^2 at the IMU's 8 cm lever) is still
// estimated still and level.
TEST_P(StateEstimator, AnImuOffTheCentreOfMassFeelsNoFalseAcceleration) {
  Motion motion{quadruped()};
  LegKinematicEstimatorSettings s = settings();
  s.imu.position = Vec3(0.1, 0.05, 0.08);
  LegKinematicEstimator est(motion.robot, s);
  est.reset(motion.start, 0.0);
  const double amplitude = 0.1, w = 2 * M_PI * 2.0;
  auto rotation = [&](double t) { return Mat3(Eigen::AngleAxisd(amplitude * std::sin(w * t), Vec3::UnitX())); };
  Measurement m;
  double worst_v = 0, worst_roll = 0;
  for (int k = 1; k <= 2000; ++k) {
    const double t = 1e-3 * k;
    SensorReadings r = motion.readings(t);  // the joints of a still trunk; rotation replaced below
    const Mat3 rot = rotation(t);
    const Vec3 omega = Vec3(amplitude * w * std::cos(w * t), 0, 0),
               omega_dot = Vec3(-amplitude * w * w * std::sin(w * t), 0, 0);
    r.imu.gyro = omega;
    r.imu.accel = rot.transpose() * Vec3(0, 0, motion.robot.gravity) + omega_dot.cross(s.imu.position) +
                  omega.cross(omega.cross(s.imu.position));
    // The feet stand still in the world: the joints of the rocking trunk.
    for (int i = 0; i < 4; ++i) {
      const auto kk = static_cast<std::size_t>(i);
      const Vec3 foot = motion.start.feet.col(i);
      const Vec3 in_hip = rot.transpose() * (foot - motion.start.position) - motion.robot.legs[kk].hip;
      Vec3 q;
      ASSERT_TRUE(motion.leg.inverse(in_hip, q));
      r.joints.q[kk] = q;
      const Vec3 rate = rot.transpose() * (-(rot * omega).cross(foot - motion.start.position));
      r.joints.qdot[kk] = motion.leg.jacobian(q).inverse() * rate;
    }
    est.update(r, ContactMode::all_stance(4), m);
    if (t > 0.5) {
      worst_v = std::max(worst_v, m.body.velocity.norm());
      worst_roll = std::max(worst_roll, std::abs(roll_of(m.body.rotation) - amplitude * std::sin(w * t)));
    }
  }
  EXPECT_LT(worst_v, 0.01);
  EXPECT_LT(worst_roll, 0.2 * M_PI / 180);
}

TEST_P(StateEstimator, AnImuThatGivesItsOrientationIsBelievedThroughItsMount) {
  Motion motion{quadruped()};
  LegKinematicEstimatorSettings s = settings();
  s.imu.rotation = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();  // mounted turned by 90 degrees
  LegKinematicEstimator est(motion.robot, s);
  Measurement m;
  // A trunk standing still in a new heading, tilted, 25 m from the origin:
  // the IMU's own orientation says so, through its mount. The estimator
  // starts from the right place but the old heading (the EKF turns about
  // the trunk, not about the world's origin, so the trunk stays put).
  const Mat3 truth =
      (Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(0.05, Vec3::UnitX())).toRotationMatrix();
  const Vec3 away(20, -15, 0);
  BodyState believed = motion.start;
  believed.position += away;
  believed.feet.colwise() += away;
  est.reset(believed, 0.0);
  motion.start.position += away;
  motion.start.rotation = truth;
  for (int i = 0; i < 4; ++i) {  // the feet turned with it, on the ground
    const Vec3 f = motion.start.position + truth * (Vec3(motion.start.feet.col(i)) + away - motion.start.position);
    motion.start.feet.col(i) = Vec3(f.x(), f.y(), 0.0);
  }
  const bool complementary = GetParam() == EstimatorFilter::complementary;
  // The complementary filter takes it as it is; the EKF turns to its
  // heading at the first sample, then weighs each (0.01 rad) against its
  // own belief and converges.
  const int ticks = 200;
  for (int k = 1; k <= ticks; ++k) {
    SensorReadings r = motion.readings(1e-3 * k);
    r.imu.has_orientation = true;
    r.imu.orientation = truth * s.imu.rotation;  // world from IMU
    est.update(r, ContactMode::all_stance(4), m);
  }
  EXPECT_LT((m.body.rotation - truth).norm(), complementary ? 1e-12 : 2e-3);
  EXPECT_LT(m.body.velocity.norm(), 0.01);
  // The EKF turns the feet it holds with the heading; the complementary
  // filter's feet keep the old heading's places, and its trunk settles
  // between the two (1.3 cm off here).
  if (!complementary) {
    EXPECT_LT((m.body.position - motion.start.position).norm(), 0.005);
  }
}

// A gyro reading off by a constant bias: its roll and pitch parts are
// learnt (gravity fixes roll and pitch), and the attitude does not drift.
// Its yaw part is seen only by the invariant EKF: the feet standing still
// in the world, a trunk turning at the biased rate would turn against the
// legs' kinematics (the complementary filter's yaw is the gyro's alone).
TEST_P(StateEstimator, LearnsTheGyroBias) {
  Motion motion{quadruped()};
  LegKinematicEstimator est(motion.robot, settings());
  est.reset(motion.start, 0.0);
  const Vec3 bias(0.01, -0.008, 0.005);
  Measurement m;
  EstimatorStatus st;
  for (int k = 1; k <= 20000; ++k) {
    SensorReadings r = motion.readings(1e-3 * k);
    r.imu.gyro += bias;
    st = est.update(r, ContactMode::all_stance(4), m);
  }
  // The EKF learns it within 20 s; the complementary filter's integrator
  // (bias_gain 0.05 / s^2 under attitude_gain 2 / s: a slow pole at 0.025
  // / s, 40 s) has learnt about 1 - exp(-0.5) of it, its proportional part
  // holding the attitude meanwhile.
  if (GetParam() == EstimatorFilter::invariant_ekf) {
    EXPECT_LT((st.gyro_bias - bias).norm(), 1e-3) << st.gyro_bias.transpose();
    const double yaw = std::atan2(m.body.rotation(1, 0), m.body.rotation(0, 0));
    EXPECT_LT(std::abs(yaw), 0.5 * M_PI / 180);  // unlearnt, 0.005 rad/s would be 5.7 deg in 20 s
  } else
    EXPECT_LT((st.gyro_bias - bias).head<2>().norm(), 0.75 * bias.norm()) << st.gyro_bias.transpose();
  EXPECT_LT(std::abs(roll_of(m.body.rotation)), 0.2 * M_PI / 180);
  EXPECT_LT(std::abs(pitch_of(m.body.rotation)), 0.2 * M_PI / 180);
}

INSTANTIATE_TEST_SUITE_P(BothFilters, StateEstimator,
                         ::testing::Values(EstimatorFilter::complementary, EstimatorFilter::invariant_ekf),
                         [](const ::testing::TestParamInfo<EstimatorFilter>& i) {
                           return std::string(to_string(i.param));
                         });

// The EKF takes a foot in touchdown_time after it touches down (its
// touchdown's slide left out), and drops it when it lifts.
TEST(InvariantEkfFeet, AFootJoinsTouchdownTimeAfterItTouchesDown) {
  Motion motion{quadruped()};
  LegKinematicEstimatorSettings s;
  s.filter = EstimatorFilter::invariant_ekf;
  s.touchdown_time = 0.005;
  LegKinematicEstimator est(motion.robot, s);
  est.reset(motion.start, 0.0);
  Measurement m;
  int k = 1;
  for (; k <= 50; ++k) est.update(motion.readings(1e-3 * k), ContactMode::parse("0111"), m);
  EXPECT_FALSE(est.invariant_ekf().standing(0));
  EXPECT_TRUE(est.invariant_ekf().standing(1));
  // Down from tick 51: in the filter from its 5th tick down (5 ms), not before.
  for (int j = 1; j <= 6; ++j, ++k) {
    const EstimatorStatus& st = est.update(motion.readings(1e-3 * k), ContactMode::all_stance(4), m);
    EXPECT_EQ(est.invariant_ekf().standing(0), j >= 5) << "tick " << j << " down";
    EXPECT_EQ(st.trusted[0], j >= 5) << "tick " << j << " down";
  }
  est.update(motion.readings(1e-3 * k), ContactMode::parse("0111"), m);
  EXPECT_FALSE(est.invariant_ekf().standing(0));
}

TEST(StateEstimatorSettings, BadSettingsNameTheirField) {
  LegKinematicEstimatorSettings s;
  s.slip_speed = 0;
  try {
    LegKinematicEstimator est(quadruped(), s);
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_EQ(e.field(), "LegKinematicEstimatorSettings::slip_speed");
  }
  s = {};
  s.imu.rotation(0, 0) = 2;
  EXPECT_THROW(LegKinematicEstimator(quadruped(), s), SettingsError);
  s = {};
  s.gyro_noise = -1;
  try {
    LegKinematicEstimator est(quadruped(), s);
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_EQ(e.field(), "LegKinematicEstimatorSettings::gyro_noise");
  }
  EXPECT_EQ(estimator_filter_named("invariant-ekf"), EstimatorFilter::invariant_ekf);
  EXPECT_THROW(estimator_filter_named("ukf"), SettingsError);
}

}  // namespace
