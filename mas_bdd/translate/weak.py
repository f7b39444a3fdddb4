"""Acceptance of the SCCs of a progression automaton for an obligation formula.

Why one lasso per SCC suffices: Boolean combinations of safety and co-safety formulas define
obligation languages (Manna & Pnueli 1990), the languages of deterministic weak automata
(Staiger & Wagner 1974). For such a language the automaton of its right congruence is weak
with suitable acceptance (Staiger 1983; it is the minimal deterministic weak automaton,
Löding 2001). Our structure maps onto that one (each state stands for a residual of the
formula), so pulling that acceptance back shows that all infinite runs ending up in one SCC
agree. Hence an SCC accepts iff the lasso word that reaches it and then repeats one of its
cycles satisfies the formula, which `holds_on_lasso` decides. States on no cycle are visited
at most once, so their flag is irrelevant; they are marked rejecting.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

from .._compiled import checkpoint
from ..automata.digraph import cyclic, sccs
from ..ltl import Formula, holds_on_lasso
from .progression import Structure

__all__ = ["weak_flags"]


def weak_flags(s: Structure, f: Formula, labels: Any) -> list[bool]:
    """Per state: whether its SCC is accepting; state 0 is initial and has obligation f."""
    from_initial = _shortest_paths(s, 0, lambda q: True)
    flags = [False] * len(s.edges)
    for scc in sccs([list(out) for out in s.edges]):
        checkpoint()
        q = min(scc)
        if not cyclic(s.edges, scc):
            continue
        within = _shortest_paths(s, q, set(scc).__contains__)
        last = next(p for p in within if q in s.edges[p])
        prefix = [_letter(labels, lab) for lab in from_initial[q]]
        loop = [_letter(labels, lab) for lab in (*within[last], s.edges[last][q])]
        accepting = holds_on_lasso(f, prefix, loop)
        for r in scc:
            flags[r] = accepting
    return flags


def _shortest_paths(s: Structure, source: int, inside: Callable[[int], bool]) -> dict[int, list]:
    """Label sequences of breadth-first paths from `source` through states `inside`."""
    paths: dict[int, list] = {source: []}
    frontier = deque([source])
    while frontier:
        q = frontier.popleft()
        for dst, label in s.edges[q].items():
            if dst not in paths and inside(dst):
                paths[dst] = [*paths[q], label]
                frontier.append(dst)
    return paths


def _letter(labels: Any, label: Any) -> frozenset[str]:
    return frozenset(p for p, value in labels.pick(label).items() if value)
