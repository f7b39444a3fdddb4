"""Büchi and co-Büchi games whose acceptance is a set of transitions, not of states.

``good`` is a BDD over pre-state and post-state variables (the product transitions of
even colour, see :class:`~mas_bdd.synthesis.product.EdgeView`); a controllable
predecessor of a target that mentions both is ``Game.pre_forall`` of it as ``primed``,
so no state is split by colour.  Both solvers return a progress controller:

* Büchi, ``νZ. μY. safe ∧ CPre((good ∧ Z') ∨ Y')``: at a state first added in layer
  ``k`` of the last inner fixpoint, the inputs all of whose transitions are good and
  stay in ``Z``, or lead into layer ``k - 1`` (none for ``k = 1``).  The layer drops on
  every other transition, so a good one is taken infinitely often.
* co-Büchi, ``μY. νZ. safe ∧ CPre((good ∧ Z') ∨ Y')``: at a state first in ``Y_k``,
  the inputs all of whose transitions are good and stay in ``Y_k``, or lead into
  ``Y_{k-1}``.  The layer never grows and drops on every bad transition, so bad ones
  stop.

Both strategies are positional on the product, whose automaton state is the memory.
"""

from __future__ import annotations

from mas_bdd.symbolic import BDDNode
from mas_bdd.synthesis.conjunction import Solved
from mas_bdd.synthesis.controller import Controller
from mas_bdd.synthesis.game import Game
from mas_bdd.synthesis.product import ProductAgent


def _moves(game: Game, care: BDDNode, target_post: BDDNode) -> BDDNode:
    """``(s, u)`` with ``s`` in ``care`` and every transition in ``target_post``."""
    return care & game.enforcing(game.ctx.false, target_post)


def edge_buchi(game: Game, good: BDDNode, safe: BDDNode | None = None) -> Controller:
    """Progress controller of ``□ safe ∧ □◇ good`` on transitions; its ``winning`` is
    the winning region (see the module)."""
    ctx = game.ctx
    states = game.states()
    safe = states if safe is None else safe & states
    z = safe
    while True:
        good_z = good & ctx.prime(z, game.state_vars)
        moves = [_moves(game, safe, good_z)]  # layer 1: a good transition for sure
        y = ctx.exist(moves[0], game.input_vars)
        frontier = y
        while frontier != ctx.false:
            if game.on_iteration:
                game.on_iteration("reach", len(moves), y)
            known_post = None if game.deterministic else good_z | ctx.prime(y, game.state_vars)
            # one successor: a pair into the older layers or along a good transition
            # put its state in those layers already, so only the frontier matters
            step = game.entering(y, frontier, safe, known_post)
            frontier = ctx.exist(step, game.input_vars)
            if frontier != ctx.false:
                moves.append(step)
                y |= frontier
        if y == z:
            return Controller(ctx, tuple(game.state_vars), tuple(game.input_vars),
                              tuple(m for m in moves if m != ctx.false), z)
        z = y


def edge_cobuchi(game: Game, good: BDDNode, safe: BDDNode | None = None) -> Controller:
    """Progress controller of ``□ safe ∧ ◇□ good`` on transitions; its ``winning`` is
    the winning region (see the module)."""
    ctx = game.ctx
    states = game.states()
    safe = states if safe is None else safe & states
    y = ctx.false
    parts: list[BDDNode] = []
    while True:
        y_post = ctx.prime(y, game.state_vars)
        z = safe
        while True:  # νZ. safe ∧ CPre((good ∧ Z') ∨ Y')
            moves = _moves(game, z, (good & ctx.prime(z, game.state_vars)) | y_post)
            nxt = ctx.exist(moves, game.input_vars)
            if game.on_iteration:
                game.on_iteration("safety", len(parts) + 1, nxt)
            if nxt == z:
                break
            z = nxt
        if z == y:
            return Controller(ctx, tuple(game.state_vars), tuple(game.input_vars),
                              tuple(parts), y)
        parts.append(moves & ~y)
        y = z


def solve_edges(game: Game, product: ProductAgent) -> Solved:
    """The task of a product with an :class:`EdgeView`, solved on the edges and carried
    over to the state-based product's variables: ``game`` is the state-based product's
    (its constraints must not read the automaton state), the winning region and the
    controller are over its variables, each split state taking its origin's inputs."""
    view = product.edges
    if view is None:
        raise ValueError("the product has no transition-based automaton")
    ctx = game.ctx
    edged = view.product
    edge_game = Game(ctx, [edged.player()], game.constraints, game.on_iteration)
    solve = edge_buchi if view.buchi else edge_cobuchi
    found = solve(edge_game, edged.accepting)

    def lift(u: BDDNode) -> BDDNode:
        return ctx.and_exists(u, view.origin, [edged.q])

    winning = lift(found.winning)

    def strategy() -> Controller:
        return Controller(ctx, tuple(game.state_vars), tuple(game.input_vars),
                          tuple(lift(p) for p in found.parts), winning)

    return Solved(winning, game, None, strategy)
