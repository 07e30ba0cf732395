// MPC solve times (Google Benchmark; read the medians of repetitions):
//  BM_RolloutSolve*: the gait planner's rollout problem, 6 x 0.1 s,
//    quadruped, warm-started from a parent's solution (a sequence that shares
//    all but the last steps), disturbed initial states;
//  BM_RolloutCost*: the same solves as the planner makes them (Mpc::solve_cost:
//    the cost alone, no predicted states); BM_RolloutBuild*: the problem's
//    build alone (linearise and condense), the share the QP does not take;
//  BM_ControlSolve*: the controller's problem, 20 x 0.02 s, warm-started from
//    the previous cycle's solution shifted by one step, the state perturbed
//    as in closed loop.
// Counters: solves/s, iterations per solve, mean cost, and the largest
// friction-pyramid violation seen (max(|fx|, |fy|) - mu fz, N; <= 0 holds).
#include <benchmark/benchmark.h>

#include <mcts/rng.hpp>

#include "legged/gait/fixed_gait.hpp"
#include "legged/gait/gait_planner.hpp"
#include "legged/mpc/mpc.hpp"

#ifndef MCTS_GAIT_CONFIG_DIR
#error "MCTS_GAIT_CONFIG_DIR must name examples/config"
#endif

namespace {

using namespace legged;

enum class Solver { active_set, ceres };

const RobotModel& quadruped() {
  static const RobotModel r = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini");
  return r;
}

double cone_violation(const RobotModel& robot, const MpcSolution& s) {
  double worst = -1e300;
  for (std::size_t k = 0; k < s.inputs.size(); ++k)
    for (int i = 0; i < robot.leg_count(); ++i) {
      if (!s.modes[k].stance(i)) continue;
      const Vec3 f = s.inputs[k].forces.col(i);
      worst = std::max(worst, std::max(std::abs(f.x()), std::abs(f.y())) - robot.friction * f.z());
    }
  return worst;
}

// A random contact sequence that obeys the 0.2 s minimum swing from standing.
std::vector<ContactMode> random_sequence(mcts::Rng& rng, std::size_t steps, double dt) {
  const MinSwingRule rule{0.2};
  SwingClock clock = SwingClock::standing(4);
  std::vector<ContactMode> seq, options;
  for (std::size_t k = 0; k < steps; ++k) {
    options.clear();
    rule.feasible(clock, options);
    seq.push_back(options[rng.uniform_index(options.size())]);
    clock = clock.after(seq.back(), dt);
  }
  return seq;
}

struct Case {
  BodyState x0;
  Reference ref;
  std::vector<ContactMode> parent, child;
};

// A start at 0.5..2 m/s with a push-like velocity disturbance, and its
// reference over `steps` steps of `dt` (the speed, then the disturbances,
// drawn in that order).
Case disturbed_start(mcts::Rng& rng, const RobotModel& robot, double dt, int steps) {
  Case k;
  const double speed = 0.5 + 1.5 * rng.uniform01();
  k.x0 = standing_state(robot);
  k.x0.velocity = Vec3(speed + 0.3 * (rng.uniform01() - 0.5), 0.3 * (rng.uniform01() - 0.5), 0.0);
  k.x0.angular_velocity =
      Vec3(0.4 * (rng.uniform01() - 0.5), 0.4 * (rng.uniform01() - 0.5), 0.2 * (rng.uniform01() - 0.5));
  k.ref = make_reference(robot, k.x0, {speed, 0.0, 0.0}, dt, steps);
  return k;
}

// Speeds 0.5..2 m/s, a push-like velocity disturbance, a parent sequence and a
// child that differs in the last two steps.
std::vector<Case> rollout_cases(bool trot) {
  const auto& robot = quadruped();
  mcts::Rng rng(12345);
  std::vector<Case> cases;
  const auto trot_modes = FixedGait::named("trot", robot, 0.4).schedule(0.0, 0.1, 6).modes;
  for (int c = 0; c < 32; ++c) {
    Case k = disturbed_start(rng, robot, 0.1, 6);
    k.parent = trot ? trot_modes : random_sequence(rng, 6, 0.1);
    k.child = k.parent;
    if (!trot) {
      // Re-draw the last two steps feasibly.
      SwingClock clock = SwingClock::standing(4);
      for (std::size_t s = 0; s < 4; ++s) clock = clock.after(k.child[s], 0.1);
      std::vector<ContactMode> options;
      for (std::size_t s = 4; s < 6; ++s) {
        options.clear();
        MinSwingRule{0.2}.feasible(clock, options);
        k.child[s] = options[rng.uniform_index(options.size())];
        clock = clock.after(k.child[s], 0.1);
      }
    }
    cases.push_back(std::move(k));
  }
  return cases;
}

void run_rollouts(benchmark::State& state, bool trot, bool warm,
                  FrictionParameterization friction = FrictionParameterization::smooth, Solver solver = Solver::ceres,
                  bool cost_only = false) {
  const auto& robot = quadruped();
  const auto cases = rollout_cases(trot);
  MpcSettings settings = MpcSettings::rollout();
  if (solver == Solver::ceres) settings.solver = CeresSettings{.friction = friction};
  Mpc mpc(robot, settings);
  std::vector<MpcSolution> parents(cases.size());
  for (std::size_t c = 0; c < cases.size(); ++c) mpc.solve(cases[c].x0, cases[c].parent, cases[c].ref, {}, parents[c]);
  MpcSolution out;
  std::size_t c = 0;
  double iterations = 0, cost = 0, worst = -1e300, solves = 0, failed = 0;
  for (auto _ : state) {
    const Case& k = cases[c];
    if (cost_only) {
      mpc.solve_cost(k.x0, k.child, k.ref, {warm ? &parents[c] : nullptr, 0}, out);
    } else {
      mpc.solve(k.x0, k.child, k.ref, {warm ? &parents[c] : nullptr, 0}, out);
      worst = std::max(worst, cone_violation(robot, out));
    }
    iterations += out.iterations;
    cost += out.cost;
    solves += 1;
    failed += out.usable() ? 0 : 1;
    c = (c + 1) % cases.size();
  }
  state.counters["solves/s"] = benchmark::Counter(solves, benchmark::Counter::kIsRate);
  state.counters["iters"] = iterations / solves;
  state.counters["cost"] = cost / solves;
  if (!cost_only) state.counters["cone_violation_N"] = worst;
  state.counters["failed"] = failed;
}

void BM_RolloutSolveTrotWarm(benchmark::State& s) { run_rollouts(s, true, true); }
void BM_RolloutSolveRandomWarm(benchmark::State& s) { run_rollouts(s, false, true); }
void BM_RolloutSolveRandomCold(benchmark::State& s) { run_rollouts(s, false, false); }
void BM_RolloutSolveRandomWarmBoxBounds(benchmark::State& s) {
  run_rollouts(s, false, true, FrictionParameterization::box);
}
// The exact QP (the default solver): no warm start.
void BM_RolloutSolveTrotActiveSet(benchmark::State& s) {
  run_rollouts(s, true, false, FrictionParameterization::smooth, Solver::active_set);
}
void BM_RolloutSolveRandomActiveSet(benchmark::State& s) {
  run_rollouts(s, false, false, FrictionParameterization::smooth, Solver::active_set);
}
// The rollout problem's build alone (linearise and condense, no solve): the
// share of a solve the QP does not take.
void rollout_builds(benchmark::State& state, bool trot) {
  const auto& robot = quadruped();
  const auto cases = rollout_cases(trot);
  const MpcSettings settings = MpcSettings::rollout();
  CondensedProblem problem(robot, settings.steps, settings.dt, settings.problem);
  std::string why;
  std::size_t c = 0;
  double builds = 0, failed = 0, variables = 0;
  for (auto _ : state) {
    const Case& k = cases[c];
    failed += problem.build(k.x0, k.child, k.ref, why) == MpcStatus::ok ? 0 : 1;
    variables += problem.variables();
    builds += 1;
    c = (c + 1) % cases.size();
  }
  state.counters["builds/s"] = benchmark::Counter(builds, benchmark::Counter::kIsRate);
  state.counters["variables"] = variables / builds;
  state.counters["failed"] = failed;
}
void BM_RolloutBuildTrot(benchmark::State& s) { rollout_builds(s, true); }
void BM_RolloutBuildRandom(benchmark::State& s) { rollout_builds(s, false); }
// The planner's call (Mpc::solve_cost): the same solve, the cost alone.
void BM_RolloutCostTrotActiveSet(benchmark::State& s) {
  run_rollouts(s, true, false, FrictionParameterization::smooth, Solver::active_set, true);
}
void BM_RolloutCostRandomActiveSet(benchmark::State& s) {
  run_rollouts(s, false, false, FrictionParameterization::smooth, Solver::active_set, true);
}
BENCHMARK(BM_RolloutSolveTrotActiveSet)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RolloutCostTrotActiveSet)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RolloutCostRandomActiveSet)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RolloutBuildTrot)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RolloutBuildRandom)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RolloutSolveRandomActiveSet)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RolloutSolveTrotWarm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RolloutSolveRandomWarmBoxBounds)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RolloutSolveRandomWarm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RolloutSolveRandomCold)->Unit(benchmark::kMicrosecond);

