"""Transition-based acceptance: the automata against the lasso semantics, their state-based
forms, HOA and JSON round trips, and what games get."""

import random

import networkx as nx
import pytest
from lassos import random_lasso
from seeds import fresh

from mas_bdd.automata import for_games, from_hoa, from_json, to_hoa, to_json
from mas_bdd.ltl import holds_on_lasso, neg, parse, random_formula
from mas_bdd.translate import translate

ATOMS = ("a", "b", "c")




@pytest.mark.parametrize("seed", range(4))
def test_both_forms_against_semantics(seed):
    rng = random.Random(fresh(seed))
    for _ in range(12):
        f = random_formula(rng, rng.randint(4, 13), ATOMS)
        for g in (f, neg(f)):
            tb = translate(g, transition_based=True)
            sb = translate(g)
            assert tb.transition_based and not sb.transition_based
            assert tb.is_deterministic() and tb.is_complete()
            assert tb.num_states <= sb.num_states, str(g)
            split = tb.state_based()
            for _ in range(25):
                prefix, loop = random_lasso(rng, ATOMS)
                expected = holds_on_lasso(g, prefix, loop)
                assert tb.accepts_lasso(prefix, loop) == expected, (str(g), prefix, loop)
                assert sb.accepts_lasso(prefix, loop) == expected, (str(g), prefix, loop)
                assert split.accepts_lasso(prefix, loop) == expected, (str(g), prefix, loop)


@pytest.mark.parametrize(("text", "edges", "states"), [
    ("GF a", 1, 2), ("FG a", 1, 2), ("GF a & GF b", 2, 3), ("FG a | FG b", 2, 3),
    ("GF a & GF b & GF c", 3, 4), ("G(a -> F b)", 2, 2),
    ("G((a -> F b) & (c -> F b))", 2, 2), ("GF a -> GF b", 1, 3), ("G a & GF b", 2, 3),
    ("G((p0 -> F p1) & (p2 -> F p3))", 5, 6),
])
def test_transition_based_sizes(text, edges, states):
    assert translate(text, transition_based=True).num_states == edges
    assert translate(text).num_states == states


def test_round_trips_and_games_keep_the_language():
    rng = random.Random(fresh(7))
    for text in ["GF a & FG b", "G(a -> F b) & GF c", "(a U b) R GF c", "GF a | X b"]:
        tb = translate(text, transition_based=True)
        hoa = to_hoa(tb)
        assert "trans-acc" in hoa and "state-acc" not in hoa
        back = from_hoa(hoa)  # our reader makes marks state-based
        json_back = from_json(to_json(tb))
        assert json_back.edge_marks == tb.edge_marks
        game = for_games(tb)
        assert not game.transition_based
        game.min_even_colours()  # what the product needs
        f = parse(text)
        for _ in range(60):
            prefix, loop = random_lasso(rng, sorted(f.atoms()))
            expected = holds_on_lasso(f, prefix, loop)
            for aut in (back, json_back, game):
                assert aut.accepts_lasso(prefix, loop) == expected, (text, prefix, loop)


def differ(a1, a2):
    """Whether two deterministic complete automata over the same atoms accept different
    languages, decided exactly: some reachable cycle of their product has an even least
    colour in one and an odd one in the other. Such a cycle exists iff for some e and o
    of opposite parities, the product's edges whose colours are at least e (first
    automaton) and at least o (second) have an SCC holding an edge of colour e and one of
    colour o. Colours are min-even state colours of the state-based forms."""
    s1, s2 = a1.state_based(), a2.state_based()
    c1, c2 = s1.min_even_colours(), s2.min_even_colours()
    aps = s1.aps
    letters = [frozenset(p for k, p in enumerate(aps) if i >> k & 1) for i in range(2 ** len(aps))]
    start = (s1.initial, s2.initial)
    edges, seen, todo = [], {start}, [start]
    while todo:
        p, q = todo.pop()
        for letter in letters:
            d = (s1.step(p, letter), s2.step(q, letter))
            edges.append(((p, q), d, c1[p], c2[q]))
            if d not in seen:
                seen.add(d)
                todo.append(d)
    for e in set(c1):
        for o in set(c2):
            if e % 2 == o % 2:
                continue
            g = nx.DiGraph()
            g.add_edges_from((u, v, {"c": (x, y)}) for u, v, x, y in edges if x >= e and y >= o)
            for comp in nx.strongly_connected_components(g):
                inside = [d["c"] for u, v, d in g.edges(comp, data=True) if v in comp]
                if any(x == e for x, _ in inside) and any(y == o for _, y in inside):
                    return True
    return False


def test_the_exact_comparison_tells_languages_apart():
    assert differ(translate("GF a"), translate("FG a"))
    assert differ(translate("G(a -> F b)"), translate("G(a -> X F b)"))
    assert not differ(translate("GF a"), translate("GF a", transition_based=True))
    assert not differ(translate("GF a & GF b"), translate("G F(a & X F b)"))


@pytest.mark.parametrize("seed", range(3))
def test_transition_based_reductions_keep_the_language_exactly(seed):
    # the state-based automaton is the previous construction; the transition-based one
    # went through the new reductions (edge colours, alignment, products on edges)
    rng = random.Random(fresh(100 + seed))
    for _ in range(15):
        f = random_formula(rng, rng.randint(4, 13), ATOMS)
        for g in (f, neg(f)):
            assert not differ(translate(g), translate(g, transition_based=True)), str(g)


def test_marks_on_edges_never_cost_states():
    """Where the parity construction's edge colours leave more states than its state
    colours (3 against 2 here, found with --random-seed), the state-based automaton is
    given with each state's marks on its edges: the same states, the same language."""
    g = parse("G(X G(b & c) U !b)")
    sb, tb = translate(g), translate(g, transition_based=True)
    assert tb.transition_based and tb.num_states <= sb.num_states
    assert not differ(sb, tb)
    edged = sb.edge_based()
    assert edged.transition_based and edged.num_states == sb.num_states
    assert not differ(sb, edged) and edged.edge_based() is edged


def test_state_marks_and_edge_marks_do_not_mix():
    tb = translate("GF a", transition_based=True)
    with pytest.raises(ValueError, match="acceptance is on edges"):
        type(tb)(tb.aps, tb.bdd, 1, 0, tb.edges, tb.acceptance, [frozenset({0})], None,
                 tb.edge_marks)
    with pytest.raises(ValueError, match="use state_based"):
        tb.min_even_colours()
