"""Symbolic fixpoints and controllers against explicit solvers on small random games.

Each random game has one or two players; player i has a state variable of card 3..12,
an input variable of card 2..4 and a random nondeterministic relation T_i(s, u, s')
(some (s, u) without successor).  The constraints are the admissible pairs ∃s'. T_i,
sometimes intersected with a random (joint, for two players) constraint table.  The
explicit game in ``oracles`` is built from the same numpy arrays, never from BDDs.
"""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from oracles import (
    buchi_winning,
    closed_loop_graph,
    reach_ranks,
    safety_winning,
    worst_case_steps,
)
from random_games import RandomGame, deterministic_game
from random_games import random_game as make_game

from mas_bdd.symbolic import Context
from mas_bdd.synthesis import (
    Game,
    Player,
    buchi,
    permissive,
    progress,
    reach_avoid,
    reachability,
    safety,
)

GAMES = 220  # random games per fixpoint kind


def random_game(seed: int, players: int | None = None) -> RandomGame:
    return make_game(seed, players, states=(3, 12), inputs=(2, 4),
                     fanout=(0.15, 0.45, 0.25, 0.15), constraint=0.5)


def layers_as_ranks(rg: RandomGame, layers) -> dict[tuple[int, ...], int]:
    rank: dict[tuple[int, ...], int] = {}
    for k, layer in enumerate(layers):
        for s in rg.states_of(layer):
            rank.setdefault(s, k)
    return rank


def assert_within_game(rg: RandomGame, cmap) -> None:
    for s, inputs in cmap.items():
        assert set(inputs) <= set(rg.explicit.allowed[s]), (s, inputs)


# ------------------------------------------------------------------------ one-step operators
@pytest.mark.parametrize("seed", range(60))
def test_cpre_pre_forall_enforcing(seed):
    rg = random_game(seed)
    ex = rg.explicit
    target, target_set = rg.subset()
    assert rg.states_of(rg.game.cpre(target)) == ex.cpre(target_set)
    enforcing = rg.game.enforcing(target)
    got = set(rg.ctx.values(enforcing, [*rg.game.state_vars, *rg.game.input_vars]))
    n = len(rg.state_vars)
    want = {(*s, *u) for s in ex.states for u in ex.allowed[s] if ex.succ[(s, u)] <= target_set}
    assert got == want
    # pre_forall is vacuously true on pairs without successor: compare on allowed pairs
    pf = rg.game.pre_forall(target) & rg.game.allowed()
    got = set(rg.ctx.values(pf, [*rg.game.state_vars, *rg.game.input_vars]))
    assert got == want
    assert all(len(t) == 2 * n for t in got)


# ------------------------------------------------------------------------ safety
@pytest.mark.parametrize("seed", range(GAMES))
def test_safety(seed):
    rg = random_game(seed)
    safe, safe_set = rg.subset(rg.rng.choice([0.5, 0.7, 0.9, 1.0]))
    win = safety(rg.game, safe)
    expected = safety_winning(rg.explicit, safe_set)
    assert rg.states_of(win) == expected
    # the maximally permissive controller
    ctrl = permissive(rg.game, win)
    cmap = rg.controller_map(ctrl)
    assert_within_game(rg, cmap)
    assert set(cmap) == expected  # every winning state keeps an input, others none
    ex = rg.explicit
    for s in expected:
        keep = [u for u in ex.allowed[s] if ex.succ[(s, u)] <= expected]
        assert cmap[s] == sorted(keep)
    assert ctrl.domain_size() == len(expected)
    assert ctrl.size() == sum(len(v) for v in cmap.values())
    assert rg.states_of(ctrl.domain()) == expected


# ------------------------------------------------------------------------ reachability
def check_attractor(rg: RandomGame, attr, target_set, safe_set):
    ranks = reach_ranks(rg.explicit, target_set, safe_set)
    assert rg.states_of(attr.winning) == set(ranks)
    assert layers_as_ranks(rg, attr.layers) == ranks
    assert len(attr.layers) == (max(ranks.values()) + 1 if ranks else 1)
    # layers are increasing and strictly so (the loop stops at the first repetition)
    for a, b in zip(attr.layers, attr.layers[1:], strict=False):
        assert a & ~b == rg.ctx.false and a != b
    return ranks


