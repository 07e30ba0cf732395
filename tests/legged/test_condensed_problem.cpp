// The condensed MPC problem against a direct evaluation of the paper's
// cost, its all-inputs form (the MIQP's) against the by-contact one, the
// Cholesky factor against Eigen::LLT, and both solvers on one problem.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <utility>

#include "../../src/legged/mpc/cholesky.hpp"
#include "legged/gait/fixed_gait.hpp"
#include "legged/model/settings_error.hpp"
#include "legged/model/so3.hpp"
#include "legged/mpc/active_set_qp.hpp"
#include "legged/mpc/condensed_problem.hpp"
#include "legged/mpc/mpc.hpp"
#include "mcts/rng.hpp"

namespace {

using namespace legged;

RobotModel load(const char* name) { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR "/") + name); }

// The paper's J~ summed over the horizon, from a solution's states and
// inputs: every weighted squared error written out, none of the condensing.
double direct_cost(const RobotModel& robot, const MpcWeights& w, const Reference& ref, const MpcSolution& s) {
  const int L = robot.leg_count();
  double j = 0;
  auto sq = [](const auto& weight, const auto& e) { return weight.dot(e.cwiseAbs2()); };
  for (std::size_t k = 0; k + 1 < s.states.size(); ++k) {
    const BodyState& x = s.states[k + 1];
    const StepReference& rn = ref.steps[k + 1];
    const StepReference& rk = ref.steps[k];
    j += sq(w.position, Vec3(x.position - rn.position));
    j += sq(w.velocity, Vec3(x.velocity - rn.velocity));
    j += sq(w.orientation, so3::log(rn.rotation.transpose() * x.rotation));
    j += sq(w.angular_velocity, Vec3(x.angular_velocity - rn.angular_velocity));
    for (int i = 0; i < L; ++i) {
      // A foot that swings in step k against its foothold, one that stands
      // against the point under its hip (the foothold less its offset).
      Vec3 foot_ref = rn.feet.col(i);
      if (s.modes[k].stance(i)) foot_ref.head<2>() -= rn.foot_offset;
      j += sq(w.foot, Vec3(x.feet.col(i) - foot_ref));
      j += sq(w.force, Vec3(s.inputs[k].forces.col(i) - Vec3(0, 0, robot.weight() / L)));
      if (!s.modes[k].stance(i))
        j += sq(w.foot_velocity, Eigen::Vector2d(s.inputs[k].foot_velocities.col(i) - rk.velocity.head<2>()));
    }
  }
  return j;
}

struct Case {
  BodyState x0;
  Reference ref;
  std::vector<ContactMode> modes;
};

Case turning_trot(const RobotModel& robot, int steps, double dt) {
  Case s;
  s.x0 = standing_state(robot, Vec3(0.1, -0.2, 0.0), 0.3);
  s.x0.velocity = Vec3(0.7, 0.1, -0.05);
  s.x0.angular_velocity = Vec3(0.1, -0.2, 0.4);
  s.x0.rotation = s.x0.rotation * so3::exp(Vec3(0.02, -0.03, 0.0));
  s.ref = make_reference(robot, s.x0, {0.8, 0.1, 0.5}, dt, steps);
  s.modes = FixedGait::named("trot", robot, 0.4).schedule(0.0, dt, static_cast<std::size_t>(steps)).modes;
  return s;
}

