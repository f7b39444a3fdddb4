"""Transition-based acceptance: the automata against the lasso semantics, their state-based
forms, HOA and JSON round trips, and what games get."""

import random

import pytest

from mas_bdd.automata import for_games, from_hoa, from_json, to_hoa, to_json
from mas_bdd.ltl import holds_on_lasso, neg, parse, random_formula
from mas_bdd.translate import translate

ATOMS = ("a", "b", "c")


def random_lasso(rng, atoms):
    def word(n):
        return [frozenset(x for x in atoms if rng.random() < 0.5) for _ in range(n)]

    return word(rng.randint(0, 4)), word(rng.randint(1, 4))


@pytest.mark.parametrize("seed", range(4))
def test_both_forms_against_semantics(seed):
    rng = random.Random(seed)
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
    rng = random.Random(7)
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


def test_state_marks_and_edge_marks_do_not_mix():
    tb = translate("GF a", transition_based=True)
    with pytest.raises(ValueError, match="acceptance is on edges"):
        type(tb)(tb.aps, tb.bdd, 1, 0, tb.edges, tb.acceptance, [frozenset({0})], None,
                 tb.edge_marks)
    with pytest.raises(ValueError, match="use state_based"):
        tb.min_even_colours()
