"""Whether an automaton (e.g. loaded from a HOA file) can be a task in a game.

A game product needs a deterministic automaton (the controller must know the automaton
state from the labels seen), complete (a missing edge is a run that dies, i.e. rejects:
such automata get a rejecting sink) and, unless its acceptance is generalized Büchi, at
most one mark per state (so that it is a parity condition, see
:meth:`Automaton.min_even_colours`).

Games on edges (:mod:`mas_bdd.synthesis.edge_games`) take a transition-based automaton
as it is when its edges carry a parity condition (one mark per edge, both parities,
colours up to `MAX_EDGE_COLOURS`: Büchi, co-Büchi or parity) and splitting it would add
states; otherwise it is split (`Automaton.state_based`).
"""

from __future__ import annotations

import dataclasses

from .acceptance import AcceptanceKind
from .automaton import Automaton
from .export import label_to_str

__all__ = ["MAX_EDGE_COLOURS", "AutomatonError", "edge_colours", "for_games", "split_origins"]


MAX_EDGE_COLOURS = 5
"""Games on edges take parity automata of colours 0 .. 4 (`edge_colours`); the nested
parity fixpoint costs a power of the product's size per two colours, so beyond that the
split automaton's Zielonka game is the safer cost."""


class AutomatonError(ValueError):
    """An automaton that no game here can use, with the reason."""


def for_games(aut: Automaton, edges: bool = False) -> Automaton:
    """``aut``, completed with a rejecting sink if needed; AutomatonError if it is not
    deterministic, marks a state with several sets, or cannot reject in a sink. A
    transition-based automaton is first made state-based (`Automaton.state_based`),
    unless ``edges`` and it is one that games on edges take (see the module)."""
    if edges and _keeps_edges(aut):
        return aut
    aut = aut.state_based()
    bdd = aut.bdd
    for q, out in enumerate(aut.edges):
        seen = bdd.false
        for label, dst in out:
            shared = seen & label
            if shared != bdd.false:
                letter = label_to_str(bdd, bdd.cube(bdd.pick(shared)))
                raise AutomatonError(
                    f"the automaton is not deterministic: state {q} has two edges on the "
                    f"letter {letter} (one of them to state {dst}); a game needs a "
                    "deterministic automaton (e.g. Spot's `ltl2tgba -D -P` or "
                    "`autfilt -D -P` make one)")
            seen |= label
    several = aut.acceptance.kind is not AcceptanceKind.GENERALIZED_BUCHI
    for q, m in enumerate(aut.marks):
        if several and len(m) > 1:
            raise AutomatonError(
                f"state {q} is in the acceptance sets {sorted(m)}, but a game here needs at "
                f"most one set per state of {aut.acceptance} acceptance (e.g. `autfilt "
                "-D -P -S` makes a state-based parity automaton)")
    if aut.is_complete():
        return aut
    return _with_sink(aut)


def _with_sink(aut: Automaton) -> Automaton:
    bdd = aut.bdd
    acc = aut.acceptance
    options = [frozenset()] + [frozenset({i}) for i in range(acc.num_sets)]
    mark = next((m for m in options if not acc.accepts(m)), None)
    if mark is None:
        raise AutomatonError(
            f"the automaton is not complete and its acceptance ({acc}) rejects no run, so "
            "the missing edges cannot go to a rejecting sink; complete it first")
    sink = aut.num_states
    edges = []
    for out in aut.edges:
        missing = bdd.true
        for label, _ in out:
            missing &= ~label
        edges.append((*out, (missing, sink)) if missing != bdd.false else out)
    edges.append(((bdd.true, sink),))
    names = None if aut.state_names is None else (*aut.state_names, "sink")
    return Automaton(aut.aps, bdd, sink + 1, aut.initial, tuple(edges), acc,
                     (*aut.marks, mark), names)


def edge_colours(aut: Automaton) -> list[list[int]]:
    """Per state, per edge, a min-even colour of a transition-based automaton (a run
    accepts iff the least colour of the edges it takes infinitely often is even): the
    colours :meth:`Automaton.min_even_colours` gives states carrying the edges' marks,
    renumbered 0, 1, 2, … (from 1 when the least is odd) with each run of used colours of
    one parity merged into one: the least colour seen infinitely often keeps its parity,
    and each colour is a level of a parity game."""
    sets = sorted({m for out in aut.edge_marks for m in out}, key=sorted)
    bdd = aut.bdd
    # one state per mark set, each looping on itself: only its marks matter
    carrier = Automaton(aut.aps, bdd, len(sets), 0, [((bdd.true, i),) for i in range(len(sets))],
                        aut.acceptance, sets)
    colour = dict(zip(sets, carrier.min_even_colours(), strict=True))
    new: dict[int, int] = {}
    last = None
    for c in sorted(set(colour.values())):
        new[c] = c % 2 if last is None else new[last] + (c - last) % 2
        last = c
    return [[new[colour[m]] for m in out] for out in aut.edge_marks]


def split_origins(aut: Automaton) -> tuple[Automaton, list[int]]:
    """``aut.state_based()`` and, per state of it, the state of ``aut`` it splits (read
    from the state names, which `state_based` carries over)."""
    named = dataclasses.replace(aut, state_names=tuple(str(q) for q in range(aut.num_states)))
    split = named.state_based()
    origins = [int(name) for name in split.state_names]
    names = None if aut.state_names is None else tuple(aut.state_names[q] for q in origins)
    return dataclasses.replace(split, state_names=names), origins


def _keeps_edges(aut: Automaton) -> bool:
    """Whether ``aut`` is deterministic, complete and transition-based with a parity
    condition of two colours or more on its edges, and smaller than its state-based
    form."""
    if not aut.transition_based or not aut.is_deterministic() or not aut.is_complete():
        return False
    kind = aut.acceptance.kind
    if kind is AcceptanceKind.GENERALIZED_BUCHI or any(len(m) > 1 for out in aut.edge_marks
                                                        for m in out):
        return False
    used = {c for out in edge_colours(aut) for c in out}
    return (len({c % 2 for c in used}) == 2 and max(used) < MAX_EDGE_COLOURS
            and aut.state_based().num_states > aut.num_states)
