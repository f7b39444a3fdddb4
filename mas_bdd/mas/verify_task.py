"""One agent's task as the verifier sees it, rebuilt from the problem and the automaton
alone, on no code of :mod:`mas_bdd.synthesis`.

* the atoms' cell labels by the polarity rule: an atom the formula uses only unnegated
  holds on the cells inside its region, one it uses only negated on the cells that meet
  it, and otherwise (both ways, or a task given as an automaton) on the cells inside and
  possibly on those that only meet it (:func:`~mas_bdd.abstraction.atom_labels`);
* the automaton's edge relation ``Δ(q, x', q')``: an edge is taken into cell ``x'``
  when one of the letters possible there satisfies its label (a label's cubes, each
  literal ``a`` possible where ``a`` may hold, ``¬a`` where it need not);
* the first automaton state, after reading the letter of the concrete initial point;
* the atoms the task forbids for ever, decided on the automaton: every edge on a letter
  with the atom, from a state reachable from the initial one, leads to a state with an
  empty language;
* the cycles its acceptance condition rejects, as pairs (stay, often) of automaton-state
  sets: a run whose states from some point on stay in ``stay`` and visit ``often``
  infinitely often is rejected (for a parity colouring and each odd colour c, the
  colours ≥ c and c; for generalized Büchi and each set, the states outside it twice).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mas_bdd.abstraction import Approximation, LabellingError, SymbolicModel, atom_labels, cell_mask
from mas_bdd.abstraction.labelling import AtomLabel
from mas_bdd.automata import AcceptanceKind, Automaton, label_cubes
from mas_bdd.automata.digraph import cyclic, reachable, reverse, sccs
from mas_bdd.ltl import LTLSyntaxError, ap_polarities, parse
from mas_bdd.mas.problem import Agent
from mas_bdd.symbolic import BDDNode, Context, IntVar


class VerificationError(ValueError):
    """Input the verifier cannot check (a controller that does not fit its problem)."""


@dataclass(frozen=True)
class Rejecting:
    """Runs that from some point on stay in ``stay`` and visit ``often`` infinitely often
    are rejected; both are sets of automaton states (BDDs over ``q``)."""

    name: str
    stay: BDDNode
    often: BDDNode


@dataclass(frozen=True)
class Task:
    """What the verifier knows of one agent: its abstraction, automaton state variable,
    edge relation, initial cell and automaton state, forbidden regions (the cells that
    meet them) and the cycles its acceptance rejects."""

    name: str
    model: SymbolicModel
    q: IntVar
    automaton: Automaton
    delta: BDDNode  # over q, x', q'
    initial: dict[IntVar, int]  # x and q
    forbidden: dict[str, BDDNode]  # atom -> cells (over x) that meet its region
    rejecting: tuple[Rejecting, ...]

    @property
    def state(self) -> tuple[IntVar, ...]:
        return (*self.model.x, self.q)


def task_of(agent: Agent, model: SymbolicModel, q: IntVar, automaton: Automaton) -> Task:
    """The verifier's view of ``agent``'s task, with ``automaton`` the controller's (its
    states are the values of ``q``)."""
    if not (automaton.is_deterministic() and automaton.is_complete()):
        raise VerificationError(f"agent {agent.name!r}: the controller's automaton is not "
                                "deterministic and complete")
    if q.card != automaton.num_states:
        raise VerificationError(f"agent {agent.name!r}: automaton-state variable {q.name!r} "
                                f"has {q.card} values for {automaton.num_states} states")
    try:
        labels = atom_labels(agent.grid, agent.regions, _polarity(agent, automaton))
    except (KeyError, LabellingError) as e:
        raise VerificationError(f"agent {agent.name!r}: its task's atoms cannot be labelled "
                                f"on its regions: {e}") from None
    regions = {r.name: r for r in agent.regions}
    forbidden = {a: model.cell_predicate(cell_mask(agent.grid, regions[a],
                                                   Approximation.OUTER))
                 for a in sorted(forbidden_atoms(automaton))}
    return Task(agent.name, model, q, automaton, _delta(model, q, automaton, labels),
                _initial(agent, model, q, automaton, labels), forbidden,
                rejecting_cycles(model.ctx, q, automaton))


def _polarity(agent: Agent, automaton: Automaton) -> dict[str, str]:
    """Each atom of the automaton: "positive", "negative" or "both" (see the module)."""
    seen = {}
    if agent.automaton is None:
        try:
            seen = {a: p.name.lower() for a, p in ap_polarities(parse(agent.formula)).items()}
        except LTLSyntaxError as e:
            raise VerificationError(f"agent {agent.name!r}: task {agent.formula!r}: {e}") from None
    return {a: seen.get(a, "both") for a in automaton.aps}


def _delta(model: SymbolicModel, q: IntVar, automaton: Automaton,
           labels: dict[str, AtomLabel]) -> BDDNode:
    ctx = model.ctx
    post = list(model.x_post)
    literal = {}
    for a, lab in labels.items():
        literal[a, True] = ctx.table(post, lab.may)
        literal[a, False] = ~ctx.table(post, lab.must) & ctx.valid(post)
    q_post = ctx.post(q)
    delta = ctx.false
    for src, out in enumerate(automaton.edges):
        for label, dst in out:
            cells = ctx.false
            for cube in label_cubes(automaton.bdd, label):
                here = ctx.valid(post)
                for a, value in cube.items():
                    here &= literal[a, value]
                cells |= here
            delta |= ctx.eq(q, src) & cells & ctx.eq(q_post, dst)
    return delta


def _initial(agent: Agent, model: SymbolicModel, q: IntVar, automaton: Automaton,
             labels: dict[str, AtomLabel]) -> dict[IntVar, int]:
    point = np.asarray(agent.initial, dtype=float)
    cell = agent.grid.cell_of(point) if point.shape == (agent.grid.dim,) else None
    if cell is None or cell[0] < 0:
        raise VerificationError(f"agent {agent.name!r}: initial state {agent.initial} is not "
                                "a point of its grid")
    index = tuple(int(i) for i in cell)
    inside = agent.regions_at(point)
    letter = {a: bool(lab.must[index] or (lab.may[index] and inside[a]))
              for a, lab in labels.items()}
    return {**model.cell_values(index), q: automaton.step(automaton.initial, letter)}


def live_states(automaton: Automaton) -> set[int]:
    """States with a non-empty language: they reach a cycle the acceptance accepts
    (state-based acceptance, as games have it)."""
    if automaton.transition_based:
        raise ValueError("live_states reads marks on states; use state_based() first")
    succ = automaton.successor_lists()
    acc = automaton.acceptance
    good: set[int] = set()
    if acc.kind is AcceptanceKind.GENERALIZED_BUCHI:
        for scc in sccs(succ):
            marks = set().union(*(automaton.marks[v] for v in scc))
            if cyclic(succ, scc) and marks >= set(range(acc.num_sets)):
                good.update(scc)
    else:
        colours = automaton.min_even_colours()
        for c in sorted({c for c in colours if c % 2 == 0}):
            high = [q for q, colour in enumerate(colours) if colour >= c]
            for scc in sccs(succ, high):
                if cyclic(succ, scc) and any(colours[v] == c for v in scc):
                    good.update(scc)
    return reachable(reverse(succ), good)


def forbidden_atoms(automaton: Automaton) -> set[str]:
    """Atoms on which every edge from a reachable state leads to an empty language."""
    live = live_states(automaton)
    seen = reachable(automaton.successor_lists(), [automaton.initial])
    bdd = automaton.bdd
    return {a for a in automaton.aps
            if all(dst not in live for q in seen for label, dst in automaton.edges[q]
                   if label & bdd.var(a) != bdd.false)}


def rejecting_cycles(ctx: Context, q: IntVar, automaton: Automaton) -> tuple[Rejecting, ...]:
    """The (stay, often) pairs of the acceptance condition (see the module)."""
    states = range(automaton.num_states)
    acc = automaton.acceptance
    out = []
    if acc.kind is AcceptanceKind.GENERALIZED_BUCHI:
        for j in range(acc.num_sets):
            outside = ctx.in_set(q, [s for s in states if j not in automaton.marks[s]])
            out.append(Rejecting(f"acceptance set {j} only finitely often", outside, outside))
    else:
        colours = automaton.min_even_colours()
        for c in sorted({c for c in colours if c % 2 == 1}):
            out.append(Rejecting(f"least colour seen infinitely often {c} (odd)",
                                 ctx.in_set(q, [s for s in states if colours[s] >= c]),
                                 ctx.in_set(q, [s for s in states if colours[s] == c])))
    return tuple(r for r in out if r.often != ctx.false)
