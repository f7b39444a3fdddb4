"""Merge the language-equivalent states of a deterministic weak structure.

After Löding ("Efficient minimization of deterministic weak ω-automata", IPL 2001): give
each state a colour that tells acceptance and that language-equivalent states share, then
refine by Moore's algorithm with the colours as the output. The coarsest congruence that
keeps the colours contains language equivalence (which is a congruence and keeps them),
and states it merges see equal colour sequences on every word, so equal acceptance: the
classes are exactly the language-equivalence classes.

The colours (`_colours`) never increase along a transition, are even on accepting and
odd on rejecting cyclic SCCs, and are the least such, from the bottom SCCs up. A state's
colour is then the greatest colour of an alternating chain of cycles it reaches (cycles
one below the other whose acceptance alternates, coloured from the last one up). Chains
carry over between language-equivalent states (read the words that loop through them
from the other state), and two such states on cycles lie in SCCs of equal acceptance
(else one of them would reach a longer chain), so they get one colour. States on no cycle
have no acceptance of their own, which is why plain Moore refinement on the flags would be
finer: a transient state merges with any state of the same language.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from .._compiled import checkpoint
from ..automata.digraph import cyclic, sccs
from .progression import Structure

__all__ = ["minimize_blocks", "quotient_flags"]


def minimize_blocks(s: Structure, flags: Sequence[bool]) -> tuple[Structure, list[int]]:
    """The quotient of s by language equivalence, and the class (state of the quotient) of
    each state of s (see the module). Linear in the edges per round of refinement; the
    comparison of all pairs of states it replaces was quadratic (3.8 s at 514 states)."""
    colour = _colours(s, flags)
    rows = s.rows  # `explore` read them off its split, for up to 256 letters
    block = _number(colour)
    count = max(block) + 1
    while True:
        checkpoint()
        at = block.__getitem__
        if rows is not None:
            keys: list[Any] = [(at(q), *map(at, rows[q])) for q in range(len(block))]
        else:
            keys = [(at(q), frozenset(_joined(out, at).items())) for q, out in enumerate(s.edges)]
        block = _number(keys)
        refined = max(block) + 1
        if refined == count:
            break
        count = refined
    first = [0] * count
    for q in reversed(range(len(block))):
        first[block[q]] = q
    edges = [_joined(s.edges[r], block.__getitem__) for r in first]
    return Structure(edges, [s.names[r] for r in first]), block


def _colours(s: Structure, flags: Sequence[bool]) -> list[int]:
    """Per state: a colour that never increases along a transition, even on accepting and
    odd on rejecting cyclic SCCs (so a run accepts iff the colour it ends with is even),
    the least such (see the module): a cyclic SCC takes the least colour of its parity at
    or above its successors' colours, a state on no cycle the greatest of its
    successors'."""
    succ = [list(out) for out in s.edges]
    colour = [0] * len(succ)
    for comp in sccs(succ, range(len(succ))):  # successors' components first
        inside = set(comp)
        above = max((colour[d] for q in comp for d in succ[q] if d not in inside), default=-1)
        if cyclic(succ, comp):
            parity = 0 if flags[comp[0]] else 1
            value = max(above, 0) + (max(above, 0) - parity) % 2
        else:
            value = above
        for q in comp:
            colour[q] = value
    return colour


def _joined(out: dict[int, Any], at: Callable[[int], int]) -> dict[int, Any]:
    """The edges `out` (destination -> label) with destinations replaced by their blocks
    and the labels of one block joined."""
    joined: dict[int, Any] = {}
    for d, label in out.items():
        b = at(d)
        joined[b] = joined[b] | label if b in joined else label
    return joined


def _number(keys: Sequence[Any]) -> list[int]:
    """Each key's block: 0, 1, 2, … in order of first occurrence."""
    ids: dict[Any, int] = {}
    return [ids.setdefault(k, len(ids)) for k in keys]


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
