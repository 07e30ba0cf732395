// Single-rigid-body dynamics: free fall, standing equilibrium, conservation
// of angular momentum, and the linearisation's accuracy.
#include <gtest/gtest.h>

#include <cmath>

#include "legged/model/dynamics.hpp"
#include "legged/model/so3.hpp"

namespace {

using namespace legged;

// A tilted, turning operating point near standing: the feet spread a little,
// each stance leg carrying (4 i, -3, fz) N, the swing legs nothing.
OperatingPoint tilted_turning_op(const RobotModel& robot, const ContactMode& stance, double fz) {
  OperatingPoint op;
  op.position = Vec3(0.2, -0.1, 0.31);
  op.rotation = so3::exp(Vec3(0.05, -0.1, 0.6));
  op.angular_velocity = Vec3(0.3, -0.2, 0.8);
  const BodyState stand = standing_state(robot);
  for (int i = 0; i < robot.leg_count(); ++i) {
    op.feet.col(i) = stand.feet.col(i) + Vec3(0.03 * i, -0.02, 0.0);
    op.forces.col(i) = stance.stance(i) ? Vec3(4.0 * i, -3.0, fz) : Vec3::Zero();
  }
  return op;
}

RobotModel quadruped() { return RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini"); }

TEST(Dynamics, FreeFallWithZeroForces) {
  const auto robot = quadruped();
  const SrbDynamics dyn(robot);
  BodyState s = standing_state(robot);
  const BodyState s0 = s;
  const double dt = 0.01;
  const int n = 50;
  for (int k = 0; k < n; ++k) s = dyn.step(s, ContactMode::all_swing(4), BodyInput{}, dt);
  EXPECT_NEAR(s.velocity.z(), -robot.gravity * dt * n, 1e-12);
  // Explicit Euler: p_n = p_0 - g dt^2 n (n - 1) / 2.
  EXPECT_NEAR(s.position.z(), s0.position.z() - robot.gravity * dt * dt * n * (n - 1) / 2.0, 1e-12);
  EXPECT_TRUE(s.rotation.isApprox(s0.rotation));
  EXPECT_TRUE(s.feet.isApprox(s0.feet));
  // Forces on swing legs are ignored.
  BodyInput u;
  u.forces.setConstant(100.0);
  const BodyState t = dyn.step(s0, ContactMode::all_swing(4), u, dt);
  EXPECT_NEAR(t.velocity.z(), -robot.gravity * dt, 1e-12);
}

TEST(Dynamics, StandingOnMgOverNIsAnEquilibrium) {
  const auto robot = quadruped();
  const SrbDynamics dyn(robot);
  BodyState s = standing_state(robot, Vec3(1.0, -2.0, 0.0), 0.7);
  const BodyState s0 = s;
  BodyInput u;
  for (int i = 0; i < 4; ++i) u.forces.col(i) = Vec3(0, 0, robot.weight() / 4);
  for (int k = 0; k < 100; ++k) s = dyn.step(s, ContactMode::all_stance(4), u, 0.01);
  EXPECT_LT(s.velocity.norm(), 1e-12);
  EXPECT_LT(s.angular_velocity.norm(), 1e-12);
  EXPECT_LT((s.position - s0.position).norm(), 1e-12);
  EXPECT_TRUE(s.rotation.isApprox(s0.rotation, 1e-12));
}

// World-frame angular momentum R I w, with no contact, drifts only by the
// integration error, which halves with the step.
TEST(Dynamics, AngularMomentumIsConservedWithoutTorque) {
  const auto robot = quadruped();
  const SrbDynamics dyn(robot);
  auto drift = [&](double dt) {
    BodyState s = standing_state(robot);
    s.angular_velocity = Vec3(2.0, -1.0, 3.0);
    const Vec3 l0 = s.rotation * robot.inertia * s.angular_velocity;
    for (int k = 0; k < static_cast<int>(std::lround(0.5 / dt)); ++k) s = dyn.step(s, ContactMode::all_swing(4), BodyInput{}, dt);
    return (s.rotation * robot.inertia * s.angular_velocity - l0).norm() / l0.norm();
  };
  const double coarse = drift(1e-3), fine = drift(5e-4);
  EXPECT_LT(fine, 1e-2);
  EXPECT_NEAR(coarse / fine, 2.0, 0.3) << "first-order integrator: the drift should halve with dt";
}

// The linear model agrees with the nonlinear one to second order: halving
// the perturbation quarters the error.
// The structure of A the MPC's condensing multiplies by: identity in the
// velocity and feet rows, position rows only in (p, v), orientation rows
// only in (xi, omega); for every contact mode (the fixed linearisation is
// the all-stance one with more columns in B).
TEST(Dynamics, LinearisedAIsIdentityOutsideThePositionOrientationAndSpinRows) {
  for (const char* config : {"/quadruped.ini", "/tripod.ini"}) {
    const auto robot = RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + config);
    const SrbDynamics dyn(robot);
    const int n = robot.leg_count(), nx = dyn.layout().nx();
    auto check = [&](const Eigen::MatrixXd& A, const std::string& what) {
      for (int r = 0; r < nx; ++r) {
        if (r >= StateLayout::omega && r < StateLayout::feet) continue;  // dense
        for (int c = 0; c < nx; ++c) {
          const bool p_row = r < StateLayout::v, xi_row = r >= StateLayout::xi && r < StateLayout::omega;
          if (p_row && c < StateLayout::xi) continue;
          if (xi_row && c >= StateLayout::xi && c < StateLayout::feet) continue;
          const double expected = p_row || xi_row ? 0.0 : (r == c ? 1.0 : 0.0);
          EXPECT_EQ(A(r, c), expected) << config << " " << what << ": A(" << r << ", " << c << ")";
        }
      }
    };
    const OperatingPoint op = tilted_turning_op(robot, ContactMode::all_stance(n), robot.weight() / n);
    LinearStep lin;
    for (unsigned bits = 0; bits < (1u << n); ++bits) {
      const ContactMode mode(static_cast<std::uint8_t>(bits), n);
      dyn.linearize(op, mode, 0.1, lin);
      check(lin.A, "mode " + mode.str());
    }
  }
}

TEST(Dynamics, LinearisationIsAccurateToSecondOrder) {
  for (const char* config : {"/quadruped.ini", "/tripod.ini"}) {
    const auto robot = RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + config);
    const SrbDynamics dyn(robot);
    const int n = robot.leg_count();
    const auto& lay = dyn.layout();
    const ContactMode mode = ContactMode::all_stance(n).with(0, false);  // one leg swinging
    const OperatingPoint op = tilted_turning_op(robot, mode, robot.weight() / (n - 1));
    LinearStep lin;
    const double dt = 0.05;
    dyn.linearize(op, mode, dt, lin);
    const Mat3 r_next = op.rotation * so3::exp(dt * op.angular_velocity);

    Eigen::VectorXd dx = Eigen::VectorXd::LinSpaced(lay.nx(), -1.0, 1.0);
    Eigen::VectorXd du = Eigen::VectorXd::LinSpaced(lay.nu(), 1.0, -0.5) * 20.0;
    auto error = [&](double eps) {
      BodyState s;
      s.position = op.position;
      s.rotation = op.rotation;
      s.angular_velocity = op.angular_velocity;
      s.feet = op.feet;
      Eigen::VectorXd x(lay.nx()), u(lay.nu());
      dyn.to_vector(s, op.rotation, x);
      BodyInput in;
      in.forces = op.forces;
      dyn.to_vector(in, u);
      x += eps * dx;
      u += eps * du;
      const BodyState xs = dyn.from_vector(x, op.rotation);
      BodyInput us;
      for (int i = 0; i < n; ++i) {
        us.forces.col(i) = u.segment<3>(lay.force(i));
        us.foot_velocities.col(i) = u.segment<2>(lay.foot_velocity(i));
      }
      Eigen::VectorXd nonlinear(lay.nx());
      dyn.to_vector(dyn.step(xs, mode, us, dt), r_next, nonlinear);
      const Eigen::VectorXd linear = lin.A * x + lin.B * u + lin.d;
      return (nonlinear - linear).norm();
    };
    EXPECT_LT(error(0.0), 1e-12) << config << ": exact at the operating point";
    const double e1 = error(1e-2), e2 = error(5e-3);
    EXPECT_GT(e1, 0.0);
    EXPECT_NEAR(e1 / e2, 4.0, 0.5) << config << ": " << e1 << " then " << e2;
  }
}

}  // namespace
