"""Products of explicit deterministic automata, for top-level conjunctions and disjunctions.

Helper of `dpa`. An explicit automaton is (succ, colour, names): `succ[q][i]` is the successor
of state q on the i-th letter, `colour[q][i]` the min-even parity colour of that transition
(as after `dpa_edges.reduce_edge_colours`), `names[q]` a formula for the residual language;
state 0 is initial. Translating the operands of `φ1 & … & φk` one by one and taking the
product avoids the blow-up of one monolithic construction on independent conjuncts such as
`G(p1 -> F q1) & G(p2 -> F q2)`, when the product stays within simple acceptance:

* Büchi factors (colours in {0, 1}): a generalised Büchi product, made Büchi by a
  round-robin index (the index waits for factor j; when j takes a colour-0 edge, it moves
  on, and the step that completes the round has colour 0);
* co-Büchi factors (colours in {1, 2}): a step has colour 1 if some factor's step has;
* Büchi and co-Büchi factors: Inf(round completed) & Fin(some co-Büchi step 1) is a min-even
  parity condition: 1 for a step of colour 1 in a co-Büchi factor, else 2 for a step that
  completes the round of the Büchi factors, else 3;
* one parity factor and co-Büchi factors: 1 for a step of colour 1 in a co-Büchi factor,
  else the parity factor's colour + 2 (once the co-Büchi factors stop rejecting, the
  parity factor decides).

A weak factor (one colour on the edges inside each SCC) counts as Büchi or co-Büchi; the
kinds are read so that all factors have one kind where they can. Disjunctions are the
duals: complement the factors (colour + 1), take the conjunction, complement the result.
Other combinations (two parity factors, or parity with Büchi) return None and are left to
the monolithic construction.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from .._compiled import checkpoint
from ..automata.digraph import sccs
from ..ltl import Formula, conj, disj

__all__ = ["Explicit", "complement", "conjunction", "disjunction"]

Explicit = tuple[list[list[int]], list[list[int]], list[Formula]]


def conjunction(factors: Sequence[Explicit], max_states: int,
                join: Callable[..., Any] = conj) -> Explicit | None:
    """The product automaton of the conjunction, or None (acceptance not simple, or more
    than `max_states` states); a product state's name is `join` of its factors' names."""
    return _combine(factors, max_states, join)


def disjunction(factors: Sequence[Explicit], max_states: int,
                join: Callable[..., Any] = disj) -> Explicit | None:
    """The product automaton of the disjunction (the dual of `conjunction`), or None."""
    duals = [(s, complement(col), names) for s, col, names in factors]
    got = _combine(duals, max_states, join)
    if got is None:
        return None
    succ, colour, names = got
    return succ, complement(colour), names


def complement(colour: list[list[int]]) -> list[list[int]]:
    """Every colour plus one: the complement of a deterministic min-parity automaton."""
    return [[c + 1 for c in row] for row in colour]


def _combine(factors: Sequence[Explicit], max_states: int,
             join: Callable[..., Any]) -> Explicit | None:
    read = [(_as_kind(s, c, "buchi"), _as_kind(s, c, "cobuchi")) for s, c, _ in factors]
    for i, kind in enumerate(("buchi", "cobuchi")):  # one kind for all (weak: either)
        if all(r[i] is not None for r in read):
            return _product(factors, [r[i] for r in read], [kind] * len(factors), join,
                            max_states)
    if all(b is not None or cb is not None for b, cb in read):  # Büchi and co-Büchi
        kinds = ["buchi" if b is not None else "cobuchi" for b, _ in read]
        colours = [b if b is not None else cb for b, cb in read]
    elif sum(cb is None for _, cb in read) == 1:  # one parity factor (weak: co-Büchi)
        kinds = ["cobuchi" if cb is not None else "parity" for _, cb in read]
        colours = [cb if cb is not None else _shifted(f[1])
                   for (_, cb), f in zip(read, factors, strict=True)]
    else:
        return None
    return _product(factors, colours, kinds, join, max_states)


def _shifted(colour: list[list[int]]) -> list[list[int]]:
    """The colours shifted down by an even number (parities kept) to start at 0 or 1."""
    low = min(c for row in colour for c in row) // 2 * 2
    return [[c - low for c in row] for row in colour]


def _as_kind(succ: list[list[int]], colour: list[list[int]], kind: str
             ) -> list[list[int]] | None:
    """The colours as Büchi ({0, 1}) or co-Büchi ({1, 2}) colours, or None if the automaton
    is not of that kind. Edges on no cycle may take any colour."""
    colour = _shifted(colour)
    used = {c for row in colour for c in row}
    if kind == "buchi" and used <= {0, 1} or kind == "cobuchi" and used <= {1, 2}:
        return colour
    if len(used) > 2 or not _weak(succ, colour):
        return None
    good, bad = (0, 1) if kind == "buchi" else (2, 1)  # weak: even SCCs accept
    return [[good if c % 2 == 0 else bad for c in row] for row in colour]


def _weak(succ: list[list[int]], colour: list[list[int]]) -> bool:
    adj = [sorted(set(s)) for s in succ]
    for comp in sccs(adj, range(len(succ))):
        inside = set(comp)
        seen = {colour[q][li] for q in comp for li, d in enumerate(succ[q]) if d in inside}
        if len(seen) > 1:
            return False
    return True


def _product(factors: Sequence[Explicit], colours: list[list[list[int]]], kinds: list[str],
             join: Callable[..., Any], max_states: int) -> Explicit | None:
    """The product of the factors with these colours and kinds (see the module's list);
    a state is the factors' states and the index of the Büchi factor waited for."""
    succs = [f[0] for f in factors]
    k = len(succs)
    buchi = [f for f in range(k) if kinds[f] == "buchi"]
    cobuchi = [f for f in range(k) if kinds[f] == "cobuchi"]
    parity = kinds.index("parity") if "parity" in kinds else None
    start = ((0,) * k, 0)
    index = {start: 0}
    states = [start]
    succ: list[list[int]] = []
    colour: list[list[int]] = []
    i = 0
    while i < len(states):
        checkpoint()
        qs, j = states[i]
        row, row_colours = [], []
        # per letter, the factors' successors and step colours (columns of their rows)
        targets = zip(*[s[q] for s, q in zip(succs, qs, strict=True)], strict=True)
        events = zip(*[c[q] for c, q in zip(colours, qs, strict=True)], strict=True)
        for q2, steps in zip(targets, events, strict=True):
            j2, done = j, False
            while buchi and steps[buchi[j2]] == 0:
                j2 += 1
                if j2 == len(buchi):
                    j2, done = 0, True
                    break
            if any(steps[f] == 1 for f in cobuchi):
                row_colours.append(1)
            elif parity is not None:
                row_colours.append(steps[parity] + 2)
            elif not cobuchi:
                row_colours.append(0 if done else 1)
            else:
                row_colours.append(2 if done or not buchi else 3)
            target = (q2, j2)
            d = index.get(target)
            if d is None:
                d = index[target] = len(states)
                states.append(target)
                if len(states) > max_states:
                    return None
            row.append(d)
        succ.append(row)
        colour.append(row_colours)
        i += 1
    product_names = [join(*(factors[f][2][q] for f, q in enumerate(qs))) for qs, _ in states]
    return succ, colour, product_names
