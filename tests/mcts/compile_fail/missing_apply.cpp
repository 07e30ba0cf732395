// Must NOT compile: the domain has no apply.
#include <mcts/mcts.hpp>
#include <vector>

struct NoApply {
  using State = int;
  using Action = int;
  void actions(const State& s, std::vector<Action>& out) const {
    if (s < 3) out.push_back(1);
  }
  double rollout(const State& s, mcts::Rng&) const { return s; }
};

int main() {
  mcts::Search<NoApply> search(NoApply{});
  return 0;
}
