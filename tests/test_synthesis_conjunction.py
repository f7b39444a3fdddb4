"""Conjunctions of acceptance conditions (``mas_bdd.synthesis.conjunction``) against a
brute-force Streett oracle on small random games.

Each game gets one to three conjuncts of random classes — weak (one colour per strongly
connected component of the game graph), Büchi (colours 0/1), co-Büchi (1/2) and parity
(0..3) — and sometimes a safe set; one mix of them has a parity task beside a Büchi
or another parity task (a Streett condition, through an appearance record).
The oracle (``oracles.conjunction_winning``) enumerates the adversary's memoryless
strategies and looks for good cycles; it shares nothing with the symbolic solvers.  The
controllers are checked on their closed loop over (state, counter): it stays safe,
always offers an input, and has no reachable cycle whose least colour is odd in any
colouring.
"""

from __future__ import annotations

import itertools
import random

import networkx as nx
import numpy as np
import pytest
from oracles import conjunction_winning, odd_cycle
from random_games import RandomGame, random_game
from seeds import fresh

from mas_bdd.synthesis import (
    Conjunct,
    Game,
    TaskClass,
    UnsupportedConjunction,
    appearance_record,
    round_robin,
    solve_conjunction,
)
from mas_bdd.synthesis.conjunction import close_gaps
from mas_bdd.synthesis.memory import RECORD_LIMIT

GAMES = 200
State = tuple[int, ...]


# ------------------------------------------------------------------------ colour classes
def test_close_gaps_examples():
    assert close_gaps([0, 2, 4]) == [0, 0, 0]
    assert close_gaps([1, 3, 2]) == [1, 3, 2]
    assert close_gaps([1, 3, 4]) == [1, 1, 2]
    assert close_gaps([3, 5, 6, 8, 9]) == [1, 1, 2, 2, 3]
    assert close_gaps([2, 3, 4]) == [0, 1, 2]
    assert close_gaps([]) == []


@pytest.mark.parametrize("seed", range(50))
def test_close_gaps_keeps_every_recurring_set(seed):
    rng = random.Random(fresh(seed))
    colours = [rng.randint(0, 7) for _ in range(rng.randint(1, 8))]
    closed = close_gaps(colours)
    assert len(set(closed)) <= len(set(colours))
    assert sorted(set(closed)) == list(range(min(closed), max(closed) + 1))
    for _ in range(30):
        subset = [q for q in range(len(colours)) if rng.random() < 0.5] or [0]
        assert min(colours[q] for q in subset) % 2 == min(closed[q] for q in subset) % 2


# ------------------------------------------------------------------------ random conjuncts
def game_graph(rg: RandomGame) -> nx.DiGraph:
    ex = rg.explicit
    g = nx.DiGraph()
    g.add_nodes_from(ex.states)
    g.add_edges_from((s, t) for s in ex.states for u in ex.allowed[s] for t in ex.succ[(s, u)])
    return g


def settles(graph: nx.DiGraph, colour: dict[State, int]) -> bool:
    good = {s for s, c in colour.items() if c % 2 == 0}
    for s in good:
        for t in graph.successors(s):
            if t not in good and (nx.descendants(graph, t) | {t}) & good:
                return False
    return True


def random_conjunct(rg: RandomGame, task: TaskClass, name: str,
                    graph: nx.DiGraph) -> tuple[Conjunct, dict[State, int]]:
    if task is TaskClass.WEAK:
        arr = np.zeros(rg.shape, dtype=int)
        for scc in nx.strongly_connected_components(graph):
            c = int(rg.rng.integers(0, 2))
            for s in scc:
                arr[s] = c
        colour = {tuple(int(i) for i in idx): int(c) for idx, c in np.ndenumerate(arr)}
        preds = [rg.bdd(arr == c) for c in range(2)]
    else:
        # few bad states for co-Büchi, some good ones for Büchi, uniform parity colours
        weights = {TaskClass.BUCHI: [0.4, 0.6, 0, 0], TaskClass.COBUCHI: [0, 0.25, 0.75, 0],
                   TaskClass.PARITY: [0.25] * 4}[task]
        arr = rg.rng.choice(4, size=rg.shape, p=weights)
        colour = {tuple(int(i) for i in idx): int(c) for idx, c in np.ndenumerate(arr)}
        preds = [rg.bdd(arr == c) for c in range(int(arr.max()) + 1)]
    good = rg.ctx.false
    for c, p in enumerate(preds):
        if c % 2 == 0:
            good |= p
    return Conjunct(name, task, tuple(preds), good, settles(graph, colour)), colour


