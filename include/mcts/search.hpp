/// @file
/// mcts::Search: the generic Monte Carlo Tree Search, with selection, expansion,
/// evaluation and backup as type parameters.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <limits>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include "mcts/domain.hpp"
#include "mcts/options.hpp"
#include "mcts/policies.hpp"
#include "mcts/rng.hpp"
#include "mcts/tree.hpp"
#include "mcts/worker_pool.hpp"

/// The search, for any discrete planning problem: mcts::Search, its policies, options and tree (header-only).
namespace mcts {

/// The generic Monte Carlo Tree Search over a Domain `D`, with its four policies as type parameters.
template <Domain D, SelectPolicy Select = Lcb, ExpandPolicy Expand = ExpandAll, class Evaluate = RandomRollouts,
          BackupPolicy Backup = MeanBackup>
requires EvaluatePolicy<Evaluate, D>
class Search {
 public:
  using DomainType = D;                  ///< the domain type
  using State = typename D::State;       ///< the domain's state
  using Action = typename D::Action;     ///< the domain's action
  using TreeType = Tree<State, Action>;  ///< the tree the search grows
  /// Whether rollouts report their actions, so that Result::best_evaluated is kept.
  static constexpr bool records_rollouts = RecordingEvaluatePolicy<Evaluate, D>;

  /// Takes the domain, the options (validated: bad ones throw std::invalid_argument) and the policies.
  explicit Search(D domain, Options options = {}, Select select = {}, Expand expand = {}, Evaluate evaluate = {},
                  Backup backup = {})
      : domain_(std::move(domain)),
        options_(validated(options)),
        select_(std::move(select)),
        expand_(std::move(expand)),
        evaluate_(std::move(evaluate)),
        backup_(std::move(backup)) {
    if (options_.threads > 1) pool_ = std::make_unique<detail::WorkerPool>(options_.threads);
  }

  /// Start afresh from `root` and search within `budget`.
  Result<D> run(const State& root, const Budget& budget) {
    reset(root);
    return run(budget);
  }

  /// Go on searching the current tree (after advance(), or to spend more budget).
  Result<D> run(const Budget& budget) {
    if (tree_.empty()) throw std::logic_error("mcts::Search::run(budget): no root; call run(state, budget) first");
    Result<D> result;
    run_into(budget, result);
    return result;
  }

  /// As run(budget), writing into `result` so that its storage is reused.
  void run_into(const Budget& budget, Result<D>& result) {
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    const bool has_deadline = budget.time_limit.count() > 0;
    const auto deadline = start + budget.time_limit;
    result.iterations = 0;
    result.evaluations = 0;
    result.stop = StopReason::not_run;
    std::uint64_t stable = 0;
    bool have_path = false;
    have_best_ = false;
    best_value_ = std::numeric_limits<double>::quiet_NaN();
    best_actions_.clear();

    try {
      for (;;) {
        StopReason why = StopReason::not_run;
        if (budget.cancel.stop_requested())
          why = StopReason::cancelled;
        else if (budget.max_iterations && result.iterations >= budget.max_iterations)
          why = StopReason::iterations;
        else if (budget.max_evaluations && result.evaluations >= budget.max_evaluations)
          why = StopReason::evaluations;
        else if (has_deadline && result.iterations > 0 && clock::now() >= deadline)
          why = StopReason::time_limit;
        if (why != StopReason::not_run) {
          result.stop = why;
          break;
        }

        const NodeId leaf = select_leaf();
        if (leaf == no_node) {
          result.stop = StopReason::node_limit;
          break;
        }
        const Node& n = tree_.node(leaf);
        if (n.terminal()) {
          if (leaf == tree_.root()) {
            result.stop = StopReason::root_terminal;
            break;
          }
          if (budget.stop_at_full_depth) {
            result.stop = StopReason::full_depth;
            break;
          }
          result.evaluations += evaluate_terminal(leaf);
        } else {
          const std::size_t want =
              std::min<std::size_t>(expand_.batch(n.num_children - n.num_created), n.num_children - n.num_created);
          if (want == 0) throw std::logic_error("mcts::Search: the expansion policy created no child");
          result.evaluations += expand_and_evaluate(leaf, static_cast<std::uint32_t>(want));
        }
        ++result.iterations;

        if (budget.stable_iterations) {
          recommended_path(path_now_);
          if (have_path && path_now_ == path_before_) {
            if (++stable >= budget.stable_iterations) {
              result.stop = StopReason::converged;
              break;
            }
          } else {
            stable = 0;
          }
          std::swap(path_now_, path_before_);
          have_path = true;
        }
      }
    } catch (...) {
      // A half-updated tree would hold children without statistics: drop it.
      tree_.clear();
      throw;
    }

    fill_result(result);
    result.elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(clock::now() - start);
  }

