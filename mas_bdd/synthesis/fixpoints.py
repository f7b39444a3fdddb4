"""Safety, reachability, reach-avoid and Büchi fixpoints on a :class:`Game`.

Each fixpoint is a short loop that stops when the canonical BDD stops changing, and
returns the iterates that strategies are built from (attractor layers).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from mas_bdd.symbolic import BDDNode
from mas_bdd.synthesis.game import Game

Progress = Callable[[str, int, BDDNode], None]


@dataclass(frozen=True)
class Attractor:
    """Layers ``Y_0 ⊆ Y_1 ⊆ …`` of a least fixpoint; ``layers[-1]`` is the winning set.

    With ``moves`` recorded, ``moves[k-1]`` holds the (s, u) pairs of the states added in
    layer k with the inputs that force them into layer k-1: a progress controller.
    """

    layers: tuple[BDDNode, ...]
    moves: tuple[BDDNode, ...] | None = None

    @property
    def winning(self) -> BDDNode:
        return self.layers[-1]


def safety(game: Game, safe: BDDNode, progress: Progress | None = None) -> BDDNode:
    """Greatest fixpoint ``νZ. safe ∧ CPre(Z)``: states that can stay in ``safe`` forever.

    The allowed inputs that keep every successor in ``Z`` are computed once and then
    only lose those with a successor among the states ``Z`` just dropped, as
    ``Pre∀(Z_{k+1}) = Pre∀(Z_k) ∖ Pre∃(Z_k ∖ Z_{k+1})``: each iteration looks at the
    removed states, not the whole relation.
    """
    progress = progress or game.on_iteration
    z = safe & game.states()
    keep = game.enforcing(z)
    k = 0
    while True:
        nxt = z & game.ctx.exist(keep, game.input_vars)
        k += 1
        if progress:
            progress("safety", k, nxt)
        if nxt == z:
            return z
        keep &= ~game.pre_exists(z & ~nxt, True)  # keep holds allowed pairs only
        z = nxt


def reach_avoid(
    game: Game,
    target: BDDNode,
    safe: BDDNode | None = None,
    progress: Progress | None = None,
    record: bool = False,
) -> Attractor:
    """Least fixpoint ``μY. target ∨ (safe ∧ CPre(Y))`` with its layers.

    ``Y_0 = target``; ``Y_k`` adds the safe states forced into ``Y_{k-1}``.  With
    ``safe`` omitted this is plain reachability; with ``record`` the moves of each layer
    are kept (building them costs little more than the fixpoint itself).
    """
    ctx = game.ctx
    progress = progress or game.on_iteration
    states = game.states()
    target = target & states
    safe = states if safe is None else safe & states
    layers = [target]
    moves: list[BDDNode] = []
    frontier = target
    # the newest layer over the post-state variables, grown by each frontier instead of
    # renamed whole (a third of the renaming on the vehicle); only the universal
    # predecessor of nondeterministic games reads it
    known_post = None if game.deterministic else ctx.prime(target, game.state_vars)
    while True:
        if record:
            move = game.entering(layers[-1], frontier, safe, known_post)
            frontier = ctx.exist(move, game.input_vars)
        else:
            frontier = game.grow(layers[-1], frontier, safe, known_post)
        if progress:
            progress("reach", len(layers), frontier)
        if frontier == ctx.false:
            return Attractor(tuple(layers), tuple(moves) if record else None)
        if record:
            moves.append(move)
        layers.append(layers[-1] | frontier)
        if known_post is not None:
            known_post |= ctx.prime(frontier, game.state_vars)


def reachability(game: Game, target: BDDNode, progress: Progress | None = None) -> Attractor:
    """Least fixpoint ``μY. target ∨ CPre(Y)``."""
    return reach_avoid(game, target, None, progress)


@dataclass(frozen=True)
class BuchiSolution:
    """Winning region of ``□ safe ∧ □◇ accepting``, the attractor a progress strategy
    follows, and ``stay``: where inputs from the attractor's first layer must lead."""

    winning: BDDNode
    attractor: Attractor
    iterations: int
    stay: BDDNode


def buchi(
    game: Game,
    accepting: BDDNode,
    safe: BDDNode | None = None,
    progress: Progress | None = None,
    record: bool = False,
) -> BuchiSolution:
    """``νZ. μY. safe ∧ ((accepting ∧ CPre(Z)) ∨ CPre(Y))``.

    The outer iterate shrinks to the states from which the accepting set can be forced
    again and again while staying in ``safe``.
    """
    states = game.states()
    safe = states if safe is None else safe & states
    z = safe
    outer = 0
    while True:
        outer += 1
        recur = safe & accepting & game.cpre(z)
        attr = reach_avoid(game, recur, safe, progress, record)
        if attr.winning == z:
            return BuchiSolution(z, attr, outer, z)
        z = attr.winning


def persistence(
    game: Game,
    accepting: BDDNode,
    safe: BDDNode | None = None,
    progress: Progress | None = None,
    record: bool = False,
) -> BuchiSolution:
    """Winning region of ``□ safe ∧ ◇□ accepting``: the attractor of the largest set
    inside ``accepting`` that can be kept forever.

    For a product whose automata never return to their accepting states once they left
    them (weak automata of depth one, e.g. every reach-avoid task), this equals the
    Büchi winning region: a winning play that leaves the accepting states is lost, so
    winning plays reach that trap and stay — one attractor instead of nested ones.
    """
    states = game.states()
    safe = states if safe is None else safe & states
    trap = safety(game, safe & accepting, progress)
    attr = reach_avoid(game, trap, safe, progress, record)
    return BuchiSolution(attr.winning, attr, 1, trap)