MIXES = {
    "any": lambda rng: rng.choices(list(TaskClass), weights=[1, 2, 1, 1],
                                   k=rng.choice([1, 2, 2, 3])),
    "recurrences": lambda rng: ([TaskClass.BUCHI] * rng.choice([2, 3])
                                + [TaskClass.WEAK] * rng.choice([0, 1])),
    "streett": lambda rng: ([TaskClass.PARITY] + rng.choice([[TaskClass.BUCHI],
                                                              [TaskClass.PARITY]])
                            + rng.choice([[], [TaskClass.COBUCHI], [TaskClass.WEAK]])),
}


def small_game(seed: int) -> RandomGame:
    """A random game whose adversary has few enough memoryless strategies."""
    for attempt in range(100):
        s = seed * 100 + attempt
        players = random.Random(fresh(s)).choice([1, 1, 2])
        rg = random_game(s, players, states=(3, 7) if players == 1 else (2, 3),
                         inputs=(2, 3), fanout=(0.02, 0.68, 0.3))
        ex = rg.explicit
        count = 1
        for s_ in ex.states:
            for u in ex.allowed[s_]:
                count *= len(ex.succ[(s_, u)])
        if count <= 512:
            return rg
    raise AssertionError("no small game found")


def check_controller(rg: RandomGame, sol, colourings: list[dict[State, int]],
                     expected: set[State], safe_set: set[State]) -> None:
    ctrl = sol.strategy()
    ex, memory = rg.explicit, sol.memory
    initial = 0 if memory is None else memory.initial

    def sym(s: State, m: int) -> dict:
        values = dict(zip(rg.state_vars, s, strict=True))
        if memory is not None:
            values[memory.var] = m
        return values

    starts = [(s, initial) for s in expected]
    loop = nx.DiGraph()
    loop.add_nodes_from(starts)
    todo = list(starts)
    while todo:
        s, m = todo.pop()
        assert s in safe_set
        inputs = ctrl.allowed_inputs(sym(s, m))
        assert inputs, (s, m)
        assert set(inputs) <= set(ex.allowed[s])
        m2 = m if memory is None else memory.update(m, sym(s, m))
        for u in inputs:
            for t in ex.succ[(s, u)]:
                if (t, m2) not in loop:
                    todo.append((t, m2))
                loop.add_edge((s, m), (t, m2))
    for colour in colourings:
        assert odd_cycle(loop, {v: colour[v[0]] for v in loop.nodes}) is None


@pytest.mark.parametrize("mix", sorted(MIXES))
@pytest.mark.parametrize("seed", range(GAMES))
def test_conjunction_random(seed, mix):
    rg = small_game(seed + 10_000 * sorted(MIXES).index(mix))
    rng = random.Random(fresh(seed))
    graph = game_graph(rg)
    tasks = MIXES[mix](rng)
    made = [random_conjunct(rg, t, f"c{k}", graph) for k, t in enumerate(tasks)]
    conjuncts = [c for c, _ in made]
    colourings = [col for _, col in made]
    safe, safe_set = rg.safe()
    sol = solve_conjunction(rg.game, conjuncts, safe)
    expected = conjunction_winning(rg.explicit, colourings, safe_set)
    won = sol.winning
    if sol.memory is not None:
        won = rg.ctx.restrict(won, {sol.memory.var: sol.memory.initial})
    assert rg.states_of(won) == expected, [c.task for c in conjuncts]
    check_controller(rg, sol, colourings, expected, safe_set)