// Closed-loop-like: trot at 1 m/s; each cycle starts from the previous plan's
// next state plus noise, the schedule advanced by one 0.02 s step.
void control_solves(benchmark::State& state, Solver solver, const RobotModel& robot = quadruped(), int steps = 20) {
  MpcSettings settings = MpcSettings::control();
  settings.steps = steps;
  if (solver == Solver::ceres) settings.solver = CeresSettings{};
  Mpc mpc(robot, settings);
  const auto gait = FixedGait::named("trot", robot, 0.4);
  mcts::Rng rng(7);
  BodyState x = standing_state(robot);
  x.velocity.x() = 1.0;
  const VelocityCommand cmd{1.0, 0.0, 0.0};
  MpcSolution sol;
  Reference ref;
  double t = 0, iterations = 0, cost = 0, worst = -1e300, solves = 0, failed = 0;
  bool have = false;
  for (auto _ : state) {
    make_reference(robot, x, cmd, 0.02, steps, {}, ref);
    const auto modes = gait.schedule(t, 0.02, static_cast<std::size_t>(steps)).modes;
    mpc.solve(x, modes, ref, {have ? &sol : nullptr, 1}, sol);
    iterations += sol.iterations;
    cost += sol.cost;
    solves += 1;
    failed += sol.usable() ? 0 : 1;
    worst = std::max(worst, cone_violation(robot, sol));
    if (sol.usable()) {
      have = true;
      x = sol.states[1];
      x.velocity +=
          Vec3(0.02 * (rng.uniform01() - 0.5), 0.02 * (rng.uniform01() - 0.5), 0.02 * (rng.uniform01() - 0.5));
      x.angular_velocity += Vec3(0.05 * (rng.uniform01() - 0.5), 0.05 * (rng.uniform01() - 0.5), 0.0);
    }
    t += 0.02;
  }
  state.counters["solves/s"] = benchmark::Counter(solves, benchmark::Counter::kIsRate);
  state.counters["iters"] = iterations / solves;
  state.counters["cost"] = cost / solves;
  state.counters["cone_violation_N"] = worst;
  state.counters["failed"] = failed;
}
void BM_ControlSolveTrotWarm(benchmark::State& s) { control_solves(s, Solver::ceres); }
void BM_ControlSolveTrotActiveSet(benchmark::State& s) { control_solves(s, Solver::active_set); }
BENCHMARK(BM_ControlSolveTrotWarm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ControlSolveTrotActiveSet)->Unit(benchmark::kMicrosecond);