  /// Re-root on the child reached by `action`, keeping its subtree and its
  /// statistics. Returns false when that child was never created, in which case
  /// the tree restarts from apply(root, action).
  bool advance(const Action& action) {
    if (tree_.empty()) throw std::logic_error("mcts::Search::advance: the search has no root");
    const NodeId root = tree_.root();
    for (NodeId c : tree_.children(root)) {
      if (tree_.action(c) == action) {
        tree_.keep_subtree(c, spare_, scratch_ids_);
        return true;
      }
    }
    State next = domain_.apply(tree_.state(root), action);
    reset(next);
    return false;
  }

  /// Drop the tree and start from `root` (storage is kept). Random streams
  /// restart too, so run(state, budget) depends only on seed, state and budget.
  void reset(const State& root) {
    next_serial_ = 0;
    lowest_sample_ = std::numeric_limits<double>::infinity();
    highest_sample_ = -std::numeric_limits<double>::infinity();
    tree_.make_root(root, next_serial_++);
  }

  /// Drops the tree (its storage is kept): run(state, budget) starts a new one.
  void clear() noexcept { tree_.clear(); }

  /// Destroys every state and action the tree does not hold: the slots
  /// past it, the spare tree advance() re-packed from, the last action
  /// list and recorded rollouts. For a domain whose values own resources
  /// (the Python bindings' objects); storage is otherwise kept for reuse,
  /// and a real-time owner need not call this.
  void release_unused() {
    tree_.release_unused();
    spare_.clear();
    spare_.release_unused();
    actions_scratch_.clear();
    for (auto& c : completions_) c.clear();
    best_actions_.clear();
  }

  /// The current tree.
  [[nodiscard]] const TreeType& tree() const noexcept { return tree_; }
  /// The domain the search uses.
  [[nodiscard]] const D& domain() const noexcept { return domain_; }
  /// The one instance the search uses, for its owner to update between runs
  /// (e.g.\ the situation a receding-horizon domain plans from); not during one.
  [[nodiscard]] D& domain() noexcept { return domain_; }
  /// The options, as validated.
  [[nodiscard]] const Options& options() const noexcept { return options_; }
  /// The selection policy the search uses.
  [[nodiscard]] const Select& select_policy() const noexcept { return select_; }

  /// The recommended path as node ids, root excluded.
  void recommended_path(std::vector<NodeId>& out) const {
    out.clear();
    if (tree_.empty()) return;
    NodeId id = tree_.root();
    for (;;) {
      const auto kids = tree_.children(id);
      if (kids.size() == 0) return;
      NodeId best = kids.first;
      double best_pref = select_.preference(tree_.stats(best));
      for (NodeId c : kids) {
        const double p = select_.preference(tree_.stats(c));
        if (p > best_pref) {
          best_pref = p;
          best = c;
        }
      }
      out.push_back(best);
      id = best;
    }
  }

  /// Room for `nodes` tree nodes, and for expansions of up to `samples`
  /// rollouts whose recorded completions have up to `completion_length`
  /// actions: a search within these sizes allocates nothing, even on its
  /// first run (a real-time owner sizes it up front instead of waiting for
  /// its tables to grow).
  void reserve(std::size_t nodes, std::size_t samples = 0, std::size_t completion_length = 0) {
    tree_.reserve(nodes);
    spare_.reserve(nodes);
    samples_.reserve(samples);
    path_now_.reserve(completion_length + 64);
    path_before_.reserve(completion_length + 64);
    scratch_ids_.reserve(std::max<std::size_t>(nodes, 64));
    best_actions_.reserve(completion_length + 64);
    if constexpr (records_rollouts) {
      if (completions_.size() < samples) completions_.resize(samples);
      for (auto& c : completions_) c.reserve(completion_length);
    }
  }

