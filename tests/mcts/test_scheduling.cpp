// The paper's default policies (Lcb, ExpandAll, RandomRollouts, MeanBackup)
// find the brute-force optimum of small scheduling instances.
#include <gtest/gtest.h>

#include <mcts/mcts.hpp>

#include "domains/scheduling.hpp"

namespace {

namespace sch = examples::scheduling;

TEST(Scheduling, BruteForceIsTheOptimumOfTheDomain) {
  sch::Domain d({{3, 2, 1}, {1, 1, 5}, {2, 10, 1}});
  // Order 1, 0, 2: job 1 ends at 1 (on time), job 0 at 4 (2 late, w 1), job 2 at 6 (on time) = 2.
  EXPECT_DOUBLE_EQ(d.cost_of({1, 0, 2}), 2.0);
  EXPECT_DOUBLE_EQ(d.brute_force_optimum(), 2.0);
}

struct Outcome {
  int found = 0;
  double mean_ratio = 0;
};

// The paper's policies on `instances` seeded random instances of n jobs. The
// exploration constant is in cost units (costs here are ~30..300).
Outcome solve_instances(std::size_t n, int instances, double exploration, std::uint64_t iterations) {
  Outcome out;
  for (int inst = 1; inst <= instances; ++inst) {
    sch::Domain d(sch::random_instance(n, static_cast<std::uint64_t>(inst)));
    const double optimum = d.brute_force_optimum();
    // The paper's raw LCB: c in cost units, no scaling.
    mcts::Search<sch::Domain> s(
        d,
        mcts::Options{.exploration = exploration, .rollouts_per_node = 9, .seed = 7, .normalize_exploration = false});
    const auto r = s.run(sch::State{}, mcts::Budget{.max_iterations = iterations, .stop_at_full_depth = false});
    EXPECT_EQ(r.actions.size(), n);
    const double cost = d.cost_of(r.actions);
    // At full depth a rollout is exact: the reported cost is the path's cost
    // (up to the rounding of summing the same value many times).
    EXPECT_NEAR(r.cost, cost, 1e-9 * cost);
    EXPECT_GE(cost, optimum * (1 - 1e-12));
    if (cost <= optimum * (1 + 1e-12)) ++out.found;
    out.mean_ratio += (optimum > 0 ? cost / optimum : 1.0) / instances;
  }
  return out;
}

TEST(Scheduling, DefaultPoliciesFindTheOptimumOfSmallInstances) {
  const auto o = solve_instances(4, 20, 100.0, 300);
  EXPECT_EQ(o.found, 20) << "optimum found on " << o.found << " of 20 four-job instances";
}

// Mean backup recommends by average cost, which is not always the minimum: on
// six jobs (720 orders) the optimum is found most of the time and the rest
// stay close (measured 16 of 20, mean ratio 1.0067).
TEST(Scheduling, DefaultPoliciesCloseToTheOptimumOfLargerInstances) {
  const auto o = solve_instances(6, 20, 200.0, 2000);
  EXPECT_GE(o.found, 14) << "optimum found on " << o.found << " of 20 six-job instances";
  EXPECT_LE(o.mean_ratio, 1.02);
}

// The best evaluated sequence (the domain records its rollouts): a real
// order whose cost is the reported value, no worse than the recommended
// path, the brute-force optimum on four jobs, the same for any thread count.
TEST(Scheduling, BestEvaluatedIsARealSequenceAndTheOptimumOfSmallInstances) {
  static_assert(mcts::DomainRecordsRollouts<sch::Domain>);
  int found = 0;
  for (int inst = 1; inst <= 20; ++inst) {
    sch::Domain d(sch::random_instance(4, static_cast<std::uint64_t>(inst)));
    const mcts::Budget budget{.max_iterations = 30};
    mcts::Search<sch::Domain> one(d, mcts::Options{.seed = 3});
    mcts::Search<sch::Domain> two(d, mcts::Options{.seed = 3, .threads = 2});
    const auto r = one.run(sch::State{}, budget);
    const auto r2 = two.run(sch::State{}, budget);
    ASSERT_EQ(r.best_evaluated.size(), 4u);
    EXPECT_NEAR(d.cost_of(r.best_evaluated), r.best_evaluated_value, 1e-12 * r.best_evaluated_value);
    EXPECT_LE(r.best_evaluated_value, d.cost_of(r.actions));
    EXPECT_EQ(r.best_evaluated, r2.best_evaluated);
    EXPECT_EQ(r.best_evaluated_value, r2.best_evaluated_value);
    if (r.best_evaluated_value <= d.brute_force_optimum()) ++found;
  }
  EXPECT_EQ(found, 20);
}

// A client's own domain, written only against the README, with costs in
// the hundreds, searched with the default Options and Budget: the search
// spends its budget and scales exploration to the costs, so both selection
// policies recommend paths close to the brute-force optimum (Ucb1 on
// rewards = -cost). Five steps of six actions (7,776 sequences), the cost
// of a step a seeded random function of the step, the action before and
// the action (0-300).
struct RandomChain {
  struct State {
    int depth = 0;
    int last = 0;
    double cost = 0;
  };
  using Action = int;
  std::vector<double> table;  // [depth][last][action]
  double sign = 1;            // +1: values are costs (Lcb), -1: rewards (Ucb1)

