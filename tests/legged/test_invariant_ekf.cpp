// legged::InvariantEkf on its own: each measurement's Jacobian and sign
// (a reading of a state the estimate is off from, nearly noise-free against
// a wide prior, takes the estimate to where the reading holds, up to the
// second order of the 0.01-0.03 error: a wrong sign or Jacobian leaves it
// as far or farther), the
// propagation of a state moving at constant velocity, and the heading turn.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "legged/estimation/invariant_ekf.hpp"
#include "legged/model/so3.hpp"

namespace {

using namespace legged;

struct State {
  Mat3 rotation;
  Vec3 velocity, position, foot;
};

// The estimate: tilted, turned and away from the origin, one foot standing.
State estimate() {
  return {(Eigen::AngleAxisd(0.4, Vec3::UnitZ()) * Eigen::AngleAxisd(0.1, Vec3::UnitX())).toRotationMatrix(),
          Vec3(0.8, -0.2, 0.05), Vec3(12.0, -7.0, 0.32), Vec3(12.3, -6.9, 0.02)};
}

// The truth: the estimate moved by exp(xi), as the filter defines its error.
State truth(const State& e, const Vec3& phi, const Vec3& dv, const Vec3& dp, const Vec3& dd) {
  const Mat3 r = so3::exp(phi), j = so3::right_jacobian(-phi);
  return {r * e.rotation, r * e.velocity + j * dv, r * e.position + j * dp, r * e.foot + j * dd};
}

// The filter at e, every state uncertain by sigma (the foot's place too).
InvariantEkf filter_at(const State& e, double sigma) {
  InvariantEkf f;
  f.reset(1, e.rotation, e.velocity, e.position, sigma, sigma, sigma, sigma, 1e-3, 1e-3);
  f.place_foot(0, e.rotation.transpose() * (e.foot - e.position), sigma);
  f.apply();
  return f;
}

const Vec3 phi(0.02, -0.015, 0.01), dv(0.03, -0.02, 0.01), dp(0.01, 0.02, -0.01), dd(-0.01, 0.005, 0.015);

TEST(InvariantEkf, AFootReadingTakesTheEstimateToWhereItHolds) {
  const State e = estimate(), t = truth(e, phi, dv, dp, dd);
  InvariantEkf f = filter_at(e, 0.5);
  const Vec3 reading = t.rotation.transpose() * (t.foot - t.position);
  const Vec3 before = f.rotation().transpose() * (f.foot(0) - f.position());
  f.measure_foot(0, reading, 1e-6);
  f.apply();
  const Vec3 after = f.rotation().transpose() * (f.foot(0) - f.position());
  EXPECT_GT((before - reading).norm(), 0.01);
  EXPECT_LT((after - reading).norm(), 1e-2 * (before - reading).norm());
}

TEST(InvariantEkf, AHeightReadingTakesTheFootToItsHeight) {
  const State e = estimate();
  InvariantEkf f = filter_at(e, 0.5);
  f.measure_foot_height(0, 0.05, 1e-6);
  f.apply();
  // Linearised about a foot 14 m from the origin, where the orientation's
  // share of the correction is large: second order is what is left.
  EXPECT_LT(std::abs(f.foot(0).z() - 0.05), 1e-3 * 0.03);
}

TEST(InvariantEkf, ABodyVelocityReadingTakesTheEstimateToIt) {
  const State e = estimate(), t = truth(e, phi, dv, dp, dd);
  InvariantEkf f = filter_at(e, 0.5);
  const Vec3 reading = t.rotation.transpose() * t.velocity;
  const Vec3 before = f.rotation().transpose() * f.velocity();
  f.measure_body_velocity(reading, 1e-6);
  f.apply();
  const Vec3 after = f.rotation().transpose() * f.velocity();
  EXPECT_GT((before - reading).norm(), 0.01);
  EXPECT_LT((after - reading).norm(), 1e-2 * (before - reading).norm());
}

TEST(InvariantEkf, AnOrientationReadingTakesTheEstimateToIt) {
  const State e = estimate(), t = truth(e, phi, dv, dp, dd);
  InvariantEkf f = filter_at(e, 0.5);
  f.measure_orientation(t.rotation, 1e-6);
  f.apply();
  EXPECT_LT(so3::log(f.rotation() * t.rotation.transpose()).norm(), 1e-6);
}

// A trunk at constant velocity, level, the IMU reading gravity's reaction:
// the propagation carries it there, and the covariance stays symmetric
// and positive.
TEST(InvariantEkf, PropagatesAConstantVelocity) {
  const State e{Mat3::Identity(), Vec3(1.0, 0.5, 0), Vec3(0, 0, 0.3), Vec3(0.2, 0.1, 0)};
  InvariantEkf f = filter_at(e, 0.1);
  std::array<Vec3, max_legs> rates{};
  rates.fill(Vec3::Zero());
  for (int k = 0; k < 1000; ++k) f.propagate(Vec3::Zero(), Vec3(0, 0, 9.81), 9.81, 1e-3, rates, InvariantEkfNoise{});
  EXPECT_LT((f.position() - Vec3(1.0, 0.5, 0.3)).norm(), 1e-9);
  EXPECT_LT((f.velocity() - e.velocity).norm(), 1e-9);
  EXPECT_LT((f.foot(0) - e.foot).norm(), 1e-12);
  const InvariantEkf::Covariance& p = f.covariance();
  EXPECT_LT((p - p.transpose()).norm(), 1e-12 * p.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<InvariantEkf::Covariance>(p).eigenvalues().minCoeff(), 0.0);
}

// The heading turn is about the trunk: the trunk stays, the foot and the
// velocity turn about it.
TEST(InvariantEkf, TurnsTheHeadingAboutTheTrunk) {
  const State e = estimate();
  InvariantEkf f = filter_at(e, 0.1);
  f.turn_heading(0.5, 0.01);
  const Mat3 turn = Eigen::AngleAxisd(0.5, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_LT((f.position() - e.position).norm(), 1e-12);
  EXPECT_LT((f.foot(0) - (e.position + turn * (e.foot - e.position))).norm(), 1e-12);
  EXPECT_LT((f.velocity() - turn * e.velocity).norm(), 1e-12);
  EXPECT_LT((f.rotation() - turn * e.rotation).norm(), 1e-12);
  EXPECT_NEAR(f.covariance()(2, 2), 1e-4, 1e-12);
}

}  // namespace
