"""Büchi, co-Büchi and parity games whose colours are on transitions, not on states.

``good`` is a BDD over pre-state and post-state variables (the product transitions of
even colour, see :class:`~mas_bdd.synthesis.product.EdgeView`); a controllable
predecessor of a target that mentions both is ``Game.pre_forall`` of it as ``primed``,
so no state is split by colour.  The solvers return a progress controller:

* Büchi, ``νZ. μY. safe ∧ CPre((good ∧ Z') ∨ Y')``: at a state first added in layer
  ``k`` of the last inner fixpoint, the inputs all of whose transitions are good and
  stay in ``Z``, or lead into layer ``k - 1`` (none for ``k = 1``).  The layer drops on
  every other transition, so a good one is taken infinitely often.
* co-Büchi, ``μY. νZ. safe ∧ CPre((good ∧ Z') ∨ Y')``: at a state first in ``Y_k``,
  the inputs all of whose transitions are good and stay in ``Y_k``, or lead into
  ``Y_{k-1}``.  The layer never grows and drops on every bad transition, so bad ones
  stop.

* parity (min-even, colours ``0 .. d-1``), the nested fixpoint
  ``νZ_0. μZ_1. νZ_2 … safe ∧ CPre(⋀_c (E_c → Z_c'))`` (Emerson and Jutla; ν on even
  levels, μ on odd ones), where ``E_c`` are the transitions that may have colour ``c``
  (the adversary picks the colour where a cell lets several letters take edges of
  different colours).  A state's rank is the vector of the least approximant indices of
  the μ-levels that hold it, lexicographically least; its inputs are those all of whose
  transitions of colour ``c`` enter ``Z_c`` as the state's rank fixes it: the same
  fixpoint or approximant at even levels, the approximant before at odd levels.  So a
  transition of odd colour ``c`` lowers the rank at level ``c`` and raises none at the
  outer levels (those below ``c``); one of even colour raises none at the outer levels.
  If the least colour taken infinitely often were odd, the rank at its level would drop
  infinitely often while the outer levels' ranks stay fixed.

The strategies are positional on the product, whose automaton state is the memory.
"""

from __future__ import annotations

from collections.abc import Sequence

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


def edge_parity(game: Game, colours: Sequence[BDDNode], safe: BDDNode | None = None
                ) -> Controller:
    """Progress controller of ``□ safe`` and a least colour taken infinitely often that is
    even, ``colours[c]`` the transitions that may have colour ``c`` (over pre- and
    post-state variables); its ``winning`` is the winning region (see the module)."""
    ctx = game.ctx
    states = game.states()
    safe = states if safe is None else safe & states
    d = len(colours)
    if d == 0:
        raise ValueError("a parity game needs at least one colour")
    unless = [~e for e in colours]  # ¬E_c: no condition on the transitions of other colours
    fixpoints: dict[tuple[int, BDDNode], BDDNode] = {}

    def enter(level: int, outer: BDDNode, z: BDDNode) -> BDDNode:
        """The target with Z_level = z below the outer levels' part ``outer``."""
        return outer & (unless[level] | ctx.prime(z, game.state_vars))

    def inner(level: int, target: BDDNode) -> BDDNode:
        """The value of the levels below ``level`` in the context ``target``."""
        if level + 1 == d:
            return ctx.exist(_moves(game, safe, target), game.input_vars)
        return fix(level + 1, target)

    def fix(level: int, outer: BDDNode) -> BDDNode:
        key = (level, outer)
        if key not in fixpoints:
            z = safe if level % 2 == 0 else ctx.false
            rounds = 0
            while True:
                rounds += 1
                if game.on_iteration and level == 0:  # the outermost rounds
                    game.on_iteration("parity", rounds, z)
                nxt = inner(level, enter(level, outer, z))
                if nxt == z:
                    break
                z = nxt
            fixpoints[key] = z
        return fixpoints[key]

    def parts(level: int, outer: BDDNode, care: BDDNode) -> list[BDDNode]:
        """Disjoint progress parts for the states of ``care`` (all in the fixpoint of
        ``level`` in the context ``outer``)."""
        def below(target: BDDNode, here: BDDNode) -> list[BDDNode]:
            if level + 1 == d:
                return [_moves(game, here, target)]
            return parts(level + 1, target, here)

        if level % 2 == 0:
            return below(enter(level, outer, fix(level, outer)), care)
        out: list[BDDNode] = []
        y = ctx.false
        while True:  # the approximants of μZ_level, each state in the first holding it
            target = enter(level, outer, y)
            nxt = inner(level, target)
            new = care & nxt & ~y
            if new != ctx.false:
                out.extend(below(target, new))
            if nxt == y:
                return out
            y = nxt

    winning = fix(0, ctx.true)
    found = [p for p in parts(0, ctx.true, winning) if p != ctx.false]
    return Controller(ctx, tuple(game.state_vars), tuple(game.input_vars), tuple(found),
                      winning)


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
    used = [c for c, e in enumerate(view.colours) if e != ctx.false]
    if len(used) == 2 and (used[1] - used[0]) % 2 == 1:  # one colour pair
        solve = edge_buchi if used[0] % 2 == 0 else edge_cobuchi
        found = solve(edge_game, edged.accepting)
    else:
        found = edge_parity(edge_game, view.colours)

    def lift(u: BDDNode) -> BDDNode:
        return ctx.and_exists(u, view.origin, [edged.q])

    winning = lift(found.winning)

    def strategy() -> Controller:
        return Controller(ctx, tuple(game.state_vars), tuple(game.input_vars),
                          tuple(lift(p) for p in found.parts), winning)

    return Solved(winning, game, None, strategy)