 private:
  static Options validated(Options o) {
    o.validate();
    return o;
  }

  // Descend from the root by the selection policy to the first node that is
  // terminal or still has untried actions; no_node when the arena is full.
  NodeId select_leaf() {
    NodeId id = tree_.root();
    for (;;) {
      if (!tree_.node(id).generated && !generate(id)) return no_node;
      const Node& g = tree_.node(id);
      if (g.terminal() || !g.fully_expanded()) return id;
      NodeId best = g.first_child;
      double best_priority = -std::numeric_limits<double>::infinity();
      const std::uint32_t parent_visits = g.stats.visits;
      const double exploration = options_.exploration * exploration_scale();
      for (NodeId c : tree_.children(id)) {
        const double p = select_.priority(tree_.stats(c), parent_visits, exploration);
        if (p > best_priority) {
          best_priority = p;
          best = c;
        }
      }
      id = best;
    }
  }

  // Ask the domain for the actions of `id` and allocate their slots; false
  // (and nothing changed) when they would not fit under Options::max_nodes.
  bool generate(NodeId id) {
    actions_scratch_.clear();
    domain_.actions(tree_.state(id), actions_scratch_);
    if (tree_.slots() + actions_scratch_.size() > options_.max_nodes) return false;
    const NodeId first = tree_.allocate_children(id, actions_scratch_);
    if (shuffles(expand_)) {
      Rng rng = Rng::stream(options_.seed, tree_.node(id).serial, shuffle_stream);
      for (std::size_t i = actions_scratch_.size(); i > 1; --i) {
        const auto j = static_cast<NodeId>(rng.uniform_index(i));
        tree_.swap_slots(first + static_cast<NodeId>(i - 1), first + j);
      }
    }
    return true;
  }

  // Create `count` untried children of `parent`, evaluate each, back up.
  std::size_t expand_and_evaluate(NodeId parent, std::uint32_t count) {
    const Node& p = tree_.node(parent);
    const NodeId first = p.first_child + p.num_created;
    for (std::uint32_t k = 0; k < count; ++k) {
      const NodeId c = first + k;
      tree_.create(c, domain_.apply(tree_.state(parent), tree_.action(c)), next_serial_++);
    }
    tree_.mutable_node(parent).num_created += count;

    std::size_t per_node = evaluate_.samples(options_);
    if (options_.rollouts_per_expansion > 0)
      per_node =
          std::clamp<std::size_t>(options_.rollouts_per_expansion / count, 1, std::max<std::size_t>(per_node, 1));
    if (per_node == 0) throw std::logic_error("mcts::Search: the evaluation policy draws no sample");
    evaluate_nodes(first, count, per_node);

    double total = 0.0;
    for (std::uint32_t k = 0; k < count; ++k) {
      double sum = 0.0;
      for (std::size_t r = 0; r < per_node; ++r) sum += samples_[k * per_node + r];
      Node& c = tree_.mutable_node(first + k);
      c.stats.value_sum = sum;
      c.stats.visits = static_cast<std::uint32_t>(per_node);
      total += sum;
    }
    back_up(parent, backup_.to_parent(total), static_cast<std::uint32_t>(count * per_node));
    return count * per_node;
  }

  // A terminal node selected again: sample it afresh (for games its value is
  // exact) and back that up through it.
  std::size_t evaluate_terminal(NodeId id) {
    const std::size_t per_node = evaluate_.samples(options_);
    evaluate_nodes(id, 1, per_node);
    double sum = 0.0;
    for (std::size_t r = 0; r < per_node; ++r) sum += samples_[r];
    back_up(id, sum, static_cast<std::uint32_t>(per_node));
    return per_node;
  }