  explicit RandomChain(std::uint64_t seed) : table(5 * 6 * 6) {
    mcts::Rng g(seed);
    for (double& x : table) x = 300.0 * g.uniform01() * g.uniform01();
  }
  void actions(const State& s, std::vector<Action>& out) const {
    if (s.depth < 5)
      for (int a = 0; a < 6; ++a) out.push_back(a);
  }
  State apply(const State& s, const Action& a) const {
    return {s.depth + 1, a, s.cost + table[static_cast<std::size_t>((s.depth * 6 + s.last) * 6 + a)]};
  }
  double rollout(const State& s, mcts::Rng& rng) const {
    State t = s;
    while (t.depth < 5) t = apply(t, static_cast<int>(rng.uniform_index(6)));
    return sign * t.cost;
  }
  double cost_of(const std::vector<int>& seq) const {
    State t;
    for (int a : seq) t = apply(t, a);
    return t.cost;
  }
};

TEST(GenericDefaults, BothPoliciesFindNearOptimaOfDomainsInCostUnits) {
  double mean_lcb = 0, mean_ucb = 0, worst = 0;
  const int instances = 30;
  for (int inst = 0; inst < instances; ++inst) {
    RandomChain costs(100 + static_cast<std::uint64_t>(inst)), rewards = costs;
    rewards.sign = -1;
    double best = 1e300, worst_sequence = 0;
    std::vector<int> seq(5);
    for (int code = 0; code < 7776; ++code) {
      for (int k = 0, c = code; k < 5; ++k, c /= 6) seq[static_cast<std::size_t>(k)] = c % 6;
      best = std::min(best, costs.cost_of(seq));
      worst_sequence = std::max(worst_sequence, costs.cost_of(seq));
    }
    mcts::Search<RandomChain> lcb(costs);
    mcts::Search<RandomChain, mcts::Ucb1> ucb(rewards);
    const auto a = lcb.run(RandomChain::State{}, mcts::Budget{});
    const auto b = ucb.run(RandomChain::State{}, mcts::Budget{});
    ASSERT_EQ(a.iterations, mcts::Budget{}.max_iterations);  // the budget is spent, not cut at full depth
    ASSERT_EQ(a.actions.size(), 5u);
    ASSERT_EQ(b.actions.size(), 5u);
    // How far above the optimum, as a fraction of the spread of all sequences.
    const double ea = (costs.cost_of(a.actions) - best) / (worst_sequence - best);
    const double eb = (costs.cost_of(b.actions) - best) / (worst_sequence - best);
    mean_lcb += ea / instances;
    mean_ucb += eb / instances;
    worst = std::max({worst, ea, eb});
  }
  // Measured: 0.42 % on average for both, 5.6 % at worst.
  EXPECT_LT(mean_lcb, 0.01);
  EXPECT_LT(mean_ucb, 0.01);
  EXPECT_LT(worst, 0.08);
  // The paper's raw c = 1.5 and its stop at full depth, against these costs,
  // recorded beside it (the reason for the change of defaults).
  RandomChain costs(100);
  mcts::Search<RandomChain> raw(
      costs, mcts::Options{.exploration = 1.5, .rollouts_per_node = 9, .normalize_exploration = false});
  const auto c = raw.run(RandomChain::State{}, mcts::Budget{.stop_at_full_depth = true});
  RecordProperty("paper_raw_iterations", std::to_string(c.iterations));
}

}  // namespace
