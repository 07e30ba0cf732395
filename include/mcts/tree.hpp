/// @file
/// The search tree: nodes in one contiguous arena addressed by 32-bit indices,
/// children of a node in one contiguous block, states and actions in parallel
/// arrays. Storage is reused across runs (clear() keeps capacity), so a warm
/// search allocates nothing per iteration.
#pragma once

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "mcts/policies.hpp"

namespace mcts {

/// Index of a node in the tree's arena.
using NodeId = std::uint32_t;
/// The null NodeId: no parent, no child block, or no node.
inline constexpr NodeId no_node = std::numeric_limits<NodeId>::max();

/// One slot of the arena: a node's statistics, its links and its state flags.
struct Node {
  Stats stats;                     ///< its value statistics (16 bytes)
  std::uint64_t serial = 0;        ///< creation number: keys the node's random streams
  NodeId parent = no_node;         ///< no_node for the root
  NodeId first_child = no_node;    ///< block of num_children slots
  std::uint32_t num_children = 0;  ///< feasible actions (slots allocated)
  std::uint32_t num_created = 0;   ///< slots [0, num_created) hold real children
  std::uint16_t depth = 0;         ///< actions from the root
  bool generated = false;          ///< actions have been asked of the domain
  bool created = false;            ///< holds a state (false: an untried action's slot)
  /// Its actions have been asked for and there are none.
  [[nodiscard]] bool terminal() const noexcept { return generated && num_children == 0; }
  /// Its actions have been asked for and every one has its child created.
  [[nodiscard]] bool fully_expanded() const noexcept { return generated && num_created == num_children; }
};
static_assert(sizeof(Node) <= 48, "a Node should stay small: it is walked on every selection");

template <class State, class Action>
/// The search tree: an arena of nodes, with their states and actions in parallel arrays (see tree.hpp).
class Tree {
 public:
  /// Slots in use, the root's included (as slots()).
  [[nodiscard]] std::uint32_t size() const noexcept { return used_; }
  /// No root yet.
  [[nodiscard]] bool empty() const noexcept { return used_ == 0; }
  /// The root's id (0), or no_node when empty.
  [[nodiscard]] NodeId root() const noexcept { return used_ ? 0 : no_node; }

  /// Node `id`.
  [[nodiscard]] const Node& node(NodeId id) const { return nodes_[checked(id)]; }
  /// The statistics of node `id`.
  [[nodiscard]] const Stats& stats(NodeId id) const { return nodes_[checked(id)].stats; }
  /// The state of a created node (every node reachable through children()).
  [[nodiscard]] const State& state(NodeId id) const { return *states_[checked(id)]; }
  /// The action that leads from the parent into this node (not for the root).
  [[nodiscard]] const Action& action(NodeId id) const { return *actions_[checked(id)]; }

  /// The created children of a node, as a half-open index range.
  struct Children {
    NodeId first;         ///< the first child's id
    std::uint32_t count;  ///< how many children
    /// Iterates over the children's ids.
    struct iterator {
      NodeId id;  ///< the current child's id
      /// The current child's id.
      NodeId operator*() const noexcept { return id; }
      /// The next child.
      iterator& operator++() noexcept {
        ++id;
        return *this;
      }
      /// Whether both are at the same child.
      bool operator==(const iterator&) const = default;
    };
    /// The first child.
    [[nodiscard]] iterator begin() const noexcept { return {first}; }
    /// One past the last child.
    [[nodiscard]] iterator end() const noexcept { return {first + count}; }
    /// How many children.
    [[nodiscard]] std::uint32_t size() const noexcept { return count; }
  };
  /// The created children of node `id`.
  [[nodiscard]] Children children(NodeId id) const {
    const Node& n = nodes_[checked(id)];
    return {n.first_child, n.num_created};
  }

  /// Total slots allocated (created nodes plus untried actions).
  [[nodiscard]] std::uint32_t slots() const noexcept { return used_; }
  /// Nodes that hold a state (created, not just allocated).
  [[nodiscard]] std::uint32_t created() const noexcept { return created_; }

  // ---- mutation, for the search ----------------------------------------
  /// Drops every node, keeping the storage.
  void clear() noexcept {
    used_ = 0;
    created_ = 0;
  }

  /// Clears the tree and makes a root holding `s`; returns its id.
  NodeId make_root(const State& s, std::uint64_t serial) {
    clear();
    const NodeId id = grow();
    nodes_[id] = Node{};
    nodes_[id].serial = serial;
    nodes_[id].created = true;
    assign(states_[id], s);
    ++created_;
    return id;
  }

