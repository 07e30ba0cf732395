"""The generic search on domains written in Python: right answers, determinism, threads, errors, references."""
import gc
import importlib.util
import pathlib
import weakref

import pytest

import mcts_gait as mg

EXAMPLES = pathlib.Path(__file__).resolve().parent.parent / "examples"


class Nim:
    """Take 1-3 from a heap; who takes the last wins. State (heap, to_move); a rollout is valued for the player
    who moved into the state (the negamax convention)."""

    def actions(self, s):
        return [a for a in (1, 2, 3) if a <= s[0]]

    def apply(self, s, a):
        return (s[0] - a, 1 - s[1])

    def rollout(self, s, rng):
        heap, to_move = s
        mover = 1 - to_move
        last = mover
        while heap > 0:
            heap -= min(heap, rng.randrange(3) + 1)
            last, to_move = to_move, 1 - to_move
        return 1.0 if last == mover else -1.0


class Digits:
    """Choose `n` digits 0-9, one per step; the cost is the squared distance to a hidden target (one player)."""

    def __init__(self, target):
        self.target = tuple(target)

    def actions(self, s):
        return [] if len(s) == len(self.target) else list(range(10))

    def apply(self, s, a):
        return s + (a,)

    def cost(self, s):
        return float(sum((a - t) ** 2 for a, t in zip(s, self.target)))

    def rollout(self, s, rng):
        while len(s) < len(self.target):
            s = s + (rng.randrange(10),)
        return self.cost(s)


@pytest.mark.parametrize("heap", [5, 6, 7, 9, 10, 11])
def test_nim_finds_the_winning_move(heap):
    """From a heap that is not a multiple of 4 the winning move leaves one: take heap % 4."""
    with mg.Search(Nim(), mg.SearchOptions(seed=1), select="ucb1", backup="negamax") as s:
        r = s.run((heap, 0), mg.Budget(max_iterations=2000))
        assert r.actions[0] == heap % 4, (heap, s.root_children())
        assert r.iterations == 2000 and r.stop == "iterations" and r.elapsed > 0


def test_a_cost_is_minimised():
    """One player, costs: the recommended path is the hidden target (cost 0)."""
    d = Digits([3, 7, 1])
    with mg.Search(d, mg.SearchOptions(seed=2, rollouts_per_node=2)) as s:
        assert s.minimizes
        r = s.run((), mg.Budget(max_iterations=3000))
        assert tuple(r.actions) == d.target, r
        assert r.cost == pytest.approx(0.0)


def test_seeded_and_thread_count_independent():
    """Same seed, same answer; two threads (queueing for the GIL) answer as one does."""
    def once(threads, seed):
        with mg.Search(Digits([5, 2, 8, 4]), mg.SearchOptions(seed=seed, threads=threads, rollouts_per_node=3)) as s:
            r = s.run((), mg.Budget(max_iterations=400))
            return r.actions, r.cost, r.evaluations, s.root_children()

    one = once(1, 7)
    assert once(1, 7) == one
    assert once(2, 7) == one
    assert once(1, 8) != one


def test_advance_keeps_the_subtree():
    with mg.Search(Digits([1, 2, 3]), mg.SearchOptions(seed=3)) as s:
        r = s.run((), mg.Budget(max_iterations=500))
        first = r.actions[0]
        assert s.advance(first) is True
        assert s.root == (first,)
        r2 = s.go_on(mg.Budget(max_iterations=200))
        assert len(r2.actions) == 2
        assert "digraph" in s.graphviz()


class Boom(Exception):
    pass


class Raising(Digits):
    def __init__(self, where):
        super().__init__([1, 1])
        self.where = where
        self.calls = 0

    def rollout(self, s, rng):
        self.calls += 1
        if self.where == "rollout" and self.calls == 5:
            raise Boom("rollout number 5")
        if self.where == "value":
            return "not a number"
        return super().rollout(s, rng)

    def actions(self, s):
        if self.where == "actions" and len(s) == 1:
            raise Boom("no actions today")
        return super().actions(s)


@pytest.mark.parametrize("threads", [1, 2])
def test_a_domains_exception_reaches_the_caller_as_itself(threads):
    """An exception the domain raises, on the caller's thread or a worker's, ends the run unchanged; the tree is
    dropped, so going on asks for a root."""
    with mg.Search(Raising("rollout"), mg.SearchOptions(threads=threads)) as s:
        with pytest.raises(Boom, match="rollout number 5"):
            s.run((), mg.Budget(max_iterations=100))
        assert s.root is None
        with pytest.raises(ValueError, match="no tree"):
            s.go_on(mg.Budget(max_iterations=1))
    with mg.Search(Raising("actions")) as s, pytest.raises(Boom, match="no actions"):
        s.run((), mg.Budget(max_iterations=100))
    with mg.Search(Raising("value")) as s, pytest.raises(TypeError, match="must return a number"):
        s.run((), mg.Budget(max_iterations=10))


