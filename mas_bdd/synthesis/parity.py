"""Parity and co-Büchi games on a :class:`Game`, by symbolic Zielonka recursion.

Semantics (min-even): the controller picks an allowed input, the nondeterminism of ``T``
(the adversary) picks the successor; the controller wins a play iff every visited state
lies in ``safe`` and the least colour seen infinitely often is even.  A state without an
allowed input is lost by the controller.

Subgames
--------
The game is a bipartite one: controller nodes ``s`` and adversary nodes ``(s, u)``.
Zielonka (1998) recurses on subgames obtained by removing attractors; a subgame is here a
pair ``(X, E)``: a set ``X`` of states and a set ``E`` of pairs ``(s, u)`` with ``s ∈ X``
the controller may pick, the adversary choosing at ``(s, u)`` among ``Post(s, u) ∩ X``.

* Removing a *controller* attractor ``A`` leaves a controller trap: every pair of a state
  outside ``A`` has a successor outside ``A``; the controller keeps all its pairs
  (``E ∧ ¬A``) and the adversary loses the successors into ``A``.
* Removing an *adversary* attractor ``B`` leaves an adversary trap: a state outside ``B``
  has a pair all of whose successors avoid ``B``; the controller keeps only those pairs
  (``E ∧ ¬B ∧ ¬Pre∃(B)``), and the adversary then has all its successors.

So neither restriction creates dead ends, and both are exactly the node-removal subgames
of the bipartite game (restricting only the controller in the first case would be wrong:
it could turn a state from which the controller wins, using a pair whose successors
partly lie in ``A``, into a dead end).  The top-level arena is the safety winning region
``νZ. safe ∧ CPre(Z)`` with the pairs that stay in it; its complement is lost.

Strategy
--------
``_solve`` returns the controller's winning region of ``(X, E)`` with disjoint ``(s, u)``
parts on it such that every play that follows, at each step, *any* input of the parts
stays in the region and wins (a winning multi-strategy).  With ``d`` the least colour in
``X`` and ``U`` its states:

* ``d`` even, and the controller wins all of ``X ∖ Attr_c(U)``: on ``U`` every pair of
  ``E`` (the play stays in ``X``), on ``Attr_c(U) ∖ U`` the rank-decreasing pairs, on
  the rest the sub-solution.  A play that meets ``Attr_c(U)`` infinitely often meets
  ``U`` (colour ``d``, the least) infinitely often; otherwise it ends in the subgame,
  where it follows a winning sub-strategy.
* ``d`` even otherwise: the adversary wins ``B = Attr_a(W_a')``; the controller wins
  what it wins in ``X ∖ B`` (an adversary trap: the sub-strategy's pairs never lead
  into ``B``), with the sub-strategy.
* ``d`` odd: ``A = Attr_a(U)``; the controller wins ``W_c'`` of ``X ∖ A`` (an adversary
  trap) with the sub-strategy, then ``B = Attr_c(W_c')`` with rank-decreasing pairs, then
  the winning region of the controller trap ``X ∖ B`` with its sub-strategy: a play there
  either stays (and wins in the subgame) or is pushed into ``B``, won from there on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from mas_bdd.symbolic import BDDNode
from mas_bdd.synthesis.controller import Controller
from mas_bdd.synthesis.fixpoints import safety
from mas_bdd.synthesis.game import Game


@dataclass(frozen=True)
class ParitySolution:
    """The controller's winning region and a winning (multi-)strategy on it."""

    winning: BDDNode
    controller: Controller


def upre(game: Game, target: BDDNode, within: BDDNode, moves: BDDNode | None = None) -> BDDNode:
    """Adversary predecessor: states of ``within`` where every pair of ``moves`` has some
    successor in ``target`` (states without a pair in ``moves`` included: the controller
    is stuck there).

    ``moves`` defaults to the allowed inputs whose successors all stay in ``within``.
    """
    ctx = game.ctx
    if moves is None:
        moves = game.enforcing(within)
    escapes = moves & ~game.pre_exists(target)
    return within & ~ctx.exist(escapes, game.input_vars)


