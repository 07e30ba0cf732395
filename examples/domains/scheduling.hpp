// Single-machine scheduling with total weighted tardiness: a small
// cost-minimisation mcts::Domain whose optimum can be found by brute force.
// Actions pick the next job; a rollout completes the order at random.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

#include <mcts/rng.hpp>

namespace examples::scheduling {

struct Job {
  double duration;
  double due;
  double weight;
};

struct State {
  std::uint32_t done = 0;  // bitmask of scheduled jobs
  double time = 0.0;       // completion time of the last scheduled job
  double cost = 0.0;       // weighted tardiness so far
};

class Domain {
 public:
  using State = scheduling::State;
  using Action = int;  // job index

  explicit Domain(std::vector<Job> jobs) : jobs_(std::move(jobs)) {
    if (jobs_.empty() || jobs_.size() > 20) throw std::invalid_argument("scheduling::Domain: need 1 to 20 jobs");
  }

  void actions(const State& s, std::vector<Action>& out) const {
    for (int j = 0; j < static_cast<int>(jobs_.size()); ++j)
      if (!(s.done >> j & 1u)) out.push_back(j);
  }
  [[nodiscard]] State apply(State s, const Action& j) const {
    const Job& job = jobs_.at(static_cast<std::size_t>(j));
    s.done |= 1u << j;
    s.time += job.duration;
    s.cost += job.weight * std::max(0.0, s.time - job.due);
    return s;
  }
  // Total cost of a uniformly random completion; the jobs it appended go
  // to `completion` (mcts::DomainRecordsRollouts: the search then keeps the
  // cheapest order it evaluated, Result::best_evaluated).
  double rollout(const State& s, mcts::Rng& rng, std::size_t /*worker*/, std::vector<Action>& completion) const {
    int rest[20];
    int n = 0;
    for (int j = 0; j < static_cast<int>(jobs_.size()); ++j)
      if (!(s.done >> j & 1u)) rest[n++] = j;
    State t = s;
    while (n > 0) {
      const auto k = static_cast<int>(rng.uniform_index(static_cast<std::uint64_t>(n)));
      t = apply(t, rest[k]);
      completion.push_back(rest[k]);
      rest[k] = rest[--n];
    }
    return t.cost;
  }

  [[nodiscard]] double cost_of(const std::vector<int>& order) const {
    State s;
    for (int j : order) s = apply(s, j);
    return s.cost;
  }
  // The optimum by trying every order.
  [[nodiscard]] double brute_force_optimum() const {
    std::vector<int> order(jobs_.size());
    std::iota(order.begin(), order.end(), 0);
    double best = std::numeric_limits<double>::infinity();
    do best = std::min(best, cost_of(order));
    while (std::next_permutation(order.begin(), order.end()));
    return best;
  }
  [[nodiscard]] std::size_t size() const noexcept { return jobs_.size(); }

 private:
  std::vector<Job> jobs_;
};

// A seeded random instance: durations 1..10, weights 1..5, due dates spread
// over the first 60 % of the total duration (so tardiness is unavoidable).
inline std::vector<Job> random_instance(std::size_t n, std::uint64_t seed) {
  mcts::Rng rng(seed);
  std::vector<Job> jobs(n);
  double total = 0;
  for (auto& j : jobs) {
    j.duration = 1.0 + static_cast<double>(rng.uniform_index(10));
    j.weight = 1.0 + static_cast<double>(rng.uniform_index(5));
    total += j.duration;
  }
  for (auto& j : jobs) j.due = rng.uniform01() * 0.6 * total;
  return jobs;
}

}  // namespace examples::scheduling
