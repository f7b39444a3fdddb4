"""Strongly connected components and reachability on an automaton's state graph.

Automata here have tens to thousands of states, so plain adjacency lists and an
iterative Tarjan do; importing networkx for them cost 0.4 s of every start-up (networkx
stays for the graph export, :mod:`mas_bdd.automata.export`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

__all__ = ["Successors", "reachable", "reverse", "sccs"]

Successors = Sequence[Sequence[int]]
"""``succ[q]``: the states with an edge from ``q`` (states are ``0 .. len(succ)-1``)."""


def sccs(succ: Successors) -> list[set[int]]:
    """The strongly connected components of ``succ``, each state in exactly one
    (Tarjan's algorithm without recursion, so deep graphs need no recursion limit)."""
    index: list[int | None] = [None] * len(succ)
    low = [0] * len(succ)
    on_stack = [False] * len(succ)
    stack: list[int] = []
    out: list[set[int]] = []
    counter = 0
    for root in range(len(succ)):
        if index[root] is not None:
            continue
        work = [(root, 0)]
        while work:
            v, i = work.pop()
            if i == 0:
                index[v] = low[v] = counter
                counter += 1
                stack.append(v)
                on_stack[v] = True
            else:  # back from the child succ[v][i - 1]
                low[v] = min(low[v], low[succ[v][i - 1]])
            while i < len(succ[v]):
                w = succ[v][i]
                i += 1
                if index[w] is None:
                    work.append((v, i))
                    work.append((w, 0))
                    break
                if on_stack[w]:
                    low[v] = min(low[v], index[w])  # type: ignore[type-var]
            else:
                if low[v] == index[v]:
                    scc = set()
                    while True:
                        w = stack.pop()
                        on_stack[w] = False
                        scc.add(w)
                        if w == v:
                            break
                    out.append(scc)
    return out


def reachable(succ: Successors, sources: Iterable[int]) -> set[int]:
    """The states reachable from ``sources`` in zero or more steps (sources included)."""
    seen = set(sources)
    todo = list(seen)
    while todo:
        for w in succ[todo.pop()]:
            if w not in seen:
                seen.add(w)
                todo.append(w)
    return seen


def reverse(succ: Successors) -> list[list[int]]:
    """The predecessor lists of ``succ``."""
    pred: list[list[int]] = [[] for _ in succ]
    for q, out in enumerate(succ):
        for w in out:
            pred[w].append(q)
    return pred