def check_progress_reaches(rg: RandomGame, attr, target_set, ranks):
    ctrl = progress(rg.game, attr)
    cmap = rg.controller_map(ctrl)
    assert_within_game(rg, cmap)
    ex = rg.explicit
    # exactly the rank-decreasing inputs, off the target
    for s in ex.states:
        if s in ranks and ranks[s] > 0:
            want = [u for u in ex.allowed[s]
                    if all(ranks.get(t, 1 << 30) < ranks[s] for t in ex.succ[(s, u)])]
            assert cmap.get(s) == sorted(want), s
        else:
            assert s not in cmap, s
    # every play under every allowed choice reaches the target within the rank
    for s, r in ranks.items():
        steps = worst_case_steps(ex, cmap, target_set, s)
        assert steps is not None and steps <= r <= len(attr.layers) - 1, (s, steps, r)


@pytest.mark.parametrize("seed", range(GAMES))
def test_reachability(seed):
    rg = random_game(10_000 + seed)
    target, target_set = rg.subset(rg.rng.choice([0.0, 0.05, 0.15, 0.3]))
    attr = reachability(rg.game, target)
    ranks = check_attractor(rg, attr, target_set, None)
    check_progress_reaches(rg, attr, target_set, ranks)


@pytest.mark.parametrize("seed", range(GAMES))
def test_reach_avoid(seed):
    rg = random_game(20_000 + seed)
    target, target_set = rg.subset(rg.rng.choice([0.05, 0.15, 0.3]))
    safe, safe_set = rg.subset(rg.rng.choice([0.5, 0.7, 0.9]))
    attr = reach_avoid(rg.game, target, safe)
    ranks = check_attractor(rg, attr, target_set, safe_set)
    # off the target, winning states are safe
    assert all(s in safe_set for s, r in ranks.items() if r > 0)
    check_progress_reaches(rg, attr, target_set, ranks)


@pytest.mark.parametrize("seed", range(GAMES))
def test_reach_avoid_recorded_moves(seed):
    """Nondeterministic reach-avoid with ``record``: the layers are the explicit ranks
    and ``moves[k-1]`` holds exactly the pairs (s, u) of the rank-k states with the
    allowed inputs all of whose successors have rank below k.  A safety fixpoint and a
    second attractor on the same game run in between, so the products each kind of
    predecessor keeps alive (``Game._product``) come from other fixpoints too."""
    rg = random_game(70_000 + seed)
    ex, game = rg.explicit, rg.game
    target, target_set = rg.subset(rg.rng.choice([0.05, 0.15, 0.3]))
    safe, safe_set = rg.subset(rg.rng.choice([0.5, 0.7, 0.9]))
    other = reach_avoid(game, safe, target)
    safety(game, safe)
    attr = reach_avoid(game, target, safe, record=True)
    ranks = check_attractor(rg, attr, target_set, safe_set)
    assert attr.moves is not None and len(attr.moves) == len(attr.layers) - 1
    for k, move in enumerate(attr.moves, start=1):
        want = {(*s, *u) for s, r in ranks.items() if r == k for u in ex.allowed[s]
                if all(ranks.get(t, k) < k for t in ex.succ[(s, u)])}
        assert set(rg.ctx.values(move, [*game.state_vars, *game.input_vars])) == want, k
    assert reach_avoid(game, safe, target).layers == other.layers


# ------------------------------------------------------------------------ deterministic games
DETERMINISTIC = 60  # random deterministic games per check


@pytest.mark.parametrize("seed", range(DETERMINISTIC))
def test_deterministic_grow_and_entering(seed):
    """The deterministic fast paths against the explicit game, layer by layer of an
    attractor: ``grow`` the states of ``care`` outside the layer with an allowed input
    into it, ``entering`` those (state, input) pairs."""
    rg = deterministic_game(40_000 + seed)
    ex, game = rg.explicit, rg.game
    target, target_set = rg.subset(rg.rng.choice([0.05, 0.15, 0.3]))
    care, care_set = rg.subset(rg.rng.choice([0.6, 0.9, 1.0]))
    layers = reachability(game, target).layers
    for old, known in zip((rg.ctx.false, *layers), layers, strict=False):
        known_set = rg.states_of(known)
        want = {(*s, *u) for s in care_set - known_set for u in ex.allowed[s]
                if ex.succ[(s, u)] <= known_set}
        got = game.entering(known, known & ~old, care)
        assert set(rg.ctx.values(got, [*game.state_vars, *game.input_vars])) == want
        assert rg.states_of(game.grow(known, known & ~old, care)) == {w[:len(rg.shape)]
                                                                      for w in want}


@pytest.mark.parametrize("seed", range(DETERMINISTIC))
def test_deterministic_reach_avoid_and_buchi(seed):
    """Reach-avoid (ranks, progress controller) and Büchi winning regions of
    deterministic games against the explicit solvers."""
    rg = deterministic_game(50_000 + seed)
    target, target_set = rg.subset(rg.rng.choice([0.05, 0.15, 0.3]))
    safe, safe_set = rg.subset(rg.rng.choice([0.7, 0.9, 1.0]))
    attr = reach_avoid(rg.game, target, safe)
    ranks = check_attractor(rg, attr, target_set, safe_set)
    check_progress_reaches(rg, attr, target_set, ranks)
    sol = buchi(rg.game, target, safe)
    assert rg.states_of(sol.winning) == buchi_winning(rg.explicit, target_set, safe_set)


