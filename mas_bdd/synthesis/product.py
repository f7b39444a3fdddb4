"""The product Σ̂ × A of a symbolic model with a deterministic automaton.

Product states are ``(x̂, q)`` where ``q`` is the automaton state after reading the
labels of every cell visited so far, the current one included:
``(x̂, q) --û--> (x̂', δ(q, L(x̂')))`` and initially ``q = δ(q_init, L(x̂_0))``.

An atom is given by two predicates over cells, where it must and where it may hold
(:class:`~mas_bdd.abstraction.AtomLabel`); on the cells in between both values are
possible letters, and the product moves to ``δ(q, ℓ)`` for each of them (the adversary
chooses, as the concrete point inside the cell decides).  Where the two predicates agree
the product is deterministic.

A transition-based automaton (see :func:`~mas_bdd.automata.for_games`) gives two
products: the state-based one, on ``state_based()`` (what the global step, the verifier,
the simulation and controller files read), and, as its :class:`EdgeView`, the product on
the automaton itself, whose colours are on product transitions: the colour of
``(x̂, q) --û--> (x̂', q')`` is that of the edge ``q --L(x̂')--> q'``, a BDD over
``(q, x', q')`` per colour with no extra state.  Where a cell lets several letters take
edges of different colours from ``q`` to ``q'``, the transition has each of them: the
adversary picks the letter, and the states after are the same.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mas_bdd.abstraction import SymbolicModel
from mas_bdd.automata import AcceptanceKind
from mas_bdd.automata.game_ready import edge_colours, split_origins
from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis.game import Player

STAGE_NODES = 10_000  # product relations below this size are quantified in one pass

Atom = tuple[BDDNode, BDDNode]  # (must, may) predicates over the cell variables


def transfer_label(aut_bdd: Any, label: Any, ctx: Context, atoms: Mapping[str, Atom]) -> BDDNode:
    """The cells where some possible letter satisfies a label over atomic propositions
    (automaton manager), by Shannon expansion: ``(may_a ∧ f|a) ∨ (¬must_a ∧ f|¬a)``, which
    is ``ite(p_a, f|a, f|¬a)`` where both predicates are ``p_a``."""
    return _shannon(aut_bdd, label, ctx, atoms, {})


def _shannon(aut_bdd: Any, f: Any, ctx: Context, atoms: Mapping[str, Atom],
             memo: dict[Any, BDDNode]) -> BDDNode:
    if f == aut_bdd.true:
        return ctx.true
    if f == aut_bdd.false:
        return ctx.false
    if f not in memo:
        top = min(aut_bdd.support(f), key=aut_bdd.level_of_var)
        hi = _shannon(aut_bdd, aut_bdd.let({top: True}, f), ctx, atoms, memo)
        lo = _shannon(aut_bdd, aut_bdd.let({top: False}, f), ctx, atoms, memo)
        must, may = atoms[top]
        memo[f] = ctx.bdd.ite(must, hi, lo) if must == may else (may & hi) | (~must & lo)
    return memo[f]


def first_states(ctx: Context, automaton: Any, q: IntVar, atoms: Mapping[str, Atom]
                 ) -> BDDNode:
    """``(x̂, q)``: the automaton states a run can start in at each cell, after reading
    one of the cell's possible letters from the initial state."""
    out = ctx.false
    for label, dst in automaton.edges[automaton.initial]:
        out |= transfer_label(automaton.bdd, label, ctx, atoms) & ctx.eq(q, dst)
    return out


def good_states(automaton: Any) -> set[int]:
    """Automaton states whose colour is even: the accepting states of a Büchi automaton,
    the states a parity automaton accepts on when they recur, and the states in every set
    of a generalized Büchi automaton (reported as reached); state-based automata only."""
    if automaton.transition_based:
        raise ValueError("good_states reads marks on states; use state_based() first")
    acc = automaton.acceptance
    if acc.kind is AcceptanceKind.GENERALIZED_BUCHI:
        return {q for q, m in enumerate(automaton.marks) if len(m) == acc.num_sets}
    return {q for q, c in enumerate(automaton.min_even_colours()) if c % 2 == 0}


@dataclass(frozen=True)
class EdgeView:
    """The task on a transition-based automaton: ``product`` (whose ``accepting`` is over
    ``(q, x', q')``: the transitions of even colour only, see the module), ``origin``,
    over the state-based product's ``q`` and this one's: which state each split state
    is, and ``colours[c]``, over ``(q, x', q')``: the transitions that may have colour
    ``c`` (the colours of `edge_colours`)."""

    product: ProductAgent
    origin: BDDNode
    colours: tuple[BDDNode, ...]