def test_bad_domains_and_options_are_refused():
    class NoRollout:
        def actions(self, s):
            return []

        def apply(self, s, a):
            return s

    with pytest.raises(TypeError, match="rollout"):
        mg.Search(NoRollout())
    with pytest.raises(ValueError, match="select"):
        mg.Search(Nim(), select="max")
    with pytest.raises(ValueError, match="backup"):
        mg.Search(Nim(), backup="minimax")
    with pytest.raises(ValueError, match="threads"):
        mg.Search(Nim(), mg.SearchOptions(threads=0))
    with pytest.raises(ValueError, match="exploration"):
        mg.Search(Nim(), mg.SearchOptions(exploration=-1))
    with mg.Search(Nim()) as s:
        r = s.run((0, 0), mg.Budget(max_iterations=10))
        assert r.stop == "root_terminal" and r.actions == []


class State:
    def __init__(self, path):
        self.path = path


class Tracked:
    """A domain whose every created state is watched (weak references)."""

    def __init__(self, depth=3, fail_at=None):
        self.depth, self.fail_at, self.created = depth, fail_at, []

    def actions(self, s):
        return [] if len(s.path) == self.depth else [0, 1]

    def apply(self, s, a):
        if self.fail_at is not None and len(self.created) == self.fail_at:
            raise Boom("apply failed")
        child = State(s.path + (a,))
        self.created.append(weakref.ref(child))
        return child

    def rollout(self, s, rng):
        return float(sum(s.path))

    def alive(self):
        gc.collect()
        return sum(r() is not None for r in self.created)


@pytest.mark.parametrize("threads", [1, 2])
def test_states_die_with_the_tree_that_held_them(threads):
    """clear(), reset(), a failed run and advance() release the states no node holds any longer."""
    d = Tracked()
    with mg.Search(d, mg.SearchOptions(threads=threads)) as s:
        s.run(State(()), mg.Budget(max_iterations=50))
        assert d.alive() == 14  # the whole depth-3 binary tree
        s.advance(0)
        assert 0 < d.alive() < 14  # the kept subtree under action 0
        assert all(st.path[0] == 0 for st in (r() for r in d.created) if st is not None)
        s.clear()
        assert d.alive() == 0
        s.run(State(()), mg.Budget(max_iterations=50))
        s.reset(State((1,)))
        assert d.alive() == 0
    failing = Tracked(fail_at=5)
    with mg.Search(failing, mg.SearchOptions(threads=threads)) as s:
        with pytest.raises(Boom):
            s.run(State(()), mg.Budget(max_iterations=50))
        assert failing.alive() == 0


def test_one_call_at_a_time():
    """The domain calling back into its own search while it runs is refused, not a data race."""
    class Reentrant(Digits):
        search = None

        def rollout(self, s, rng):
            self.search.root_children()
            return 0.0

    d = Reentrant([1])
    with mg.Search(d) as s:
        d.search = s
        with pytest.raises(RuntimeError, match="in use"):
            s.run((), mg.Budget(max_iterations=5))
        d.search = None  # break the cycle


def test_no_python_value_is_kept_after_close():
    """The search holds the domain and the states it created only while it lives: closed (or collected), every
    one of them is released."""
    class Domain:
        def actions(self, s):
            return [] if len(s.path) == 3 else [0, 1]

        def apply(self, s, a):
            return State(s.path + (a,))

        def rollout(self, s, rng):
            return float(sum(s.path))

    domain, root = Domain(), State(())
    refs = [weakref.ref(domain), weakref.ref(root)]
    s = mg.Search(domain, mg.SearchOptions(threads=2))
    s.run(root, mg.Budget(max_iterations=50))
    children = [weakref.ref(s.root)]
    del domain, root
    gc.collect()
    assert all(r() is not None for r in refs + children)  # the search holds them
    s.close()
    s.close()  # idempotent
    gc.collect()
    assert all(r() is None for r in refs + children)
    with pytest.raises(RuntimeError, match="closed"):
        s.run(State(()), mg.Budget(max_iterations=1))


def test_rng_draws():
    r = mg.Rng(5)
    draws = [r.randrange(6) for _ in range(6000)]
    assert set(draws) == set(range(6))
    assert all(900 < draws.count(k) < 1100 for k in range(6))
    assert 0.0 <= r.random() < 1.0
    assert mg.Rng(5).bits() == mg.Rng(5).bits()
    with pytest.raises(ValueError):
        r.randrange(0)
    with pytest.raises(IndexError):
        r.choice([])


def test_connect_four_example_wins_against_random(capsys):
    """The example's MCTS (X, 400 iterations a move) beats the random player."""
    spec = importlib.util.spec_from_file_location("connect_four", EXAMPLES / "connect_four.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--iterations", "400", "--seed", "4", "--quiet"]) == 0
    assert capsys.readouterr().out.startswith("X wins")
