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
    mcts::Search<sch::Domain> s(d, mcts::Options{.exploration = exploration, .rollouts_per_node = 9, .seed = 7});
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

}  // namespace
