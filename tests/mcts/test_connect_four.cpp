// A two-player game with Ucb1 + NegamaxBackup: tactics and strength.
#include <gtest/gtest.h>

#include "domains/connect_four.hpp"
#include <mcts/mcts.hpp>

namespace {

namespace c4 = examples::connect_four;
using Search = mcts::Search<c4::Domain, mcts::Ucb1, mcts::ExpandAll, mcts::RandomRollouts, mcts::NegamaxBackup>;

int best_move(const c4::Board& b, std::uint64_t seed, std::uint64_t iterations = 1500) {
  Search s(c4::Domain{}, mcts::Options{.exploration = 1.0, .rollouts_per_node = 1, .seed = seed, .threads = 1});
  return s.run(b, mcts::Budget{.max_iterations = iterations, .stop_at_full_depth = false}).actions.front();
}

TEST(ConnectFour, RulesDetectFourInARow) {
  EXPECT_EQ(c4::from_moves({0, 6, 1, 6, 2, 6, 3}).winner, 0);              // horizontal
  EXPECT_EQ(c4::from_moves({0, 1, 0, 1, 0, 1, 0}).winner, 0);              // vertical
  EXPECT_EQ(c4::from_moves({0, 1, 1, 2, 2, 3, 2, 3, 3, 6, 3}).winner, 0);  // diagonal
  EXPECT_EQ(c4::from_moves({0, 1, 0, 1, 0, 1}).winner, -1);
  EXPECT_THROW((void)c4::from_moves({0, 0, 0, 0, 0, 0, 0}), std::invalid_argument);
}

TEST(ConnectFour, TakesAWinInOne) {
  // X has 0,1,2 on the bottom row, O stacked on 6; X to move wins with 3.
  const auto b = c4::from_moves({0, 6, 1, 6, 2, 5});
  for (std::uint64_t seed = 1; seed <= 5; ++seed) EXPECT_EQ(best_move(b, seed), 3) << "seed " << seed;
}

TEST(ConnectFour, BlocksALossInOne) {
  // O has three stacked in column 4; X (to move) has no win and must play 4.
  const auto b = c4::from_moves({0, 4, 6, 4, 2, 4});
  ASSERT_EQ(b.to_move, 0);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) EXPECT_EQ(best_move(b, seed), 4) << "seed " << seed;
}

TEST(ConnectFour, BeatsARandomPlayer) {
  int mcts_wins = 0;
  const int games = 100;
  for (int g = 0; g < games; ++g) {
    mcts::Rng random_player(1000 + static_cast<std::uint64_t>(g));
    Search s(c4::Domain{},
             mcts::Options{.exploration = 1.0, .rollouts_per_node = 1, .seed = static_cast<std::uint64_t>(g)});
    const unsigned mcts_side = static_cast<unsigned>(g % 2);  // alternate who starts
    c4::Board b;
    while (!b.over()) {
      int col;
      if (b.to_move == mcts_side) {
        col = s.run(b, mcts::Budget{.max_iterations = 300, .stop_at_full_depth = false}).actions.front();
      } else {
        std::vector<int> open;
        c4::Domain{}.actions(b, open);
        col = open[random_player.uniform_index(open.size())];
      }
      b = c4::play(b, col);
    }
    if (b.winner == static_cast<int>(mcts_side)) ++mcts_wins;
  }
  EXPECT_GE(mcts_wins, 95) << "MCTS won " << mcts_wins << " of " << games;
}

}  // namespace
