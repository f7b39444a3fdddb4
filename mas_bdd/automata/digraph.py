"""Strongly connected components and reachability on an automaton's state graph.

Automata here have tens to thousands of states, so plain adjacency lists and an
iterative Tarjan do; importing networkx for them cost 0.4 s of every start-up (networkx
stays for the graph export, :mod:`mas_bdd.automata.export`).
"""

from __future__ import annotations

from collections.abc import Container, Iterable, Sequence, Set

__all__ = ["Successors", "cyclic", "never_returns", "reachable", "reverse", "sccs"]

Successors = Sequence[Sequence[int]]
"""``succ[q]``: the states with an edge from ``q`` (states are ``0 .. len(succ)-1``)."""


def sccs(succ: Sequence[Iterable[int]], nodes: Iterable[int] | None = None) -> list[list[int]]:
    """Strongly connected components of the subgraph induced by `nodes` (iterative Tarjan),
    in the order Tarjan's algorithm completes them, roots tried in increasing order.

    All states when `nodes` is None. Plain lists indexed by state (states are
    0 .. len(succ)-1), not dicts and sets; no recursion, so deep graphs need no limit.
    """
    n = len(succ)
    if nodes is None:
        nodes = range(n)
    inside = [False] * n
    roots = sorted(set(nodes))
    for q in roots:
        inside[q] = True
    everything = len(roots) == n
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    stack: list[int] = []
    out: list[list[int]] = []
    counter = 0
    for root in roots:
        if index[root] >= 0:
            continue
        work = [(root, iter(succ[root] if everything
                            else [d for d in succ[root] if inside[d]]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        while work:
            q, it = work[-1]
            for d in it:
                if index[d] < 0:
                    index[d] = low[d] = counter
                    counter += 1
                    stack.append(d)
                    on_stack[d] = True
                    work.append((d, iter(succ[d] if everything
                                         else [x for x in succ[d] if inside[x]])))
                    break
                if on_stack[d] and index[d] < low[q]:
                    low[q] = index[d]
            else:
                work.pop()
                if work:
                    parent = work[-1][0]
                    if low[q] < low[parent]:
                        low[parent] = low[q]
                if low[q] == index[q]:
                    comp = []
                    while True:
                        x = stack.pop()
                        on_stack[x] = False
                        comp.append(x)
                        if x == q:
                            break
                    out.append(comp)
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


def cyclic(succ: Sequence[Container[int]], comp: Sequence[int]) -> bool:
    """Whether the component ``comp`` of ``succ`` holds a cycle (several states, or one
    with an edge to itself)."""
    return len(comp) > 1 or comp[0] in succ[comp[0]]


def never_returns(succ: Successors, good: Set[int]) -> bool:
    """No run leaves the states ``good`` and later comes back to them."""
    left = {d for q in good for d in succ[q] if d not in good}
    return not reachable(succ, left) & good
