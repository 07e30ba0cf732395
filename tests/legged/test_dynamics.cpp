// Single-rigid-body dynamics: free fall, standing equilibrium, conservation
// of angular momentum, and the linearisation's accuracy.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "legged/model/dynamics.hpp"
#include "legged/mpc/condensed_problem.hpp"
#include "legged/mpc/reference.hpp"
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
    for (int k = 0; k < static_cast<int>(std::lround(0.5 / dt)); ++k)
      s = dyn.step(s, ContactMode::all_swing(4), BodyInput{}, dt);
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

// The rest of the structure the dense condensing uses (CondensedProblem:
// G propagated in A's 3 x 3 blocks, the translational rows of H in closed
// form): p' = p + dt v exactly (A(p, p) = I, A(p, v) = dt I), omega' not
// from v; B moves p by nothing, v by dt/m I from every stance leg's force
// and by nothing else, the body by no foot velocity, and a foot only by its
// own velocity (dt on the diagonal). Every mode of 3, 4 and 6 legs, and the
// fixed linearisation (every leg's force and velocity an input).
TEST(Dynamics, LinearisationHasTheBlockStructureTheCondensingUses) {
  constexpr int p = StateLayout::p, v = StateLayout::v, om = StateLayout::omega;
  const double dt = 0.1;
  for (const char* config : {"/quadruped.ini", "/tripod.ini", "/hexapod.ini"}) {
    const auto robot = RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + config);
    const SrbDynamics dyn(robot);
    const StateLayout& lay = dyn.layout();
    const int n = robot.leg_count(), nx = lay.nx(), nu = lay.nu();
    auto check = [&](const LinearStep& lin, const ContactMode& mode, bool fixed, const std::string& what) {
      const Eigen::MatrixXd& A = lin.A;
      const Eigen::MatrixXd& B = lin.B;
      for (int c = 0; c < nx; ++c)
        for (int a = 0; a < 3; ++a) {
          const double pp = c == p + a ? 1.0 : (c == v + a ? dt : 0.0);
          EXPECT_EQ(A(p + a, c), pp) << what << ": A(" << p + a << ", " << c << ")";
        }
      const Eigen::Matrix3d omega_v = A.block<3, 3>(om, v);
      EXPECT_EQ(omega_v.cwiseAbs().maxCoeff(), 0.0) << what << ": A(omega, v)";
      for (int i = 0; i < n; ++i) {
        const bool force = fixed || mode.stance(i), velocity = fixed || !mode.stance(i);
        const auto f = B.middleCols<3>(lay.force(i));
        EXPECT_EQ(f.middleRows<3>(p).cwiseAbs().maxCoeff(), 0.0) << what << ": B(p, f" << i << ")";
        const Eigen::Matrix3d fv =
            force ? Eigen::Matrix3d(dt / robot.mass * Eigen::Matrix3d::Identity()) : Eigen::Matrix3d::Zero();
        EXPECT_EQ((f.middleRows<3>(v) - fv).cwiseAbs().maxCoeff(), 0.0) << what << ": B(v, f" << i << ")";
        EXPECT_EQ(f.bottomRows(nx - StateLayout::feet).cwiseAbs().maxCoeff(), 0.0) << what << ": B(feet, f" << i << ")";
        const auto u = B.middleCols<2>(lay.foot_velocity(i));
        EXPECT_EQ(u.topRows<StateLayout::feet>().cwiseAbs().maxCoeff(), 0.0) << what << ": B(body, v" << i << ")";
        for (int r = StateLayout::feet; r < nx; ++r)
          for (int a = 0; a < 2; ++a) {
            const double expected = velocity && r == lay.foot(i) + a ? dt : 0.0;
            EXPECT_EQ(u(r, a), expected) << what << ": B(" << r << ", v" << i << a << ")";
          }
      }
      EXPECT_EQ(B.cols(), nu);
    };
    LinearStep lin;
    for (unsigned bits = 0; bits < (1u << n); ++bits) {
      const ContactMode mode(static_cast<std::uint8_t>(bits), n);
      const OperatingPoint op = tilted_turning_op(robot, mode, robot.weight() / std::max(1, mode.stance_count()));
      dyn.linearize(op, mode, dt, lin);
      check(lin, mode, false, std::string(config) + " mode " + mode.str());
    }
    const BodyState x0 = standing_state(robot);
    const Reference ref = make_reference(robot, x0, {0.7, 0.2, 0.4}, dt, 2);
    linearize_fixed(dyn, ref.steps[1], so3::exp(Vec3(0.02, -0.03, 0.3)), dt, lin);
    check(lin, ContactMode::all_stance(n), true, std::string(config) + " fixed");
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
