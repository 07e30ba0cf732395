// The simulated sensors (sim/include/sim/sensors.hpp): their noise has the
// datasheet's size, a seed repeats them, delays and rates hold, and a
// perfect sensor reports the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "legged/model/settings_error.hpp"
#include "sim/sensors.hpp"

namespace {

using legged::Vec3;

legged::RobotModel quadruped() {
  return legged::RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini");
}

legged::Measurement still(const legged::RobotModel& robot, double t) {
  legged::Measurement m;
  m.time = t;
  m.body = legged::standing_state(robot);
  for (auto& q : m.q) q = Vec3(0.1, 0.7, -1.4);
  m.has_contact = true;
  m.contact.fill(true);
  return m;
}

TEST(SimulatedSensors, PerfectSensorsReportTheTruth) {
  const auto robot = quadruped();
  sim::SimulatedSensors s(robot, sim::SensorSettings::ideal());
  legged::SensorReadings r;
  for (int k = 0; k < 5; ++k) s.read(still(robot, 1e-3 * k), r);
  EXPECT_EQ(r.time, 0.004);
  EXPECT_EQ(r.imu.time, 0.004);
  EXPECT_LT((r.imu.gyro).norm(), 1e-12);
  EXPECT_LT((r.imu.accel - Vec3(0, 0, robot.gravity)).norm(), 1e-9);  // at rest: +g up
  EXPECT_EQ(r.joints.q[2], Vec3(0.1, 0.7, -1.4));
  EXPECT_TRUE(r.feet.has_contact);
}

TEST(SimulatedSensors, NoiseHasTheDatasheetSizeAndASeedRepeatsIt) {
  const auto robot = quadruped();
  const sim::SensorSettings ds = sim::SensorSettings::datasheet();
  sim::SimulatedSensors a(robot, ds), b(robot, ds);
  legged::SensorReadings ra, rb;
  double sum = 0, sum2 = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    a.read(still(robot, 1e-3 * k), ra);
    b.read(still(robot, 1e-3 * k), rb);
    ASSERT_EQ(ra.imu.gyro, rb.imu.gyro);
    ASSERT_EQ(ra.joints.q[0], rb.joints.q[0]);
    sum += ra.imu.gyro.x();
    sum2 += ra.imu.gyro.x() * ra.imu.gyro.x();
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  // 0.014 deg/s/sqrt(Hz) at 1 kHz: 0.44 deg/s rms (plus the quantum's 0.009).
  const double expected = ds.imu.gyro.density * std::sqrt(ds.imu.rate);
  EXPECT_NEAR(sd, expected, 0.05 * expected);
  // A quantised reading is a whole number of LSBs.
  const double lsb = ds.imu.gyro.quantum;
  EXPECT_NEAR(ra.imu.gyro.y() / lsb, std::round(ra.imu.gyro.y() / lsb), 1e-6);
  // Another seed, other readings.
  sim::SensorSettings other = ds;
  other.seed = 2;
  sim::SimulatedSensors c(robot, other);
  legged::SensorReadings rc;
  c.read(still(robot, 0.0), rc);
  a.read(still(robot, 1e-3 * n), ra);
  EXPECT_NE(rc.imu.gyro, ra.imu.gyro);
}

TEST(SimulatedSensors, DelaysAndRatesHold) {
  const auto robot = quadruped();
  sim::SensorSettings s = sim::SensorSettings::ideal();
  s.imu.delay = 0.005;
  s.joints.rate = 250;  // every 4 ms
  sim::SimulatedSensors sensors(robot, s);
  legged::SensorReadings r;
  for (int k = 0; k <= 20; ++k) {
    legged::Measurement m = still(robot, 1e-3 * k);
    m.q[0].x() = 1e-3 * k;  // the angle tells the instant it was read
    sensors.read(m, r);
    if (k >= 5) {
      EXPECT_NEAR(r.imu.time, 1e-3 * (k - 5), 1e-12) << k;
    }
    EXPECT_NEAR(r.joints.time, 4e-3 * (k / 4), 1e-12) << k;
    EXPECT_NEAR(r.joints.q[0].x(), 4e-3 * (k / 4), 1e-12) << k;
  }
}

TEST(SimulatedSensors, TheAccelerometerFeelsTheTrunksAcceleration) {
  const auto robot = quadruped();
  sim::SimulatedSensors sensors(robot, sim::SensorSettings::ideal());
  legged::SensorReadings r;
  for (int k = 0; k <= 10; ++k) {
    legged::Measurement m = still(robot, 1e-3 * k);
    m.body.velocity = Vec3(2.0 * 1e-3 * k, 0, 0);  // 2 m/s^2 forward
    sensors.read(m, r);
  }
  EXPECT_NEAR(r.imu.accel.x(), 2.0, 1e-9);
  EXPECT_NEAR(r.imu.accel.z(), robot.gravity, 1e-9);
}

TEST(SimulatedSensors, BadSettingsNameTheirField) {
  sim::SensorSettings s = sim::SensorSettings::datasheet();
  s.imu.delay = 1.0;
  try {
    sim::SimulatedSensors sensors(quadruped(), s);
    FAIL();
  } catch (const legged::SettingsError& e) {
    EXPECT_EQ(e.field(), "SensorSettings::imu.delay");
  }
  s = sim::SensorSettings::datasheet();
  s.joints.angle.density = -1;
  EXPECT_THROW(sim::SimulatedSensors(quadruped(), s), legged::SettingsError);
}

}  // namespace

