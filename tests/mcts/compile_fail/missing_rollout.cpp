// Must NOT compile (unless MCTS_GAIT_COMPLETE_DOMAIN): the domain has no rollout.
#include <mcts/mcts.hpp>
#include <vector>

struct NoRollout {
  using State = int;
  using Action = int;
  void actions(const State& s, std::vector<Action>& out) const {
    if (s < 3) out.push_back(1);
  }
  State apply(const State& s, const Action& a) const { return s + a; }
#ifdef MCTS_GAIT_COMPLETE_DOMAIN
  double rollout(const State& s, mcts::Rng&) const { return s; }
#endif
};

static_assert(mcts::Domain<NoRollout>);
template class mcts::Search<NoRollout>;
