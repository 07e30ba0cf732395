/// @file
/// Export of a search tree as Graphviz DOT through Boost.Graph, so that any
/// search can be drawn with `dot -Tsvg`. Boost.Graph is used only here, at the
/// edge: the live tree is the arena of mcts/tree.hpp.
#pragma once

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/graphviz.hpp>
#include <boost/property_map/dynamic_property_map.hpp>
#include <cstdint>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "mcts/tree.hpp"

namespace mcts {

namespace detail {
template <class T>
concept Streamable = requires(std::ostream& os, const T& t) {
  os << t;
};
}  // namespace detail

/// A vertex of the exported graph: one created node of the tree.
struct GraphvizVertex {
  std::string label;         ///< `"<action>\nn=<visits> J=<mean>"`
  std::uint32_t visits = 0;  ///< the node's visits (Stats::visits)
  double mean = 0.0;         ///< its mean value (Stats::mean())
  std::uint32_t depth = 0;   ///< actions from the root
};
/// An edge of the exported graph: from a node to one of its children.
struct GraphvizEdge {
  std::string label;  ///< the action
};
// bidirectionalS keeps one edge list, whose iterator GCC 12 does not flag
// (directedS's edge iterator trips a false -Wmaybe-uninitialized in Boost 1.74).
/// The exported graph: vertices and edges carry GraphvizVertex and GraphvizEdge.
using GraphvizGraph =
    boost::adjacency_list<boost::vecS, boost::vecS, boost::bidirectionalS, GraphvizVertex, GraphvizEdge>;

/// The created nodes of a tree as a Boost graph (vertex i = i-th node in
/// breadth-first order, vertex 0 = root).
template <class State, class Action>
GraphvizGraph to_boost_graph(const Tree<State, Action>& tree) {
  GraphvizGraph g;
  if (tree.empty()) return g;
  auto action_text = [&](NodeId id) -> std::string {
    if constexpr (detail::Streamable<Action>) {
      std::ostringstream s;
      s << tree.action(id);
      return s.str();
    } else {
      return "#" + std::to_string(id - tree.node(tree.node(id).parent).first_child);
    }
  };
  std::vector<std::pair<NodeId, GraphvizGraph::vertex_descriptor>> queue;
  auto add = [&](NodeId id) {
    const auto& s = tree.stats(id);
    const std::string action = id == tree.root() ? std::string("root") : action_text(id);
    std::ostringstream label;
    label << action << "\\nn=" << s.visits << " J=" << s.mean();
    // add_vertex(g) then assign: the property overload goes through
    // named_graph's optional, which GCC 12 flags falsely (-Wmaybe-uninitialized).
    const auto v = boost::add_vertex(g);
    g[v] = GraphvizVertex{label.str(), s.visits, s.mean(), tree.node(id).depth};
    queue.emplace_back(id, v);
    return v;
  };
  add(tree.root());
  for (std::size_t i = 0; i < queue.size(); ++i) {
    const auto [id, v] = queue[i];
    for (NodeId c : tree.children(id)) {
      const auto w = add(c);
      const auto e = boost::add_edge(v, w, g).first;
      g[e].label = action_text(c);
    }
  }
  return g;
}

/// The dynamic properties under which vertices and edges are written (and can
/// be read back with boost::read_graphviz).
inline boost::dynamic_properties graphviz_properties(GraphvizGraph& g) {
  boost::dynamic_properties dp(boost::ignore_other_properties);
  dp.property("node_id", boost::get(boost::vertex_index, g));
  dp.property("label", boost::get(&GraphvizVertex::label, g));
  dp.property("visits", boost::get(&GraphvizVertex::visits, g));
  dp.property("mean", boost::get(&GraphvizVertex::mean, g));
  dp.property("depth", boost::get(&GraphvizVertex::depth, g));
  dp.property("label", boost::get(&GraphvizEdge::label, g));
  return dp;
}

/// Write the tree of a search (anything with tree()) as DOT.
template <class SearchT>
void write_graphviz(std::ostream& os, const SearchT& search) {
  GraphvizGraph g = to_boost_graph(search.tree());
  boost::write_graphviz_dp(os, g, graphviz_properties(g));
}

}  // namespace mcts
