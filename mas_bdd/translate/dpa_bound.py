"""A lower bound on the states of every deterministic automaton with a given language.

Helper of `dpa`'s race: when the automaton one side built has as many states as every
deterministic automaton for its language must have, the other side need not be built.
An explicit automaton here is `succ[q][i]`, the successor of state q on the i-th letter,
and `colour[q][i]` the colour of that transition (min-even parity; a state-based automaton
gives all edges of a state its colour); all states are reachable from the initial one.

* Every deterministic automaton for a language L has a state for each residual u⁻¹L
  (the language of the state a word u leads to), so at least as many states as the
  automaton has classes of states with equal languages.
* With colours on states, a residual R needs two: if letters a and b lead from R back to
  R, and a^ω is in R but b^ω is not, a single state for R would loop on both with one
  colour.

The classes: states with equal `keys` have equal languages (the translator's states: the
obligation still to be met). States are told apart when one's language is empty or
universal and the other's not, or when some letter leads them to states told apart
(Moore's refinement from that partition); keys left together are compared exactly on the
pair graph, where a word in one language and not the other is a reachable cycle whose
least colours differ in parity.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

from .._compiled import checkpoint
from ..automata.digraph import reachable, reverse, sccs
from .dpa_edges import letter_classes

__all__ = ["PAIR_LIMIT", "fewest_states"]

PAIR_LIMIT = 64
"""State pairs compared on the pair graph at most (each adds a state of it or more)."""


def fewest_states(succ: Sequence[Sequence[int]], colour: Sequence[Sequence[int]],
                  keys: Sequence[Hashable], state_based: bool) -> bool:
    """Whether every deterministic automaton with this one's language (`state_based`: with
    colours on states) has at least as many states, where states with equal `keys` have
    equal languages. False when that is not shown: beyond `PAIR_LIMIT` pairs to compare,
    or when the keys put states of unequal languages together (then nothing they say is
    taken)."""
    groups: dict[Hashable, list[int]] = {}
    for q, k in enumerate(keys):
        groups.setdefault(k, []).append(q)
    # the bound counts one state per class, two for a class that needs two (state-based)
    if any(len(g) > (2 if state_based else 1) for g in groups.values()):
        return False
    succ, colour, _ = letter_classes(succ, colour)
    cls = [0] * len(succ)
    for g in groups.values():
        for q in g:
            cls[q] = g[0]
    if any(len(g) == 2 and not _needs_two(succ, colour, cls, g[0]) for g in groups.values()):
        return False
    block = _refined(succ, _empty_or_universal(succ, colour))
    members: dict[int, list[int]] = {}
    for g in groups.values():
        if any(block[q] != block[g[0]] for q in g):  # keys that the languages contradict
            return False
        members.setdefault(block[g[0]], []).append(g[0])
    pairs = [(p, q) for same in members.values() for i, p in enumerate(same)
             for q in same[i + 1:]]
    if not pairs:
        return True
    # states with the same successors have the same language (their runs differ only in
    # the first state); the other pairs go to the pair graph
    unsure = [(p, q) for p, q in pairs if succ[p] != succ[q]]
    if len(unsure) > PAIR_LIMIT:
        return False
    differ = _differing(succ, colour, unsure) if unsure else set()
    for p, q in pairs:  # equal languages: one class (languages are an equivalence)
        if (p, q) not in differ:
            for x in groups[keys[q]]:
                cls[x] = cls[p]
    size: dict[int, int] = {}
    for c in cls:
        size[c] = size.get(c, 0) + 1
    if any(k > 2 for k in size.values()):
        return False
    return all(k == 1 or state_based and _needs_two(succ, colour, cls, c)
               for c, k in size.items())


def _empty_or_universal(succ: list[list[int]], colour: list[list[int]]) -> list[int]:
    """Per state: 1 if a run from it accepts, + 2 if one rejects (a language-invariant
    key), from whether each strongly connected component has an accepting and a rejecting
    cycle, and the components it reaches."""
    n = len(succ)
    where = [0] * n
    flags: list[int] = []
    # Tarjan completes a component after every component it reaches
    for k, comp in enumerate(sccs(succ)):
        for q in comp:
            where[q] = k
        own = _cycles(succ, colour, comp, -1)
        reached = {where[d] for q in comp for d in succ[q] if where[d] != k}
        for r in reached:
            own |= flags[r]
        flags.append(own)
    return [flags[where[q]] for q in range(n)]


def _cycles(succ: list[list[int]], colour: list[list[int]], comp: list[int], above: int
            ) -> int:
    """1 if the component has a cycle of edges coloured above `above` whose least colour is
    even, + 2 if one whose least colour is odd (the recursion of Carton & Maceiras: the
    least colour c of its edges, then the components of the edges above c)."""
    inside = set(comp)
    edges = [(q, d, c) for q in comp for d, c in zip(succ[q], colour[q], strict=True)
             if d in inside and c > above]
    if not edges:
        return 0
    least = min(c for _, _, c in edges)
    got = 1 << (least % 2)
    if got == 3:
        return got
    adj: dict[int, list[int]] = {q: [] for q in comp}
    for q, d, c in edges:
        if c > least:
            adj[q].append(d)
    nodes = sorted(comp)
    local = {q: i for i, q in enumerate(nodes)}
    for sub in sccs([[local[d] for d in adj[q]] for q in nodes]):
        members = [nodes[i] for i in sub]
        got |= _cycles(succ, colour, members, least)
        if got == 3:
            break
    return got


def _refined(succ: list[list[int]], block: list[int]) -> list[int]:
    """Moore's refinement of `block` (a partition by language-invariant keys): states end
    in distinct blocks only when some word leads them to states of distinct keys."""
    count = len(set(block))
    while True:
        checkpoint()
        ids: dict[tuple[int, ...], int] = {}
        block = [ids.setdefault((block[q], *[block[d] for d in row]), len(ids))
                 for q, row in enumerate(succ)]
        if len(ids) == count:
            return block
        count = len(ids)


def _differing(succ: list[list[int]], colour: list[list[int]],
               pairs: list[tuple[int, int]]) -> set[tuple[int, int]]:
    """The pairs (p, q) whose languages differ: from (p, q) the pair graph reaches a
    cycle whose least colour is even on one side and odd on the other, that is, for some
    colours e and o of unlike parity, a cycle of edges of colours at least (e, o) through
    an edge of first colour e and one of second colour o."""
    index = {pq: k for k, pq in enumerate(pairs)}
    nodes = list(pairs)
    edges: list[list[tuple[int, int, int]]] = []
    i = 0
    while i < len(nodes):
        checkpoint()
        p, q = nodes[i]
        out = []
        for dp, dq, cp, cq in zip(succ[p], succ[q], colour[p], colour[q], strict=True):
            k = index.get((dp, dq))
            if k is None:
                k = index[dp, dq] = len(nodes)
                nodes.append((dp, dq))
            out.append((k, cp, cq))
        edges.append(out)
        i += 1
    hit: set[int] = set()
    firsts = sorted({cp for out in edges for _, cp, _ in out})
    seconds = sorted({cq for out in edges for _, _, cq in out})
    for e in firsts:
        for o in seconds:
            if e % 2 == o % 2:
                continue
            adj = [[k for k, cp, cq in out if cp >= e and cq >= o] for out in edges]
            for comp in sccs(adj):
                inside = set(comp)
                inner = [(cp, cq) for x in comp for k, cp, cq in edges[x]
                         if k in inside and cp >= e and cq >= o]
                if any(cp == e for cp, _ in inner) and any(cq == o for _, cq in inner):
                    hit |= inside
    back = reachable(reverse([[k for k, _, _ in out] for out in edges]), hit)
    return {nodes[x] for x in back}


def _needs_two(succ: list[list[int]], colour: list[list[int]], cls: list[int], q: int
               ) -> bool:
    """Whether the residual of q (class `cls[q]`) loops on two letters of which one's
    ω-power is in it and the other's not."""
    accepting = set()
    for li, d in enumerate(succ[q]):
        if cls[d] != cls[q]:
            continue
        seen: dict[int, int] = {}
        path = []
        x = q
        while x not in seen:  # the run of letter li forever, until it cycles
            seen[x] = len(path)
            path.append(x)
            x = succ[x][li]
        accepting.add(min(colour[y][li] for y in path[seen[x]:]) % 2 == 0)
    return len(accepting) == 2
