// The MCTS gait planner against physics and against the exhaustive optimum.
#include <gtest/gtest.h>

#include <cmath>

#include "legged/gait/fixed_gait.hpp"
#include "legged/gait/gait_planner.hpp"
#include "../../src/legged/gait/gait_domain.hpp"

namespace {

using namespace legged;

RobotModel load(const char* name) { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR "/") + name); }

// Small budgets keep the suite fast: each MPC solve is ~0.3-1.5 ms.
PlannerSettings small(int horizon, std::uint64_t iterations, std::size_t rollouts = 3) {
  PlannerSettings s;
  s.horizon = horizon;
  s.search.rollouts_per_node = rollouts;
  s.budget = {.max_iterations = iterations, .stop_at_full_depth = true};
  return s;
}

// The per-plan cache: what was stored is found, a key keeps its first value,
// clear() forgets everything, and growing (past half full) loses nothing.
TEST(SequenceCache, StoresFindsForgetsAndGrows) {
  detail::SequenceCache c;
  EXPECT_EQ(c.find(42), nullptr);
  std::vector<std::uint64_t> keys;
  for (std::uint64_t k = 0; k < 5000; ++k)
    keys.push_back((k * 2654435761ULL) ^ (k << 40));  // spread and clustered bits
  for (std::size_t i = 0; i < keys.size(); ++i) c.insert(keys[i], static_cast<double>(i));
  EXPECT_EQ(c.size(), keys.size());
  EXPECT_GE(c.capacity(), keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const double* v = c.find(keys[i]);
    ASSERT_NE(v, nullptr) << i;
    EXPECT_EQ(*v, static_cast<double>(i));
  }
  c.insert(keys[7], -1.0);
  EXPECT_EQ(*c.find(keys[7]), 7.0);
  EXPECT_EQ(c.find(keys.back() + 1), nullptr);
  const std::size_t capacity = c.capacity();
  c.clear();
  EXPECT_EQ(c.size(), 0u);
  EXPECT_EQ(c.capacity(), capacity);  // storage kept
  for (std::uint64_t k : keys) EXPECT_EQ(c.find(k), nullptr);
  c.insert(keys[3], 9.0);
  EXPECT_EQ(*c.find(keys[3]), 9.0);
  EXPECT_EQ(c.find(keys[4]), nullptr);
}