TEST(CondensedProblem, CostOfAnyInputEqualsTheDirectCostOfItsPrediction) {
  for (const char* name : {"quadruped.ini", "tripod.ini"}) {
    const auto robot = load(name);
    // The rollout's grid and the controller's (the Riccati factor over 20 steps).
    for (const auto& [steps, dt] : {std::pair{6, 0.1}, std::pair{20, 0.02}})
      for (auto lin : {Linearization::per_mode, Linearization::fixed}) {
        MpcProblemSettings ps;
        ps.linearization = lin;
        CondensedProblem problem(robot, steps, dt, ps);
        const Case s = turning_trot(robot, steps, dt);
        std::string why;
        ASSERT_EQ(problem.build(s.x0, s.modes, s.ref, why), MpcStatus::ok) << why;
        // Inputs near the optimum, disturbed: forces off by up to 10 N, foot
        // velocities by 0.5 m/s.
        mcts::Rng rng(3);
        Eigen::VectorXd u(problem.variables());
        problem.unconstrained_minimum(u);
        for (int k = 0; k < steps; ++k)
          for (int i = 0; i < robot.leg_count(); ++i) {
            const InputBlock b = problem.block(k, i);
            for (int a = 0; a < 3 && b.force >= 0; ++a) u[b.force + a] += 20.0 * (rng.uniform01() - 0.5);
            for (int a = 0; a < 2 && b.velocity >= 0; ++a) u[b.velocity + a] += rng.uniform01() - 0.5;
          }
        MpcSolution sol;
        problem.extract(u, sol);
        const double direct = direct_cost(robot, ps.weights, s.ref, sol);
        EXPECT_NEAR(sol.cost, direct, 1e-9 * direct) << name;
        EXPECT_NEAR(problem.cost(u), direct, 1e-9 * direct) << name;
        // The square-root form: J = u'Hu + 2 g'u + ||q||^2 + constant.
        const Eigen::MatrixXd H = problem.factor().transpose() * problem.factor();
        const double quadratic =
            u.dot(H * u) + 2 * problem.gradient().dot(u) + problem.residual_offset().squaredNorm() + problem.constant();
        EXPECT_NEAR(quadratic, direct, 1e-8 * direct) << name;
        // Inactive inputs are zero in the solution: swing legs carry nothing,
        // stance feet do not move.
        for (int k = 0; k < steps; ++k)
          for (int i = 0; i < robot.leg_count(); ++i) {
            const InputBlock b = problem.block(k, i);
            EXPECT_EQ(b.force >= 0, s.modes[static_cast<std::size_t>(k)].stance(i));
            EXPECT_EQ(b.velocity >= 0, !s.modes[static_cast<std::size_t>(k)].stance(i));
            if (b.force < 0) {
              EXPECT_EQ(sol.inputs[static_cast<std::size_t>(k)].forces.col(i).norm(), 0.0);
            }
            if (b.velocity < 0) {
              EXPECT_EQ(sol.inputs[static_cast<std::size_t>(k)].foot_velocities.col(i).norm(), 0.0);
            }
          }
      }
  }
}

