// The dense dual active-set QP: hand-solved cases, and the KKT conditions
// (primal and dual feasibility, complementarity, stationarity) on random
// problems shaped like the MPC's (two-variable constraints, bounds).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "legged/mpc/active_set_qp.hpp"

using legged::ActiveSetQp;
using legged::QpConstraint;
using legged::QpStatus;

namespace {

Eigen::MatrixXd upper_factor(const Eigen::MatrixXd& H) { return H.llt().matrixU(); }

QpConstraint one(int i, double c, double b) { return {{i, -1}, {c, 0.0}, b}; }
QpConstraint two(int i, double ci, int j, double cj, double b) { return {{i, j}, {ci, cj}, b}; }

double value(const QpConstraint& c, const Eigen::VectorXd& x) {
  double s = c.coefficient[0] * x[c.index[0]];
  if (c.index[1] >= 0) s += c.coefficient[1] * x[c.index[1]];
  return s;
}

void expect_kkt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const std::vector<QpConstraint>& cs,
                const ActiveSetQp& qp, const Eigen::VectorXd& x, double tol) {
  Eigen::VectorXd grad = H * x + g;
  for (int i = 0; i < static_cast<int>(cs.size()); ++i) {
    const auto& c = cs[static_cast<std::size_t>(i)];
    const double slack = value(c, x) - c.bound;
    const double lambda = qp.multiplier(i);
    EXPECT_GE(slack, -tol) << "constraint " << i << " violated";
    EXPECT_GE(lambda, -tol) << "negative multiplier " << i;
    EXPECT_LE(std::abs(lambda * slack), tol * (1 + std::abs(lambda))) << "complementarity " << i;
    grad[c.index[0]] -= lambda * c.coefficient[0];
    if (c.index[1] >= 0) grad[c.index[1]] -= lambda * c.coefficient[1];
  }
  EXPECT_LE(grad.lpNorm<Eigen::Infinity>(), tol * (1 + H.norm())) << "stationarity";
}

}  // namespace

TEST(ActiveSetQp, HandSolvedTwoVariables) {
  // min (x-1)^2 + (y-2)^2  s.t. x + y <= 2, x >= 0, y >= 0: the projection of
  // (1, 2) onto the line x + y = 2 is (0.5, 1.5), multiplier 2 * 0.5 * ... = 1.
  Eigen::MatrixXd H = 2 * Eigen::MatrixXd::Identity(2, 2);
  Eigen::VectorXd g(2);
  g << -2, -4;
  std::vector<QpConstraint> cs{two(0, -1, 1, -1, -2), one(0, 1, 0), one(1, 1, 0)};
  ActiveSetQp qp;
  Eigen::VectorXd x(2);
  ASSERT_EQ(qp.solve(upper_factor(H), g, cs, x), QpStatus::optimal);
  EXPECT_NEAR(x[0], 0.5, 1e-12);
  EXPECT_NEAR(x[1], 1.5, 1e-12);
  EXPECT_NEAR(qp.multiplier(0), 1.0, 1e-12);  // grad = 2 (x - (1,2)) = (-1, -1) = -lambda (1, 1)
  EXPECT_EQ(qp.multiplier(1), 0.0);
  EXPECT_EQ(qp.active_count(), 1);
}

TEST(ActiveSetQp, UnconstrainedOptimumWhenFeasible) {
  Eigen::MatrixXd H(2, 2);
  H << 4, 1, 1, 3;
  Eigen::VectorXd g(2);
  g << -1, -2;
  std::vector<QpConstraint> cs{one(0, 1, -10), one(1, 1, -10)};
  ActiveSetQp qp;
  Eigen::VectorXd x(2);
  ASSERT_EQ(qp.solve(upper_factor(H), g, cs, x), QpStatus::optimal);
  const Eigen::VectorXd expected = H.ldlt().solve(-g);
  EXPECT_NEAR((x - expected).norm(), 0.0, 1e-12);
  EXPECT_EQ(qp.active_count(), 0);
}

