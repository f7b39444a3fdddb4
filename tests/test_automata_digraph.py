"""The automaton graph helpers against networkx on random graphs."""

import random

import networkx as nx
import pytest

from mas_bdd.automata.digraph import reachable, reverse, sccs


@pytest.mark.parametrize("seed", range(20))
def test_components_and_reachability_equal_networkx(seed):
    rng = random.Random(seed)
    for _ in range(50):
        n = rng.randint(1, 25)
        p = rng.random() * 0.3
        succ = [[w for w in range(n) if rng.random() < p] for _ in range(n)]
        g = nx.DiGraph()
        g.add_nodes_from(range(n))
        g.add_edges_from((q, w) for q in range(n) for w in succ[q])
        assert sorted(map(sorted, sccs(succ))) == sorted(
            map(sorted, nx.strongly_connected_components(g)))
        s = rng.randrange(n)
        assert reachable(succ, [s]) == {s} | nx.descendants(g, s)
        assert reachable(reverse(succ), [s]) == {s} | nx.ancestors(g, s)


def test_a_long_cycle_needs_no_recursion():
    n = 100_000
    succ = [[(q + 1) % n] for q in range(n)]
    assert [len(c) for c in sccs(succ)] == [n]
    chain = [[q + 1] for q in range(n - 1)] + [[]]
    assert len(sccs(chain)) == n


def test_components_of_an_induced_subgraph():
    rng = random.Random(3)
    for _ in range(200):
        n = rng.randint(1, 20)
        succ = [[w for w in range(n) if rng.random() < 0.2] for _ in range(n)]
        nodes = [q for q in range(n) if rng.random() < 0.6]
        g = nx.DiGraph()
        g.add_nodes_from(nodes)
        g.add_edges_from((q, w) for q in nodes for w in succ[q] if w in nodes)
        assert sorted(map(sorted, sccs(succ, nodes))) == sorted(
            map(sorted, nx.strongly_connected_components(g)))
