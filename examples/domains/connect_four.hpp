// Connect Four on a 7 x 6 bitboard: a two-player zero-sum mcts::Domain, used
// with mcts::Ucb1 + mcts::NegamaxBackup to show that the search knows nothing
// about robots.
#pragma once

#include <array>
#include <cstdint>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <mcts/rng.hpp>

namespace examples::connect_four {

inline constexpr int columns = 7;
inline constexpr int rows = 6;
inline constexpr int stride = rows + 1;  // one sentinel bit per column keeps shifts from wrapping

struct Board {
  std::array<std::uint64_t, 2> stones{};  // per player
  std::array<std::uint8_t, columns> height{};
  std::uint8_t moves = 0;
  std::uint8_t to_move = 0;  // 0 = 'X', 1 = 'O'
  std::int8_t winner = -1;   // -1 while nobody has four in a row

  [[nodiscard]] bool over() const noexcept { return winner >= 0 || moves == columns * rows; }
  [[nodiscard]] bool can_play(int col) const noexcept {
    return col >= 0 && col < columns && height[static_cast<std::size_t>(col)] < rows && !over();
  }
  [[nodiscard]] int at(int col, int row) const noexcept {
    const std::uint64_t bit = std::uint64_t{1} << (col * stride + row);
    if (stones[0] & bit) return 0;
    if (stones[1] & bit) return 1;
    return -1;
  }
};

[[nodiscard]] inline bool four_in_a_row(std::uint64_t b) noexcept {
  for (int shift : {1, stride, stride - 1, stride + 1}) {
    const std::uint64_t m = b & (b >> shift);
    if (m & (m >> (2 * shift))) return true;
  }
  return false;
}

[[nodiscard]] inline Board play(Board b, int col) {
  if (!b.can_play(col))
    throw std::invalid_argument("connect_four::play: column " + std::to_string(col) + " is not playable");
  const auto c = static_cast<std::size_t>(col);
  b.stones[b.to_move] |= std::uint64_t{1} << (col * stride + b.height[c]);
  ++b.height[c];
  ++b.moves;
  if (four_in_a_row(b.stones[b.to_move])) b.winner = static_cast<std::int8_t>(b.to_move);
  b.to_move ^= 1u;
  return b;
}

// Play a sequence of columns (0-based) from the empty board.
[[nodiscard]] inline Board from_moves(const std::vector<int>& cols) {
  Board b;
  for (int c : cols) b = play(b, c);
  return b;
}

inline std::ostream& operator<<(std::ostream& os, const Board& b) {
  for (int row = rows - 1; row >= 0; --row) {
    os << '|';
    for (int col = 0; col < columns; ++col) {
      const int who = b.at(col, row);
      os << (who == 0 ? 'X' : who == 1 ? 'O' : '.');
    }
    os << "|\n";
  }
  os << "+0123456+\n";
  return os;
}

struct Domain {
  using State = Board;
  using Action = int;  // column

  void actions(const State& s, std::vector<Action>& out) const {
    if (s.over()) return;
    for (int c = 0; c < columns; ++c)
      if (s.height[static_cast<std::size_t>(c)] < rows) out.push_back(c);
  }
  [[nodiscard]] State apply(const State& s, const Action& a) const { return play(s, a); }

  // +1 if the player who moved into `s` wins the random playout, -1 if the
  // other player does, 0 for a draw.
  double rollout(const State& s, mcts::Rng& rng) const {
    const unsigned mover = s.to_move ^ 1u;
    Board b = s;
    int open[columns];
    while (!b.over()) {
      int n = 0;
      for (int c = 0; c < columns; ++c)
        if (b.height[static_cast<std::size_t>(c)] < rows) open[n++] = c;
      b = play(b, open[rng.uniform_index(static_cast<std::uint64_t>(n))]);
    }
    if (b.winner < 0) return 0.0;
    return static_cast<unsigned>(b.winner) == mover ? 1.0 : -1.0;
  }
};

}  // namespace examples::connect_four