TEST(ActiveSetQp, DiagonalHessianWithBoxesIsTheClampedMinimum) {
  // Separable: the optimum is each variable's minimum clamped to its box.
  const int n = 40;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3, 3);
  Eigen::VectorXd h(n), g(n);
  std::vector<QpConstraint> cs;
  for (int i = 0; i < n; ++i) {
    h[i] = 0.5 + std::abs(u(rng));
    g[i] = 4 * u(rng);
    cs.push_back(one(i, 1, -1));   // x >= -1
    cs.push_back(one(i, -1, -1));  // x <= 1
  }
  const Eigen::MatrixXd H = h.asDiagonal();
  ActiveSetQp qp;
  Eigen::VectorXd x(n);
  ASSERT_EQ(qp.solve(upper_factor(H), g, cs, x), QpStatus::optimal);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(x[i], std::clamp(-g[i] / h[i], -1.0, 1.0), 1e-10) << i;
}

TEST(ActiveSetQp, FrictionPyramidsOnRandomProblemsMeetKkt) {
  // Forces of k legs: |fx|, |fy| <= mu fz, fz <= f_max, with a dense coupled
  // cost pulling them outside the cones; plus bounded velocities.
  std::mt19937 rng(11);
  std::normal_distribution<double> nd;
  std::uniform_real_distribution<double> u01(0, 1);
  ActiveSetQp qp;
  for (int trial = 0; trial < 100; ++trial) {
    const int forces = 6 + trial % 10, velocities = 4;
    const int n = 3 * forces + velocities;
    // Odd trials: sparse and causal like the condensed MPC (row r sees only
    // variables up to about r, many exact zeros), with forces of ~100 N
    // against speeds of ~1: the structure that broke an early version.
    const bool structured = trial % 2 == 1;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + 5, n);
    for (int r = 0; r < A.rows(); ++r)
      for (int c = 0; c < n; ++c)
        if (!structured || (c <= r && u01(rng) < 0.4)) A(r, c) = nd(rng) * (structured && c < 3 * forces ? 0.01 : 1.0);
    const Eigen::MatrixXd H = A.transpose() * A + 1e-3 * Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd g(n);
    for (int i = 0; i < n; ++i) g[i] = (structured ? 1.0 : 50.0) * nd(rng);
    const double mu = 0.7, f_max = structured ? 250 : 5;
    std::vector<QpConstraint> cs;
    for (int f = 0; f < forces; ++f) {
      const int x = 3 * f, y = x + 1, z = x + 2;
      cs.push_back(two(z, mu, x, -1, 0));
      cs.push_back(two(z, mu, x, 1, 0));
      cs.push_back(two(z, mu, y, -1, 0));
      cs.push_back(two(z, mu, y, 1, 0));
      cs.push_back(one(z, -1, -f_max));
    }
    for (int v = 3 * forces; v < n; ++v) {
      cs.push_back(one(v, 1, -2));
      cs.push_back(one(v, -1, -2));
    }
    Eigen::VectorXd x(n);
    const Eigen::MatrixXd U = upper_factor(H);
    ASSERT_EQ(qp.solve(U, g, cs, x), QpStatus::optimal) << "trial " << trial;
    expect_kkt(H, g, cs, qp, x, 1e-7);
    EXPECT_GT(qp.active_count(), 0);
    // The square-root form of the same problem, ||U x + q||^2 with q =
    // U^-T g, has the same optimum and the same active set.
    const int active = qp.active_count();
    const Eigen::VectorXd q = U.triangularView<Eigen::Upper>().transpose().solve(g);
    Eigen::VectorXd y(n);
    ASSERT_EQ(qp.solve_least_squares(U, q, cs, y), QpStatus::optimal) << "trial " << trial;
    expect_kkt(H, g, cs, qp, y, 1e-7);
    EXPECT_EQ(qp.active_count(), active) << "trial " << trial;
    EXPECT_LE((y - x).lpNorm<Eigen::Infinity>(), 1e-8 * (1 + x.lpNorm<Eigen::Infinity>())) << "trial " << trial;
  }
}

