// The torque law: power balance in stance, PD at rest on target, saturation,
// and the swing trajectory's boundary conditions.
#include <gtest/gtest.h>

#include "legged/control/leg_laws.hpp"
#include <cmath>
#include <numbers>

#include "legged/model/so3.hpp"

namespace {

using namespace legged;

const LegKinematics leg{0.22, 0.22, 0.0};
const Vec3 no_limit(1e9, 1e9, 1e9);

TEST(LegController, StanceTorquesDoTheWorkOfTheFootForce) {
  const Mat3 r = so3::exp(Vec3(0.1, -0.2, 0.7));
  const Vec3 q(0.1, 0.6, 1.1), f(12.0, -5.0, 60.0);
  const Vec3 tau = stance_torques(leg, q, r, f, no_limit);
  // Power: tau . qdot = F_foot . v_foot for every qdot, with F_foot = -R^T f.
  for (const Vec3& qdot : {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0.3, -0.7, 2.0)}) {
    const Vec3 v_foot = leg.jacobian(q) * qdot;
    EXPECT_NEAR(tau.dot(qdot), (-(r.transpose() * f)).dot(v_foot), 1e-9);
  }
}

TEST(LegController, StandingLegCarriesItsShare) {
  // Thigh and shank at +-45 degrees (knee 90): a vertical ground force of
  // mg/4 needs a knee torque of f * l2 sin(45 deg) plus a hip torque.
  const Vec3 q(0.0, std::numbers::pi / 4, std::numbers::pi / 2);  // q1 + q2 = 3 pi / 4
  const double fz = 19.0 * 9.81 / 4;
  const Vec3 tau = stance_torques(leg, q, Mat3::Identity(), Vec3(0, 0, fz), no_limit);
  EXPECT_NEAR(tau[0], 0.0, 1e-9);  // no lateral lever
  // Knee: d foot_x / d q2 = -l2 cos(q1 + q2); F = (0, 0, -fz): tau2 = -fz * dz/dq2 = -fz * l2 sin(q1 + q2).
  EXPECT_NEAR(tau[2], -fz * 0.22 * std::sin(3 * std::numbers::pi / 4), 1e-9);
}

TEST(LegController, SwingPdIsZeroOnTargetAndPullsTowardsIt) {
  const Vec3 q(0.05, 0.4, 0.9), qdot(0.2, -0.1, 0.3);
  const Vec3 p = leg.foot(q), v = leg.jacobian(q) * qdot;
  EXPECT_LT(swing_torques(leg, q, qdot, p, v, {}, no_limit).norm(), 1e-9);
  // Target 2 cm forward, at rest: the torques do positive work moving the foot forward.
  const Vec3 tau = swing_torques(leg, q, Vec3::Zero(), p + Vec3(0.02, 0, 0), Vec3::Zero(), {}, no_limit);
  const Vec3 qdot_forward = leg.jacobian(q).inverse() * Vec3(1, 0, 0);
  EXPECT_GT(tau.dot(qdot_forward), 0.0);
}

TEST(LegController, TorquesSaturateAtTheLimits) {
  const Vec3 limit(5, 5, 5);
  const Vec3 tau = stance_torques(leg, Vec3(0, 0.7, 1.2), Mat3::Identity(), Vec3(0, 0, 1000), limit);
  EXPECT_LE(tau.cwiseAbs().maxCoeff(), 5.0 + 1e-12);
  EXPECT_NEAR(tau.cwiseAbs().maxCoeff(), 5.0, 1e-12);
}

// A stance force the joints cannot make is made smaller, not turned: the
// foot force J^-T tau stays parallel to the one asked for, so a force inside
// the friction cone stays inside it. (Clamping each joint on its own turned
// a 249 N push with 119 N sideways into a mostly sideways one at 2.5 m/s.)
TEST(LegController, SaturatedStanceForceKeepsItsDirection) {
  const Vec3 q(0.15, -0.4, 1.3);  // foot well ahead of the hip: the hip flexion saturates first
  const Vec3 f(-40.0, -119.0, 249.0);
  const Vec3 limit(40, 40, 40);
  const Vec3 tau = stance_torques(leg, q, Mat3::Identity(), f, limit);
  ASSERT_NEAR(tau.cwiseAbs().maxCoeff(), 40.0, 1e-9);                // it did saturate
  const Vec3 made = -(leg.jacobian(q).transpose().inverse() * tau);  // ground force on the foot
  EXPECT_LT(made.norm(), f.norm());
  EXPECT_NEAR(made.normalized().dot(f.normalized()), 1.0, 1e-12);
  EXPECT_LE(std::hypot(made.x(), made.y()) / made.z(), std::hypot(f.x(), f.y()) / f.z() + 1e-12);
}

TEST(SwingTrajectory, StartsAndEndsAtRestAndClearsTheGround) {
  const SwingTrajectory s{Vec3(0, 0, 0), Vec3(0.15, 0.02, 0.01), 0.25, 0.08};
  EXPECT_TRUE(s.position(0).isApprox(s.start));
  EXPECT_TRUE(s.position(0.25).isApprox(s.target));
  EXPECT_LT(s.velocity(0).norm(), 1e-12);
  EXPECT_LT(s.velocity(0.25).norm(), 1e-12);
  EXPECT_NEAR(s.position(0.125).z(), 0.01 + 0.08, 1e-12);  // top at mid-swing
  // Velocity is the derivative of position (central differences), and continuous.
  for (double t = 0.01; t < 0.25; t += 0.01) {
    const Vec3 fd = (s.position(t + 1e-6) - s.position(t - 1e-6)) / 2e-6;
    EXPECT_LT((fd - s.velocity(t)).norm(), 1e-5) << t;
    EXPECT_GE(s.position(t).z(), 0.0);
  }
}

}  // namespace