// The same algebra on random contact sequences under the minimum swing
// (flight and all-stance steps among them, and both drawn on purpose), on
// 3, 4 and 6 legs, both grids and both linearisations, one problem rebuilt
// for every sequence (its sizes change from build to build) with a failed
// build between: the cost of disturbed inputs equals the direct cost of
// their prediction.
TEST(CondensedProblem, RebuiltOnRandomSequencesTheCostIsStillTheDirectCost) {
  mcts::Rng rng(17);
  for (const char* name : {"quadruped.ini", "tripod.ini", "hexapod.ini"}) {
    const auto robot = load(name);
    const int L = robot.leg_count();
    for (const auto& [steps, dt] : {std::pair{6, 0.1}, std::pair{20, 0.02}})
      for (auto lin : {Linearization::per_mode, Linearization::fixed}) {
        MpcProblemSettings ps;
        ps.linearization = lin;
        CondensedProblem problem(robot, steps, dt, ps);
        const MinSwingRule rule{0.2};
        for (int trial = 0; trial < 8; ++trial) {
          BodyState x0 = standing_state(robot, Vec3(0.1, -0.1, 0.0), 0.2);
          x0.velocity = Vec3(1.5 * rng.uniform01(), rng.uniform01() - 0.5, 0.0);
          x0.angular_velocity =
              Vec3(0.4 * (rng.uniform01() - 0.5), 0.4 * (rng.uniform01() - 0.5), rng.uniform01() - 0.5);
          const Reference ref = make_reference(robot, x0, {1.0, 0.2, 0.4}, dt, steps);
          std::vector<ContactMode> modes, options;
          if (trial == 0) {
            modes.assign(static_cast<std::size_t>(steps), ContactMode::all_stance(L));
          } else if (trial == 1) {
            modes.assign(static_cast<std::size_t>(steps), ContactMode::all_stance(L));
            for (int k = steps / 3; k < 2 * steps / 3; ++k)
              modes[static_cast<std::size_t>(k)] = ContactMode::all_swing(L);
          } else {
            SwingClock clock = SwingClock::standing(L);
            for (int k = 0; k < steps; ++k) {
              options.clear();
              rule.feasible(clock, options);
              modes.push_back(options[rng.uniform_index(options.size())]);
              clock = clock.after(modes.back(), dt);
            }
          }
          std::string why;
          if (trial == 3) {
            BodyState bad = x0;
            bad.velocity.x() = std::nan("");
            ASSERT_EQ(problem.build(bad, modes, ref, why), MpcStatus::invalid_input);
            EXPECT_TRUE(std::isnan(problem.cost(Eigen::VectorXd::Zero(problem.max_variables()))));
          }
          ASSERT_EQ(problem.build(x0, modes, ref, why), MpcStatus::ok) << name << " " << why;
          // Any inputs will do for the algebra, but the direct cost's log
          // wraps past pi where the linear xi does not, and this light body
          // turns fast: a few newtons off the optimum over the 0.6 s
          // horizon turn it by more than 2 rad. So the constrained optimum,
          // disturbed a little: forces by up to 10 N and foot velocities by
          // 0.5 m/s on the 0.02 s grid, 0.2 N and 0.01 m/s on the 0.1 s one
          // (a foot that lands 5 cm off turns the body as much).
          Eigen::VectorXd u(problem.variables());
          ActiveSetQp qp;
          ASSERT_EQ(qp.solve_least_squares(problem.factor(), problem.residual_offset(), problem.constraints(), u),
                    QpStatus::optimal);
          const double push = steps == 20 ? 20.0 : 0.4, nudge = steps == 20 ? 1.0 : 0.02;
          for (int k = 0; k < steps; ++k)
            for (int i = 0; i < L; ++i) {
              const InputBlock b = problem.block(k, i);
              for (int a = 0; a < 3 && b.force >= 0; ++a) u[b.force + a] += push * (rng.uniform01() - 0.5);
              for (int a = 0; a < 2 && b.velocity >= 0; ++a) u[b.velocity + a] += nudge * (rng.uniform01() - 0.5);
            }
          MpcSolution sol;
          problem.extract(u, sol);
          const double direct = direct_cost(robot, ps.weights, ref, sol);
          const std::string where =
              std::string(name) + " " + std::to_string(steps) + " steps, trial " + std::to_string(trial);
          EXPECT_NEAR(problem.cost(u), direct, 1e-9 * direct) << where;
          const Eigen::MatrixXd H = problem.factor().transpose() * problem.factor();
          const double quadratic = u.dot(H * u) + 2 * problem.gradient().dot(u) +
                                   problem.residual_offset().squaredNorm() + problem.constant();
          EXPECT_NEAR(quadratic, direct, 1e-8 * direct) << where;
        }
      }
  }
}

// The MIQP's objective: with every input active and the unused ones at
// zero, J_all less the zero-velocity cost of each stance foot is the
// by-contact problem's J, for any inputs.
TEST(CondensedProblem, AllInputsLessStanceFootVelocityCostIsTheByContactCost) {
  const auto robot = load("quadruped.ini");
  MpcProblemSettings ps;
  ps.linearization = Linearization::fixed;
  CondensedProblem by_contact(robot, 5, 0.1, ps), all(robot, 5, 0.1, ps, ActiveInputs::all);
  const Case s = turning_trot(robot, 5, 0.1);
  std::string why;
  ASSERT_EQ(by_contact.build(s.x0, s.modes, s.ref, why), MpcStatus::ok) << why;
  ASSERT_EQ(all.build(s.x0, s.modes, s.ref, why), MpcStatus::ok) << why;
  EXPECT_EQ(all.variables(), 5 * 4 * 5);
  mcts::Rng rng(11);
  Eigen::VectorXd u(by_contact.variables()), ua = Eigen::VectorXd::Zero(all.variables());
  for (int c = 0; c < u.size(); ++c) u[c] = 30.0 * (rng.uniform01() - 0.2);
  double stance_velocity_cost = 0;
  for (int k = 0; k < 5; ++k)
    for (int i = 0; i < 4; ++i) {
      const InputBlock b = by_contact.block(k, i), a = all.block(k, i);
      ASSERT_GE(a.force, 0);
      ASSERT_GE(a.velocity, 0);
      if (b.force >= 0) ua.segment<3>(a.force) = u.segment<3>(b.force);
      if (b.velocity >= 0) ua.segment<2>(a.velocity) = u.segment<2>(b.velocity);
      if (s.modes[static_cast<std::size_t>(k)].stance(i)) stance_velocity_cost += all.zero_velocity_cost(k);
    }
  const double j = by_contact.cost(u);
  EXPECT_NEAR(all.cost(ua) - stance_velocity_cost, j, 1e-9 * j);
  // ActiveInputs::all needs the mode-independent linearisation.
  EXPECT_THROW(CondensedProblem(robot, 5, 0.1, MpcProblemSettings{}, ActiveInputs::all), SettingsError);
}

