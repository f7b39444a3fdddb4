"""Explicit deterministic min-parity automata with colours on transitions.

Helper of `dpa`. Here `succ[q][i]` is the successor of state q on the i-th letter and
`colour[q][i]` the colour of that transition; a run accepts iff the least colour it takes
infinitely often is even. The construction of `dpa` colours steps, so this is its natural
form, and it needs fewer states than colouring the states entered (`split` gives that
form, for callers that need state-based acceptance).

* `reduce_edge_colours`: the fewest colours keeping the parity of the least colour of
  every cycle (Carton & Maceiras's recursion on SCCs, removing the least-coloured edges of
  an SCC at each level instead of its least-coloured states), shifted as in
  `dpa_reduce.reduce_colours`. Edges on no cycle get the least colour in use. Then states
  with the same successors are given the same colours where raising some allows it: an
  edge u -> v of colour c may take a higher colour when every path from v back to u has
  an edge of colour c or less, for then no cycle changes its least colour (the initial
  state of `GF a` colours `!a` like `a`; raised, it merges with the other state).
* `bisimulation_quotient` and `merge_transients` of `dpa_reduce` apply unchanged when each
  state's "colour" is its row of edge colours as a tuple.
"""

from __future__ import annotations

from collections.abc import Sequence

from .._compiled import checkpoint
from ..automata.digraph import sccs

__all__ = ["cycle_edge_colours", "letter_classes", "reduce_edge_colours", "split"]

Group = tuple[int, int, int, tuple[int, ...]]  # (source, destination, colour, letters)


def letter_classes(succ: Sequence[Sequence[int]], colour: Sequence[Sequence[int]]
                   ) -> tuple[list[list[int]], list[list[int]], list[int]]:
    """The automaton over classes of letters with the same successor and colour from every
    state, and each letter's class (classes numbered by first letter): languages, runs and
    every construction here correspond letter for class, at the cost of the classes."""
    index: dict[tuple[tuple[int, int], ...], int] = {}
    of_letter = [index.setdefault(column, len(index)) for column in
                 zip(*(zip(row, c, strict=True) for row, c in zip(succ, colour, strict=True)),
                     strict=True)]
    columns = list(index)
    return ([[col[q][0] for col in columns] for q in range(len(succ))],
            [[col[q][1] for col in columns] for q in range(len(succ))], of_letter)


def _groups(succ: Sequence[Sequence[int]], colour: Sequence[Sequence[int]]) -> list[Group]:
    """The edges grouped by (source, destination, colour)."""
    out = []
    for q, row in enumerate(succ):
        by: dict[tuple[int, int], list[int]] = {}
        for li, d in enumerate(row):
            by.setdefault((d, colour[q][li]), []).append(li)
        out += [(q, d, c, tuple(lis)) for (d, c), lis in by.items()]
    return out


def _internal(groups: list[Group], n: int) -> list[list[Group]]:
    """The groups inside each SCC with a cycle, of the graph these groups make."""
    adj: list[set[int]] = [set() for _ in range(n)]
    for q, d, _, _ in groups:
        adj[q].add(d)
    nodes = sorted({q for q, _, _, _ in groups})
    where = {}
    for k, comp in enumerate(sccs(adj, nodes)):
        for q in comp:
            where[q] = k
    inside: dict[int, list[Group]] = {}
    for g in groups:
        q, d = g[0], g[1]
        if d in where and where[q] == where[d]:
            inside.setdefault(where[q], []).append(g)
    return list(inside.values())