namespace {

// A [sensors] section sets the fields it names and leaves the rest; the
// robot's own config may carry it (RobotModel ignores it); a bad key or
// value is refused naming the file and the key.
TEST(SensorConfig, ASectionSetsWhatItNamesAndTheRobotConfigMayCarryIt) {
  const std::string robot_text = [] {
    std::ifstream in(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini");
    std::stringstream t;
    t << in.rdbuf();
    return t.str();
  }();
  const std::string text = robot_text +
                           "\n[sensors]\nimu_rate = 400\nimu_delay = 0.002\nimu_position = 0.1 0 0.05\n"
                           "imu_rpy = 0 0 1.5707963267948966\ngyro_density = 1e-4\naccel_bias_initial = 0.05\n"
                           "angle_quantum = 1e-4\ncontact = false\ncontact_delay = 0.003\nseed = 7\n";
  const auto robot = legged::RobotModel::from_string(text, "robot.ini");  // the section is not the model's
  EXPECT_EQ(robot.mass, quadruped().mass);
  sim::SensorSettings s = sim::SensorSettings::datasheet();
  const sim::SensorSettings before = s;
  sim::read_sensor_config_text(text, "robot.ini", s);
  EXPECT_EQ(s.imu.rate, 400);
  EXPECT_EQ(s.imu.delay, 0.002);
  EXPECT_EQ(s.imu.mount.position, Vec3(0.1, 0, 0.05));
  EXPECT_LT((s.imu.mount.rotation * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-12);  // the IMU's x along the body's y
  EXPECT_EQ(s.imu.gyro.density, 1e-4);
  EXPECT_EQ(s.imu.gyro.quantum, before.imu.gyro.quantum);  // not named: kept
  EXPECT_EQ(s.imu.accel.bias_initial, 0.05);
  EXPECT_EQ(s.joints.angle.quantum, 1e-4);
  EXPECT_EQ(s.joints.rate, before.joints.rate);
  EXPECT_FALSE(s.feet.present);
  EXPECT_EQ(s.feet.delay, 0.003);
  EXPECT_EQ(s.seed, 7u);
  // No section: nothing changes.
  sim::SensorSettings same = before;
  sim::read_sensor_config_text(robot_text, "robot.ini", same);
  EXPECT_EQ(same.imu.rate, before.imu.rate);
  EXPECT_EQ(same.imu.gyro.density, before.imu.gyro.density);

  struct Bad {
    std::string line, key, reason;
  };
  for (const Bad& b :
       {Bad{"imu_rat = 100", "sensors.imu_rat", "unknown key"},
        Bad{"imu_rate = fast", "sensors.imu_rate", "'fast' is not a number"},
        Bad{"imu_rate = inf", "sensors.imu_rate", "'inf' is not finite"},
        Bad{"imu_position = 0 0", "sensors.imu_position", "expected 3"},
        Bad{"contact = maybe", "sensors.contact", "true or false"}, Bad{"imu_rate = 0", "sensors", "imu.rate"},
        Bad{"gyro_density = -1", "sensors", "gyro.density"}, Bad{"imu_delay = 5", "sensors", "imu.delay"},
        Bad{"seed = 1.5", "sensors.seed", "whole number"}}) {
    sim::SensorSettings t = before;
    try {
      sim::read_sensor_config_text("[sensors]\n" + b.line + "\n", "s.ini", t);
      ADD_FAILURE() << b.line << ": accepted";
    } catch (const legged::ConfigError& e) {
      EXPECT_EQ(e.key(), b.key) << e.what();
      EXPECT_NE(std::string(e.what()).find(b.reason), std::string::npos) << e.what();
      EXPECT_EQ(t.imu.rate, before.imu.rate) << "a refused file changes nothing";
    }
  }
  // A robot config's unknown section is still refused; only [sensors] is passed over.
  EXPECT_THROW((void)legged::RobotModel::from_string(robot_text + "\n[sensor]\nimu_rate = 1\n"), legged::ConfigError);
}

}  // namespace