TEST(CondensedProblem, BadInputIsAStatusWithItsReason) {
  const auto robot = load("quadruped.ini");
  CondensedProblem problem(robot, 6, 0.1, MpcProblemSettings{});
  Case s = turning_trot(robot, 6, 0.1);
  std::string why;
  s.x0.position.x() = std::nan("");
  EXPECT_EQ(problem.build(s.x0, s.modes, s.ref, why), MpcStatus::invalid_input);
  EXPECT_NE(why.find("not finite"), std::string::npos) << why;
  s = turning_trot(robot, 6, 0.1);
  s.ref.steps.resize(3);
  EXPECT_EQ(problem.build(s.x0, s.modes, s.ref, why), MpcStatus::invalid_input);
  EXPECT_NE(why.find("reference"), std::string::npos) << why;
  // A velocity that overflows the cost: not positive definite / not finite.
  s = turning_trot(robot, 6, 0.1);
  s.x0.velocity.x() = 1e200;
  EXPECT_EQ(problem.build(s.x0, s.modes, s.ref, why), MpcStatus::solver_failed);
  // A failed build leaves no problem: no variables, an empty factor, a cost
  // that is not a number, nothing written by the unconstrained minimum.
  EXPECT_EQ(problem.variables(), 0);
  EXPECT_EQ(problem.factor().size(), 0);
  EXPECT_EQ(problem.gradient().size(), 0);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(problem.max_variables(), 7.0);
  problem.unconstrained_minimum(u);
  EXPECT_EQ(u, Eigen::VectorXd::Constant(problem.max_variables(), 7.0));
  EXPECT_TRUE(std::isnan(problem.cost(u)));
  // And the next good build is whole again.
  s = turning_trot(robot, 6, 0.1);
  ASSERT_EQ(problem.build(s.x0, s.modes, s.ref, why), MpcStatus::ok) << why;
  EXPECT_GT(problem.variables(), 0);
  problem.unconstrained_minimum(u);
  EXPECT_TRUE(std::isfinite(problem.cost(u)));
  // Inputs that are not a number cost what is not a number (a solution the
  // MPC then reports as not finite, not as free).
  Eigen::VectorXd nan_u = u.head(problem.variables());
  nan_u[0] = std::nan("");
  EXPECT_TRUE(std::isnan(problem.cost(nan_u)));
  MpcSolution nan_solution;
  problem.extract(nan_u, nan_solution);
  EXPECT_TRUE(std::isnan(nan_solution.cost));
  EXPECT_THROW(CondensedProblem(robot, 0, 0.1, MpcProblemSettings{}), SettingsError);
  MpcProblemSettings negative;
  negative.weights.force.x() = -1;
  EXPECT_THROW(CondensedProblem(robot, 6, 0.1, negative), SettingsError);
}