// Scaling: the control solve (exact QP) against the horizon (steps of
// 0.02 s) and the legs (3: tripod.ini, 4: quadruped.ini, 6: hexapod.ini):
// 32 cases cycled, each a trot at a random phase, 0.5-2 m/s, from a
// disturbed state (not chained: a short horizon's closed loop need not be
// stable). Args: legs, steps.
void BM_ControlSolveScaling(benchmark::State& state) {
  static const RobotModel tripod = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/tripod.ini");
  static const RobotModel hexapod = RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/hexapod.ini");
  const auto legs = state.range(0);
  const RobotModel& robot = legs == 3 ? tripod : legs == 6 ? hexapod : quadruped();
  const int steps = static_cast<int>(state.range(1));
  MpcSettings settings = MpcSettings::control();
  settings.steps = steps;
  Mpc mpc(robot, settings);
  const auto gait = FixedGait::named("trot", robot);
  mcts::Rng rng(99);
  std::vector<Case> cases;
  for (int c = 0; c < 32; ++c) {
    Case k = disturbed_start(rng, robot, 0.02, steps);
    k.child = gait.schedule(gait.period * rng.uniform01(), 0.02, static_cast<std::size_t>(steps)).modes;
    cases.push_back(std::move(k));
  }
  MpcSolution out;
  std::size_t c = 0;
  double iterations = 0, solves = 0, failed = 0;
  for (auto _ : state) {
    const Case& k = cases[c];
    mpc.solve(k.x0, k.child, k.ref, {}, out);
    iterations += out.iterations;
    solves += 1;
    failed += out.usable() ? 0 : 1;
    c = (c + 1) % cases.size();
  }
  state.counters["iters"] = iterations / solves;
  state.counters["failed"] = failed;
  state.counters["variables"] = mpc.problem().variables();
}
BENCHMARK(BM_ControlSolveScaling)
    ->ArgsProduct({{3, 4, 6}, {10, 20, 40}})
    ->ArgNames({"legs", "steps"})
    ->Unit(benchmark::kMicrosecond);

