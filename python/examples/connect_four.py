#!/usr/bin/env python3
"""Connect Four in Python on the library's generic search: MCTS against a random player (or itself).

    PYTHONPATH=build/release/python python3 python/examples/connect_four.py --iterations 2000

The domain is written here, in Python: a state is (board, to_move, winner),
an action a column. The search is mcts::Search, with UCB1 and the negamax
backup (two players taking turns), the same policies as the C++ example
`connect_four`; each rollout is valued +1 when the player who moved into the
state wins the random playout, -1 when the other does, 0 for a draw. Slow
next to the C++ domain: every call into the domain is a Python call (the
last line prints the rollouts per second).
"""
import argparse
import sys
import time

import mcts_gait as mg

COLUMNS, ROWS = 7, 6
EMPTY = "."
MARKS = "XO"


def winner_after(board, column, row, player):
    """Whether the piece of `player` just dropped at (column, row) makes four in a line."""
    for dc, dr in ((1, 0), (0, 1), (1, 1), (1, -1)):
        run = 1
        for sign in (1, -1):
            c, r = column + sign * dc, row + sign * dr
            while 0 <= c < COLUMNS and 0 <= r < len(board[c]) and board[c][r] == player:
                run += 1
                c, r = c + sign * dc, r + sign * dr
        if run >= 4:
            return True
    return False


class ConnectFour:
    """The planning problem: board[c] is column c, bottom first (0 or 1 per piece)."""

    @staticmethod
    def start():
        return (tuple(() for _ in range(COLUMNS)), 0, None)

    @staticmethod
    def over(state):
        board, _, winner = state
        return winner is not None or all(len(col) == ROWS for col in board)

    def actions(self, state):
        if self.over(state):
            return []
        return [c for c in range(COLUMNS) if len(state[0][c]) < ROWS]

    def apply(self, state, column):
        board, player, _ = state
        if len(board[column]) >= ROWS:
            raise ValueError(f"column {column} is full")
        col = board[column] + (player,)
        new = board[:column] + (col,) + board[column + 1:]
        won = winner_after(new, column, len(col) - 1, player)
        return (new, 1 - player, player if won else None)

    def rollout(self, state, rng):
        mover = 1 - state[1]
        while not self.over(state):
            state = self.apply(state, rng.choice(self.actions(state)))
        winner = state[2]
        if winner is None:
            return 0.0
        return 1.0 if winner == mover else -1.0


def show(state):
    board = state[0]
    lines = []
    for r in reversed(range(ROWS)):
        lines.append(" ".join(MARKS[board[c][r]] if r < len(board[c]) else EMPTY for c in range(COLUMNS)))
    lines.append(" ".join(str(c) for c in range(COLUMNS)))
    return "\n".join(lines)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--iterations", type=int, default=2000, help="MCTS iterations per move (default 2000)")
    p.add_argument("--seed", type=int, default=1, help="seed of the search and of the random player (default 1)")
    p.add_argument("--opponent", choices=("random", "mcts"), default="random", help="who plays O (default random)")
    p.add_argument("--exploration", type=float, default=1.0, help="UCB1's exploration constant c (default 1)")
    p.add_argument("--threads", type=int, default=1, help="rollout threads (they queue for the GIL; default 1)")
    p.add_argument("--quiet", action="store_true", help="print only the result")
    a = p.parse_args(argv)
    if a.iterations < 1:
        p.error("--iterations must be >= 1")

    domain = ConnectFour()
    options = mg.SearchOptions(exploration=a.exploration, seed=a.seed, threads=a.threads)
    budget = mg.Budget(max_iterations=a.iterations)
    random_player = mg.Rng(a.seed ^ 0x5EED)
    state = domain.start()
    rollouts, searching = 0, 0.0
    with mg.Search(domain, options, select="ucb1", backup="negamax") as search:
        while not domain.over(state):
            mover = MARKS[state[1]]
            if state[1] == 0 or a.opponent == "mcts":
                t0 = time.perf_counter()
                result = search.run(state, budget)
                searching += time.perf_counter() - t0
                rollouts += result.evaluations
                column = result.actions[0]
                score = next(mean for action, _, mean in search.root_children() if action == column)
                if not a.quiet:
                    print(f"{mover} (mcts) plays {column}  [{result.iterations} iterations, {result.evaluations} rollouts, "
                          f"expected score {score:+.2f}, {result.elapsed * 1e3:.0f} ms]")
            else:
                column = random_player.choice(domain.actions(state))
                if not a.quiet:
                    print(f"{mover} (random) plays {column}")
            state = domain.apply(state, column)
            if not a.quiet:
                print(show(state), end="\n\n")
    winner = state[2]
    print("draw" if winner is None else f"{MARKS[winner]} wins", end="")
    if searching > 0:
        print(f"  ({rollouts} rollouts in {searching:.2f} s of search: {rollouts / searching:.0f} rollouts/s, "
              f"a Python domain)")
    else:
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