  // samples_[k * per_node + r] = value of rollout r of node first + k. Each
  // rollout's random stream depends on (seed, node serial, r) only, so the
  // values do not depend on the thread count or on scheduling.
  void evaluate_nodes(NodeId first, std::uint32_t count, std::size_t per_node) {
    const std::size_t total = count * per_node;
    if (samples_.size() < total) samples_.resize(total);
    if constexpr (records_rollouts)
      if (completions_.size() < total) completions_.resize(total);
    auto one = [&](std::size_t index, std::size_t worker) {
      const NodeId id = first + static_cast<NodeId>(index / per_node);
      Rng rng = Rng::stream(options_.seed, tree_.node(id).serial, index % per_node);
      double v;
      if constexpr (records_rollouts) {
        v = static_cast<double>(evaluate_.sample(domain_, tree_.state(id), rng, worker, completions_[index]));
      } else {
        v = static_cast<double>(evaluate_.sample(domain_, tree_.state(id), rng, worker));
      }
      samples_[index] = v;
    };
    if (pool_) {
      pool_->run(total, one);
    } else {
      for (std::size_t i = 0; i < total; ++i) one(i, 0);
    }
    for (std::size_t i = 0; i < total; ++i) {
      if (std::isnan(samples_[i])) throw std::runtime_error("mcts::Search: a rollout returned NaN");
      lowest_sample_ = std::min(lowest_sample_, samples_[i]);
      highest_sample_ = std::max(highest_sample_, samples_[i]);
      if constexpr (records_rollouts) {
        const double v = samples_[i];
        if (!have_best_ || (minimizes() ? v < best_value_ : v > best_value_)) {
          have_best_ = true;
          best_value_ = v;
          path_to(first + static_cast<NodeId>(i / per_node), best_actions_);
          const auto& c = completions_[i];
          best_actions_.insert(best_actions_.end(), c.begin(), c.end());
        }
      }
    }
  }

  // The actions from the root to `id`.
  void path_to(NodeId id, std::vector<Action>& out) {
    scratch_ids_.clear();
    for (; tree_.node(id).parent != no_node; id = tree_.node(id).parent) scratch_ids_.push_back(id);
    out.clear();
    for (auto it = scratch_ids_.rbegin(); it != scratch_ids_.rend(); ++it) out.push_back(tree_.action(*it));
  }

  static constexpr bool minimizes() {
    static_assert(
        !records_rollouts || requires { Select::minimizes; },
        "mcts::Search: a domain that records its rollouts needs a Select policy that says whether it "
        "minimizes (static constexpr bool minimizes), to keep the best evaluated sequence");
    if constexpr (requires { Select::minimizes; }) {
      return Select::minimizes;
    } else {
      return true;
    }
  }

  // Add (sum, visits) to `id`, then carry it up to the root through the
  // backup policy.
  void back_up(NodeId id, double sum, std::uint32_t visits) {
    for (;;) {
      Node& n = tree_.mutable_node(id);
      n.stats.value_sum += sum;
      n.stats.visits += visits;
      if (n.parent == no_node) return;
      id = n.parent;
      sum = backup_.to_parent(sum);
    }
  }

  void fill_result(Result<D>& result) {
    recommended_path(path_now_);
    result.actions.clear();
    for (NodeId id : path_now_) result.actions.push_back(tree_.action(id));
    result.cost = path_now_.empty() ? std::numeric_limits<double>::quiet_NaN() : tree_.stats(path_now_.back()).mean();
    result.tree_nodes = tree_.created();
    result.best_evaluated = best_actions_;  // reuses the result's storage
    result.best_evaluated_value = have_best_ ? best_value_ : std::numeric_limits<double>::quiet_NaN();
  }

  // 1, or the spread of the sampled values (Options::normalize_exploration).
  [[nodiscard]] double exploration_scale() const noexcept {
    if (!options_.normalize_exploration || !(highest_sample_ > lowest_sample_)) return 1.0;
    return highest_sample_ - lowest_sample_;
  }

  static constexpr std::uint64_t shuffle_stream = 0xffffffffffffULL;

  D domain_;
  Options options_;
  Select select_;
  Expand expand_;
  Evaluate evaluate_;
  Backup backup_;
  std::unique_ptr<detail::WorkerPool> pool_;
  TreeType tree_;
  TreeType spare_;
  std::vector<Action> actions_scratch_;
  std::vector<double> samples_;
  std::vector<NodeId> path_now_, path_before_, scratch_ids_;
  std::vector<std::vector<Action>> completions_;  // per sample of an expansion (recording rollouts)
  std::vector<Action> best_actions_;
  double best_value_ = std::numeric_limits<double>::quiet_NaN();
  bool have_best_ = false;
  std::uint64_t next_serial_ = 0;
  double lowest_sample_ = std::numeric_limits<double>::infinity();
  double highest_sample_ = -std::numeric_limits<double>::infinity();
};

}  // namespace mcts
