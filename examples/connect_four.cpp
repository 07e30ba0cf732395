// Plays Connect Four: MCTS (UCB1 + negamax backup) against a random player or
// against itself, printing the board after every move.
#include <boost/program_options.hpp>
#include <fstream>
#include <iostream>
#include <string>

#include <mcts/graphviz.hpp>
#include <mcts/mcts.hpp>

#include "cli.hpp"

#include "domains/connect_four.hpp"

namespace po = boost::program_options;
namespace c4 = examples::connect_four;

int main(int argc, char** argv) {
  po::options_description desc("connect_four: MCTS plays Connect Four\nOptions");
  desc.add_options()("help,h", "show this help")("iterations", po::value<std::uint64_t>()->default_value(2000),
                                                 "MCTS iterations per move")(
      "seed", po::value<std::uint64_t>()->default_value(1), "random seed (search and random player)")(
      "opponent", po::value<std::string>()->default_value("random"), "random | mcts")(
      "mcts-first", po::value<bool>()->default_value(true), "whether MCTS (X) moves first")(
      "exploration", po::value<double>()->default_value(1.0), "UCB1 exploration constant c")(
      "threads", po::value<std::size_t>()->default_value(1), "rollout threads")(
      "dot", po::value<std::string>(), "write the search tree of MCTS's first move as Graphviz DOT here");
  po::variables_map vm;
  if (const auto exit_code = examples::parse_command_line(argc, argv, desc, "connect_four", vm)) return *exit_code;
  const auto iterations = vm["iterations"].as<std::uint64_t>();
  const auto seed = vm["seed"].as<std::uint64_t>();
  const auto opponent = vm["opponent"].as<std::string>();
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
    const mcts::Options options{.exploration = vm["exploration"].as<double>(),
                                .rollouts_per_node = 1,
                                .seed = seed,
                                .threads = vm["threads"].as<std::size_t>()};
    Search search(c4::Domain{}, options);
    const mcts::Budget budget{.max_iterations = iterations, .stop_at_full_depth = false};
    mcts::Rng random_player(seed ^ 0x5eedULL);

    c4::Board board;
    const unsigned mcts_player = vm["mcts-first"].as<bool>() ? 0u : 1u;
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
        if (vm.count("dot") && !dot_written) {
          std::ofstream out(vm["dot"].as<std::string>());
          if (!out) throw std::runtime_error("cannot write --dot file '" + vm["dot"].as<std::string>() + "'");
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