# ------------------------------------------------------------------------ counter
def test_counter_update_and_wrap():
    rg = small_game(0)
    s = rg.state_vars[0]
    targets = [rg.ctx.eq(s, 0), rg.ctx.eq(s, 1)]
    counter, wrap = round_robin(rg.ctx, targets)
    assert counter.update(0, {s: 0}) == 1
    assert counter.update(0, {s: 1}) == 0
    assert counter.update(1, {s: 1}) == 0
    assert counter.update(1, {s: 0}) == 1
    assert rg.ctx.restrict(wrap, {counter.var: 1, s: 1}) == rg.ctx.true
    assert rg.ctx.restrict(wrap, {counter.var: 0, s: 1}) == rg.ctx.false
    assert counter.player().is_deterministic(rg.ctx)
    with pytest.raises(ValueError, match="at least two"):
        round_robin(rg.ctx, targets[:1])


def test_appearance_record_moves_satisfied_pairs_back():
    # pairs (R_i, G_i) over one variable s: pair 0 is satisfied at s = 0, pair 1 at
    # s = 1, pair 2 never; s = 2 requests pair 2, s = 3 requests nothing
    rg = small_game(3)
    ctx = rg.ctx
    (s,) = ctx.declare_block([("iar_s", 4)])
    eq = [ctx.eq(s, k) for k in range(4)]
    pairs = [(ctx.false, eq[0]), (ctx.false, eq[1]), (eq[2], ctx.false)]
    record, colours = appearance_record(ctx, pairs)
    perms = {p: k for k, p in enumerate(itertools.permutations(range(3)))}

    def colour(m, v):
        found = [c for c, p in enumerate(colours)
                 if ctx.restrict(p, {record.var: m, s: v}) == ctx.true]
        assert len(found) == 1
        return found[0]

    start = perms[(0, 1, 2)]
    assert record.update(start, {s: 0}) == perms[(1, 2, 0)]
    assert record.update(start, {s: 1}) == perms[(0, 2, 1)]
    assert record.update(start, {s: 2}) == start
    assert colour(start, 0) == 0  # pair 0 satisfied at position 0
    assert colour(start, 1) == 2  # pair 1 satisfied at position 1
    assert colour(start, 2) == 5  # pair 2 requested, unsatisfied, at position 2
    assert colour(start, 3) == 6  # nothing concerned
    assert colour(perms[(2, 0, 1)], 2) == 1
    assert record.player().is_deterministic(ctx)
    with pytest.raises(ValueError, match="1 to"):
        appearance_record(ctx, [])


# ------------------------------------------------------------------------ classes, refusals
def test_too_many_streett_pairs_are_refused_naming_a_parity_task():
    rg = small_game(1)
    graph = game_graph(rg)
    # parity tasks of colours 0..3 (up to two pairs each) until they ask for too many
    conj, asking = [], 0
    while asking <= RECORD_LIMIT:
        assert len(conj) < 50, "random parity tasks that hardly ask for pairs"
        c = random_conjunct(rg, TaskClass.PARITY, f"p{len(conj)}", graph)[0]
        conj.append(c)
        asking += sum(g != rg.ctx.false for _, g in c.streett_pairs())
    with pytest.raises(UnsupportedConjunction, match="Streett pairs") as info:
        solve_conjunction(rg.game, conj)
    assert info.value.name == "p0"


def test_game_is_not_changed_without_memory():
    rg = small_game(2)
    graph = game_graph(rg)
    conj = [random_conjunct(rg, TaskClass.COBUCHI, "c", graph)[0],
            random_conjunct(rg, TaskClass.WEAK, "w", graph)[0]]
    sol = solve_conjunction(rg.game, conj)
    assert sol.memory is None and sol.game is rg.game
    assert isinstance(sol.game, Game)
