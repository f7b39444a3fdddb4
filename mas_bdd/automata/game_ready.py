"""Whether an automaton (e.g. loaded from a HOA file) can be a task in a game.

A game product needs a deterministic automaton (the controller must know the automaton
state from the labels seen), complete (a missing edge is a run that dies, i.e. rejects:
such automata get a rejecting sink) and, unless its acceptance is generalized Büchi, at
most one mark per state (so that it is a parity condition, see
:meth:`Automaton.min_even_colours`).
"""

from __future__ import annotations

from .acceptance import AcceptanceKind
from .automaton import Automaton
from .export import label_to_str

__all__ = ["AutomatonError", "for_games"]


class AutomatonError(ValueError):
    """An automaton that no game here can use, with the reason."""


def for_games(aut: Automaton) -> Automaton:
    """``aut``, completed with a rejecting sink if needed; AutomatonError if it is not
    deterministic, marks a state with several sets, or cannot reject in a sink. A
    transition-based automaton is first made state-based (`Automaton.state_based`)."""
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