  /// Allocate a contiguous block of untried child slots holding `actions`.
  NodeId allocate_children(NodeId parent, const std::vector<Action>& actions) {
    const auto first = used_;
    for (const Action& a : actions) {
      const NodeId id = grow();
      Node& n = nodes_[id];
      n = Node{};
      n.parent = parent;
      n.depth = static_cast<std::uint16_t>(nodes_[parent].depth + 1);
      assign(actions_[id], a);
    }
    Node& p = nodes_[parent];
    p.generated = true;
    p.first_child = actions.empty() ? no_node : first;
    p.num_children = static_cast<std::uint32_t>(actions.size());
    p.num_created = 0;
    return first;
  }

  /// Turn slot `id` into a real node with its state.
  template <class S>
  void create(NodeId id, S&& state, std::uint64_t serial) {
    Node& n = nodes_[id];
    n.serial = serial;
    n.created = true;
    assign(states_[id], std::forward<S>(state));
    ++created_;
  }

  /// Node `id`, for writing.
  Node& mutable_node(NodeId id) { return nodes_[checked(id)]; }
  /// Exchanges the actions of slots `a` and `b` (untried slots, for a shuffled expansion).
  void swap_slots(NodeId a, NodeId b) { std::swap(actions_[a], actions_[b]); }

  /// Keep only the subtree under `new_root`, re-packed breadth first into
  /// `spare` (whose storage is reused), then swap. Depths are re-based.
  /// Breadth-first order keeps every node's children in one block.
  void keep_subtree(NodeId new_root, Tree& spare, std::vector<NodeId>& old_of_new) {
    spare.clear();
    old_of_new.clear();
    const std::uint16_t base_depth = nodes_[new_root].depth;
    auto copy_slot = [&](NodeId old_id, NodeId new_parent) {
      const NodeId id = spare.grow();
      const Node& o = nodes_[old_id];
      Node& n = spare.nodes_[id];
      n = o;
      n.parent = new_parent;
      n.depth = static_cast<std::uint16_t>(o.depth - base_depth);
      // A leaf is asked for its actions again: in a receding-horizon domain
      // (the gait planner's) the old horizon is no longer the end, and a
      // node kept as terminal would stop the next search at once.
      if (o.generated && o.num_children == 0) n.generated = false;
      if (actions_[old_id]) assign(spare.actions_[id], *actions_[old_id]);
      if (o.created) {
        assign(spare.states_[id], *states_[old_id]);
        ++spare.created_;
      }
      old_of_new.push_back(old_id);
      return id;
    };
    copy_slot(new_root, no_node);
    for (NodeId i = 0; i < spare.used_; ++i) {
      const Node& o = nodes_[old_of_new[i]];
      if (!o.created || !o.generated || o.num_children == 0) continue;
      const NodeId first = spare.used_;
      for (std::uint32_t k = 0; k < o.num_children; ++k) copy_slot(o.first_child + k, i);
      spare.nodes_[i].first_child = first;
    }
    swap(spare);
  }

  /// Exchanges the contents of the two trees.
  void swap(Tree& other) noexcept {
    std::swap(nodes_, other.nodes_);
    std::swap(states_, other.states_);
    std::swap(actions_, other.actions_);
    std::swap(used_, other.used_);
    std::swap(created_, other.created_);
  }

  /// Destroys the states and actions of the slots past the tree (kept by
  /// clear() and by a smaller tree, for reuse), keeping the vectors'
  /// capacity: for a domain whose values own resources. Allocates nothing.
  void release_unused() {
    nodes_.resize(used_);
    states_.resize(used_);
    actions_.resize(used_);
  }

  /// Room for `n` slots without reallocation.
  void reserve(std::size_t n) {
    nodes_.reserve(n);
    states_.reserve(n);
    actions_.reserve(n);
  }

 private:
  NodeId checked(NodeId id) const {
    assert(id < used_);
    return id;
  }

  NodeId grow() {
    const NodeId id = used_++;
    if (id == nodes_.size()) {
      nodes_.emplace_back();
      states_.emplace_back();
      actions_.emplace_back();
    }
    return id;
  }

  // Assign into an optional, reusing the held object's storage when engaged.
  template <class T, class V>
  static void assign(std::optional<T>& slot, V&& value) {
    if (slot) {
      *slot = std::forward<V>(value);
    } else {
      slot.emplace(std::forward<V>(value));
    }
  }

  std::vector<Node> nodes_;
  std::vector<std::optional<State>> states_;
  std::vector<std::optional<Action>> actions_;
  std::uint32_t used_ = 0;
  std::uint32_t created_ = 0;
};

}  // namespace mcts