def reduce_edge_colours(succ: Sequence[Sequence[int]], colour: Sequence[Sequence[int]]
                        ) -> list[list[int]]:
    """Fewest colours with the same parity of the least colour on every cycle."""
    n = len(succ)
    new: dict[Group, int] = {}
    tops: list[tuple[list[Group], int]] = []
    work = [(_groups(succ, colour), 0, True)]
    while work:
        checkpoint()
        groups, base, top = work.pop()
        for comp in _internal(groups, n):
            least = min(g[2] for g in comp)
            value = base if base % 2 == least % 2 else base + 1
            for g in comp:
                new[g] = value
            if top:
                tops.append((comp, value))
            rest = [g for g in comp if g[2] != least]
            if rest:
                work.append((rest, value, False))
    width = {start: max((max(new[g] for g in comp) - v + 1 for comp, v in tops if v == start),
                        default=0) for start in (0, 1)}
    if max(width[0] + 1, width[1]) < max(width[0], width[1] + 1):
        for comp, v in tops:
            if v == 0:
                for g in comp:
                    new[g] += 2
    fill = min(new.values(), default=0)
    out = [[fill] * len(row) for row in succ]
    for g in _groups(succ, colour):
        if g in new:
            for li in g[3]:
                out[g[0]][li] = new[g]
    return _align(succ, out)


def _align(succ: Sequence[Sequence[int]], colour: list[list[int]]) -> list[list[int]]:
    """States with the same successor row get the same colour row where raising colours
    (`_can_raise`, one edge at a time) allows it, greedily in state order."""
    classes: dict[tuple[int, ...], list[list[int]]] = {}
    for q, row in enumerate(succ):
        options = classes.setdefault(tuple(row), [])
        for members in options:
            if _match(succ, colour, members, q):
                members.append(q)
                break
        else:
            options.append([q])
    return colour


def _match(succ: Sequence[Sequence[int]], colour: list[list[int]], members: list[int],
           q: int) -> bool:
    """Raise colours so that q's row equals the row the `members` share; undone (False)
    when some raise is not allowed."""
    done: list[tuple[int, int, int]] = []
    for li, (a, b) in enumerate(zip(colour[members[0]], colour[q], strict=True)):
        if a == b:
            continue
        for p in (members if b > a else [q]):
            if not _can_raise(succ, colour, p, li):
                for r, lj, old in reversed(done):
                    colour[r][lj] = old
                return False
            done.append((p, li, colour[p][li]))
            colour[p][li] = max(a, b)
    return True


def _can_raise(succ: Sequence[Sequence[int]], colour: list[list[int]], p: int, li: int
               ) -> bool:
    """Whether the edge of p on letter li lies on no cycle whose other edges all have
    higher colours (then raising it changes no cycle's least colour)."""
    c = colour[p][li]
    start = succ[p][li]
    seen, stack = {start}, [start]
    while stack:
        u = stack.pop()
        if u == p:
            return False
        for d, cd in zip(succ[u], colour[u], strict=True):
            if cd > c and d not in seen:
                seen.add(d)
                stack.append(d)
    return True


def cycle_edge_colours(succ: Sequence[Sequence[int]], colour: Sequence[Sequence[int]]
                       ) -> set[int]:
    """Colours of the edges that lie on a cycle (after `reduce_edge_colours`, every cycle's
    least colour among them: all even iff the language is universal, all odd iff empty)."""
    return {g[2] for comp in _internal(_groups(succ, colour), len(succ)) for g in comp}


def split(succ: Sequence[Sequence[int]], colour: Sequence[Sequence[int]], initial: int
          ) -> tuple[list[list[int]], list[int], list[int]]:
    """State-based colours: state (q, c) is q entered by an edge of colour c, the initial
    one (initial, none) and coloured like no edge (it is on no cycle). Returns (succ,
    colour, origin) with state 0 initial and origin[s] the state s splits."""
    start = (initial, -1)
    index = {start: 0}
    nodes = [start]
    out: list[list[int]] = []
    i = 0
    while i < len(nodes):
        q, _ = nodes[i]
        row = []
        for d, c in zip(succ[q], colour[q], strict=True):
            key = (d, c)
            if key not in index:
                index[key] = len(nodes)
                nodes.append(key)
            row.append(index[key])
        out.append(row)
        i += 1
    top = max((c for row in colour for c in row), default=0)
    return out, [top + 1 if c < 0 else c for _, c in nodes], [q for q, _ in nodes]
