"""`translate`: one front door for the LTL-to-automaton backends."""

from __future__ import annotations

from ..automata import Automaton
from ..ltl import Formula, parse
from .native import translate_native
from .spot import spot_available, translate_spot

__all__ = ["BACKENDS", "translate"]

BACKENDS = ("native", "spot", "auto")


def translate(formula: Formula | str, backend: str = "native",
              transition_based: bool = False) -> Automaton:
    """Translate an LTL formula (or its text in Spot syntax) to a deterministic complete
    automaton.

    Backends: "native" (all of LTL: a weak Büchi automaton by progression for Boolean
    combinations of safety and co-safety formulas, else a parity automaton through the
    Master Theorem, see `native` and `dpa`), "spot" (Spot's parity automata through its
    Python bindings, see `spot`), "auto" (Spot when `import spot` works, else native).
    Acceptance is on states (what games here take), or with `transition_based` on edges,
    as Spot's automata have it, often with fewer states.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    f = parse(formula) if isinstance(formula, str) else formula
    if backend == "auto":
        backend = "spot" if spot_available() else "native"
    if backend == "spot":
        return translate_spot(f, transition_based)
    return translate_native(f, transition_based)