def _controller_attractor(
    game: Game, arena: BDDNode, moves: BDDNode, target: BDDNode
) -> tuple[BDDNode, list[BDDNode]]:
    """``Attr_c(target)`` in ``(arena, moves)`` with the rank-decreasing pairs per layer."""
    ctx = game.ctx
    y = target & arena
    outside = ~arena  # successors the adversary cannot pick
    layers: list[BDDNode] = []
    while True:
        step = arena & ~y & moves & game.pre_forall(y | outside)
        new = ctx.exist(step, game.input_vars)
        if game.on_iteration:
            game.on_iteration("attractor", len(layers) + 1, new)
        if new == ctx.false:
            return y, layers
        layers.append(step)
        y |= new


def _adversary_attractor(game: Game, arena: BDDNode, moves: BDDNode, target: BDDNode) -> BDDNode:
    """``Attr_a(target)`` in ``(arena, moves)``."""
    y = target & arena
    k = 0
    while True:
        nxt = y | upre(game, y, arena, moves)
        k += 1
        if game.on_iteration:
            game.on_iteration("adversary attractor", k, nxt)
        if nxt == y:
            return y
        y = nxt


def _solve(
    game: Game, priority: Sequence[BDDNode], arena: BDDNode, moves: BDDNode
) -> tuple[BDDNode, list[BDDNode]]:
    """Controller's winning region of the subgame ``(arena, moves)`` and its strategy."""
    ctx = game.ctx
    if arena == ctx.false:
        return ctx.false, []
    d, top = next((c, p & arena) for c, p in enumerate(priority) if p & arena != ctx.false)
    if d % 2 == 0:
        attr, steps = _controller_attractor(game, arena, moves, top)
        sub = arena & ~attr
        win, parts = _solve(game, priority, sub, moves & sub)
        if win == sub:  # the adversary wins nothing in the subgame
            return arena, [moves & top, *steps, *parts]
        lost = _adversary_attractor(game, arena, moves, sub & ~win)
        rest = arena & ~lost
        return _solve(game, priority, rest, moves & rest & ~game.pre_exists(lost))
    attr = _adversary_attractor(game, arena, moves, top)
    sub = arena & ~attr
    win, parts = _solve(game, priority, sub, moves & sub & ~game.pre_exists(attr))
    if win == ctx.false:
        return ctx.false, []
    won, steps = _controller_attractor(game, arena, moves, win)
    rest = arena & ~won
    win2, parts2 = _solve(game, priority, rest, moves & rest)
    return won | win2, [*parts, *steps, *parts2]


def solve_parity(
    game: Game, priority: Sequence[BDDNode], safe: BDDNode | None = None
) -> ParitySolution:
    """Min-even parity game: ``priority[c]`` holds the states of colour ``c`` (a partition
    of the valid states); states outside ``safe`` are losing sinks."""
    states = game.states()
    arena = safety(game, states if safe is None else safe & states)
    moves = arena & game.enforcing(arena)
    win, parts = _solve(game, [p & states for p in priority], arena, moves)
    parts = [p for p in parts if p != game.ctx.false]
    ctrl = Controller(game.ctx, tuple(game.state_vars), tuple(game.input_vars), tuple(parts),
                      win)
    return ParitySolution(win, ctrl)


def solve_cobuchi(
    game: Game, accepting: BDDNode, safe: BDDNode | None = None
) -> ParitySolution:
    """``□ safe ∧ ◇□ accepting`` as the parity game with colour 2 on ``accepting`` and
    colour 1 elsewhere (colour 1 seen infinitely often loses)."""
    states = game.states()
    acc = accepting & states
    return solve_parity(game, [game.ctx.false, states & ~acc, acc], safe)
