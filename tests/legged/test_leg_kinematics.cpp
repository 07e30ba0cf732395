// 3-DOF leg kinematics: Jacobian against finite differences, IK(FK(q)) = q
// over the workspace, and an unreachable target reported.
#include <gtest/gtest.h>

#include <numbers>

#include "legged/model/leg_kinematics.hpp"

namespace {

using legged::LegKinematics;

// Joint angles whose foot is below the hip in the leg plane (the inverse
// kinematics' domain: a foot above the hip is no walking posture).
std::vector<Eigen::Vector3d> workspace() {
  std::vector<Eigen::Vector3d> qs;
  for (double q0 = -0.6; q0 <= 0.61; q0 += 0.3)
    for (double q1 = -1.0; q1 <= 1.01; q1 += 0.25)
      for (double q2 = 0.2; q2 <= 2.41; q2 += 0.3) {
        const double depth = -0.22 * std::cos(q1) - 0.2 * std::cos(q1 + q2);
        if (depth < -0.05) qs.emplace_back(q0, q1, q2);
      }
  return qs;
}

TEST(LegKinematics, StraightLegHangsDown) {
  const LegKinematics leg{0.22, 0.22, 0.0};
  EXPECT_TRUE(leg.foot(Eigen::Vector3d::Zero()).isApprox(Eigen::Vector3d(0, 0, -0.44)));
  // Knee at 90 degrees with the thigh vertical: the foot is l2 behind the knee.
  EXPECT_TRUE(leg.foot(Eigen::Vector3d(0, 0, std::numbers::pi / 2)).isApprox(Eigen::Vector3d(-0.22, 0, -0.22)));
}

TEST(LegKinematics, JacobianMatchesFiniteDifferences) {
  for (double offset : {0.0, 0.08, -0.08}) {
    const LegKinematics leg{0.22, 0.2, offset};
    for (const auto& q : workspace()) {
      const Eigen::Matrix3d j = leg.jacobian(q);
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d dq = Eigen::Vector3d::Zero();
        dq[k] = 1e-6;
        const Eigen::Vector3d fd = (leg.foot(q + dq) - leg.foot(q - dq)) / 2e-6;
        EXPECT_LT((fd - j.col(k)).norm(), 1e-8) << "q " << q.transpose() << " column " << k << " offset " << offset;
      }
    }
  }
}

TEST(LegKinematics, WorkspaceIsLarge) { EXPECT_GT(workspace().size(), 250u); }

TEST(LegKinematics, InverseOfForwardIsIdentity) {
  for (double offset : {0.0, 0.08, -0.08}) {
    const LegKinematics leg{0.22, 0.2, offset};
    for (const auto& q : workspace()) {
      Eigen::Vector3d back;
      ASSERT_TRUE(leg.inverse(leg.foot(q), back)) << q.transpose();
      EXPECT_LT((back - q).norm(), 1e-9) << "q " << q.transpose() << " came back as " << back.transpose();
    }
  }
}

// A knee that bends the other way (knee_direction -1) reaches the same foot
// with the mirrored posture: q2 negated, the hip turned the other side of
// the foot's line, and the forward kinematics agreeing to 1e-9.
TEST(LegKinematics, KneeDirectionMirrorsTheKnee) {
  for (double offset : {0.0, 0.08}) {
    const LegKinematics back_knee{0.22, 0.2, offset, 1}, front_knee{0.22, 0.2, offset, -1};
    for (const auto& q : workspace()) {
      const Eigen::Vector3d p = back_knee.foot(q);
      Eigen::Vector3d qa, qb;
      ASSERT_TRUE(back_knee.inverse(p, qa));
      ASSERT_TRUE(front_knee.inverse(p, qb)) << q.transpose();
      EXPECT_LE(qb[2], 0.0) << q.transpose();
      EXPECT_NEAR(qb[2], -qa[2], 1e-9);
      EXPECT_NEAR(qb[0], qa[0], 1e-9);  // the leg plane does not depend on the knee
      EXPECT_LT((front_knee.foot(qb) - p).norm(), 1e-9) << q.transpose();
      // The foot's line from the hip bisects the two postures' thighs.
      if (std::abs(qa[2]) > 1e-6) {
        EXPECT_GT(qb[1] - qa[1], 0.0) << q.transpose();
      }
    }
  }
}

TEST(LegKinematics, UnreachableTargetIsReported) {
  const LegKinematics leg{0.22, 0.22, 0.0};
  Eigen::Vector3d q;
  EXPECT_FALSE(leg.inverse(Eigen::Vector3d(0, 0, -0.6), q));  // beyond the stretched leg
  EXPECT_TRUE(q.allFinite());
  EXPECT_NEAR(q[2], 0.0, 1e-12);  // the nearest: stretched
  EXPECT_TRUE(leg.inverse(Eigen::Vector3d(0.05, 0.02, -0.3), q));
  // Above the hip the solution turns the leg plane over (q0 = pi): valid
  // kinematics, for joint limits (issue 5) to rule out.
  ASSERT_TRUE(leg.inverse(Eigen::Vector3d(0.1, 0.0, 0.2), q));
  EXPECT_NEAR(std::abs(q[0]), std::numbers::pi, 1e-12);
}

}  // namespace