// Every constraint given twice more (once scaled by 3): redundant copies
// change neither the optimum nor the KKT conditions.
TEST(ActiveSetQp, RedundantCopiesGiveTheSameOptimum) {
  std::mt19937 rng(5);
  std::normal_distribution<double> nd;
  ActiveSetQp qp;
  for (int trial = 0; trial < 30; ++trial) {
    const int forces = 4 + trial % 5, n = 3 * forces;
    Eigen::MatrixXd A(n + 3, n);
    for (int r = 0; r < A.rows(); ++r)
      for (int c = 0; c < n; ++c) A(r, c) = nd(rng);
    const Eigen::MatrixXd H = A.transpose() * A + 1e-2 * Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd g(n);
    for (int i = 0; i < n; ++i) g[i] = 20.0 * nd(rng);
    std::vector<QpConstraint> cs, copies;
    for (int f = 0; f < forces; ++f) {
      const int x = 3 * f, y = x + 1, z = x + 2;
      for (const QpConstraint& c :
           {two(z, 0.7, x, -1, 0), two(z, 0.7, x, 1, 0), two(z, 0.7, y, -1, 0), two(z, 0.7, y, 1, 0), one(z, -1, -5)}) {
        cs.push_back(c);
        copies.push_back(c);
        copies.push_back(c);
        QpConstraint scaled = c;
        scaled.coefficient[0] *= 3;
        scaled.coefficient[1] *= 3;
        scaled.bound *= 3;
        copies.push_back(scaled);
      }
    }
    Eigen::VectorXd x(n), x_copies(n);
    ASSERT_EQ(qp.solve(upper_factor(H), g, cs, x), QpStatus::optimal) << "trial " << trial;
    ASSERT_EQ(qp.solve(upper_factor(H), g, copies, x_copies), QpStatus::optimal) << "trial " << trial;
    EXPECT_LE((x - x_copies).lpNorm<Eigen::Infinity>(), 1e-7 * (1 + x.lpNorm<Eigen::Infinity>())) << "trial " << trial;
    expect_kkt(H, g, copies, qp, x_copies, 1e-7);
  }
}

// min x^2 + y^2 s.t. x + y >= 2, x - y >= 1, x >= 1.6. From (0, 0) the
// method adds the first two (at (1.5, 0.5)); the third is then violated and
// its normal (1, 0) lies in the span of the two active ones: no primal step
// can serve it until a multiplier reaches zero and x - y >= 1 is dropped.
// Optimum (1.6, 0.4), multipliers 0.8 (x + y >= 2) and 2.4 (x >= 1.6).
TEST(ActiveSetQp, ADependentNormalDropsAConstraint) {
  const Eigen::MatrixXd H = 2 * Eigen::MatrixXd::Identity(2, 2);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(2);
  const std::vector<QpConstraint> cs{two(0, 1, 1, 1, 2), two(0, 1, 1, -1, 1), one(0, 1, 1.6)};
  ActiveSetQp qp;
  Eigen::VectorXd x(2);
  ASSERT_EQ(qp.solve(upper_factor(H), g, cs, x), QpStatus::optimal);
  EXPECT_NEAR(x[0], 1.6, 1e-12);
  EXPECT_NEAR(x[1], 0.4, 1e-12);
  EXPECT_NEAR(qp.multiplier(0), 0.8, 1e-12);
  EXPECT_EQ(qp.multiplier(1), 0.0);
  EXPECT_NEAR(qp.multiplier(2), 2.4, 1e-12);
  EXPECT_EQ(qp.active_count(), 2);
}

TEST(ActiveSetQp, InfeasibleIsReported) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(1, 1);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(1);
  std::vector<QpConstraint> cs{one(0, 1, 1), one(0, -1, 0)};  // x >= 1 and x <= 0
  ActiveSetQp qp;
  Eigen::VectorXd x(1);
  EXPECT_EQ(qp.solve(upper_factor(H), g, cs, x), QpStatus::infeasible);
}

TEST(ActiveSetQp, WrongSizesAreInvalid) {
  Eigen::MatrixXd U = Eigen::MatrixXd::Identity(2, 2);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3), x(2);
  ActiveSetQp qp;
  EXPECT_EQ(qp.solve(U, g, {}, x), QpStatus::invalid);
}
