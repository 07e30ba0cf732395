// The tree's own overhead per evaluation: a trivial domain (16 actions, depth
// 6, a rollout of a few ns), default policies (Lcb, ExpandAll, 9 rollouts per
// node, mean backup). Counters: evaluations/s and ns per evaluation.
#include <benchmark/benchmark.h>

#include <mcts/mcts.hpp>

namespace {

struct Trivial {
  struct State {
    std::uint32_t depth = 0;
    std::uint64_t code = 0;
  };
  using Action = std::uint32_t;
  static constexpr std::uint32_t width = 16;
  static constexpr std::uint32_t horizon = 6;
  void actions(const State& s, std::vector<Action>& out) const {
    if (s.depth < horizon)
      for (Action a = 0; a < width; ++a) out.push_back(a);
  }
  State apply(const State& s, const Action& a) const { return {s.depth + 1, s.code * 31 + a + 1}; }
  // A few ns: one hash of the state and one random draw.
  double rollout(const State& s, mcts::Rng& rng) const {
    std::uint64_t z = s.code * 0x9e3779b97f4a7c15ULL;
    z ^= z >> 29;
    return static_cast<double>(z & 1023) * 1e-3 + rng.uniform01();
  }
};

template <class SearchT>
void run_bench(benchmark::State& state, SearchT& search, std::uint64_t iterations) {
  mcts::Result<Trivial> result;
  std::uint64_t evaluations = 0;
  const mcts::Budget budget{.max_iterations = iterations, .stop_at_full_depth = false};
  search.reset(Trivial::State{});
  search.run_into(budget, result);  // warm
  for (auto _ : state) {
    search.reset(Trivial::State{});
    search.run_into(budget, result);
    evaluations += result.evaluations;
    benchmark::DoNotOptimize(result.cost);
  }
  state.counters["evals/s"] = benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kIsRate);
  // Wall time per evaluation, printed in seconds with an SI prefix (e.g. 11.2n = 11.2 ns).
  state.counters["time/eval"] =
      benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["nodes"] = static_cast<double>(result.tree_nodes);
}

void BM_TreeOverheadPerEvaluation(benchmark::State& state) {
  mcts::Search<Trivial> search(Trivial{},
                               mcts::Options{.exploration = 1.5, .rollouts_per_node = 9, .seed = 1, .threads = 1});
  run_bench(state, search, static_cast<std::uint64_t>(state.range(0)));
}
BENCHMARK(BM_TreeOverheadPerEvaluation)->Arg(100)->Arg(1000)->Arg(5000)->Unit(benchmark::kMicrosecond);

// One rollout per node: the overhead is then shared by fewer evaluations.
void BM_TreeOverheadOneRolloutPerNode(benchmark::State& state) {
  mcts::Search<Trivial> search(Trivial{},
                               mcts::Options{.exploration = 1.5, .rollouts_per_node = 1, .seed = 1, .threads = 1});
  run_bench(state, search, static_cast<std::uint64_t>(state.range(0)));
}
BENCHMARK(BM_TreeOverheadOneRolloutPerNode)->Arg(1000)->Unit(benchmark::kMicrosecond);

// Classic UCT shape: one new child per iteration.
void BM_TreeOverheadExpandOne(benchmark::State& state) {
  mcts::Search<Trivial, mcts::Lcb, mcts::ExpandOne> search(
      Trivial{}, mcts::Options{.exploration = 1.5, .rollouts_per_node = 1, .seed = 1, .threads = 1});
  run_bench(state, search, static_cast<std::uint64_t>(state.range(0)));
}
BENCHMARK(BM_TreeOverheadExpandOne)->Arg(5000)->Unit(benchmark::kMicrosecond);

// Tree reuse: re-root on the best child (compacting its subtree).
void BM_Advance(benchmark::State& state) {
  mcts::Search<Trivial> search(Trivial{}, mcts::Options{.exploration = 1.5, .rollouts_per_node = 9, .seed = 1});
  mcts::Result<Trivial> result;
  const mcts::Budget budget{.max_iterations = 1000, .stop_at_full_depth = false};
  for (auto _ : state) {
    state.PauseTiming();
    search.reset(Trivial::State{});
    search.run_into(budget, result);
    state.ResumeTiming();
    search.advance(result.actions.front());
  }
}
BENCHMARK(BM_Advance)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
