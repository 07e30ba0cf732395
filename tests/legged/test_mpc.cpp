// The MPC: physics of its plans (weight support, friction pyramid, swing and
// stance constraints, velocity tracking), warm and fresh solves agreeing,
// and failures as statuses.
#include <gtest/gtest.h>

#include "legged/gait/fixed_gait.hpp"
#include "legged/mpc/mpc.hpp"
#include "mcts/rng.hpp"

namespace {

using namespace legged;

RobotModel load(const char* name) { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR "/") + name); }

std::vector<ContactMode> modes_of(const ContactSchedule& s) { return s.modes; }

void expect_constraints(const RobotModel& robot, const MpcSolution& sol, double tol = 1e-6) {
  const double mu = robot.friction * MpcProblemSettings{}.friction_fraction;
  for (std::size_t k = 0; k < sol.inputs.size(); ++k) {
    const auto& mode = sol.modes[k];
    for (int i = 0; i < robot.leg_count(); ++i) {
      const Vec3 f = sol.inputs[k].forces.col(i);
      if (mode.stance(i)) {
        EXPECT_GE(f.z(), -tol) << "step " << k << " leg " << i;
        EXPECT_LE(f.z(), robot.max_normal_force + tol);
        EXPECT_LE(std::abs(f.x()), mu * f.z() + tol) << "pyramid, step " << k << " leg " << i;
        EXPECT_LE(std::abs(f.y()), mu * f.z() + tol) << "pyramid, step " << k << " leg " << i;
        EXPECT_LE(f.head<2>().norm(), robot.friction * f.z() + tol) << "Coulomb cone, step " << k << " leg " << i;
        // A stance foot does not move.
        EXPECT_EQ(sol.inputs[k].foot_velocities.col(i).norm(), 0.0);
        EXPECT_LT((sol.states[k + 1].feet.col(i) - sol.states[k].feet.col(i)).norm(), 1e-12);
      } else {
        EXPECT_EQ(f.norm(), 0.0) << "a swing leg carries no force, step " << k << " leg " << i;
      }
    }
  }
}

TEST(Mpc, StandingForcesCarryTheWeight) {
  for (const char* name : {"quadruped.ini", "tripod.ini"}) {
    const auto robot = load(name);
    Mpc mpc(robot, MpcSettings::control());
    const BodyState x0 = standing_state(robot);
    const auto ref = make_reference(robot, x0, {}, 0.02, 20);
    const auto sol = mpc.solve(x0, std::vector<ContactMode>(20, ContactMode::all_stance(robot.leg_count())), ref);
    ASSERT_TRUE(sol.usable()) << name << ": " << to_string(sol.status) << " " << sol.message;
    EXPECT_EQ(sol.status, MpcStatus::ok) << sol.message;
    // Within 1 % over the first half of the horizon (the applied inputs).
    // Near its end the force reference mg/N_leg outweighs the little effect a
    // last input still has on the state (no terminal cost, as in the paper):
    // the tripod's rear leg, which must carry mg/2, drifts towards mg/3.
    for (std::size_t k = 0; k < sol.inputs.size() / 2; ++k) {
      const double fz = sol.inputs[k].forces.row(2).sum();
      EXPECT_NEAR(fz, robot.weight(), 0.01 * robot.weight()) << name << " step " << k;
    }
    expect_constraints(robot, sol);
    EXPECT_LT(std::abs(sol.states.back().position.z() - robot.nominal_height), 0.005) << name;
  }
}

TEST(Mpc, TrotAtOneMeterPerSecondTracksTheCommand) {
  const auto robot = load("quadruped.ini");
  Mpc mpc(robot, MpcSettings::control());
  BodyState x0 = standing_state(robot);
  x0.velocity.x() = 1.0;
  const VelocityCommand cmd{1.0, 0.0, 0.0};
  const auto ref = make_reference(robot, x0, cmd, 0.02, 20);
  const auto gait = FixedGait::named("trot", robot, 0.4);
  const auto sol = mpc.solve(x0, modes_of(gait.schedule(0.0, 0.02, 20)), ref);
  ASSERT_TRUE(sol.usable()) << sol.message;
  expect_constraints(robot, sol);
  double mean_vx = 0;
  for (std::size_t k = 1; k < sol.states.size(); ++k) mean_vx += sol.states[k].velocity.x() / 20.0;
  EXPECT_NEAR(mean_vx, 1.0, 0.1);
  // The body moves forward as commanded and stays up.
  EXPECT_NEAR(sol.states.back().position.x(), 0.4, 0.05);
  EXPECT_NEAR(sol.states.back().position.z(), robot.nominal_height, 0.02);
}

