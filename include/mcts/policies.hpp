/// @file
/// The four policies of mcts::Search (selection, expansion, evaluation, backup),
/// each with its own small concept, and the stock implementations.
///
/// Value convention: a node's statistics are kept in the frame of its Select
/// policy: costs for Lcb (lower is better), rewards for Ucb1 (higher is better).
/// A Backup policy maps a child's contribution into its parent's frame.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "mcts/domain.hpp"
#include "mcts/options.hpp"
#include "mcts/rng.hpp"

namespace mcts {

/// What a node knows about its value: the sum of the values backed up through it
/// and how many samples that sum holds.
struct Stats {
  double value_sum = 0.0;    ///< the sum of the values backed up through the node
  std::uint32_t visits = 0;  ///< how many samples that sum holds
  /// The mean value, value_sum / visits (0 before the first visit).
  [[nodiscard]] double mean() const noexcept { return visits ? value_sum / visits : 0.0; }
};

// ---- Selection -----------------------------------------------------------
/// priority(): the child with the largest priority is descended into.
/// preference(): the child with the largest preference is recommended in the
/// final path (exploitation only).
/// Optionally `static constexpr bool minimizes`: whether lower values are
/// better (costs, Lcb) or higher (rewards, Ucb1); the search needs it to keep
/// the best evaluated sequence of a domain that records its rollouts.
template <class P>
concept SelectPolicy = requires(const P& p, const Stats& child, std::uint32_t parent_visits, double exploration) {
  { p.priority(child, parent_visits, exploration) } -> std::convertible_to<double>;
  { p.preference(child) } -> std::convertible_to<double>;
};

/// The paper's tree policy: minimise the lower confidence bound of the cost,
///   LCB = J_mean - c * sqrt(log N_parent / n_child).
struct Lcb {
  static constexpr bool minimizes = true;  ///< lower values are better: Lcb keeps costs
  /// The bound J_mean - c * sqrt(log N_parent / n_child) of `child`.
  [[nodiscard]] static double bound(const Stats& child, std::uint32_t parent_visits, double exploration) noexcept {
    return child.mean() - exploration * std::sqrt(std::log(static_cast<double>(parent_visits)) / child.visits);
  }
  /// Minus the bound: the child with the lowest bound is descended into.
  [[nodiscard]] double priority(const Stats& child, std::uint32_t parent_visits, double exploration) const noexcept {
    return -bound(child, parent_visits, exploration);
  }
  /// Recommend the lowest mean cost.
  [[nodiscard]] double preference(const Stats& child) const noexcept { return -child.mean(); }
};

/// UCB1 on rewards: maximise mean + c * sqrt(log N_parent / n_child);
/// recommends the most visited child (robust for noisy game values).
struct Ucb1 {
  static constexpr bool minimizes = false;  ///< higher values are better: Ucb1 keeps rewards
  /// The bound mean + c * sqrt(log N_parent / n_child) of `child`.
  [[nodiscard]] static double bound(const Stats& child, std::uint32_t parent_visits, double exploration) noexcept {
    return child.mean() + exploration * std::sqrt(std::log(static_cast<double>(parent_visits)) / child.visits);
  }
  /// The bound itself: the child with the highest bound is descended into.
  [[nodiscard]] double priority(const Stats& child, std::uint32_t parent_visits, double exploration) const noexcept {
    return bound(child, parent_visits, exploration);
  }
  /// The child's visits: the most visited child is recommended.
  [[nodiscard]] double preference(const Stats& child) const noexcept { return static_cast<double>(child.visits); }
};

// ---- Expansion -----------------------------------------------------------
/// batch(untried): how many of a selected node's untried children to create now.
/// shuffle_actions (a constant) or shuffle() (a policy's choice at run time):
/// create them in a seeded random order instead of the domain's order.
template <class P>
concept ExpandPolicy = requires(const P& p, std::size_t untried) {
  { p.batch(untried) } -> std::convertible_to<std::size_t>;
}
&&(
    requires {
      { P::shuffle_actions } -> std::convertible_to<bool>;
    } ||
    requires(const P& p) {
      { p.shuffle() } -> std::convertible_to<bool>;
    });

/// Whether `p` creates children in a seeded random order (its shuffle(), or else its shuffle_actions).
template <ExpandPolicy P>
[[nodiscard]] bool shuffles(const P& p) noexcept {
  if constexpr (requires { p.shuffle(); })
    return p.shuffle();
  else
    return P::shuffle_actions;
}

/// The paper's rule: every feasible child of the selected leaf at once.
struct ExpandAll {
  static constexpr bool shuffle_actions = false;  ///< in the domain's order
  /// Every untried child.
  [[nodiscard]] std::size_t batch(std::size_t untried) const noexcept { return untried; }
};

/// At most `most` new children per iteration, in seeded random order (0:
/// every child at once, in the domain's order: ExpandAll). A node keeps being
/// selected for expansion until all its children exist, so a wide node is
/// opened over several iterations, each spending a few rollouts, and a
/// budget of iterations reaches fewer of its children.
/// With random_order false the children come in the domain's order (a
/// domain that lists its likeliest actions first gets those opened first).
struct ExpandBatch {
  std::size_t most = 0;      ///< new children per iteration at most (0: all at once)
  bool random_order = true;  ///< shuffle them (false: the domain's order)
  /// Up to `most` of the untried children (all of them when `most` is 0).
  [[nodiscard]] std::size_t batch(std::size_t untried) const noexcept {
    return most == 0 ? untried : std::min(untried, most);
  }
  /// A seeded random order when `most` caps the batch and random_order is set.
  [[nodiscard]] bool shuffle() const noexcept { return most != 0 && random_order; }
};

/// Classic UCT: one new child per iteration, in random order.
struct ExpandOne {
  static constexpr bool shuffle_actions = true;  ///< in random order
  /// One child while any is untried.
  [[nodiscard]] std::size_t batch(std::size_t untried) const noexcept { return untried ? 1 : 0; }
};

// ---- Evaluation ----------------------------------------------------------
/// samples(): values drawn per new node (averaged into its statistics);
/// sample(): one value, called concurrently from `worker` threads.
template <class E, class D>
concept EvaluatePolicy = Domain<D> &&
    requires(const E& e, const D& d, const typename D::State& s, Rng& rng, const Options& o, std::size_t worker) {
  { e.samples(o) } -> std::convertible_to<std::size_t>;
  { e.sample(d, s, rng, worker) } -> std::convertible_to<double>;
};

/// Optionally an evaluation policy also has
///   `double sample(d, s, rng, worker, std::vector<Action>& completion) const`
/// that reports the actions its sample took (for Result::best_evaluated).
template <class E, class D>
concept RecordingEvaluatePolicy = EvaluatePolicy<E, D> &&
    requires(const E& e, const D& d, const typename D::State& s, Rng& rng, std::size_t worker,
             std::vector<typename D::Action>& completion) {
  { e.sample(d, s, rng, worker, completion) } -> std::convertible_to<double>;
};

/// The paper's simulation policy: Options::rollouts_per_node random completions.
struct RandomRollouts {
  /// Options::rollouts_per_node samples per new node.
  [[nodiscard]] std::size_t samples(const Options& o) const noexcept { return o.rollouts_per_node; }
  /// One rollout of the domain (its worker-aware one when it has it).
  template <Domain D>
  double sample(const D& d, const typename D::State& s, Rng& rng, std::size_t worker) const {
    return call_rollout(d, s, rng, worker);
  }
  /// One recording rollout: `completion` receives the actions it took.
  template <Domain D>
  requires DomainRecordsRollouts<D>
  double sample(const D& d, const typename D::State& s, Rng& rng, std::size_t worker,
                std::vector<typename D::Action>& completion) const {
    return call_recording_rollout(d, s, rng, worker, completion);
  }
};

// ---- Backup --------------------------------------------------------------
/// to_parent(v): a value sum seen from a child, seen from its parent.
template <class B>
concept BackupPolicy = requires(const B& b, double v) {
  { b.to_parent(v) } -> std::convertible_to<double>;
};

/// The paper's rule: parents average everything below them.
struct MeanBackup {
  /// The value unchanged.
  [[nodiscard]] double to_parent(double v) const noexcept { return v; }
};

/// Two-player zero-sum: a child's value is the mover's, its parent belongs to
/// the other player.
struct NegamaxBackup {
  /// The value negated: what the child's player gains, the parent's player loses.
  [[nodiscard]] double to_parent(double v) const noexcept { return -v; }
};

}  // namespace mcts
