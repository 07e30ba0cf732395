// The selection formulas, averaging and backup against numbers computed by
// hand on a tiny tree (values in test_domains::Tiny).
#include <gtest/gtest.h>

#include <cmath>

#include "mcts/test_domains.hpp"

namespace {

using test_domains::Tiny;

// Find the created child of `id` reached by `action`.
template <class Tree>
mcts::NodeId child(const Tree& tree, mcts::NodeId id, int action) {
  for (mcts::NodeId c : tree.children(id))
    if (tree.action(c) == action) return c;
  ADD_FAILURE() << "no child " << action;
  return mcts::no_node;
}

TEST(Policies, LcbIsMeanMinusScaledConfidence) {
  const mcts::Stats child{.value_sum = 20.0, .visits = 6};
  // 20/6 - 1.5 * sqrt(ln 8 / 6) = 3.333333 - 1.5 * 0.588705
  EXPECT_NEAR(mcts::Lcb::bound(child, 8, 1.5), 20.0 / 6.0 - 1.5 * std::sqrt(std::log(8.0) / 6.0), 1e-12);
  EXPECT_NEAR(mcts::Lcb::bound(child, 8, 1.5), 2.450276, 1e-6);
  // Lcb prefers the lower bound; Ucb1 the upper one.
  EXPECT_DOUBLE_EQ(mcts::Lcb{}.priority(child, 8, 1.5), -mcts::Lcb::bound(child, 8, 1.5));
  EXPECT_NEAR(mcts::Ucb1::bound(child, 8, 1.5), 20.0 / 6.0 + 1.5 * 0.588705, 1e-6);
  // With one parent visit log N = 0: the bound is the mean.
  EXPECT_DOUBLE_EQ(mcts::Lcb::bound(child, 1, 1.5), child.mean());
}

TEST(Policies, BackupSigns) {
  EXPECT_DOUBLE_EQ(mcts::MeanBackup{}.to_parent(2.5), 2.5);
  EXPECT_DOUBLE_EQ(mcts::NegamaxBackup{}.to_parent(2.5), -2.5);
}

// Lcb, ExpandAll, 2 rollouts per node, c = 1, mean backup.
//  it 1: root expanded: "0" (4, n=2), "1" (6, n=2); root 20 / 4.
//  it 2: LCB("0") = 4 - sqrt(ln4/2) = 3.1674 < LCB("1") = 5.1674 -> expand "0":
//        "00" (5, n=2), "01" (1, n=2); "0": 8+12 = 20 / 6; root 32 / 8.
//  it 3: root: LCB("0") = 20/6 - sqrt(ln8/6) = 2.7446 < LCB("1") = 6 - sqrt(ln8/2) = 4.9803;
//        at "0": LCB("00") = 5 - sqrt(ln6/2) = 4.0535 > LCB("01") = 0.0535 -> "01",
//        which is terminal: the paper's rule stops here.
TEST(Policies, HandComputedTreeWithPaperStoppingRule) {
  mcts::Search<Tiny> search(Tiny{}, mcts::Options{.exploration = 1.0, .rollouts_per_node = 2, .seed = 1, .threads = 1});
  const auto r = search.run(std::string{}, mcts::Budget{.max_iterations = 100, .stop_at_full_depth = true});
  EXPECT_EQ(r.stop, mcts::StopReason::full_depth);
  EXPECT_EQ(r.iterations, 2u);
  EXPECT_EQ(r.evaluations, 8u);
  const auto& t = search.tree();
  const auto root = t.root();
  EXPECT_DOUBLE_EQ(t.stats(root).value_sum, 32.0);
  EXPECT_EQ(t.stats(root).visits, 8u);
  const auto n0 = child(t, root, 0), n1 = child(t, root, 1);
  EXPECT_DOUBLE_EQ(t.stats(n0).value_sum, 20.0);
  EXPECT_EQ(t.stats(n0).visits, 6u);
  EXPECT_DOUBLE_EQ(t.stats(n1).mean(), 6.0);
  EXPECT_EQ(t.stats(n1).visits, 2u);
  EXPECT_DOUBLE_EQ(t.stats(child(t, n0, 0)).mean(), 5.0);
  EXPECT_DOUBLE_EQ(t.stats(child(t, n0, 1)).mean(), 1.0);
  EXPECT_EQ(t.children(n1).size(), 0u);  // never expanded
  EXPECT_EQ(r.actions, (std::vector<int>{0, 1}));
  EXPECT_DOUBLE_EQ(r.cost, 1.0);
  EXPECT_EQ(r.tree_nodes, 5u);
}

// Without the paper's rule the selected terminal "01" is sampled again.
TEST(Policies, HandComputedTreeReSamplesTerminal) {
  mcts::Search<Tiny> search(Tiny{}, mcts::Options{.exploration = 1.0, .rollouts_per_node = 2, .seed = 1, .threads = 1});
  const auto r = search.run(std::string{}, mcts::Budget{.max_iterations = 3, .stop_at_full_depth = false});
  EXPECT_EQ(r.stop, mcts::StopReason::iterations);
  const auto& t = search.tree();
  const auto n0 = child(t, t.root(), 0);
  const auto n01 = child(t, n0, 1);
  EXPECT_DOUBLE_EQ(t.stats(n01).value_sum, 4.0);
  EXPECT_EQ(t.stats(n01).visits, 4u);
  EXPECT_DOUBLE_EQ(t.stats(n0).value_sum, 22.0);
  EXPECT_EQ(t.stats(n0).visits, 8u);
  EXPECT_DOUBLE_EQ(t.stats(t.root()).value_sum, 34.0);
  EXPECT_EQ(t.stats(t.root()).visits, 10u);
}

// Ucb1 + negamax: values alternate sign on the way up.
//  it 1: "0" (4, n=2), "1" (6, n=2); root -(8+12) = -20 / 4.
//  it 2: UCB picks "1" (6 > 4, same bonus); "10" (7), "11" (3): sums 14, 6;
//        "1": 12 - 20 = -8 / 6; root: -20 + 20 = 0 / 8.
TEST(Policies, HandComputedNegamax) {
  mcts::Search<Tiny, mcts::Ucb1, mcts::ExpandAll, mcts::RandomRollouts, mcts::NegamaxBackup> search(
      Tiny{}, mcts::Options{.exploration = 1.0, .rollouts_per_node = 2, .seed = 1, .threads = 1});
  search.run(std::string{}, mcts::Budget{.max_iterations = 2, .stop_at_full_depth = false});
  const auto& t = search.tree();
  const auto n1 = child(t, t.root(), 1);
  EXPECT_DOUBLE_EQ(t.stats(child(t, n1, 0)).value_sum, 14.0);
  EXPECT_DOUBLE_EQ(t.stats(child(t, n1, 1)).value_sum, 6.0);
  EXPECT_DOUBLE_EQ(t.stats(n1).value_sum, -8.0);
  EXPECT_EQ(t.stats(n1).visits, 6u);
  EXPECT_DOUBLE_EQ(t.stats(t.root()).value_sum, 0.0);
  EXPECT_EQ(t.stats(t.root()).visits, 8u);
  EXPECT_EQ(t.children(child(t, t.root(), 0)).size(), 0u);
}

// ExpandOne creates one child per iteration; the order is a seeded shuffle.
TEST(Policies, ExpandOneAddsOneChildPerIteration) {
  mcts::Search<Tiny, mcts::Lcb, mcts::ExpandOne> search(
      Tiny{}, mcts::Options{.exploration = 1.0, .rollouts_per_node = 1, .seed = 1, .threads = 1});
  const auto r = search.run(std::string{}, mcts::Budget{.max_iterations = 1});
  EXPECT_EQ(r.evaluations, 1u);
  EXPECT_EQ(search.tree().children(search.tree().root()).size(), 1u);
  search.run(mcts::Budget{.max_iterations = 1});
  EXPECT_EQ(search.tree().children(search.tree().root()).size(), 2u);
}

TEST(Policies, OptionsAreValidated) {
  EXPECT_THROW(mcts::Search<Tiny>(Tiny{}, mcts::Options{.rollouts_per_node = 0}), std::invalid_argument);
  EXPECT_THROW(mcts::Search<Tiny>(Tiny{}, mcts::Options{.threads = 0}), std::invalid_argument);
  EXPECT_THROW(mcts::Search<Tiny>(Tiny{}, mcts::Options{.exploration = -1.0}), std::invalid_argument);
  try {
    mcts::Search<Tiny> s(Tiny{}, mcts::Options{.rollouts_per_node = 0});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rollouts_per_node"), std::string::npos) << e.what();
  }
}

}  // namespace