// The mode-independent linearisation (the MIQP baseline's) still gives a
// physical plan: a trot at 1 m/s within the constraints, moving as commanded.
TEST(Mpc, FixedLinearizationPlansATrot) {
  const auto robot = load("quadruped.ini");
  BodyState x0 = standing_state(robot);
  x0.velocity.x() = 1.0;
  const VelocityCommand cmd{1.0, 0.0, 0.0};
  const auto ref = make_reference(robot, x0, cmd, 0.02, 20);
  const auto modes = modes_of(FixedGait::named("trot", robot, 0.4).schedule(0.0, 0.02, 20));
  MpcSettings fixed = MpcSettings::control();
  fixed.problem.linearization = Linearization::fixed;
  Mpc per_mode_mpc(robot, MpcSettings::control()), fixed_mpc(robot, fixed);
  const auto a = per_mode_mpc.solve(x0, modes, ref);
  const auto b = fixed_mpc.solve(x0, modes, ref);
  ASSERT_TRUE(a.usable() && b.usable()) << a.message << b.message;
  expect_constraints(robot, b);
  // Both plans move the body 0.4 m in 0.4 s and keep it up (their ends are
  // 4.5 cm apart: other operating points).
  for (const auto* sol : {&a, &b}) {
    EXPECT_NEAR(sol->states.back().position.x(), 0.4, 0.05);
    EXPECT_NEAR(sol->states.back().position.z(), robot.nominal_height, 0.02);
  }
  // The fixed linearisation gives every foot a velocity input and the same
  // A whatever the mode.
  const SrbDynamics dyn(robot);
  LinearStep s;
  Mat3 rot = ref.steps[0].rotation;
  linearize_fixed(dyn, ref.steps[0], rot, 0.02, s);
  for (int i = 0; i < robot.leg_count(); ++i)
    EXPECT_EQ(s.B(dyn.layout().foot(i), dyn.layout().foot_velocity(i)), 0.02) << "leg " << i;
}

TEST(Mpc, WarmAndFreshSolvesAgree) {
  const auto robot = load("quadruped.ini");
  BodyState x0 = standing_state(robot);
  x0.velocity = Vec3(0.6, 0.1, 0.0);
  x0.angular_velocity = Vec3(0.2, -0.1, 0.3);
  const auto ref = make_reference(robot, x0, {0.8, 0.0, 0.2}, 0.1, 6);
  const auto modes = modes_of(FixedGait::named("trot", robot, 0.4).schedule(0.0, 0.1, 6));

  Mpc fresh(robot, MpcSettings::rollout());
  const auto a = fresh.solve(x0, modes, ref);
  // Another Mpc that solved something else first, then this problem again.
  Mpc reused(robot, MpcSettings::rollout());
  const auto other = reused.solve(standing_state(robot), std::vector<ContactMode>(6, ContactMode::all_stance(4)),
                                  make_reference(robot, standing_state(robot), {}, 0.1, 6));
  ASSERT_TRUE(other.usable());
  const auto b = reused.solve(x0, modes, ref);
  // ... and warm-started from its own answer.
  const auto c = reused.solve(x0, modes, ref, {&a, 0});
  ASSERT_TRUE(a.usable() && b.usable() && c.usable());
  EXPECT_NEAR(a.cost, b.cost, 1e-6 * a.cost);
  EXPECT_NEAR(a.cost, c.cost, 1e-4 * a.cost);
  EXPECT_LE(c.iterations, a.iterations);
}

