// Search options, budgets (stopping rules), stop reasons and the result type.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace mcts {

struct Options {
  double exploration = 1.5;               // c in the confidence bound (paper, Table I)
  std::size_t rollouts_per_node = 9;      // n_sim: random completions averaged per new node (paper, Table I)
  std::uint64_t seed = 0;                 // same seed => same search
  std::size_t threads = 1;                // rollouts of one expansion run on this many threads
  std::uint32_t max_nodes = 1u << 22;     // arena cap; reaching it stops the search (StopReason::node_limit)
  // Scale the exploration term by the spread (max - min) of the values
  // sampled since the root was set, so that `exploration` means the same
  // whatever the units of the cost (off: the paper's raw formula).
  bool normalize_exploration = false;

  // Throws std::invalid_argument naming the field when a value is unusable.
  void validate() const {
    if (!(exploration >= 0.0)) throw std::invalid_argument("mcts::Options::exploration must be >= 0 (got " + std::to_string(exploration) + ")");
    if (rollouts_per_node == 0) throw std::invalid_argument("mcts::Options::rollouts_per_node must be >= 1");
    if (threads == 0) throw std::invalid_argument("mcts::Options::threads must be >= 1");
    if (threads > 256) throw std::invalid_argument("mcts::Options::threads must be <= 256 (got " + std::to_string(threads) + ")");
    if (max_nodes < 2) throw std::invalid_argument("mcts::Options::max_nodes must be >= 2");
  }
};

// Stopping rules; the first one that fires ends the run. Zero means "no limit"
// for the counters and the deadline.
struct Budget {
  std::uint64_t max_iterations = 10000;   // expansions (selection + expansion + evaluation + backup)
  std::uint64_t max_evaluations = 0;      // rollouts; checked after each iteration
  bool stop_at_full_depth = true;         // the paper's rule: stop when selection reaches a terminal node
  std::uint64_t stable_iterations = 0;    // stop when the recommended path is unchanged this many iterations
  std::chrono::nanoseconds time_limit{0}; // wall-clock deadline, anytime: overshoots by at most one iteration
};

enum class StopReason {
  not_run,
  iterations,      // Budget::max_iterations reached
  evaluations,     // Budget::max_evaluations reached
  time_limit,      // Budget::time_limit passed
  full_depth,      // selection reached a terminal node (Budget::stop_at_full_depth)
  converged,       // recommended path unchanged for Budget::stable_iterations
  node_limit,      // Options::max_nodes reached
  root_terminal,   // the root state has no feasible action
};

inline const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::not_run: return "not_run";
    case StopReason::iterations: return "iterations";
    case StopReason::evaluations: return "evaluations";
    case StopReason::time_limit: return "time_limit";
    case StopReason::full_depth: return "full_depth";
    case StopReason::converged: return "converged";
    case StopReason::node_limit: return "node_limit";
    case StopReason::root_terminal: return "root_terminal";
  }
  return "unknown";
}

template <class D>
struct Result {
  std::vector<typename D::Action> actions;  // recommended path from the root
  double cost = std::numeric_limits<double>::quiet_NaN();  // mean value of the deepest node on that path
  std::uint64_t iterations = 0;             // in this run
  std::uint64_t evaluations = 0;            // rollouts in this run
  StopReason stop = StopReason::not_run;
  std::chrono::nanoseconds elapsed{0};
  std::uint32_t tree_nodes = 0;             // nodes in the tree after the run (created, not just allocated)
};

}  // namespace mcts
