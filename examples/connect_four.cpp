// Plays Connect Four: MCTS (UCB1 + negamax backup) against a random player or
// against itself, printing the board after every move.
#include <fstream>
#include <iostream>
#include <string>

#include <mcts/graphviz.hpp>
#include <mcts/mcts.hpp>

#include "options/parser.hpp"
#include "domains/connect_four.hpp"

namespace c4 = examples::connect_four;

int main(int argc, char** argv) {
  std::uint64_t iterations = 2000, seed = 1;
  std::string opponent = "random", dot;
  bool mcts_first = true;
  double exploration = 1.0;
  std::size_t threads = 1;
  options::Parser cli("connect_four", "connect_four: MCTS plays Connect Four");
  cli.add(options::value("iterations", iterations, "MCTS iterations per move"));
  cli.add(options::value("seed", seed, "random seed (search and random player)"));
  cli.add(options::value("opponent", opponent, "random | mcts"));
  cli.add(options::value("mcts-first", mcts_first, "whether MCTS (X) moves first"));
  cli.add(options::value("exploration", exploration, "UCB1 exploration constant c"));
  cli.add(options::value("threads", threads, "rollout threads"));
  auto dot_option = options::value("dot", dot, "write the search tree of MCTS's first move as Graphviz DOT here");
  dot_option.show = nullptr;
  cli.add(std::move(dot_option));
  if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;
  if (opponent != "random" && opponent != "mcts") {
    std::cerr << "connect_four: --opponent must be 'random' or 'mcts' (got '" << opponent << "')\n";
    return 2;
  }
  if (iterations == 0) {
    std::cerr << "connect_four: --iterations must be >= 1\n";
    return 2;
  }

  try {
    using Search = mcts::Search<c4::Domain, mcts::Ucb1, mcts::ExpandAll, mcts::RandomRollouts, mcts::NegamaxBackup>;
    const mcts::Options options{.exploration = exploration, .rollouts_per_node = 1, .seed = seed, .threads = threads};
    Search search(c4::Domain{}, options);
    const mcts::Budget budget{.max_iterations = iterations, .stop_at_full_depth = false};
    mcts::Rng random_player(seed ^ 0x5eedULL);

    c4::Board board;
    const unsigned mcts_player = mcts_first ? 0u : 1u;
    bool dot_written = false;
    while (!board.over()) {
      int col;
      const bool mcts_turn = board.to_move == mcts_player || opponent == "mcts";
      if (mcts_turn) {
        const auto r = search.run(board, budget);
        col = r.actions.front();
        // The chosen child's mean is the mover's expected score in [-1, 1].
        double value = 0;
        for (auto c : search.tree().children(search.tree().root()))
          if (search.tree().action(c) == col) value = search.tree().stats(c).mean();
        std::cout << (board.to_move == 0 ? 'X' : 'O') << " (mcts) plays " << col << "  [" << r.iterations
                  << " iterations, " << r.evaluations << " rollouts, expected score " << value << ", "
                  << r.elapsed.count() / 1e6 << " ms]\n";
        if (!dot.empty() && !dot_written) {
          std::ofstream out(dot);
          if (!out) throw std::runtime_error("cannot write --dot file '" + dot + "'");
          mcts::write_graphviz(out, search);
          dot_written = true;
        }
      } else {
        std::vector<int> open;
        c4::Domain{}.actions(board, open);
        col = open[random_player.uniform_index(open.size())];
        std::cout << (board.to_move == 0 ? 'X' : 'O') << " (random) plays " << col << "\n";
      }
      board = c4::play(board, col);
      std::cout << board;
    }
    if (board.winner < 0)
      std::cout << "draw\n";
    else
      std::cout << (board.winner == 0 ? 'X' : 'O') << " wins"
                << (opponent == "random"
                        ? (static_cast<unsigned>(board.winner) == mcts_player ? " (mcts)" : " (random)")
                        : "")
                << "\n";
  } catch (const std::exception& e) {
    std::cerr << "connect_four: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
