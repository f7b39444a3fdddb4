"""Controllers: BDD relations over (state, automaton state, input), and their extraction.

A *permissive* controller allows every input that keeps the system in the winning
region; a *progress* controller allows, at each state, the inputs that force the next
state one attractor layer closer to the target (and, on the target, back into the
winning region), so the target is visited for sure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from functools import cached_property

from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis.fixpoints import Attractor
from mas_bdd.synthesis.game import Game


class ControllerKind(Enum):
    PERMISSIVE = "permissive"
    PROGRESS = "progress"


@dataclass(frozen=True)
class Controller:
    """``Ĉ ⊆ S × U`` as BDDs; ``state`` includes automaton-state variables (memory).

    The relation is kept as ``parts`` whose state sets are pairwise disjoint (the layers
    of a progress controller), so sizes add up and the union is built only on demand;
    ``winning`` is the domain when the synthesis already knows it.
    """

    ctx: Context
    state: tuple[IntVar, ...]
    inputs: tuple[IntVar, ...]
    parts: tuple[BDDNode, ...]
    winning: BDDNode | None = None

    @cached_property
    def relation(self) -> BDDNode:
        """The whole relation as one BDD."""
        rel = self.ctx.false
        for part in self.parts:
            rel |= part
        return rel

    def domain(self) -> BDDNode:
        """States with at least one allowed input."""
        if self.winning is not None:
            return self.winning
        dom = self.ctx.false
        for part in self.parts:
            dom |= self.ctx.exist(part, self.inputs)
        return dom

    def size(self) -> int:
        """Number of allowed (state, input) pairs."""
        variables = [*self.state, *self.inputs]
        return sum(self.ctx.count(part, variables) for part in self.parts)

    def domain_size(self) -> int:
        return self.ctx.count(self.domain(), list(self.state))

    @property
    def bdd_nodes(self) -> int:
        """Nodes of the parts, shared nodes counted once."""
        return self.ctx.nodes_shared(self.parts)

    def is_empty(self) -> bool:
        return all(part == self.ctx.false for part in self.parts)

    def allowed_inputs(self, state: Mapping[IntVar, int]) -> list[tuple[int, ...]]:
        """Input tuples (ordered as ``inputs``) allowed at a fully specified state."""
        missing = [v.name for v in self.state if v not in state]
        if missing:
            raise ValueError(f"state is missing values for {missing}")
        here = self.ctx.false  # the parts' inputs at the state, read out once
        for part in self.parts:
            here |= self.ctx.restrict(part, state)
        return sorted(self.ctx.values(here, list(self.inputs)))

    def first_inputs(self) -> Controller:
        """The same domain with one input per state: the least allowed input code (the
        inputs read as one number, the first variable most significant), so that on
        deterministic dynamics the closed loop from a state is one run."""
        ctx = self.ctx
        rel = self.relation & ctx.valid(self.inputs)
        bits = ctx.bit_names(self.inputs)
        for b in bits:  # most significant first: keep 0 wherever some input has it
            v = ctx.bdd.var(b)
            rel &= v.implies(~ctx.bdd.exist(bits, rel & ~v))
        return Controller(ctx, self.state, self.inputs, (rel,), self.winning)

    def contains(self, other: Controller) -> bool:
        """Whether every (state, input) pair of ``other`` is allowed here."""
        return (other.relation & ~self.relation) == self.ctx.false


def permissive(game: Game, winning: BDDNode) -> Controller:
    """Every allowed input whose successors all stay in ``winning``."""
    rel = winning & game.enforcing(winning)
    return Controller(game.ctx, tuple(game.state_vars), tuple(game.input_vars), (rel,))


def progress(game: Game, attractor: Attractor, stay: BDDNode | None = None) -> Controller:
    """Rank-decreasing inputs along ``attractor``; on its first layer, inputs into ``stay``.

    With ``stay`` omitted the first layer gets no inputs (pure reachability: the
    controller's job ends at the target).
    """
    layers: Sequence[BDDNode] = attractor.layers
    parts = [layers[0] & game.enforcing(stay)] if stay is not None else []
    if attractor.moves is not None:
        parts.extend(attractor.moves)
    else:
        frontier = layers[0]
        for k in range(1, len(layers)):
            parts.append(game.entering(layers[k - 1], frontier, layers[k]))
            frontier = layers[k] & ~layers[k - 1]
    winning = layers[-1] if stay is not None else layers[-1] & ~layers[0]
    return Controller(game.ctx, tuple(game.state_vars), tuple(game.input_vars), tuple(parts),
                      winning)