@dataclass
class ProductAgent:
    """One agent's model, automaton and their product relation over (x, q, u, x', q');
    ``edges`` when the automaton was transition-based (see the module)."""

    model: SymbolicModel
    automaton: Any  # mas_bdd.automata.Automaton (deterministic, complete)
    q: IntVar
    atoms: dict[str, Atom]  # atomic proposition -> (must, may) predicates over x
    transitions: BDDNode  # T ∧ Δ
    accepting: BDDNode  # over q: the good states (see good_states); an EdgeView's product:
    # over (q, x', q'), the transitions of even colour
    delta: BDDNode  # Δ(q, x', q'): the automaton's edges on the successor cell's letters
    edges: EdgeView | None = None

    @property
    def ctx(self) -> Context:
        return self.model.ctx

    @property
    def state(self) -> tuple[IntVar, ...]:
        return (*self.model.x, self.q)

    def player(self) -> Player:
        """The product as a player.  When its relation is large and much larger than its
        parts (the automaton's edges and the model's conjuncts), predecessors quantify
        ``q'`` along the automaton's edge relation first, then ``x'`` along the model's
        parts (``SymbolicModel.schedule``); otherwise one pass along the product relation
        is cheaper (a joint set is traversed once per pass)."""
        big = len(self.transitions)
        parts = sum(len(rel) for rel, _ in self.model.schedule()) + len(self.delta)
        stages = None
        if big > STAGE_NODES and big > 2 * parts:
            stages = ((self.delta, (self.q,)), *self.model.schedule())
        # a model with two successors somewhere has them at every automaton state too
        # (the automaton is complete): no need to count
        known = False if self.model.deterministic is False else None
        return Player(self.state, (self.model.u,), self.transitions, known, stages=stages,
                      admissible=self._admissible())

    def _admissible(self) -> BDDNode | None:
        """``∃x', q'. T ∧ Δ`` from the model's admissible set: ``∃q'. Δ`` is the set of
        valid automaton states wherever the automaton is complete, and when it does not
        depend on the successor cell, ``∃x'. T ∧ ∃q'. Δ = (∃x'. T) ∧ ∃q'. Δ``; None
        otherwise (the game quantifies the product relation)."""
        ctx = self.ctx
        some = ctx.exist(self.delta, [ctx.post(self.q)])
        if ctx.support_vars(some) & {v.name for v in self.model.x_post}:
            return None
        return self.model.admissible & some

    def letter(self, cell: Mapping[IntVar, int], point: Mapping[str, bool]) -> dict[str, bool]:
        """The letter the product reads in a cell: each atom's abstract value, and where
        the cell allows both values the concrete one (``point``: the regions that
        contain the concrete state)."""
        ctx = self.ctx
        out = {}
        for a, (must, may) in self.atoms.items():
            sure = ctx.restrict(must, cell) == ctx.true
            out[a] = sure or (point[a] and ctx.restrict(may, cell) == ctx.true)
        return out

    def initial_states(self) -> BDDNode:
        """``(x̂, q)`` with ``q`` an automaton state the run can start in at cell ``x̂``
        (after reading the cell's possible letters from the initial state), over x, q."""
        return first_states(self.ctx, self.automaton, self.q, self.atoms)

    def initial_q(self, cell: Mapping[IntVar, int], point: Mapping[str, bool]) -> int:
        return self.automaton.step(self.automaton.initial, self.letter(cell, point))

    @classmethod
    def build(
        cls, model: SymbolicModel, automaton: Any, q: IntVar, atoms: Mapping[str, Atom]
    ) -> ProductAgent:
        """``T(x,u,x') ∧ Δ(q, L(x'), q')`` where Δ is the automaton's edge relation; a
        transition-based automaton (a parity condition on its edges) gives the product on
        ``state_based()`` with the product on itself as its ``edges``, over the automaton
        variable ``<q>e`` (declared here unless the caller put it in its layout)."""
        ctx = model.ctx
        missing = sorted(set(automaton.aps) - set(atoms))
        if missing:
            raise ValueError(f"no predicate for atomic propositions {missing}")
        split, origins = (split_origins(automaton) if automaton.transition_based
                          else (automaton, []))
        if q.card != split.num_states:
            raise ValueError("automaton-state variable does not match the automaton")
        post_atoms = {a: (ctx.prime(must, model.x), ctx.prime(may, model.x))
                      for a, (must, may) in atoms.items()}
        delta = _edge_relation(ctx, split, q, post_atoms)
        accepting = ctx.in_set(q, sorted(good_states(split)))
        product = cls(model, split, q, dict(atoms), model.transitions & delta, accepting, delta)
        if automaton.transition_based:
            product.edges = _edge_view(product, automaton, origins, post_atoms)
        return product


def _edge_relation(ctx: Context, automaton: Any, q: IntVar, post_atoms: Mapping[str, Atom],
                   colour: Any = None) -> BDDNode:
    """``Δ(q, x', q')``, or with ``colour`` (a predicate on (state, edge index)) the part
    of the edges it selects."""
    q_post = ctx.post(q)
    delta = ctx.false
    for src in range(automaton.num_states):
        here = ctx.eq(q, src)
        for i, (label, dst) in enumerate(automaton.edges[src]):
            if colour is None or colour(src, i):
                guard = transfer_label(automaton.bdd, label, ctx, post_atoms)
                delta |= here & guard & ctx.eq(q_post, dst)
    return delta


def _edge_view(split: ProductAgent, automaton: Any, origins: list[int],
               post_atoms: Mapping[str, Atom]) -> EdgeView:
    """The product on the transition-based ``automaton`` beside ``split``, its product
    on ``state_based()`` (whose states split ``origins``)."""
    ctx, model = split.ctx, split.model
    colours = edge_colours(automaton)
    if len({c for out in colours for c in out}) < 2:
        raise ValueError("games on edges need two colours or more; make the automaton "
                         "state-based first (for_games or state_based())")
    (q,) = ctx.declare_block([(f"{split.q.name}e", automaton.num_states)], reuse=True)
    top = max(c for out in colours for c in out)
    by_colour = tuple(_edge_relation(ctx, automaton, q, post_atoms,
                                     lambda s, i, c=c: colours[s][i] == c)
                      for c in range(top + 1))
    delta = odd = ctx.false  # every edge has one colour: Δ is their union
    for c, part in enumerate(by_colour):
        delta |= part
        if c % 2:
            odd |= part
    product = ProductAgent(model, automaton, q, split.atoms, model.transitions & delta,
                           delta & ~odd, delta)
    origin = ctx.false
    for s, o in enumerate(origins):
        origin |= ctx.eq(split.q, s) & ctx.eq(q, o)
    return EdgeView(product, origin, by_colour)
