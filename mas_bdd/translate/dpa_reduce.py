"""Post-processing of explicit deterministic min-parity automata with state-based colours.

Helper of `dpa`. An explicit automaton here is `succ[q][i]`, the successor of state q on the
i-th letter, and `colour[q]`; a run accepts iff the least colour it visits infinitely often
is even ("parity min even").

* `reduce_colours` renumbers the colours with as few as possible while every cycle keeps the
  parity of its least colour (the top-down SCC recursion of Carton & Maceiras, "Computing
  the Rabin index of a parity automaton", RAIRO 1999). States on no cycle get the least
  colour in use; they are visited at most once, so their colour is irrelevant.
* `bisimulation_quotient` merges states with equal colour whose successors on each letter
  are merged too (Moore's partition refinement). Runs of the quotient visit the same colour
  sequences as the original ones, so the language is preserved. (Merging states that merely
  accept the same language would not be sound for ω-automata.)
"""

from __future__ import annotations

from collections.abc import Sequence

from .._compiled import checkpoint
from ..automata.digraph import cyclic, sccs

__all__ = ["bisimulation_quotient", "reduce_colours"]


def reduce_colours(succ: Sequence[Sequence[int]], colour: Sequence[int]) -> list[int]:
    """Fewest colours with the same parity of the least colour on every cycle.

    Within an SCC, the recursion gives the fewest colours, starting at 0 or 1 by the
    parity of the SCC's least colour. No cycle joins two SCCs, so each one's colours may
    be shifted by an even number: when that narrows the total range, the SCCs that start
    at 0 move to 2 (e.g. an accepting sink next to co-Büchi SCCs: {1, 2}, not {0, 1, 2}).
    """
    adj = [sorted(set(s)) for s in succ]
    new: list[int | None] = [None] * len(colour)
    tops: list[tuple[list[int], int]] = []  # each cyclic SCC and its least new colour
    work = [(list(range(len(colour))), 0, True)]
    while work:
        checkpoint()
        nodes, base, top = work.pop()
        for comp in sccs(adj, nodes):
            if not cyclic(adj, comp):
                continue
            least = min(colour[q] for q in comp)
            value = base if base % 2 == least % 2 else base + 1
            for q in comp:
                new[q] = value
            if top:
                tops.append((comp, value))
            rest = [q for q in comp if colour[q] != least]
            if rest:
                work.append((rest, value, False))
    width = {start: max((max(new[q] for q in comp) - v + 1 for comp, v in tops if v == start),
                        default=0) for start in (0, 1)}
    if max(width[0] + 1, width[1]) < max(width[0], width[1] + 1):
        for comp, v in tops:
            if v == 0:
                for q in comp:
                    new[q] += 2  # type: ignore[operator]
    used = [c for c in new if c is not None]
    fill = min(used) if used else 0
    return [fill if c is None else c for c in new]


def bisimulation_quotient(
    succ: Sequence[Sequence[int]], colour: Sequence[int], initial: int
) -> tuple[list[list[int]], list[int], int, list[int]]:
    """The quotient by the coarsest colour-respecting bisimulation.

    Returns (succ, colour, initial, representative) of the quotient; `representative[b]` is
    an original state of block b. Blocks are numbered in order of first member.
    """
    n = len(colour)
    block = _number([colour[q] for q in range(n)])
    count = max(block, default=-1) + 1  # `_number` numbers 0, 1, 2, … in order
    while True:
        checkpoint()
        at = block.__getitem__
        refined = _number([(at(q), *map(at, succ[q])) for q in range(n)])
        new_count = max(refined, default=-1) + 1
        block = refined
        if new_count == count:
            break
        count = new_count
    # Renumber so the initial state's block comes first, then by breadth-first order.
    rep: dict[int, int] = {}
    for q in range(n):
        rep.setdefault(block[q], q)
    order = [block[initial]]
    seen = {block[initial]}
    i = 0
    while i < len(order):
        for d in succ[rep[order[i]]]:
            b = block[d]
            if b not in seen:
                seen.add(b)
                order.append(b)
        i += 1
    renumber = {b: k for k, b in enumerate(order)}
    reps = [rep[b] for b in order]
    new_succ = [[renumber[block[d]] for d in succ[r]] for r in reps]
    return new_succ, [colour[r] for r in reps], 0, reps


def _number(keys: Sequence) -> list[int]:
    ids: dict = {}
    return [ids.setdefault(k, len(ids)) for k in keys]


def merge_transients(
    succ: Sequence[Sequence[int]], colour: Sequence[int], initial: int
) -> tuple[list[list[int]], list[int], int, list[int]]:
    """Merge each state on no cycle into a state with the same successor on every letter.

    A state t on no cycle is visited at most once, so its colour never matters; and
    redirecting the edges into t to a state s with t's successors creates no cycle (one
    through s would give one through t before). Runs then visit s once where they visited
    t, with the same continuation, so every run keeps its acceptance.
    Returns (succ, colour, initial, representative) like `bisimulation_quotient`.
    """
    n = len(colour)
    adj = [sorted(set(s)) for s in succ]
    transient = set()
    for comp in sccs(adj, range(n)):
        if not cyclic(adj, comp):
            transient.update(comp)
    target = list(range(n))
    by_row: dict[tuple, int] = {}
    for q in sorted(range(n), key=lambda q: q in transient):  # cyclic states first
        row = tuple(succ[q])
        if row in by_row and q in transient:
            target[q] = by_row[row]
        else:
            by_row.setdefault(row, q)
    if all(target[q] == q for q in range(n)):
        return [list(r) for r in succ], list(colour), initial, list(range(n))
    keep = [q for q in range(n) if target[q] == q]
    number = {q: k for k, q in enumerate(keep)}

    def image(q: int) -> int:
        while target[q] != q:
            q = target[q]
        return number[q]

    new_succ = [[image(d) for d in succ[q]] for q in keep]
    return new_succ, [colour[q] for q in keep], image(initial), keep
