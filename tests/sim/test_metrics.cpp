// The run's figures: tracking is the time average of the heading-frame
// velocity, so a robot driven exactly as commanded reports no error on a
// turn as on a straight line, and one that drifts reports the drift; the
// tick-by-tick RMS error adds the swing around the mean.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/metrics.hpp"

namespace {

using legged::Vec3;

// A measurement on the circle of a command (v, 0, w): heading w t,
// velocity v along the heading, position on the arc from the origin.
legged::Measurement on_circle(double v, double w, double t) {
  legged::Measurement m;
  m.time = t;
  const double yaw = w * t, r = v / w;
  m.body.position = Vec3(r * std::sin(yaw), r * (1 - std::cos(yaw)), 0.3);
  m.body.rotation = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  m.body.velocity = Vec3(v * std::cos(yaw), v * std::sin(yaw), 0);
  m.body.angular_velocity = Vec3(0, 0, w);
  return m;
}

sim::RunResult record(const legged::VelocityCommand& cmd, double duration,
                      const std::function<legged::Measurement(double)>& at) {
  const auto robot = legged::RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  sim::MetricsRecorder rec(robot, cmd, 1.0, at(0));
  legged::ControllerStatus st;
  const double dt = 0.001;
  const auto steps = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k < steps; ++k) rec.observe(at(k * dt), st, 0.0);
  sim::RunResult r;
  rec.finish(at(duration), duration, st, r);
  return r;
}

TEST(Metrics, ARobotExactlyOnItsCircleTracksWithoutError) {
  // 1 m/s on a 1 rad/s turn for 5 s: the chord over [1, 5] s is 1.82 m in
  // 4 s (0.45 m/s), which the old displacement metric reported as 0.55 m/s of error.
  const auto r = record({1.0, 0.0, 1.0}, 5.0, [](double t) { return on_circle(1.0, 1.0, t); });
  EXPECT_LT(r.speed_error, 1e-3);
  EXPECT_NEAR(r.mean_forward_speed, 1.0, 1e-3);
  EXPECT_NEAR(r.mean_lateral_speed, 0.0, 1e-3);
  EXPECT_NEAR(r.mean_yaw_rate, 1.0, 1e-3);
  EXPECT_LT(r.yaw_rate_error, 1e-3);
  EXPECT_LT(r.velocity_rms_error, 1e-3);
}

TEST(Metrics, DriftIsReportedInTheHeadingFrame) {
  // Facing +y (yaw 90 degrees), moving sideways to its right (+x world) at
  // 0.3 m/s, commanded straight ahead at 0.5 m/s: 0.5 short forward, 0.3 off laterally.
  const auto r = record({0.5, 0.0, 0.0}, 3.0, [](double t) {
    legged::Measurement m;
    m.time = t;
    m.body.rotation = Eigen::AngleAxisd(std::numbers::pi / 2, Vec3::UnitZ()).toRotationMatrix();
    m.body.velocity = Vec3(0.3, 0, 0);
    m.body.position = Vec3(0.3 * t, 0, 0.3);
    return m;
  });
  EXPECT_NEAR(r.mean_forward_speed, 0.0, 1e-9);
  EXPECT_NEAR(r.mean_lateral_speed, -0.3, 1e-9);
  EXPECT_NEAR(r.speed_error, std::hypot(0.5, 0.3), 1e-9);
  // A steady error: its RMS is the error itself.
  EXPECT_NEAR(r.velocity_rms_error, std::hypot(0.5, 0.3), 1e-9);
}

TEST(Metrics, AVelocitySwingAroundTheCommandIsNoBiasButAnRmsError) {
  // Forward at 1 + 0.2 sin(2 pi t / 0.5) m/s for 5 s: the mean is the
  // command (whole periods over [1, 5] s), the RMS error the swing's
  // amplitude over sqrt(2).
  const auto r = record({1.0, 0.0, 0.0}, 5.0, [](double t) {
    legged::Measurement m;
    m.time = t;
    m.body.velocity = Vec3(1.0 + 0.2 * std::sin(2 * std::numbers::pi * t / 0.5), 0, 0);
    m.body.position = Vec3(t, 0, 0.3);
    return m;
  });
  EXPECT_LT(r.speed_error, 1e-3);
  EXPECT_NEAR(r.velocity_rms_error, 0.2 / std::sqrt(2.0), 1e-3);
}

}  // namespace
