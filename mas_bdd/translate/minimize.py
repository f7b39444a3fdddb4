"""Merge the language-equivalent states of a deterministic weak structure.

Every cycle of the product of a weak automaton with itself stays inside one SCC of each
component, so two states p, q accept different languages iff from (p, q) the product reaches
a pair that lies on a product cycle and whose components have different acceptance. States
on no cycle have no acceptance of their own, which is why this is finer than Moore's
refinement on fixed flags: a transient state merges with any state of the same language.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..automata.digraph import cyclic, sccs
from .progression import Structure

__all__ = ["minimize_blocks", "quotient_flags"]


def minimize_blocks(s: Structure, flags: Sequence[bool]) -> tuple[Structure, list[int]]:
    """`minimize`, and the class (state of the quotient) of each state of s."""
    n = len(s.edges)
    rows = s.rows  # `explore` read them off its split, for up to 256 letters
    after: dict[tuple[int, int], set[tuple[int, int]]] = {}  # the pairs' product graph
    for p in range(n):
        for q in range(p + 1, n):
            if rows is not None:  # per letter: cheaper than intersecting every two labels
                steps = set(zip(rows[p], rows[q], strict=True))
            else:
                steps = {(dp, dq) for dp, lp in s.edges[p].items()
                         for dq, lq in s.edges[q].items() if lp & lq != lp.bdd.false}
            after[(p, q)] = {(dp, dq) if dp < dq else (dq, dp) for dp, dq in steps if dp != dq}
    number = {pair: k for k, pair in enumerate(after)}
    graph = [[number[d] for d in after[pair]] for pair in after]
    pairs = list(after)
    bad = set()
    for comp in sccs(graph, range(len(graph))):
        p, q = pairs[comp[0]]
        if flags[p] != flags[q] and cyclic(graph, comp):
            bad.update(pairs[k] for k in comp)
    before: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for pair, successors in after.items():
        for d in successors:
            before.setdefault(d, []).append(pair)
    distinct, pending = set(bad), list(bad)
    while pending:  # every pair that can reach a distinguishing cycle
        for pred in before.get(pending.pop(), ()):
            if pred not in distinct:
                distinct.add(pred)
                pending.append(pred)
    block: list[int] = []
    first: list[int] = []
    for q in range(n):
        same = next((b for b, r in enumerate(first) if (r, q) not in distinct), None)
        if same is None:
            same = len(first)
            first.append(q)
        block.append(same)
    edges = []
    for r in first:
        out: dict[int, Any] = {}
        for dst, label in s.edges[r].items():
            d = block[dst]
            out[d] = out[d] | label if d in out else label
        edges.append(out)
    return Structure(edges, [s.names[r] for r in first]), block


def quotient_flags(s: Structure, flags: Sequence[bool], quotient: Structure,
                   block: Sequence[int]) -> list[bool]:
    """Per state of the quotient: whether its SCC accepts, read off the flags of s.

    A cycle of s through p maps onto a cycle of the quotient through block[p], and an
    infinite run of the quotient inside one SCC lifts to a run of s that ends in a cycle
    mapped into that SCC; states and classes accept the same words and both structures are
    weak, so a cyclic SCC of the quotient accepts iff the SCC of s of any cyclic state
    mapped into it does (the lasso test of `weak.weak_flags`, without evaluating the
    formula). SCCs on no cycle are rejecting, as there.
    """
    seen: dict[int, bool] = {}
    for comp in sccs([list(out) for out in s.edges], range(len(s.edges))):
        if cyclic(s.edges, comp):
            for p in comp:
                seen.setdefault(block[p], flags[p])
    out = [False] * len(quotient.edges)
    graph = [list(edges) for edges in quotient.edges]
    for comp in sccs(graph, range(len(graph))):
        if cyclic(quotient.edges, comp):
            flag = next(seen[q] for q in comp if q in seen)
            for q in comp:
                out[q] = flag
    return out
