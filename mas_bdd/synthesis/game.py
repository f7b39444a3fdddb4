"""A symbolic game: players with partitioned transition relations and input constraints.

The transition relation of a composed system is kept as one conjunct per agent over
disjoint variables, and predecessors quantify agent by agent (early quantification,
``∃s'. T ∧ Z' = ∃s_1'. T_1 ∧ (∃s_2'. T_2 ∧ (… ∧ Z'))``), so the joint relation is never
built.  When every player is deterministic (one successor per admissible input, as for
the paper's agents), a predecessor needs no universal quantifier, and a least fixpoint
only has to look at the inputs that lead into its newest layer.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from mas_bdd.symbolic import BDDNode, Context, IntVar


@dataclass(frozen=True)
class Player:
    """One part of the system: pre-state vars, input vars and ``T(s, u, s')``.

    ``T`` may also read other players' pre-state variables (a memory updated from the
    joint state); such a player says whether it is ``deterministic``, which cannot be
    counted from its own variables alone.
    """

    state: tuple[IntVar, ...]
    inputs: tuple[IntVar, ...]
    transitions: BDDNode
    deterministic: bool | None = None
    stages: tuple[tuple[BDDNode, tuple[IntVar, ...]], ...] | None = None
    admissible: BDDNode | None = None  # ∃ post-state. T, when the maker knows it

    def schedule(self) -> tuple[tuple[BDDNode, list[IntVar]], ...]:
        """Conjuncts of ``T`` with the post-state variables to quantify along each, in
        order (early quantification): ``stages`` when given, whose conjunction must be
        ``T`` and each of whose variables no later conjunct mentions; else ``T`` alone."""
        stages = self.stages or ((self.transitions, self.state),)
        return tuple((rel, list(vs)) for rel, vs in stages)

    def is_deterministic(self, ctx: Context) -> bool:
        """Whether every (s, u) has at most one successor."""
        if self.deterministic is not None:
            return self.deterministic
        posts = [ctx.post(v) for v in self.state]
        pairs = ctx.count(ctx.exist(self.transitions, posts), [*self.state, *self.inputs])
        triples = ctx.count(self.transitions, [*self.state, *self.inputs, *posts])
        return pairs == triples


@dataclass
class Game:
    """States ``s = (s_1..s_N)``, inputs ``u = (u_1..u_N)``, a partitioned ``T`` and the
    constraints ``A(s, u)`` an input must meet (admissibility included)."""

    ctx: Context
    players: Sequence[Player]
    constraints: list[BDDNode] = field(default_factory=list)
    on_iteration: Callable[[str, int, BDDNode], None] | None = None  # fixpoint progress
    _allowed: BDDNode | None = field(default=None, init=False, repr=False)
    _deterministic: bool | None = field(default=None, init=False, repr=False)
    _warm: dict[tuple[str, bool], list[BDDNode]] = field(default_factory=dict, init=False,
                                                         repr=False)  # see _product

    def with_player(self, player: Player) -> Game:
        """This game with one more player (a memory), same constraints and progress."""
        return Game(self.ctx, [*self.players, player], self.constraints, self.on_iteration)

    @property
    def state_vars(self) -> list[IntVar]:
        return [v for p in self.players for v in p.state]

    @property
    def input_vars(self) -> list[IntVar]:
        return [v for p in self.players for v in p.inputs]

    @property
    def post_vars(self) -> list[IntVar]:
        return [self.ctx.post(v) for v in self.state_vars]

    @property
    def deterministic(self) -> bool:
        if self._deterministic is None:
            self._deterministic = all(p.is_deterministic(self.ctx) for p in self.players)
        return self._deterministic

    def states(self) -> BDDNode:
        """All valid state codes."""
        return self.ctx.valid(self.state_vars)

    def allowed(self) -> BDDNode:
        """``A(s, u)``: the input constraints, the valid input codes and admissibility
        (some successor) of every player, as one BDD (built once)."""
        if self._allowed is None:
            ctx = self.ctx
            w = ctx.valid(self.input_vars)
            for p in self.players:
                if p.admissible is not None:
                    w &= p.admissible
                else:
                    w &= ctx.exist(p.transitions, [ctx.post(v) for v in p.state])
            for c in self.constraints:
                w &= c
            self._allowed = w
        return self._allowed

    def _stages(self, allowed_only: bool) -> list[tuple[BDDNode, list[IntVar]]]:
        """The relational-product stages of every player, last player first, with the
        post-state variables each quantifies.  With ``allowed_only`` the caller keeps
        only pairs of :meth:`allowed`, which implies every stage that mentions no
        post-state variable (e.g. admissibility as its own conjunct): those conjuncts
        factor out of the quantifiers and are left out."""
        key = "_stages_allowed" if allowed_only else "_stages_all"
        found = self.__dict__.get(key)
        if found is None:
            ctx = self.ctx
            posts = {v.name for v in self.post_vars}
            found = []
            for p in reversed(self.players):
                for rel, vs in p.schedule():
                    if allowed_only and not vs and not ctx.support_vars(rel) & posts:
                        continue
                    found.append((rel, [ctx.post(v) for v in vs]))
            self.__dict__[key] = found
        return found

    def pre_forall(self, target: BDDNode, allowed_only: bool = False,
                   primed: BDDNode | None = None) -> BDDNode:
        """``(s, u)`` all of whose successors lie in ``target`` (vacuous if none); with
        ``allowed_only`` right on the pairs of :meth:`allowed` only (see
        :meth:`_stages`); ``primed``: ``target`` over the post-state variables, if the
        caller has it."""
        bad = ~(self.ctx.prime(target, self.state_vars) if primed is None else primed)
        return ~self._product(bad, allowed_only, "forall")

    def pre_exists(self, target: BDDNode, allowed_only: bool = False) -> BDDNode:
        """``(s, u)`` with some successor in ``target``; with ``allowed_only`` right on
        the pairs of :meth:`allowed` only (see :meth:`_stages`)."""
        return self._product(self.ctx.prime(target, self.state_vars), allowed_only, "exists")

    def _product(self, w: BDDNode, allowed_only: bool, kind: str) -> BDDNode:
        """``∃s'. T ∧ w`` stage by stage, keeping this product's intermediate BDDs alive
        until the next product of the same ``kind`` has been computed.

        Successive iterates of a fixpoint differ little, so CUDD's computed table hands
        the next product most of the last one's sub-results; were those nodes dead by
        then, CUDD would revive them one by one and free them again (on the SCOTS
        vehicle that bookkeeping was half the attractor's time)."""
        ctx = self.ctx
        steps = []
        for rel, posts in self._stages(allowed_only):
            w = ctx.and_exists(rel, w, posts)
            steps.append(w)
        self._warm[kind, allowed_only] = steps
        return w

    def cpre(self, target: BDDNode, primed: BDDNode | None = None) -> BDDNode:
        """Controllable predecessor: states with an allowed input forced into ``target``
        (``primed``: see :meth:`pre_forall`)."""
        return self.ctx.and_exists(self.pre_forall(target, True, primed), self.allowed(),
                                   self.input_vars)

    def enforcing(self, target: BDDNode, primed: BDDNode | None = None) -> BDDNode:
        """``(s, u)``: allowed inputs whose successors all lie in ``target`` (``primed``:
        see :meth:`pre_forall`)."""
        return self.pre_forall(target, True, primed) & self.allowed()

    def entering(self, known: BDDNode, frontier: BDDNode, care: BDDNode,
                 known_post: BDDNode | None = None) -> BDDNode:
        """``(s, u)``: states of ``care`` outside ``known`` with the allowed inputs that
        force them into ``known``.

        ``known`` must be an attractor layer and ``frontier`` the states it added last:
        every state of ``care`` with an input into the older part is already in
        ``known``, so for deterministic players only inputs into ``frontier`` matter.
        """
        return self._forced(known, frontier, care, known_post) & self.allowed()

    def grow(self, known: BDDNode, frontier: BDDNode, care: BDDNode,
             known_post: BDDNode | None = None) -> BDDNode:
        """States of ``care`` outside ``known`` that can be forced into ``known``."""
        return self.ctx.and_exists(self._forced(known, frontier, care, known_post),
                                   self.allowed(), self.input_vars)

    def _forced(self, known: BDDNode, frontier: BDDNode, care: BDDNode,
                known_post: BDDNode | None) -> BDDNode:
        """``(s, u)`` of :meth:`entering` before the allowed inputs are conjoined: the
        candidates ``care ∖ known`` go in first, as they shrink while the attractor
        grows and the predecessor over the whole state space does not."""
        candidates = care & ~known
        if self.deterministic:
            # one successor: it lies in ``known`` iff it lies in the newest layer
            return candidates & self.pre_exists(frontier, True)
        return candidates & self.pre_forall(known, True, known_post)