# ------------------------------------------------------------------------ Büchi
@pytest.mark.parametrize("seed", range(GAMES))
def test_buchi(seed):
    rg = random_game(30_000 + seed)
    acc, acc_set = rg.subset(rg.rng.choice([0.05, 0.15, 0.3, 0.5]))
    use_safe = seed % 2 == 0
    if use_safe:
        safe, safe_set = rg.subset(rg.rng.choice([0.6, 0.8, 0.95]))
        sol = buchi(rg.game, acc, safe)
    else:
        safe_set = set(rg.explicit.states)
        sol = buchi(rg.game, acc)
    expected = buchi_winning(rg.explicit, acc_set, safe_set)
    assert rg.states_of(sol.winning) == expected
    assert sol.attractor.winning == sol.winning
    assert sol.iterations >= 1
    # the attractor's first layer: accepting, safe states that can stay winning
    ex = rg.explicit
    first = rg.states_of(sol.attractor.layers[0])
    assert first == acc_set & safe_set & ex.cpre(expected) & expected
    # progress controller, staying in the winning region on the accepting layer
    ctrl = progress(rg.game, sol.attractor, stay=sol.winning)
    cmap = rg.controller_map(ctrl)
    assert_within_game(rg, cmap)
    assert set(cmap) == expected  # no winning state is left without an input
    loop = closed_loop_graph(ex, cmap, expected)
    assert set(loop.nodes) == expected  # never leaves the winning region
    assert expected <= safe_set
    # every infinite play visits accepting states infinitely often: no cycle avoids them
    avoiding = loop.subgraph([s for s in loop.nodes if s not in acc_set])
    assert nx.is_directed_acyclic_graph(avoiding)


def test_buchi_small_hand_example():
    """s0 -> s1 -> s0 loop with s1 accepting; s2 can only self-loop (not accepting);
    s3 may go to s0 or be pushed to s2 by the environment."""
    ctx = Context()
    (s,) = ctx.declare_block([("s", 4)])
    (u,) = ctx.declare_block([("u", 2)], primed=False)
    t = np.zeros((4, 2, 4), dtype=bool)
    t[0, 0, 1] = True
    t[1, 0, 0] = True
    t[1, 1, 2] = True
    t[2, 0, 2] = True
    t[3, 0, [0, 2]] = True
    t[3, 1, 3] = True
    rel = ctx.table([s, u, ctx.post(s)], t)
    game = Game(ctx, [Player((s,), (u,), rel)], [ctx.exist(rel, [ctx.post(s)])])
    sol = buchi(game, ctx.eq(s, 1))
    assert set(ctx.values(sol.winning, [s])) == {(0,), (1,)}
    ctrl = progress(game, sol.attractor, stay=sol.winning)
    assert ctrl.allowed_inputs({s: 1}) == [(0,)]
    assert ctrl.allowed_inputs({s: 0}) == [(0,)]
    assert ctrl.allowed_inputs({s: 3}) == []
    # safety of {0, 1, 3}: s3 stays by u=1 forever
    win = safety(game, ctx.in_set(s, [0, 1, 3]))
    assert set(ctx.values(win, [s])) == {(0,), (1,), (3,)}
    assert permissive(game, win).allowed_inputs({s: 3}) == [(1,)]


def test_empty_target_and_empty_game():
    rg = random_game(7, players=1)
    attr = reachability(rg.game, rg.ctx.false)
    assert attr.layers == (rg.ctx.false,)
    assert progress(rg.game, attr).is_empty()
    assert safety(rg.game, rg.ctx.false) == rg.ctx.false
    assert buchi(rg.game, rg.ctx.false).winning == rg.ctx.false


def test_cpre_without_constraints_ignores_invalid_input_codes():
    ctx = Context()
    (s,) = ctx.declare_block([("s", 2)])
    (u,) = ctx.declare_block([("u", 3)], primed=False)  # 2 bits: code 3 is not an input
    t = np.zeros((2, 3, 2), dtype=bool)
    t[:, :, 1] = True  # total relation: every (s, u) moves to s = 1
    game = Game(ctx, [Player((s,), (u,), ctx.table([s, u, ctx.post(s)], t))])
    assert game.cpre(ctx.false) == ctx.false
    assert set(ctx.values(reachability(game, ctx.eq(s, 0)).winning, [s])) == {(0,)}