// Eigen's two factorisations are Eigen's, to the last bit, on the sizes
// the MPC has (the Riccati pass's steps up to 30 variables; the dense
// condensing's short horizons up to 210): the unblocked one Eigen's
// unblocked kernel, the blocked one Eigen::LLT. The panels, summed in
// another order, agree with Eigen's factor to rounding (1e-13 of H's
// scale) and reproduce H; they touch nothing above the diagonal. The
// forward substitution with a factor solves L x = b.
// cholesky_lower_in_place takes the panels below 400 variables where the
// target has AVX, else Eigen's unblocked one below 150. Each path says where
// a matrix is not positive definite.
TEST(Cholesky, EqualsEigensFactorAndFindsTheFailingPivot) {
  mcts::Rng rng(5);
  enum class Path { unblocked, blocked, panels, chosen };
#if defined(__AVX__)
  const auto chosen = [](int n) { return n < 400 ? Path::panels : Path::blocked; };
#else
  const auto chosen = [](int n) { return n < 150 ? Path::unblocked : Path::blocked; };
#endif
  for (int n : {1, 2, 3, 4, 5, 7, 8, 9, 11, 12, 13, 20, 30, 31, 32, 58, 60, 72, 126, 149, 150, 240, 401})
    for (Path path : {Path::unblocked, Path::blocked, Path::panels, Path::chosen}) {
      Eigen::MatrixXd a(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) a(i, j) = rng.uniform01() - 0.5;
      const Eigen::MatrixXd h = a * a.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
      // In a larger matrix (the MPC factors a corner of its workspace),
      // with a marker above the diagonal that no path may touch.
      auto factor = [&](Eigen::MatrixXd& m) {
        auto block = m.topLeftCorner(n, n);
        switch (path) {
          case Path::unblocked:
            return detail::cholesky_lower_unblocked(block);
          case Path::blocked:
            return detail::cholesky_lower_blocked(block);
          case Path::panels:
            return detail::cholesky_lower_panels(block);
          case Path::chosen:
            break;
        }
        return detail::cholesky_lower_in_place(block);
      };
      auto in_workspace = [&](const Eigen::MatrixXd& m) {
        Eigen::MatrixXd w = Eigen::MatrixXd::Constant(n + 5, n + 3, 7.0);
        w.topLeftCorner(n, n) = m;
        w.topLeftCorner(n, n).triangularView<Eigen::StrictlyUpper>().setConstant(7.0);
        return w;
      };
      Eigen::MatrixXd ours = in_workspace(h);
      ASSERT_EQ(factor(ours), -1) << n;
      const Path taken = path == Path::chosen ? chosen(n) : path;
      Eigen::MatrixXd theirs = h;
      if (taken == Path::blocked) {
        theirs = Eigen::LLT<Eigen::MatrixXd>(h).matrixL();
      } else {
        using Kernel = Eigen::internal::llt_inplace<double, Eigen::Lower>;
        ASSERT_EQ(Kernel::unblocked(theirs), -1) << n;
      }
      const Eigen::MatrixXd mine = ours.topLeftCorner(n, n).triangularView<Eigen::Lower>();
      const Eigen::MatrixXd expected = theirs.triangularView<Eigen::Lower>();
      const double scale = h.cwiseAbs().maxCoeff();
      if (taken == Path::panels) {
        if (path == Path::chosen) {  // the choice is the panels themselves, to the bit
          Eigen::MatrixXd p = in_workspace(h);
          auto pb = p.topLeftCorner(n, n);
          ASSERT_EQ(detail::cholesky_lower_panels(pb), -1) << n;
          EXPECT_TRUE((p.triangularView<Eigen::Lower>().toDenseMatrix().topLeftCorner(n, n).array() ==
                       ours.triangularView<Eigen::Lower>().toDenseMatrix().topLeftCorner(n, n).array())
                          .all())
              << n;
        }
        EXPECT_LT((mine - expected).cwiseAbs().maxCoeff(), 1e-13 * scale) << n;
        EXPECT_LT((mine * mine.transpose() - h).cwiseAbs().maxCoeff(), 1e-13 * scale) << n;
      } else {
        EXPECT_EQ((mine - expected).cwiseAbs().maxCoeff(), 0.0) << n;
      }
      Eigen::MatrixXd untouched = ours;
      untouched.topLeftCorner(n, n).triangularView<Eigen::Lower>().setConstant(7.0);
      EXPECT_TRUE((untouched.array() == 7.0).all()) << n << ": written outside the lower triangle";
      // The forward substitution with the factor: L^-1 b, as Eigen's.
      if (taken != Path::blocked || n < 100) {
        Eigen::VectorXd b(n);
        for (int i = 0; i < n; ++i) b[i] = rng.uniform01() - 0.5;
        Eigen::VectorXd x = b;
        detail::cholesky_lower_solve(ours.topLeftCorner(n, n), x);
        const Eigen::VectorXd expected_x = mine.triangularView<Eigen::Lower>().solve(b);
        EXPECT_LT((x - expected_x).cwiseAbs().maxCoeff(), 1e-10 * (1.0 + expected_x.cwiseAbs().maxCoeff())) << n;
        EXPECT_LT((mine * x - b).cwiseAbs().maxCoeff(), 1e-12) << n;
      }
      Eigen::MatrixXd bad = in_workspace(h);
      bad(n / 2, n / 2) = -1.0;
      EXPECT_EQ(factor(bad), n / 2) << n;
      Eigen::MatrixXd nan = in_workspace(h);
      nan(n - 1, n - 1) = std::nan("");
      EXPECT_EQ(factor(nan), n - 1) << n;
    }
}