TEST(GaitPlanner, WideRobotsShareOneRolloutBudgetPerExpansion) {
  const PlannerSettings p;
  // Up to four legs the cap (n_sim x 16) never binds: 2^4 modes.
  EXPECT_EQ(p.expansion_rollouts(load("quadruped.ini")), 16 * p.search.rollouts_per_node);
  EXPECT_EQ(p.expansion_rollouts(load("tripod.ini")), 16 * p.search.rollouts_per_node);
  EXPECT_EQ(p.expansion_rollouts(load("hexapod.ini")), 16u);
  PlannerSettings q = p;
  q.rollouts_per_expansion = 40;
  EXPECT_EQ(q.expansion_rollouts(load("hexapod.ini")), 40u);
  q.rollouts_per_expansion = -1;
  EXPECT_EQ(q.expansion_rollouts(load("hexapod.ini")), 0u);  // no cap
  // The search's own field is this setting's to set: refused, named.
  q = p;
  q.search.rollouts_per_expansion = 5;
  try {
    q.validate();
    ADD_FAILURE() << "accepted";
  } catch (const legged::SettingsError& e) {
    EXPECT_EQ(e.field(), "PlannerSettings::search.rollouts_per_expansion");
  }
  // A plan without an iteration bound (mcts::Budget's 0: no limit) is
  // refused, named: it searched for seconds without a word.
  for (const std::uint64_t iterations : {std::uint64_t{0}, std::uint64_t{100'001}}) {
    q = p;
    q.budget.max_iterations = iterations;
    try {
      q.validate();
      ADD_FAILURE() << iterations << " iterations accepted";
    } catch (const legged::SettingsError& e) {
      EXPECT_EQ(e.field(), "PlannerSettings::budget.max_iterations");
    }
  }
  // On the hexapod walking at 0.5 and 1.0 m/s (the default search: 6 steps,
  // 20 expansions, n_sim 9) the plans of the capped, batched search cost
  // within 10 % of the uncapped search's on average, for under half the
  // solves (1.06 here; 1.02 with the paper's velocity weights and R_c 30,
  // the defaults before issue 23's tracking change; in closed loop, walk --robot hexapod.ini 6 s, the
  // capped search's MPC cost is 5-11 % higher at 0.5 and 1.0 m/s for a
  // twelfth to a sixteenth of the plan time, 10-11 ms against 116-164 ms).
  const auto hex = load("hexapod.ini");
  PlannerSettings capped, uncapped = capped;
  uncapped.rollouts_per_expansion = -1;
  uncapped.expansion_batch = -1;
  EXPECT_EQ(capped.expansion_children(hex), 6u);
  EXPECT_EQ(capped.expansion_children(load("quadruped.ini")), 0u);
  EXPECT_EQ(uncapped.expansion_children(hex), 0u);
  double ratio = 0;
  for (const double v : {0.5, 1.0}) {
    GaitPlanner a(hex, capped), b(hex, uncapped);
    BodyState s = standing_state(hex);
    s.velocity.x() = v;
    const Plan pa = a.plan(s, SwingClock::standing(6), {v, 0, 0}), pb = b.plan(s, SwingClock::standing(6), {v, 0, 0});
    EXPECT_LT(pa.stats.mpc_solves, pb.stats.mpc_solves / 2) << pa.stats.mpc_solves << " vs " << pb.stats.mpc_solves;
    ratio += pa.cost / pb.cost / 2;
  }
  EXPECT_LT(ratio, 1.10);
}

TEST(GaitPlanner, SettledRobotAtZeroSpeedStands) {
  const auto robot = load("quadruped.ini");
  GaitPlanner planner(robot, small(3, 5));
  const auto plan = planner.plan(standing_state(robot), SwingClock::standing(4), {});
  for (const auto& m : plan.schedule.modes) EXPECT_EQ(m, ContactMode::all_stance(4)) << m;
  EXPECT_LT(plan.cost, 1e-6);
  EXPECT_EQ(plan.stats.failed_solves, 0u);
}

TEST(GaitPlanner, PlansObeyTheMinimumSwingIncludingLegsInTheAir) {
  const auto robot = load("quadruped.ini");
  GaitPlanner planner(robot, small(4, 4));
  BodyState x = standing_state(robot);
  x.velocity.x() = 1.0;
  // Legs 0 and 3 lifted 0.1 s ago: they must stay up one more 0.1 s step.
  const SwingClock clock{ContactMode::parse("0110"), {0.1, 0, 0, 0.1, 0, 0}};
  const auto plan = planner.plan(x, clock, {1.0, 0, 0});
  ASSERT_EQ(plan.schedule.modes.size(), 4u);
  EXPECT_FALSE(plan.schedule.modes[0].stance(0));
  EXPECT_FALSE(plan.schedule.modes[0].stance(3));
  EXPECT_TRUE(MinSwingRule{0.2}.allows(clock, plan.schedule.modes, 0.1));
  EXPECT_GT(plan.stats.mpc_solves, 0u);
}

TEST(GaitPlanner, SteppingBeatsStandingAndTrotAtSpeed) {
  const auto robot = load("quadruped.ini");
  GaitPlanner planner(robot, small(4, 6));
  BodyState x = standing_state(robot);
  x.velocity.x() = 1.5;
  const auto plan = planner.plan(x, SwingClock::standing(4), {1.5, 0, 0});
  const double stand = planner.evaluate(std::vector<ContactMode>(4, ContactMode::all_stance(4)));
  const double trot = planner.evaluate(FixedGait::named("trot", robot, 0.4).schedule(0.0, 0.1, 4).modes);
  EXPECT_LT(plan.cost, stand);
  EXPECT_LE(plan.cost, trot);
}

// On a two-step horizon (at most 256 sequences) the planner's answer is the
// exhaustive optimum on most cases and close on the rest.
TEST(GaitPlanner, ReachesTheEnumerationOptimumOnAShortHorizon) {
  const auto robot = load("quadruped.ini");
  PlannerSettings settings = small(2, 20, 9);
  settings.max_reach = -1;  // the minimum-swing rule alone: 81 sequences
  settings.min_stance_legs = -1;
  int exact = 0;
  double ratio = 0;
  const std::vector<std::pair<double, double>> cases{{0.5, 0.0}, {1.0, 0.2}, {1.5, -0.3}, {2.0, 0.4}, {2.5, 0.0}};
  for (const auto& [speed, push] : cases) {
    BodyState x = standing_state(robot);
    x.velocity = Vec3(speed, push, 0.0);  // a lateral push as an initial velocity
    const VelocityCommand cmd{speed, 0, 0};
    GaitPlanner planner(robot, settings);
    const auto plan = planner.plan(x, SwingClock::standing(4), cmd);
    const auto best = enumerate_optimum(robot, settings, x, SwingClock::standing(4), cmd);
    // From standing, a leg that lifts at step 1 stays up at step 2: sum_k C(4,k) 2^(4-k) = 3^4.
    ASSERT_EQ(best.sequences, 81u);
    EXPECT_GE(plan.cost, best.cost - 1e-6 * best.cost) << "nothing beats the enumeration";
    if (plan.cost <= best.cost * (1 + 1e-9)) ++exact;
    ratio += plan.cost / best.cost / cases.size();
  }
  EXPECT_GE(exact, 4) << exact << " of " << cases.size() << " exact";
  EXPECT_LE(ratio, 1.05);
}

// The reach rule: no plan keeps a stance foot further than the reach from
// its hip (hips on the reference pose) where reach and support can both be
// met; it prunes the enumeration at speed and nothing when standing still.
TEST(GaitPlanner, StanceFeetStayWithinReach) {
  const auto robot = load("quadruped.ini");
  for (double speed : {0.0, 0.5, 1.0}) {
    PlannerSettings settings = small(3, 20, 3);
    BodyState x = standing_state(robot);
    x.velocity = Vec3(speed, 0, 0);
    const VelocityCommand cmd{speed, 0, 0};
    GaitPlanner planner(robot, settings);
    const auto plan = planner.plan(x, SwingClock::standing(4), cmd);
    // Replay the plan: feet stand where they landed (the reference foothold).
    const auto ref = make_reference(robot, x, cmd, settings.dt, settings.horizon);
    const double reach = 0.8 * std::sqrt(std::pow(robot.upper_length + robot.lower_length, 2) -
                                         std::pow(robot.nominal_height - robot.foot_radius, 2));
    Feet feet = x.feet;
    ContactMode before = ContactMode::all_stance(4);
    for (std::size_t k = 0; k < plan.schedule.modes.size(); ++k) {
      const ContactMode m = plan.schedule.modes[k];
      for (int i = 0; i < 4; ++i) {
        if (!m.stance(i)) continue;
        if (!before.stance(i)) feet.col(i) = ref.steps[k].feet.col(i);
        const Vec3 hip =
            ref.steps[k + 1].position + ref.steps[k + 1].rotation * robot.legs[static_cast<std::size_t>(i)].hip;
        EXPECT_LE((feet.col(i) - hip).head<2>().norm(), reach + 1e-9)
            << "speed " << speed << " step " << k << " leg " << i;
      }
      before = m;
    }
    PlannerSettings off = settings;
    off.max_reach = -1;
    const auto pruned = enumerate_optimum(robot, settings, x, SwingClock::standing(4), cmd);
    const auto all = enumerate_optimum(robot, off, x, SwingClock::standing(4), cmd);
    if (speed < 1.0)
      EXPECT_EQ(pruned.sequences, all.sequences);  // 0.15 m in 0.3 s: all in reach
    else
      EXPECT_LT(pruned.sequences, all.sequences) << "speed " << speed;
    EXPECT_GE(pruned.cost, all.cost - 1e-9) << "a rule can only remove sequences";
  }
}

// Support: at least two legs down at every step of every plan and of every
// enumerated sequence, even where the reach rule must give way for it (from
// standing with the body already at 2.5 m/s, every foot is soon out of reach
// while the lifted ones may not land yet).
TEST(GaitPlanner, AtLeastTwoLegsCarryTheBody) {
  for (const char* name : {"quadruped.ini", "tripod.ini"}) {
    const auto robot = load(name);
    const int n = robot.leg_count();
    for (double speed : {0.5, 2.5}) {
      const PlannerSettings settings = small(3, 20, 3);
      BodyState x = standing_state(robot);
      x.velocity = Vec3(speed, 0, 0);
      GaitPlanner planner(robot, settings);
      const auto plan = planner.plan(x, SwingClock::standing(n), {speed, 0, 0});
      for (const auto& m : plan.schedule.modes) EXPECT_GE(m.stance_count(), 2) << name << " " << speed << ": " << m;
      const auto best = enumerate_optimum(robot, settings, x, SwingClock::standing(n), {speed, 0, 0});
      for (const auto& m : best.best) EXPECT_GE(m.stance_count(), 2) << name << " " << speed << ": " << m;
    }
  }
  PlannerSettings too_many;
  too_many.min_stance_legs = 5;
  EXPECT_THROW(GaitPlanner(load("quadruped.ini"), too_many), std::invalid_argument);
}

// Where the support rule makes the reach rule give way (the body at 2.5 m/s
// over feet that stood still), a sequence pays reach_cost for each leg and
// step that a stance foot stays beyond the reach, counted here by replaying
// the sequence against the reference; where every foot is in reach (at rest)
// the cost changes no plan.
TEST(GaitPlanner, AStanceFootBeyondReachPaysEachStep) {
  const auto robot = load("quadruped.ini");
  const double reach = robot.reach_limit();
  for (double speed : {0.0, 2.5}) {
    PlannerSettings free = small(3, 20, 3), charged = free;
    free.reach_cost = 0;
    charged.reach_cost = 1000;
    BodyState x = standing_state(robot);
    x.velocity = Vec3(speed, 0, 0);
    const VelocityCommand cmd{speed, 0, 0};
    GaitPlanner a(robot, free), b(robot, charged);
    const auto pa = a.plan(x, SwingClock::standing(4), cmd);
    const auto pb = b.plan(x, SwingClock::standing(4), cmd);
    // Every leg down at every step: the feet stay where they stood.
    const std::vector<ContactMode> stand(3, ContactMode::all_stance(4));
    const auto ref = make_reference(robot, x, cmd, a.settings().dt, 3);
    int over = 0;
    for (std::size_t k = 0; k < stand.size(); ++k)
      for (int i = 0; i < 4; ++i) {
        const Vec3 hip =
            ref.steps[k + 1].position + ref.steps[k + 1].rotation * robot.legs[static_cast<std::size_t>(i)].hip;
        if ((x.feet.col(i) - hip).head<2>().norm() > reach) ++over;
      }
    EXPECT_NEAR(b.evaluate(stand) - a.evaluate(stand), 1000.0 * over, 1e-6 * a.evaluate(stand)) << "speed " << speed;
    if (speed == 0.0) {
      EXPECT_EQ(over, 0);
      EXPECT_EQ(pa.schedule.modes, pb.schedule.modes);
      EXPECT_DOUBLE_EQ(pa.cost, pb.cost);
    } else {
      EXPECT_GT(over, 0) << "0.75 m in 0.3 s: the feet fall behind";
    }
  }
  PlannerSettings bad;
  bad.reach_cost = -1;
  EXPECT_THROW(GaitPlanner(robot, bad), SettingsError);
}

TEST(GaitPlanner, SameSeedSamePlanForAnyThreadCount) {
  const auto robot = load("quadruped.ini");
  BodyState x = standing_state(robot);
  x.velocity = Vec3(1.2, 0.1, 0.0);
  Plan one;
  for (std::size_t threads : {1u, 2u}) {
    PlannerSettings s = small(3, 3);
    s.search.threads = threads;
    s.search.seed = 11;
    GaitPlanner planner(robot, s);
    const auto plan = planner.plan(x, SwingClock::standing(4), {1.2, 0, 0});
    if (threads == 1) {
      one = plan;
    } else {
      EXPECT_EQ(plan.schedule.modes, one.schedule.modes);
      EXPECT_EQ(plan.cost, one.cost);
      EXPECT_EQ(plan.stats.iterations, one.stats.iterations);
    }
  }
}

TEST(GaitPlanner, TripodPlansWithNoCodeChange) {
  const auto robot = load("tripod.ini");
  GaitPlanner planner(robot, small(3, 4));
  BodyState x = standing_state(robot);
  x.velocity.x() = 0.5;
  const auto plan = planner.plan(x, SwingClock::standing(3), {0.5, 0, 0});
  ASSERT_EQ(plan.schedule.modes.size(), 3u);
  for (const auto& m : plan.schedule.modes) EXPECT_EQ(m.legs(), 3);
  EXPECT_TRUE(std::isfinite(plan.cost));
  EXPECT_EQ(plan.stats.failed_solves, 0u);
}

TEST(GaitPlanner, BadInputThrowsWithAReason) {
  const auto robot = load("quadruped.ini");
  GaitPlanner planner(robot, small(2, 2));
  BodyState x = standing_state(robot);
  x.position.z() = std::nan("");
  EXPECT_THROW(planner.plan(x, SwingClock::standing(4), {}), std::invalid_argument);
  EXPECT_THROW(planner.plan(standing_state(robot), SwingClock::standing(3), {}), std::invalid_argument);
  PlannerSettings bad = small(2, 2);
  bad.horizon = 0;
  EXPECT_THROW(GaitPlanner(robot, bad), std::invalid_argument);
}

}  // namespace

namespace {

TEST(GaitPlanner, ReusesTheTreeAfterTheExecutedStep) {
  const auto robot = load("quadruped.ini");
  GaitPlanner planner(robot, small(3, 6));
  BodyState x = standing_state(robot);
  x.velocity.x() = 1.0;
  const VelocityCommand cmd{1.0, 0, 0};
  const auto first = planner.plan(x, SwingClock::standing(4), cmd);
  EXPECT_FALSE(first.stats.reused_tree);
  // The robot did what the first step said for 0.1 s.
  const SwingClock next = SwingClock::standing(4).after(first.schedule.modes.front(), 0.1);
  x.position.x() += 0.1;
  const auto second = planner.plan(x, next, cmd);
  EXPECT_TRUE(second.stats.reused_tree);
  ASSERT_EQ(second.schedule.modes.size(), 3u);
  EXPECT_TRUE(MinSwingRule{0.2}.allows(next, second.schedule.modes, 0.1));
  EXPECT_TRUE(std::isfinite(second.cost));
  // A contact mode other than the one planned: start afresh.
  const SwingClock other = SwingClock::standing(4);
  if (!(other.mode == first.schedule.modes.front())) {
    const auto third = planner.plan(x, other, cmd);
    EXPECT_FALSE(third.stats.reused_tree);
  }
}

// reuse_max_velocity_error: a robot pushed off its predicted velocity plans
// from a fresh tree; one within the bound (a huge bound here) keeps it.
TEST(GaitPlanner, DropsTheTreeWhenTheVelocityLeavesThePrediction) {
  const auto robot = load("quadruped.ini");
  for (const double bound : {0.2, 100.0}) {
    PlannerSettings s = small(3, 6);
    s.reuse_max_velocity_error = bound;
    GaitPlanner planner(robot, s);
    BodyState x = standing_state(robot);
    x.velocity.x() = 1.0;
    const VelocityCommand cmd{1.0, 0, 0};
    const auto first = planner.plan(x, SwingClock::standing(4), cmd);
    const SwingClock next = SwingClock::standing(4).after(first.schedule.modes.front(), 0.1);
    x.position.x() += 0.1;
    x.velocity.y() = 0.8;  // pushed sideways: the MPC predicted ~0
    const auto second = planner.plan(x, next, cmd);
    EXPECT_EQ(second.stats.reused_tree, bound > 1.0) << bound;
    EXPECT_TRUE(std::isfinite(second.cost));
  }
  PlannerSettings bad = small(3, 6);
  bad.reuse_max_velocity_error = std::nan("");
  EXPECT_THROW(GaitPlanner(robot, bad), std::invalid_argument);
}

}  // namespace