// The plans bench/python_overhead.py makes from Python, made from C++: the
// same 20 cases (standing, the velocity pushed by up to 0.3 m/s from
// mcts::Rng(1)'s draws in the same order, forward commands 0-2.5 m/s), the
// paper's horizon, no tree reuse. An iteration plans all 20; counters: the
// mean plan time (s) and the mean cost (equal to the Python run's: the same
// plans).
void BM_PlanPythonCases(benchmark::State& state) {
  const RobotModel& robot = quadruped();
  PlannerSettings settings;
  settings.reuse_tree = false;
  GaitPlanner planner(robot, settings);
  const SwingClock clock = SwingClock::standing(robot.leg_count());
  constexpr int count = 20;
  mcts::Rng rng(1);
  std::vector<std::pair<BodyState, VelocityCommand>> cases;
  for (int k = 0; k < count; ++k) {
    BodyState x = standing_state(robot);
    x.velocity.x() = 0.6 * rng.uniform01() - 0.3;
    x.velocity.y() = 0.6 * rng.uniform01() - 0.3;
    cases.emplace_back(x, VelocityCommand{.vx = 2.5 * k / (count - 1)});
  }
  Plan out;
  double cost = 0, plans = 0;
  for (auto _ : state) {
    for (const auto& [x, command] : cases) {
      planner.plan_into(x, clock, command, {}, out);
      cost += out.cost;
      plans += 1;
    }
  }
  state.counters["plan_s"] =
      benchmark::Counter(count, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["mean_cost"] = cost / plans;
}
BENCHMARK(BM_PlanPythonCases)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
