// Small domains for the search tests.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <mcts/mcts.hpp>

namespace test_domains {

// A binary tree of depth 2 whose every node has a fixed rollout value, so the
// statistics of a search can be computed by hand.
struct Tiny {
  using State = std::string;  // the path, e.g. "01"
  using Action = int;
  std::map<std::string, double> value{{"", 0.0},   {"0", 4.0},  {"1", 6.0}, {"00", 5.0},
                                      {"01", 1.0}, {"10", 7.0}, {"11", 3.0}};
  void actions(const State& s, std::vector<Action>& out) const {
    if (s.size() < 2) out.insert(out.end(), {0, 1});
  }
  State apply(const State& s, const Action& a) const { return s + static_cast<char>('0' + a); }
  double rollout(const State& s, mcts::Rng&) const { return value.at(s); }
};

// Sequences of `depth` symbols from {0..width-1} with no symbol twice in a row;
// cost of a sequence = sum of its symbols (+ noise in the rollout).
struct NoRepeat {
  struct State {
    int depth = 0;
    int last = -1;
    double cost = 0;
  };
  using Action = int;
  int width = 4;
  int depth = 5;
  bool feasible(const State& s, int a) const { return a != s.last; }
  void actions(const State& s, std::vector<Action>& out) const {
    if (s.depth >= depth) return;
    for (int a = 0; a < width; ++a)
      if (feasible(s, a)) out.push_back(a);
  }
  State apply(const State& s, const Action& a) const { return {s.depth + 1, a, s.cost + a}; }
  double rollout(const State& s, mcts::Rng& rng) const {
    State t = s;
    std::vector<Action> acts;
    while (t.depth < depth) {
      acts.clear();
      actions(t, acts);
      t = apply(t, acts[rng.uniform_index(acts.size())]);
    }
    return t.cost;
  }
};

// NoRepeat with a receding horizon: a sequence ends `horizon` steps after
// the depth in *root_depth, which the caller moves on as it advances.
struct Receding : NoRepeat {
  const int* root_depth = nullptr;
  int horizon = 2;
  void actions(const State& s, std::vector<Action>& out) const {
    if (s.depth >= *root_depth + horizon) return;
    for (int a = 0; a < width; ++a)
      if (feasible(s, a)) out.push_back(a);
  }
  double rollout(const State& s, mcts::Rng& rng) const {
    State t = s;
    std::vector<Action> acts;
    for (;;) {
      acts.clear();
      actions(t, acts);
      if (acts.empty()) return t.cost;
      t = apply(t, acts[rng.uniform_index(acts.size())]);
    }
  }
};

// A rollout that takes a fixed wall time, for the deadline.
struct Slow {
  using State = int;
  using Action = int;
  std::chrono::microseconds rollout_time{200};
  void actions(const State& s, std::vector<Action>& out) const {
    if (s < 50) out.insert(out.end(), {0, 1, 2, 3});
  }
  State apply(const State& s, const Action&) const { return s + 1; }
  double rollout(const State& s, mcts::Rng& rng) const {
    const auto until = std::chrono::steady_clock::now() + rollout_time;
    while (std::chrono::steady_clock::now() < until) {
    }
    return s + rng.uniform01();
  }
};

}  // namespace test_domains