// Ceres, selected through the settings, solves the same problem: its plan
// obeys the constraints and costs within 1 % of the exact QP's, and a warm
// start from its own answer one step on converges in fewer iterations.
TEST(CeresBackend, SolvesTheProblemAndWarmStartsHelp) {
  const auto robot = load("quadruped.ini");
  MpcSettings qs = MpcSettings::control(), cs = MpcSettings::control();
  cs.solver = CeresSettings{};
  EXPECT_STREQ(solver_name(cs.solver), "ceres");
  EXPECT_STREQ(solver_name(qs.solver), "active_set");
  Mpc qp(robot, qs), ceres(robot, cs);
  BodyState x0 = standing_state(robot);
  x0.velocity.x() = 1.0;
  const auto gait = FixedGait::named("trot", robot, 0.4);
  const auto ref = make_reference(robot, x0, {1.0, 0, 0}, 0.02, 20);
  const auto modes = gait.schedule(0.0, 0.02, 20).modes;
  const auto a = qp.solve(x0, modes, ref);
  const auto b = ceres.solve(x0, modes, ref);
  ASSERT_EQ(a.status, MpcStatus::ok) << a.message;
  ASSERT_TRUE(b.usable()) << b.message;
  EXPECT_LE(a.cost, b.cost * (1 + 1e-9));
  EXPECT_LT(b.cost, 1.01 * a.cost);
  for (std::size_t k = 0; k < b.inputs.size(); ++k)
    for (int i = 0; i < 4; ++i) {
      const Vec3 f = b.inputs[k].forces.col(i);
      if (!modes[k].stance(i)) {
        EXPECT_EQ(f.norm(), 0.0);
      } else {
        EXPECT_LE(std::max(std::abs(f.x()), std::abs(f.y())), robot.friction * f.z() + 1e-9);
      }
    }
  // On a rollout problem that Ceres needs many iterations for (a random
  // feasible sequence from a disturbed state), a warm start from its own
  // answer converges at once to the same cost.
  MpcSettings rs = MpcSettings::rollout();
  rs.solver = CeresSettings{};
  Mpc rollout(robot, rs);
  mcts::Rng rng(4);
  BodyState x = standing_state(robot);
  x.velocity = Vec3(1.2, 0.25, 0.0);
  x.angular_velocity = Vec3(0.3, -0.2, 0.1);
  const auto rref = make_reference(robot, x, {1.0, 0, 0}, 0.1, 6);
  const std::vector<ContactMode> seq{ContactMode::parse("0111"), ContactMode::parse("0110"),
                                     ContactMode::parse("1110"), ContactMode::parse("1001"),
                                     ContactMode::parse("1001"), ContactMode::parse("1111")};
  MpcSolution cold, warm;
  rollout.solve(x, seq, rref, {}, cold);
  ASSERT_TRUE(cold.usable()) << cold.message;
  ASSERT_GT(cold.iterations, 3);
  warm = cold;
  rollout.solve(x, seq, rref, {&warm, 0}, warm);  // in place: the start is read first
  ASSERT_TRUE(warm.usable()) << warm.message;
  EXPECT_LT(warm.iterations, cold.iterations / 2);
  EXPECT_NEAR(warm.cost, cold.cost, 1e-3 * cold.cost);
}

}  // namespace
