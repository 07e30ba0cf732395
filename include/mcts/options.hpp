/// @file
/// Search options, budgets (stopping rules), stop reasons and the result type.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <stop_token>
#include <string>
#include <vector>

namespace mcts {

/// The defaults are for any domain: exploration scaled to the values the
/// search sees, the budget spent. The paper's gait planner sets its own
/// (legged::PlannerSettings: Table I's c = 1.5 and n_sim = 9, its stop at
/// full depth).
struct Options {
  /// c in the confidence bound; with normalize_exploration (the default) in
  /// units of the spread of the values seen, whatever the units of the
  /// domain's. 1: on 30 random five-step, six-action domains (costs 0-300,
  /// default budget) both Lcb and Ucb1 recommended paths 0.4 % of the cost
  /// spread above the optimum on average, against 0.7 % for sqrt(2) and
  /// 1.6 % for 2 (tests/mcts/test_scheduling.cpp, GenericDefaults).
  double exploration = 1.0;
  std::size_t rollouts_per_node = 1;  ///< random completions averaged per new node (the paper's n_sim: 9)
  /// Rollouts of one expansion at most (0: no cap): a node that opens k
  /// children gives each max(1, min(rollouts_per_node, this / k)), so a wide
  /// node costs no more than a narrow one (the gait planner's hexapod opens up
  /// to 57 children where the quadruped opens 16).
  std::size_t rollouts_per_expansion = 0;
  std::uint64_t seed = 0;              ///< same seed => same search
  std::size_t threads = 1;             ///< rollouts of one expansion run on this many threads
  std::uint32_t max_nodes = 1u << 22;  ///< arena cap; reaching it stops the search (StopReason::node_limit)
  /// Scale the exploration term by the spread (max - min) of the values
  /// sampled since the root was set, so that `exploration` means the same
  /// whatever the units of the cost (off: the paper's raw formula, where c
  /// is in the domain's units: c = 1.5 against costs of hundreds is greedy).
  bool normalize_exploration = true;

  /// Throws std::invalid_argument naming the field when a value is unusable.
  void validate() const {
    if (!(exploration >= 0.0))
      throw std::invalid_argument("mcts::Options::exploration must be >= 0 (got " + std::to_string(exploration) + ")");
    if (rollouts_per_node == 0) throw std::invalid_argument("mcts::Options::rollouts_per_node must be >= 1");
    if (rollouts_per_node > 1'000'000)
      throw std::invalid_argument("mcts::Options::rollouts_per_node must be <= 1000000 (got " +
                                  std::to_string(rollouts_per_node) + ")");
    if (rollouts_per_expansion > 1'000'000'000)
      throw std::invalid_argument("mcts::Options::rollouts_per_expansion must be <= 1e9 (got " +
                                  std::to_string(rollouts_per_expansion) + ")");
    if (threads == 0) throw std::invalid_argument("mcts::Options::threads must be >= 1");
    if (threads > 256)
      throw std::invalid_argument("mcts::Options::threads must be <= 256 (got " + std::to_string(threads) + ")");
    if (max_nodes < 2) throw std::invalid_argument("mcts::Options::max_nodes must be >= 2");
  }
};

/// Stopping rules; the first one that fires ends the run. Zero means "no limit"
/// for the counters and the deadline.
struct Budget {
  std::uint64_t max_iterations = 10000;  ///< expansions (selection + expansion + evaluation + backup)
  std::uint64_t max_evaluations = 0;     ///< rollouts; checked after each iteration
  /// The paper's rule: stop when selection reaches a terminal node (off by
  /// default: a search spends the budget it is given; a selected terminal is
  /// then sampled again).
  bool stop_at_full_depth = false;
  std::uint64_t stable_iterations = 0;     ///< stop when the recommended path is unchanged this many iterations
  std::chrono::nanoseconds time_limit{0};  ///< wall-clock deadline, anytime: overshoots by at most one iteration
  /// Asked before every iteration: a stop requested (another thread shutting
  /// the search's owner down) ends the run at once (StopReason::cancelled).
  std::stop_token cancel{};
};

/// Why a run stopped (Result::stop).
enum class StopReason {
  not_run,        ///< no run has ended yet (a Result not yet filled by a run)
  iterations,     ///< Budget::max_iterations reached
  evaluations,    ///< Budget::max_evaluations reached
  time_limit,     ///< Budget::time_limit passed
  full_depth,     ///< selection reached a terminal node (Budget::stop_at_full_depth)
  converged,      ///< recommended path unchanged for Budget::stable_iterations
  node_limit,     ///< Options::max_nodes reached
  root_terminal,  ///< the root state has no feasible action
  cancelled,      ///< Budget::cancel asked for a stop
};

/// The enumerator's name ("time_limit" for StopReason::time_limit).
inline const char* to_string(StopReason r) {
  switch (r) {
    case StopReason::not_run:
      return "not_run";
    case StopReason::iterations:
      return "iterations";
    case StopReason::evaluations:
      return "evaluations";
    case StopReason::time_limit:
      return "time_limit";
    case StopReason::full_depth:
      return "full_depth";
    case StopReason::converged:
      return "converged";
    case StopReason::node_limit:
      return "node_limit";
    case StopReason::root_terminal:
      return "root_terminal";
    case StopReason::cancelled:
      return "cancelled";
  }
  return "unknown";
}

/// What a run answers: the recommended path, its value, the work done and why it stopped.
template <class D>
struct Result {
  std::vector<typename D::Action> actions;                 ///< recommended path from the root
  double cost = std::numeric_limits<double>::quiet_NaN();  ///< mean value of the deepest node on that path
  std::uint64_t iterations = 0;                            ///< in this run
  std::uint64_t evaluations = 0;                           ///< rollouts in this run
  StopReason stop = StopReason::not_run;                   ///< which stopping rule ended the run
  std::chrono::nanoseconds elapsed{0};                     ///< wall-clock time of the run
  std::uint32_t tree_nodes = 0;  ///< nodes in the tree after the run (created, not just allocated)
  /// For a domain that records its rollouts (mcts::DomainRecordsRollouts):
  /// the best full sequence any rollout of this run evaluated, from the root
  /// (the tree path to the evaluated node, then the rollout's completion),
  /// and its value; ties go to the first evaluated (in node and rollout
  /// order, so the thread count does not change it). Empty, NaN otherwise.
  /// For a deterministic domain this is a real, exactly valued answer, and
  /// often a better one than `actions`, whose mean is diluted by the
  /// exploration below it.
  std::vector<typename D::Action> best_evaluated;
  /// The value of best_evaluated (NaN when there is none).
  double best_evaluated_value = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace mcts