// solve_cost answers what solve does, cost and status, without the
// prediction: on random sequences from disturbed states, both grids, and a
// bad input.
TEST(Mpc, CostOnlySolveAgreesWithTheWholeSolve) {
  const auto robot = load("quadruped.ini");
  mcts::Rng rng(21);
  for (const MpcSettings& settings : {MpcSettings::rollout(), MpcSettings::control()}) {
    Mpc mpc(robot, settings);
    const MinSwingRule rule{0.2};
    for (int trial = 0; trial < 20; ++trial) {
      BodyState x0 = standing_state(robot);
      x0.velocity = Vec3(2.0 * rng.uniform01(), rng.uniform01() - 0.5, 0.0);
      x0.angular_velocity = Vec3(0.4 * (rng.uniform01() - 0.5), 0.4 * (rng.uniform01() - 0.5), rng.uniform01() - 0.5);
      const auto ref = make_reference(robot, x0, {1.0, 0.0, 0.3}, settings.dt, settings.steps);
      SwingClock clock = SwingClock::standing(4);
      std::vector<ContactMode> modes, options;
      for (int k = 0; k < settings.steps; ++k) {
        options.clear();
        rule.feasible(clock, options);
        modes.push_back(options[rng.uniform_index(options.size())]);
        clock = clock.after(modes.back(), settings.dt);
      }
      MpcSolution whole, cost;
      mpc.solve(x0, modes, ref, {}, whole);
      mpc.solve_cost(x0, modes, ref, {}, cost);
      ASSERT_EQ(whole.status, cost.status) << whole.message;
      ASSERT_TRUE(whole.usable());
      EXPECT_EQ(whole.cost, cost.cost);
      EXPECT_EQ(whole.iterations, cost.iterations);
      EXPECT_TRUE(cost.states.empty() && cost.inputs.empty() && cost.modes.empty());
      EXPECT_EQ(whole.states.size(), static_cast<std::size_t>(settings.steps + 1));
    }
    // A failed cost-only solve into a solution a whole solve filled leaves
    // no states behind either.
    MpcSolution bad =
        mpc.solve(standing_state(robot),
                  std::vector<ContactMode>(static_cast<std::size_t>(settings.steps), ContactMode::all_stance(4)),
                  make_reference(robot, standing_state(robot), {}, settings.dt, settings.steps));
    ASSERT_FALSE(bad.states.empty());
    BodyState x0 = standing_state(robot);
    x0.position.z() = std::nan("");
    mpc.solve_cost(x0, std::vector<ContactMode>(static_cast<std::size_t>(settings.steps), ContactMode::all_stance(4)),
                   make_reference(robot, standing_state(robot), {}, settings.dt, settings.steps), {}, bad);
    EXPECT_EQ(bad.status, MpcStatus::invalid_input);
    EXPECT_NE(bad.message.find("not finite"), std::string::npos);
    EXPECT_TRUE(bad.states.empty() && bad.inputs.empty() && bad.modes.empty());
  }
}

TEST(Mpc, SteppingIsPreferredWhenFeetFallBehind) {
  // At 1.5 m/s with footholds moving with the body, standing still on four
  // feet costs more than a trot whose swing feet follow.
  const auto robot = load("quadruped.ini");
  Mpc mpc(robot, MpcSettings::rollout());
  BodyState x0 = standing_state(robot);
  x0.velocity.x() = 1.5;
  const auto ref = make_reference(robot, x0, {1.5, 0, 0}, 0.1, 6);
  const auto stand = mpc.solve(x0, std::vector<ContactMode>(6, ContactMode::all_stance(4)), ref);
  const auto trot = mpc.solve(x0, modes_of(FixedGait::named("trot", robot, 0.4).schedule(0.0, 0.1, 6)), ref);
  ASSERT_TRUE(stand.usable() && trot.usable());
  EXPECT_LT(trot.cost, stand.cost);
}

TEST(Mpc, BadInputIsAStatusNotACrash) {
  const auto robot = load("quadruped.ini");
  Mpc mpc(robot, MpcSettings::rollout());
  BodyState x0 = standing_state(robot);
  const auto ref = make_reference(robot, x0, {}, 0.1, 6);
  const std::vector<ContactMode> modes(6, ContactMode::all_stance(4));
  x0.velocity.x() = std::nan("");
  auto sol = mpc.solve(x0, modes, ref);
  EXPECT_EQ(sol.status, MpcStatus::invalid_input);
  EXPECT_FALSE(sol.usable());
  EXPECT_NE(sol.message.find("not finite"), std::string::npos);
  sol = mpc.solve(standing_state(robot), std::vector<ContactMode>(5, ContactMode::all_stance(4)), ref);
  EXPECT_EQ(sol.status, MpcStatus::invalid_input);
  sol = mpc.solve(standing_state(robot), std::vector<ContactMode>(6, ContactMode::all_stance(3)), ref);
  EXPECT_EQ(sol.status, MpcStatus::invalid_input);
  // After bad calls a good one still works.
  sol = mpc.solve(standing_state(robot), modes, ref);
  EXPECT_EQ(sol.status, MpcStatus::ok) << sol.message;
}

}  // namespace

