"""Small random games, built twice: as a symbolic :class:`Game` and as an explicit one.

Player i has a state variable of card ``states`` and an input variable of card
``inputs``; its relation ``T_i(s, u, s')`` gives each pair 0..3 successors (drawn with
the probabilities ``fanout``; ``deterministic_game``: 0 or 1); the joint game is
sometimes cut by a random joint constraint table.  The explicit copy
(``oracles.game_from_arrays``) comes from the same numpy arrays, so oracles never read
a BDD.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np
from oracles import ExplicitGame, game_from_arrays
from seeds import fresh

from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis import Game, Player

State = tuple[int, ...]


@dataclass
class RandomGame:
    ctx: Context
    game: Game
    explicit: ExplicitGame
    state_vars: list[IntVar]
    shape: tuple[int, ...]  # joint state shape
    rng: np.random.Generator

    def bdd(self, mask: np.ndarray) -> BDDNode:
        return self.ctx.table(self.state_vars, mask)

    def explicit_set(self, mask: np.ndarray) -> set[State]:
        return {tuple(int(i) for i in idx) for idx in np.argwhere(mask)}

    def subset(self, density: float | None = None) -> tuple[BDDNode, set[State]]:
        """A random set of joint states, as a BDD and as an explicit set."""
        p = self.rng.random() if density is None else density
        mask = self.rng.random(self.shape) < p
        return self.bdd(mask), self.explicit_set(mask)

    def states_of(self, u: BDDNode) -> set[State]:
        return set(self.ctx.values(u, self.state_vars))

    def colours(self, count: int, low: int = 0) -> tuple[list[BDDNode], dict[State, int]]:
        """Random colours ``low .. low + count - 1``: predicates indexed by colour (the
        ones below ``low`` empty) and the explicit map."""
        arr = self.rng.integers(low, low + count, size=self.shape)
        priority = [self.bdd(arr == c) for c in range(low + count)]
        colour = {tuple(int(i) for i in idx): int(c) for idx, c in np.ndenumerate(arr)}
        return priority, colour

    def controller_map(self, ctrl) -> dict[State, list[tuple[int, ...]]]:
        """A controller's allowed inputs at every state that has some."""
        out = {}
        for s in self.explicit.states:
            inputs = ctrl.allowed_inputs(dict(zip(self.state_vars, s, strict=True)))
            if inputs:
                out[s] = inputs
        return out

    def safe(self) -> tuple[BDDNode | None, set[State]]:
        """No constraint half of the time, else a random large safe set."""
        if self.rng.random() < 0.5:
            return None, set(self.explicit.states)
        return self.subset(float(self.rng.choice([0.7, 0.85, 0.95])))


def random_game(seed: int, players: int | None = None, states: tuple[int, int] = (3, 10),
                inputs: tuple[int, int] = (2, 3),
                fanout: tuple[float, ...] = (0.1, 0.45, 0.3, 0.15),
                constraint: float = 0.4) -> RandomGame:
    pyrng = random.Random(fresh(seed))
    rng = np.random.default_rng(fresh(seed))
    n = players or pyrng.choice([1, 1, 2])
    ctx = Context()
    cards = [(pyrng.randint(*states), pyrng.randint(*inputs)) for _ in range(n)]
    # states in one interleaved block or one block per player, inputs after
    if n == 2 and pyrng.random() < 0.5:
        svars = ctx.declare_block([(f"s{i}", c) for i, (c, _) in enumerate(cards)])
    else:
        svars = [ctx.declare_block([(f"s{i}", c)])[0] for i, (c, _) in enumerate(cards)]
    uvars = [ctx.declare_block([(f"u{i}", m)], primed=False)[0] for i, (_, m) in enumerate(cards)]
    trans, players_, constraints = [], [], []
    for (c, m), s, u in zip(cards, svars, uvars, strict=True):
        t = np.zeros((c, m, c), dtype=bool)
        for (si, ui), k in np.ndenumerate(rng.choice(len(fanout), size=(c, m), p=fanout)):
            t[si, ui, rng.choice(c, size=min(k, c), replace=False)] = True
        trans.append(t)
        rel = ctx.table([s, u, ctx.post(s)], t)
        players_.append(Player((s,), (u,), rel))
        constraints.append(ctx.exist(rel, [ctx.post(s)]))
    shape = tuple(c for c, _ in cards)
    ishape = tuple(m for _, m in cards)
    adm = np.ones(shape + ishape, dtype=bool)
    for i, t in enumerate(trans):
        index: list = [None] * (2 * n)
        index[i] = slice(None)
        index[n + i] = slice(None)
        adm &= t.any(axis=2)[tuple(index)]
    if pyrng.random() < constraint:
        extra = rng.random(shape + ishape) < pyrng.choice([0.6, 0.8, 0.9])
        adm &= extra
        constraints.append(ctx.table([*svars, *uvars], extra))
    pyrng.shuffle(constraints)
    game = Game(ctx, players_, constraints)
    return RandomGame(ctx, game, game_from_arrays(trans, adm), svars, shape, rng)


def deterministic_game(seed: int, players: int | None = None) -> RandomGame:
    """A random game whose players have at most one successor per (s, u), as the
    integrator abstractions do: the games the fast paths of ``Game.grow`` and
    ``Game.entering`` take (random fanouts almost never give one)."""
    rg = random_game(seed, players, states=(3, 12), inputs=(2, 4), fanout=(0.15, 0.85),
                     constraint=0.5)
    assert rg.game.deterministic
    return rg
