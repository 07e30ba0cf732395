// The MPC reference (legged/mpc/reference.hpp): its path from the command,
// and the recovery from a velocity surprise (a push): the error beyond the
// deadband decays with the recovery time, the footholds step out by
// Raibert's rule on that velocity; errors within the deadband, or the rule
// off, give the paper's reference.
#include <gtest/gtest.h>

#include <cmath>

#include "legged/mpc/reference.hpp"

namespace {

using namespace legged;

RobotModel load(const char* name) { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR "/") + name); }

BodyState standing(const RobotModel& robot, const Vec3& velocity) {
  BodyState x;
  x.position = Vec3(0.4, -0.2, robot.nominal_height);
  x.velocity = velocity;
  for (int i = 0; i < robot.leg_count(); ++i) {
    const Vec3 hip = x.position + robot.legs[static_cast<std::size_t>(i)].hip;
    x.feet.col(i) = Vec3(hip.x(), hip.y(), 0.0);
  }
  return x;
}

constexpr double dt = 0.02;
constexpr int steps = 30;

// The paper's reference: it moves with the command from where the body is,
// whatever the body's velocity; the footholds are the hips' plus
// v_cmd T / 2 + k (v - v_cmd).
TEST(Reference, OffItMovesWithTheCommandAtOnce) {
  const auto robot = load("quadruped.ini");
  ReferenceSettings s;
  s.recovery_time = -1;
  const VelocityCommand cmd{0.5, 0, 0};
  const Vec3 v(0.5, 1.2, 0);  // pushed sideways
  const auto ref = make_reference(robot, standing(robot, v), cmd, dt, steps, s);
  const double T = robot.gait_timing().stance_duration;
  for (int k = 0; k <= steps; ++k) {
    const auto& r = ref.steps[static_cast<std::size_t>(k)];
    EXPECT_NEAR(r.velocity.y(), 0.0, 1e-12);
    EXPECT_NEAR(r.position.y(), -0.2, 1e-12);
    EXPECT_NEAR(r.position.x(), 0.4 + 0.5 * dt * k, 1e-12);
    EXPECT_NEAR(r.foot_offset.x(), 0.5 * T / 2, 1e-12);
    EXPECT_NEAR(r.foot_offset.y(), s.raibert_gain * 1.2, 1e-12);
  }
}

// On: the lateral error beyond the deadband decays as exp(-t / tau); the
// path is its integral; the feet are the hips of that path plus Raibert's
// offset with the decaying velocity.
TEST(Reference, AfterAPushTheFeetStepOutWithTheDecayingVelocity) {
  const auto robot = load("quadruped.ini");
  const GaitTiming g = robot.gait_timing();
  ASSERT_GT(g.recovery_time, 0);
  ASSERT_GT(g.surprise_velocity, 0);
  ReferenceSettings s;  // the robot's: recovery time and deadband from GaitTiming
  const VelocityCommand cmd{0.5, 0, 0};
  const double vy = 1.2, tau = g.recovery_time, excess = vy - g.surprise_velocity;
  const auto x = standing(robot, Vec3(0.5, vy, 0));
  const auto ref = make_reference(robot, x, cmd, dt, steps, s);
  const double T = g.stance_duration;
  for (int k = 0; k <= steps; ++k) {
    const auto& r = ref.steps[static_cast<std::size_t>(k)];
    const double t = k * dt, e = excess * std::exp(-t / tau);
    EXPECT_NEAR(r.velocity.y(), e, 1e-12) << k;
    EXPECT_NEAR(r.velocity.x(), 0.5, 1e-12) << k;
    EXPECT_NEAR(r.position.y(), -0.2 + excess * tau * (1 - std::exp(-t / tau)), 1e-12) << k;
    // Raibert's offset with the reference's velocity; the within-deadband
    // part of the error by the correction gain alone.
    const double want = e * T / 2 + s.raibert_gain * (e + g.surprise_velocity);
    if (std::hypot(0.5 * T / 2, want) < g.max_foot_offset) {
      EXPECT_NEAR(r.foot_offset.y(), want, 1e-12) << k;
    }
    EXPECT_LE(r.foot_offset.norm(), g.max_foot_offset + 1e-12);
    for (int i = 0; i < robot.leg_count(); ++i) {
      const Vec3 hip = r.position + r.rotation * robot.legs[static_cast<std::size_t>(i)].hip;
      EXPECT_NEAR(r.feet(1, i), hip.y() + r.foot_offset.y(), 1e-12);
    }
  }
  // The first touchdowns land further out than the paper's reference puts them.
  ReferenceSettings off = s;
  off.recovery_time = -1;
  const auto paper = make_reference(robot, x, cmd, dt, steps, off);
  const auto k5 = static_cast<std::size_t>(5);
  EXPECT_GT(ref.steps[k5].feet(1, 0), paper.steps[k5].feet(1, 0) + 0.05);
}

