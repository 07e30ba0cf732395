// Consumer of an installed mcts_gait: a three-step counting puzzle whose
// optimum is known (always take the action worth least), searched with the
// default policies. Exits non-zero when the search misses it.
#include <cstdio>
#include <vector>

#include <mcts/mcts.hpp>

struct Countdown {
  struct State {
    int depth;
    double cost;
  };
  using Action = int;
  void actions(const State& s, std::vector<Action>& out) const {
    if (s.depth < 3) out.insert(out.end(), {1, 2, 3});
  }
  State apply(const State& s, const Action& a) const { return {s.depth + 1, s.cost + a}; }
  double rollout(const State& s, mcts::Rng& rng) const {
    double c = s.cost;
    for (int d = s.depth; d < 3; ++d) c += 1.0 + static_cast<double>(rng.uniform_index(3));
    return c;
  }
};
static_assert(mcts::Domain<Countdown>);

int main() {
  mcts::Search<Countdown> search(Countdown{}, mcts::Options{.exploration = 1.0, .rollouts_per_node = 4, .seed = 3, .threads = 1});
  const auto r = search.run(Countdown::State{0, 0.0}, mcts::Budget{.max_iterations = 200, .stop_at_full_depth = false});
  std::printf("consumer: path");
  for (int a : r.actions) std::printf(" %d", a);
  std::printf("  cost %.3f  iterations %llu\n", r.cost, static_cast<unsigned long long>(r.iterations));
  const bool ok = r.actions == std::vector<int>{1, 1, 1} && r.cost == 3.0;
  std::printf("consumer: %s\n", ok ? "optimum found" : "MISSED the optimum");
  return ok ? 0 : 1;
}
