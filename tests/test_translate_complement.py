"""The translators checked without the lasso semantics: φ's automaton and ¬φ's must
have complementary languages.

For deterministic complete automata A (for φ) and B (for ¬φ) the product over every
letter is a graph whose cycles are the runs of both on one word; a reachable cycle on
which both accept (least min-even colour even in both) is a word in L(φ) ∩ L(¬φ), one on
which both reject a word in neither.  Both are searched explicitly (networkx, the
Streett emptiness check of ``oracles``), for every pair of translators: the parity
construction (``dpa``), the native dispatch (progression, recurrence) and its
transition-based form, so two constructions also check each other.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable

import networkx as nx
import pytest
from oracles import good_cycle_states
from seeds import fresh

from mas_bdd.automata import Automaton
from mas_bdd.ltl import Formula, neg, parse, random_formula
from mas_bdd.translate.dpa import translate_dpa
from mas_bdd.translate.native import translate_native

TRANSLATORS: dict[str, Callable[[Formula], Automaton]] = {
    "dpa": translate_dpa,
    "native": translate_native,
    "transition": lambda f: translate_native(f, transition_based=True).state_based(),
}
PAIRS = list(itertools.product(TRANSLATORS, repeat=2))
EXAMPLES = ["a U b", "a W b", "a R b", "a M b", "G F a", "F G a", "G(a -> F b)",
            "G F a -> G F b", "F(a & X !a) | G b", "(a U b) R G F a", "X X a xor G b",
            "F G a & G F b", "true", "false"]


def product(a: Automaton, b: Automaton) -> nx.DiGraph:
    """Pairs of states reachable from the initial pair, an edge per letter."""
    atoms = sorted(set(a.aps) | set(b.aps))
    letters = [frozenset(x for x, on in zip(atoms, bits, strict=True) if on)
               for bits in itertools.product((False, True), repeat=len(atoms))]
    start = (a.initial, b.initial)
    g = nx.DiGraph()
    g.add_node(start)
    todo = [start]
    while todo:
        p, q = node = todo.pop()
        for letter in letters:
            nxt = (a.step(p, letter), b.step(q, letter))
            if nxt not in g:
                todo.append(nxt)
            g.add_edge(node, nxt)
    return g


def complementary(a: Automaton, b: Automaton) -> tuple[set, set]:
    """Product states on a cycle that both accept, and on one that both reject."""
    g = product(a, b)
    ca, cb = a.min_even_colours(), b.min_even_colours()
    first = {v: ca[v[0]] for v in g}
    second = {v: cb[v[1]] for v in g}
    both = good_cycle_states(g, [first, second])
    # least colour odd in both: shift each colouring by one
    neither = good_cycle_states(g, [{v: c + 1 for v, c in first.items()},
                                    {v: c + 1 for v, c in second.items()}])
    return both, neither


def check(f: Formula) -> None:
    automata = {name: (t(f), t(neg(f))) for name, t in TRANSLATORS.items()}
    for x, y in PAIRS:
        both, neither = complementary(automata[x][0], automata[y][1])
        assert not both, (str(f), x, y, "a word in L(φ) and L(¬φ)", sorted(both)[:3])
        assert not neither, (str(f), x, y, "a word in neither", sorted(neither)[:3])


@pytest.mark.parametrize("text", EXAMPLES)
def test_examples_are_complementary(text):
    check(parse(text))


@pytest.mark.parametrize("seed", range(4))
def test_random_small_formulas_are_complementary(seed):
    """Formulas over one or two atoms, where the product stays small."""
    rng = random.Random(fresh(3000 + seed))
    for _ in range(12):
        atoms = ["a", "b"][: rng.randint(1, 2)]
        check(random_formula(rng, rng.randint(2, 9), atoms))


def test_the_check_can_fail():
    """An automaton against itself is caught both ways, and so is a wrong one: taken for
    ¬(a W b), the automaton of ``a U b`` shares its words with a W b, and a word starting
    with !a & !b is in neither."""
    f = parse("a W b")
    a, b = translate_dpa(f), translate_dpa(neg(f))
    assert all(complementary(a, a)) and all(complementary(b, b))
    assert all(complementary(a, translate_dpa(parse("a U b"))))