// Walking's own velocity swing (within the deadband) leaves the paper's
// reference unchanged: the rule acts on surprises only.
TEST(Reference, AnErrorWithinTheDeadbandIsCorrectedAtOnce) {
  const auto robot = load("quadruped.ini");
  const VelocityCommand cmd{1.0, 0.2, 0.3};
  const auto x = standing(robot, Vec3(1.08, 0.15, 0.02));
  ReferenceSettings off;
  off.recovery_time = -1;
  const auto a = make_reference(robot, x, cmd, dt, steps);
  const auto b = make_reference(robot, x, cmd, dt, steps, off);
  for (int k = 0; k <= steps; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    EXPECT_NEAR((a.steps[kk].position - b.steps[kk].position).norm(), 0.0, 1e-12);
    EXPECT_NEAR((a.steps[kk].velocity - b.steps[kk].velocity).norm(), 0.0, 1e-12);
    EXPECT_NEAR((a.steps[kk].feet - b.steps[kk].feet).norm(), 0.0, 1e-12);
  }
}

// A surprise the controller's detector measured replaces the deadband
// rule: that part of the error decays, the rest is corrected at once, and
// the reference says which part it let decay. A measured zero is walking's
// own swing, however large its error to the command.
TEST(Reference, AMeasuredSurpriseReplacesTheDeadbandRule) {
  const auto robot = load("quadruped.ini");
  const GaitTiming g = robot.gait_timing();
  const VelocityCommand cmd{0.5, 0, 0};
  const auto x = standing(robot, Vec3(0.5, 0.6, 0));  // 0.6 m/s beside the command: past the deadband
  ReferenceSettings measured;
  measured.surprise = Eigen::Vector2d(0.0, 0.35);
  const auto a = make_reference(robot, x, cmd, dt, steps, measured);
  EXPECT_NEAR((a.surprise - Eigen::Vector2d(0.0, 0.35)).norm(), 0.0, 1e-12);
  for (int k = 0; k <= steps; ++k) {
    const auto& r = a.steps[static_cast<std::size_t>(k)];
    EXPECT_NEAR(r.velocity.y(), 0.35 * std::exp(-k * dt / g.recovery_time), 1e-12) << k;
  }
  // The deadband rule on the same state lets 0.6 - 0.2 decay.
  const auto rule = make_reference(robot, x, cmd, dt, steps);
  EXPECT_NEAR(rule.surprise.y(), 0.6 - g.surprise_velocity, 1e-12);
  // None measured: the paper's reference, as with the recovery off.
  ReferenceSettings none, off;
  none.surprise = Eigen::Vector2d::Zero();
  off.recovery_time = -1;
  const auto b = make_reference(robot, x, cmd, dt, steps, none);
  const auto c = make_reference(robot, x, cmd, dt, steps, off);
  EXPECT_EQ(b.surprise.norm(), 0.0);
  for (int k = 0; k <= steps; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    EXPECT_NEAR((b.steps[kk].position - c.steps[kk].position).norm(), 0.0, 1e-12);
    EXPECT_NEAR((b.steps[kk].velocity - c.steps[kk].velocity).norm(), 0.0, 1e-12);
    EXPECT_NEAR((b.steps[kk].feet - c.steps[kk].feet).norm(), 0.0, 1e-12);
  }
  // Off, a measured surprise is ignored; an absurd one is capped where the
  // foothold clip stops following.
  ReferenceSettings off_measured = off;
  off_measured.surprise = Eigen::Vector2d(0.0, 0.35);
  EXPECT_EQ(make_reference(robot, x, cmd, dt, steps, off_measured).surprise.norm(), 0.0);
  ReferenceSettings absurd;
  absurd.surprise = Eigen::Vector2d(0.0, 1e200);
  const auto d = make_reference(robot, x, cmd, dt, steps, absurd);
  EXPECT_NEAR(d.surprise.y(), g.max_foot_offset / (0.5 * g.stance_duration), 1e-9);
  for (const auto& r : d.steps) EXPECT_TRUE(r.feet.allFinite());
}

}  // namespace