// The exact QP and Ceres solve the same problem: on random feasible
// sequences from disturbed states the QP's plan obeys every constraint to
// 1e-6 N and costs no more than Ceres' (which stops at a tolerance).
// Stopping a body that slides diagonally asks for the most friction in x
// and in y at once: the paper's pyramid (friction_fraction 1) gives forces
// at its corners, sqrt(2) past the Coulomb cone, which slip; the default
// pyramid is inside the cone. Both backends.
TEST(Mpc, TheFrictionPyramidIsInsideTheCone) {
  const auto robot = load("quadruped.ini");
  BodyState x0 = standing_state(robot);
  x0.velocity = Vec3(1.5, 1.5, 0.0);
  const auto ref = make_reference(robot, x0, {}, 0.02, 20);
  const std::vector<ContactMode> stand(20, ContactMode::all_stance(4));
  for (int backend = 0; backend < 2; ++backend) {
    double worst[2] = {0, 0};  // max |f_t| / (mu f_z): the default, then the paper's
    for (int paper = 0; paper < 2; ++paper) {
      MpcSettings s = MpcSettings::control();
      if (paper) s.problem.friction_fraction = 1.0;
      if (backend) s.solver = CeresSettings{.max_iterations = 200};
      Mpc mpc(robot, s);
      const auto sol = mpc.solve(x0, stand, ref);
      ASSERT_TRUE(sol.usable()) << to_string(sol.status) << " " << sol.message;
      for (const auto& u : sol.inputs)
        for (int i = 0; i < 4; ++i) {
          const Vec3 f = u.forces.col(i);
          if (f.z() > 1.0) worst[paper] = std::max(worst[paper], f.head<2>().norm() / (robot.friction * f.z()));
        }
    }
    EXPECT_LE(worst[0], 1.0 + 1e-4) << "backend " << backend;
    EXPECT_GT(worst[1], 1.2) << "backend " << backend << ": the paper's pyramid's corners";
  }
  MpcSettings bad = MpcSettings::control();
  for (double f : {0.0, 1.5, std::nan("")}) {
    bad.problem.friction_fraction = f;
    try {
      Mpc mpc(robot, bad);
      ADD_FAILURE() << "friction_fraction " << f << " accepted";
    } catch (const SettingsError& e) {
      EXPECT_NE(std::string(e.what()).find("MpcProblemSettings::friction_fraction"), std::string::npos) << e.what();
    }
  }
}

TEST(Mpc, ActiveSetOptimumIsFeasibleAndNoWorseThanCeres) {
  const auto robot = load("quadruped.ini");
  MpcSettings qp_settings = MpcSettings::rollout(), ceres_settings = MpcSettings::rollout();
  ceres_settings.solver = CeresSettings{.max_iterations = 200};
  Mpc qp(robot, qp_settings), ceres(robot, ceres_settings);
  mcts::Rng rng(99);
  const MinSwingRule rule{0.2};
  double worst_ratio = 0;
  for (int c = 0; c < 40; ++c) {
    BodyState x0 = standing_state(robot);
    const double speed = 2.0 * rng.uniform01();
    x0.velocity = Vec3(speed + 0.4 * (rng.uniform01() - 0.5), 0.4 * (rng.uniform01() - 0.5), 0.0);
    x0.angular_velocity = Vec3(0.5 * (rng.uniform01() - 0.5), 0.5 * (rng.uniform01() - 0.5), 0.0);
    const auto ref = make_reference(robot, x0, {speed, 0.0, 0.0}, 0.1, 6);
    SwingClock clock = SwingClock::standing(4);
    std::vector<ContactMode> seq, options;
    for (int k = 0; k < 6; ++k) {
      options.clear();
      rule.feasible(clock, options);
      seq.push_back(options[rng.uniform_index(options.size())]);
      clock = clock.after(seq.back(), 0.1);
    }
    const auto a = qp.solve(x0, seq, ref);
    const auto b = ceres.solve(x0, seq, ref);
    ASSERT_EQ(a.status, MpcStatus::ok) << a.message;
    ASSERT_TRUE(b.usable());
    expect_constraints(robot, a, 1e-6);
    EXPECT_LE(a.cost, b.cost * (1 + 1e-6) + 1e-6) << "case " << c;
    worst_ratio = std::max(worst_ratio, b.cost / std::max(a.cost, 1e-9));
  }
  RecordProperty("ceres_over_qp_worst", std::to_string(worst_ratio));
}
