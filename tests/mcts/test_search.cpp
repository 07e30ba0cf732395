// Search mechanics: feasibility, deadline, tree reuse, determinism, threads,
// errors, node limit, Graphviz export.
#include <gtest/gtest.h>

#include <atomic>
#include <boost/graph/graphviz.hpp>
#include <mcts/graphviz.hpp>
#include <sstream>
#include <stdexcept>

#include "domains/scheduling.hpp"
#include "mcts/test_domains.hpp"

namespace {

using test_domains::NoRepeat;
using test_domains::Receding;
namespace sch = examples::scheduling;

// Walk every created node.
template <class Tree, class Fn>
void for_each_node(const Tree& t, Fn fn) {
  std::vector<mcts::NodeId> stack{t.root()};
  while (!stack.empty()) {
    const auto id = stack.back();
    stack.pop_back();
    fn(id);
    for (auto c : t.children(id)) stack.push_back(c);
  }
}

TEST(Search, InfeasibleActionsNeverEnterTheTree) {
  NoRepeat domain{.width = 4, .depth = 5};
  // Exploration large against costs of 0..15, so the tree grows wide.
  mcts::Search<NoRepeat> search(
      domain, mcts::Options{.exploration = 30.0, .rollouts_per_node = 3, .seed = 11, .normalize_exploration = false});
  search.run(NoRepeat::State{}, mcts::Budget{.max_iterations = 300, .stop_at_full_depth = false});
  const auto& t = search.tree();
  std::size_t checked = 0;
  for_each_node(t, [&](mcts::NodeId id) {
    const auto& n = t.node(id);
    if (id != t.root()) {
      EXPECT_TRUE(domain.feasible(t.state(n.parent), t.action(id)));
      ++checked;
    }
    if (n.fully_expanded() && !n.terminal()) {
      EXPECT_EQ(n.num_children, id == t.root() ? 4u : 3u);  // every feasible one, once
    }
  });
  EXPECT_GT(checked, 100u);
}

TEST(Search, DeadlineStopsAnytimeWithinOneIteration) {
  test_domains::Slow domain;  // 200 us a rollout, 4 children x 2 rollouts = ~1.6 ms an iteration
  mcts::Search<test_domains::Slow> search(domain, mcts::Options{.rollouts_per_node = 2});
  const auto limit = std::chrono::milliseconds(20);
  const auto r =
      search.run(0, mcts::Budget{.max_iterations = 1'000'000, .stop_at_full_depth = false, .time_limit = limit});
  EXPECT_EQ(r.stop, mcts::StopReason::time_limit);
  EXPECT_GE(r.elapsed, limit);
  // At most one iteration past the deadline; generous slack for a loaded CI machine.
  EXPECT_LT(r.elapsed, limit + std::chrono::milliseconds(60));
  EXPECT_GE(r.iterations, 1u);
  EXPECT_FALSE(r.actions.empty());  // anytime: a path even when cut short
}

TEST(Search, EvaluationCap) {
  mcts::Search<NoRepeat> search(NoRepeat{}, mcts::Options{.rollouts_per_node = 3});
  const auto r = search.run(NoRepeat::State{},
                            mcts::Budget{.max_iterations = 0, .max_evaluations = 50, .stop_at_full_depth = false});
  EXPECT_EQ(r.stop, mcts::StopReason::evaluations);
  EXPECT_GE(r.evaluations, 50u);
  EXPECT_LT(r.evaluations, 50u + 4 * 3);  // overshoot: at most one expansion
}

TEST(Search, RolloutsPerExpansionShareOneBudgetAmongTheChildren) {
  // Root: 6 children; below it 5 each. n_sim 9, at most 12 rollouts an
  // expansion: the root's children get 12 / 6 = 2 each, their children
  // 12 / 5 = 2; with a cap of 100 (above 6 x 9) every child gets 9.
  for (const auto& [cap, root_each, below_each] : std::vector<std::tuple<std::size_t, std::uint32_t, std::uint32_t>>{
           {12, 2, 2}, {100, 9, 9}, {0, 9, 9}, {3, 1, 1}}) {
    SCOPED_TRACE(cap);
    mcts::Search<NoRepeat> search(NoRepeat{.width = 6, .depth = 4},
                                  mcts::Options{.rollouts_per_node = 9, .rollouts_per_expansion = cap});
    const auto r = search.run(NoRepeat::State{}, mcts::Budget{.max_iterations = 2, .stop_at_full_depth = false});
    const auto& t = search.tree();
    std::uint64_t expected = 0;
    for (auto c : t.children(t.root())) {
      const auto& n = t.node(c);
      // A child's visits: its own rollouts plus those of the children it opened.
      std::uint32_t below = 0;
      for (auto g : t.children(c)) below += t.node(g).stats.visits;
      EXPECT_EQ(n.stats.visits - below, root_each);
      for (auto g : t.children(c)) EXPECT_EQ(t.node(g).stats.visits, below_each);
      expected += n.stats.visits;
    }
    EXPECT_EQ(r.evaluations, expected);
  }
}

TEST(Search, ExpandBatchOpensAWideNodeOverSeveralIterations) {
  // Root: 6 children, 4 a batch: the first iteration opens 4, the second
  // the other 2 (the root stays selected until it is full), the third goes
  // below. Batch 0 is ExpandAll: 6 at once, in the domain's order.
  mcts::Search<NoRepeat, mcts::Lcb, mcts::ExpandBatch> s(
      NoRepeat{.width = 6, .depth = 3}, mcts::Options{.rollouts_per_node = 1}, {}, mcts::ExpandBatch{4});
  s.run(NoRepeat::State{}, mcts::Budget{.max_iterations = 1, .stop_at_full_depth = false});
  EXPECT_EQ(s.tree().node(s.tree().root()).num_created, 4u);
  EXPECT_FALSE(s.tree().node(s.tree().root()).fully_expanded());
  s.run(mcts::Budget{.max_iterations = 1, .stop_at_full_depth = false});
  EXPECT_EQ(s.tree().node(s.tree().root()).num_created, 6u);
  s.run(mcts::Budget{.max_iterations = 1, .stop_at_full_depth = false});
  std::uint32_t below = 0;
  for (auto c : s.tree().children(s.tree().root())) below += s.tree().node(c).num_created;
  EXPECT_EQ(below, 4u);  // one child opened 4 of its 5
  // Batch 0: all six at once, in the domain's order (0..5), as ExpandAll.
  mcts::Search<NoRepeat, mcts::Lcb, mcts::ExpandBatch> all(NoRepeat{.width = 6, .depth = 3},
                                                           mcts::Options{.rollouts_per_node = 1});
  all.run(NoRepeat::State{}, mcts::Budget{.max_iterations = 1, .stop_at_full_depth = false});
  int expect = 0;
  for (auto c : all.tree().children(all.tree().root())) EXPECT_EQ(all.tree().action(c), expect++);
  EXPECT_EQ(expect, 6);
}

TEST(Search, ConvergenceRule) {
  mcts::Search<NoRepeat> search(NoRepeat{}, mcts::Options{.exploration = 0.5, .rollouts_per_node = 3});
  const auto r = search.run(
      NoRepeat::State{}, mcts::Budget{.max_iterations = 100000, .stop_at_full_depth = false, .stable_iterations = 25});
  EXPECT_EQ(r.stop, mcts::StopReason::converged);
  EXPECT_LT(r.iterations, 100000u);
}

TEST(Search, RootWithoutActions) {
  mcts::Search<NoRepeat> search(NoRepeat{.width = 3, .depth = 0});
  const auto r = search.run(NoRepeat::State{}, mcts::Budget{});
  EXPECT_EQ(r.stop, mcts::StopReason::root_terminal);
  EXPECT_TRUE(r.actions.empty());
}

TEST(Search, NodeLimitStopsCleanly) {
  mcts::Search<NoRepeat> search(
      NoRepeat{.width = 4, .depth = 8},
      mcts::Options{.exploration = 50.0, .rollouts_per_node = 1, .max_nodes = 64, .normalize_exploration = false});
  const auto r = search.run(NoRepeat::State{}, mcts::Budget{.max_iterations = 1000, .stop_at_full_depth = false});
  EXPECT_EQ(r.stop, mcts::StopReason::node_limit);
  EXPECT_LE(search.tree().slots(), 64u);
  EXPECT_FALSE(r.actions.empty());
}

TEST(Search, SameSeedSameResultDifferentSeedDifferentTree) {
  sch::Domain d(sch::random_instance(7, 3));
  const mcts::Budget b{.max_iterations = 200, .stop_at_full_depth = false};
  auto run = [&](std::uint64_t seed) {
    mcts::Search<sch::Domain> s(
        d, mcts::Options{.exploration = 20, .rollouts_per_node = 5, .seed = seed, .normalize_exploration = false});
    auto r = s.run(sch::State{}, b);
    return std::pair{r, s.tree().stats(s.tree().root()).value_sum};
  };
  const auto [a, sa] = run(5);
  const auto [b2, sb] = run(5);
  const auto [c, sc] = run(6);
  EXPECT_EQ(a.actions, b2.actions);
  EXPECT_EQ(sa, sb);  // bit-identical
  EXPECT_NE(sa, sc);
}

TEST(Search, ThreadCountDoesNotChangeTheResult) {
  sch::Domain d(sch::random_instance(8, 4));
  const mcts::Budget b{.max_iterations = 300, .stop_at_full_depth = false};
  std::string dot_one;
  double root_sum_one = 0;
  std::vector<int> path_one;
  for (std::size_t threads : {1u, 2u, 3u, 4u}) {
    mcts::Search<sch::Domain> s(
        d,
        mcts::Options{
            .exploration = 20, .rollouts_per_node = 9, .seed = 42, .threads = threads, .normalize_exploration = false});
    const auto r = s.run(sch::State{}, b);
    std::ostringstream dot;
    mcts::write_graphviz(dot, s);
    if (threads == 1) {
      dot_one = dot.str();
      root_sum_one = s.tree().stats(s.tree().root()).value_sum;
      path_one = r.actions;
    } else {
      EXPECT_EQ(r.actions, path_one) << threads << " threads";
      EXPECT_EQ(s.tree().stats(s.tree().root()).value_sum, root_sum_one) << threads << " threads";
      EXPECT_EQ(dot.str(), dot_one) << threads << " threads: the trees differ";
    }
  }
}

TEST(Search, AdvanceKeepsTheSubtreeAndItsStatistics) {
  sch::Domain d(sch::random_instance(7, 9));
  mcts::Search<sch::Domain> s(
      d, mcts::Options{.exploration = 20, .rollouts_per_node = 4, .seed = 1, .normalize_exploration = false});
  const auto r = s.run(sch::State{}, mcts::Budget{.max_iterations = 400, .stop_at_full_depth = false});
  const auto& t = s.tree();
  // Snapshot the chosen child's subtree: size and per-depth visit sums.
  mcts::NodeId kept = mcts::no_node;
  for (auto c : t.children(t.root()))
    if (t.action(c) == r.actions.front()) kept = c;
  ASSERT_NE(kept, mcts::no_node);
  const mcts::Stats kept_stats = t.stats(kept);
  std::size_t kept_nodes = 0;
  std::vector<std::uint64_t> visits_by_depth(16);
  std::vector<mcts::NodeId> stack{kept};
  while (!stack.empty()) {
    const auto id = stack.back();
    stack.pop_back();
    ++kept_nodes;
    visits_by_depth[t.node(id).depth - 1] += t.stats(id).visits;
    for (auto c : t.children(id)) stack.push_back(c);
  }
  const sch::State expected_state = t.state(kept);

  EXPECT_TRUE(s.advance(r.actions.front()));
  const auto& u = s.tree();
  EXPECT_EQ(u.created(), kept_nodes);
  EXPECT_EQ(u.stats(u.root()).visits, kept_stats.visits);
  EXPECT_EQ(u.stats(u.root()).value_sum, kept_stats.value_sum);
  EXPECT_EQ(u.state(u.root()).done, expected_state.done);
  EXPECT_EQ(u.node(u.root()).depth, 0);
  std::vector<std::uint64_t> after(16);
  for_each_node(u, [&](mcts::NodeId id) {
    after[u.node(id).depth] += u.stats(id).visits;
    for (auto c : u.children(id)) EXPECT_EQ(u.node(c).parent, id);
  });
  EXPECT_EQ(after, visits_by_depth);

  // Searching on goes on from the kept statistics.
  const auto r2 = s.run(mcts::Budget{.max_iterations = 10, .stop_at_full_depth = false});
  EXPECT_GT(s.tree().stats(s.tree().root()).visits, kept_stats.visits);
  EXPECT_EQ(r2.actions.size(), d.size() - 1);
  // The plan continues the chosen prefix to a full order.
  std::vector<int> order{r.actions.front()};
  order.insert(order.end(), r2.actions.begin(), r2.actions.end());
  std::sort(order.begin(), order.end());
  for (int j = 0; j < static_cast<int>(d.size()); ++j) EXPECT_EQ(order[static_cast<std::size_t>(j)], j);
}

TEST(Search, AdvanceOnUnexpandedActionRestarts) {
  mcts::Search<NoRepeat> s(NoRepeat{}, mcts::Options{.rollouts_per_node = 1});
  s.run(NoRepeat::State{}, mcts::Budget{.max_iterations = 1});  // only the root's children exist
  const auto child = s.tree().children(s.tree().root()).first;
  ASSERT_TRUE(s.advance(s.tree().action(child)));
  // Now the root's children were never created: advancing creates a fresh root.
  EXPECT_FALSE(s.advance(2));
  EXPECT_EQ(s.tree().created(), 1u);
  EXPECT_EQ(s.tree().state(s.tree().root()).depth, 2);
  EXPECT_EQ(s.tree().state(s.tree().root()).last, 2);
}

TEST(Search, AdvanceReopensTheLeavesOfARecedingHorizon) {
  int root_depth = 0;
  Receding d;
  d.width = 2;
  d.root_depth = &root_depth;
  mcts::Search<Receding> s(d, mcts::Options{.rollouts_per_node = 1});
  const mcts::Budget budget{.max_iterations = 100, .stop_at_full_depth = true};
  const auto r = s.run(Receding::State{}, budget);
  ASSERT_EQ(r.stop, mcts::StopReason::full_depth);
  ASSERT_EQ(r.actions.size(), 2u);
  ASSERT_TRUE(s.advance(r.actions.front()));
  root_depth = 1;  // the horizon moves on with the root
  const auto r2 = s.run(budget);
  // The old horizon's leaves are not terminal any more: the search expands
  // them and reaches the new horizon.
  EXPECT_GT(r2.iterations, 0u);
  EXPECT_EQ(r2.stop, mcts::StopReason::full_depth);
  EXPECT_EQ(r2.actions.size(), 2u);
}

struct Throwing : NoRepeat {
  double rollout(const State& s, mcts::Rng& rng) const {
    if (s.depth == 2) throw std::runtime_error("rollout failed");
    return NoRepeat::rollout(s, rng);
  }
};

TEST(Search, AThrowingDomainLeavesNoHalfBuiltTree) {
  for (std::size_t threads : {1u, 2u}) {
    mcts::Search<Throwing> s(Throwing{}, mcts::Options{.rollouts_per_node = 2, .threads = threads});
    EXPECT_THROW(s.run(Throwing::State{}, mcts::Budget{.max_iterations = 50, .stop_at_full_depth = false}),
                 std::runtime_error);
    EXPECT_TRUE(s.tree().empty());
    EXPECT_THROW(s.run(mcts::Budget{}), std::logic_error);
  }
}

// A domain whose states count their live copies (as a Python object's
// reference count does; the Python bindings' states are such objects).
struct Counted {
  struct State {
    int depth = 0;
    int sum = 0;
    static inline std::atomic<int> live{0};
    State() { ++live; }
    State(int d, int s) : depth(d), sum(s) { ++live; }
    State(const State& o) : depth(o.depth), sum(o.sum) { ++live; }
    State& operator=(const State&) = default;
    ~State() { --live; }
  };
  using Action = int;
  void actions(const State& s, std::vector<int>& out) const {
    if (s.depth < 3) out.insert(out.end(), {0, 1});
  }
  State apply(const State& s, int a) const { return State(s.depth + 1, s.sum + a); }
  double rollout(const State& s, mcts::Rng&) const { return s.sum; }
};

TEST(Search, ReleaseUnusedDestroysWhatNoNodeHolds) {
  for (std::size_t threads : {1u, 2u}) {
    const int before = Counted::State::live;
    {
      mcts::Search<Counted> s(Counted{}, mcts::Options{.threads = threads});
      s.run(Counted::State{}, mcts::Budget{.max_iterations = 50});
      ASSERT_EQ(s.tree().created(), 15u);  // the whole depth-3 binary tree
      EXPECT_EQ(Counted::State::live - before, 15);
      ASSERT_TRUE(s.advance(1));
      EXPECT_EQ(s.tree().created(), 7u);
      EXPECT_GT(Counted::State::live - before, 7);  // the spare tree advance() re-packed from keeps its copies
      s.release_unused();
      EXPECT_EQ(Counted::State::live - before, 7);
      s.clear();
      EXPECT_EQ(Counted::State::live - before, 7);  // clear() keeps the storage for reuse...
      s.release_unused();
      EXPECT_EQ(Counted::State::live, before);                                     // ...release_unused() gives it up
      const auto r = s.run(Counted::State{}, mcts::Budget{.max_iterations = 50});  // and the search goes on
      EXPECT_EQ(r.actions, (std::vector<int>{0, 0, 0}));
    }
    EXPECT_EQ(Counted::State::live, before);
  }
}

struct NanDomain : NoRepeat {
  double rollout(const State&, mcts::Rng&) const { return std::numeric_limits<double>::quiet_NaN(); }
};

TEST(Search, NanRolloutIsAnError) {
  mcts::Search<NanDomain> s(NanDomain{});
  EXPECT_THROW(s.run(NanDomain::State{}, mcts::Budget{.max_iterations = 5}), std::runtime_error);
}

TEST(Graphviz, DotParsesBackWithBoost) {
  sch::Domain d(sch::random_instance(5, 2));
  mcts::Search<sch::Domain> s(
      d, mcts::Options{.exploration = 20, .rollouts_per_node = 3, .seed = 1, .normalize_exploration = false});
  s.run(sch::State{}, mcts::Budget{.max_iterations = 20, .stop_at_full_depth = false});
  std::ostringstream dot;
  mcts::write_graphviz(dot, s);

  struct V {
    std::string name, label;
    std::uint32_t visits = 0;
    double mean = 0;
    std::uint32_t depth = 0;
  };
  struct E {
    std::string label;
  };
  using G = boost::adjacency_list<boost::vecS, boost::vecS, boost::bidirectionalS, V, E>;
  G g;
  boost::dynamic_properties dp(boost::ignore_other_properties);
  dp.property("node_id", boost::get(&V::name, g));
  dp.property("label", boost::get(&V::label, g));
  dp.property("visits", boost::get(&V::visits, g));
  dp.property("mean", boost::get(&V::mean, g));
  dp.property("depth", boost::get(&V::depth, g));
  dp.property("label", boost::get(&E::label, g));
  std::istringstream in(dot.str());
  ASSERT_TRUE(boost::read_graphviz(in, g, dp));

  const auto& t = s.tree();
  EXPECT_EQ(boost::num_vertices(g), t.created());
  EXPECT_EQ(boost::num_edges(g), t.created() - 1);
  // Vertex "0" is the root, with the root's visits; every edge goes one level down.
  bool found_root = false;
  for (auto v : boost::make_iterator_range(boost::vertices(g))) {
    if (g[v].name == "0") {
      found_root = true;
      EXPECT_EQ(g[v].visits, t.stats(t.root()).visits);
      EXPECT_EQ(g[v].depth, 0u);
    }
  }
  EXPECT_TRUE(found_root);
  for (auto e : boost::make_iterator_range(boost::edges(g)))
    EXPECT_EQ(g[boost::target(e, g)].depth, g[boost::source(e, g)].depth + 1);
}

}  // namespace
