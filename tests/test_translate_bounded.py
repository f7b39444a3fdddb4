"""Bounded operators and the direct GF/FG constructions against independent oracles.

Bounded operators are checked against their definition on positions (`F[n..m] f`: f at
some position i in n..m of the word), evaluated by shifting the lasso, not through the
X-expansion the parser makes. The GF/FG families are checked against `holds_on_lasso` and
against the general parity construction they bypass (same verdict on every lasso).
"""

import random

import pytest
from lassos import random_lasso
from seeds import fresh

from mas_bdd.ltl import OPERATORS, Op, holds_on_lasso, parse, random_formula
from mas_bdd.translate import translate
from mas_bdd.translate.dpa import translate_dpa
from mas_bdd.translate.recurrence import recurrence_automaton

ATOMS = ("a", "b", "c")




def shift(prefix, loop, i):
    """The lasso of the suffix from position i."""
    if i < len(prefix):
        return prefix[i:], loop
    j = (i - len(prefix)) % len(loop)
    return [], loop[j:] + loop[:j]


def holds(node, prefix, loop):
    """The oracle: node is ("ltl", formula), ("X", n, node), ("F" | "G", n, m or None,
    node), ("and" | "or", node, node), ("not", node) or ("always", node)."""
    kind = node[0]
    if kind == "ltl":
        return holds_on_lasso(node[1], prefix, loop)
    if kind == "not":
        return not holds(node[1], prefix, loop)
    if kind in ("and", "or"):
        values = (holds(node[1], prefix, loop), holds(node[2], prefix, loop))
        return all(values) if kind == "and" else any(values)
    horizon = len(prefix) + len(loop)  # every suffix occurs among the first ones
    if kind == "always":
        return all(holds(node[1], *shift(prefix, loop, i)) for i in range(horizon))
    if kind == "X":
        return holds(node[2], *shift(prefix, loop, node[1]))
    low, high, sub = node[1], node[2], node[3]
    top = low + horizon if high is None else high
    values = [holds(sub, *shift(prefix, loop, i)) for i in range(low, top + 1)]
    return any(values) if kind == "F" else all(values)


def text(node):
    kind = node[0]
    if kind == "ltl":
        return f"({node[1]})"
    if kind == "not":
        return f"!({text(node[1])})"
    if kind in ("and", "or"):
        return f"({text(node[1])} {'&' if kind == 'and' else '|'} {text(node[2])})"
    if kind == "always":
        return f"G({text(node[1])})"
    if kind == "X":
        return f"X[{node[1]}] {text(node[2])}"
    bound = f"{node[1]}..{'' if node[2] is None else node[2]}"
    return f"{kind}[{bound}] {text(node[3])}"


def random_node(rng, depth):
    if depth == 0 or rng.random() < 0.2:
        return ("ltl", random_formula(rng, rng.randint(1, 4), ATOMS))
    choice = rng.choice(["X", "F", "G", "F", "G", "and", "or", "not", "always"])
    if choice == "X":
        return ("X", rng.randint(0, 3), random_node(rng, depth - 1))
    if choice in ("F", "G"):
        low = rng.randint(0, 2)
        high = None if rng.random() < 0.25 else low + rng.randint(0, 2)
        return (choice, low, high, random_node(rng, depth - 1))
    if choice in ("and", "or"):
        return (choice, random_node(rng, depth - 1), random_node(rng, depth - 1))
    return (choice, random_node(rng, depth - 1))


@pytest.mark.parametrize("seed", range(4))
def test_bounded_operators_against_their_definition(seed):
    rng = random.Random(fresh(seed))
    for _ in range(30):
        node = random_node(rng, 2)
        aut = translate(text(node))
        assert aut.is_deterministic() and aut.is_complete()
        for _ in range(15):
            prefix, loop = random_lasso(rng, ATOMS)
            assert aut.accepts_lasso(prefix, loop) == holds(node, prefix, loop), text(node)


def test_the_oracle_tells_the_bounds_apart():
    # F[1..2] a and F[1..3] a differ on a word where a holds only at position 3
    word = ([frozenset(), frozenset(), frozenset(), frozenset("a")], [frozenset()])
    a = ("ltl", parse("a"))
    assert not holds(("F", 1, 2, a), *word) and holds(("F", 1, 3, a), *word)
    assert not holds(("G", 0, None, ("not", a)), *word) and holds(("G", 4, None, ("not", a)),
                                                                   *word)
    assert translate("F[1..3] a").accepts_lasso(*word)
    assert not translate("F[1..2] a").accepts_lasso(*word)


def test_bounded_sizes():
    assert translate("X[3] a").num_states == 6  # 4 steps to a, then true and false sinks
    assert translate("F[2..4] a").num_states == 7
    walls = " | ".join(f"o{i}" for i in range(99))
    maze = translate(f"G !({walls}) & F t")
    assert maze.num_states == 3 and len(maze.aps) == 100


def family(n, outer, junction, rng=None):
    """n terms `outer b_i` (GF or FG); b_i an atom, or a random propositional formula."""
    props = {Op.AND, Op.OR, Op.NOT, Op.IMPLIES, Op.EQUIV, Op.XOR}
    terms = []
    for i in range(n):
        b = f"p{i}" if rng is None else f"({random_formula(rng, rng.randint(2, 5), ATOMS, props)})"
        terms.append(f"{outer} {b}")
    return f" {junction} ".join(terms)


@pytest.mark.parametrize("outer", ["GF", "FG"])
@pytest.mark.parametrize("junction", ["&", "|"])
def test_recurrence_families_against_semantics_and_the_parity_construction(outer, junction):
    rng = random.Random(fresh(f"{outer}{junction}"))
    cases = [family(n, outer, junction) for n in range(1, 5)]
    cases += [family(rng.randint(1, 3), outer, junction, rng) for _ in range(12)]
    for t in cases:
        f = parse(t)
        aut = translate(f)
        general = translate_dpa(f)
        assert aut.is_deterministic() and aut.is_complete()
        assert aut.num_states <= general.num_states, t
        atoms = sorted(f.atoms())
        for _ in range(40):
            prefix, loop = random_lasso(rng, atoms, p=0.7)
            expected = holds_on_lasso(f, prefix, loop)
            assert aut.accepts_lasso(prefix, loop) == expected, (t, prefix, loop)
            assert general.accepts_lasso(prefix, loop) == expected, (t, prefix, loop)


def test_recurrence_families_are_linear():
    for n in (1, 16):
        assert translate(family(n, "GF", "&")).num_states == n + 1
        assert translate(family(n, "GF", "|")).num_states == 2
        assert translate(family(n, "FG", "&")).num_states == 2
        assert translate(family(n, "FG", "|")).num_states == n + 1


def test_only_the_families_take_the_direct_construction():
    for t in ["GF a & FG b", "GF a & G b", "GF(a U b)", "G F X a", "F G a & GF b"]:
        assert recurrence_automaton(parse(t), ("a", "b")) is None, t
    assert set(OPERATORS) >= {Op.G, Op.F}


def test_a_formula_deeper_than_the_translator_takes_is_refused():
    from mas_bdd.translate import TranslationError
    from mas_bdd.translate.native import MAX_HEIGHT

    deep = parse("X[1000] " * (MAX_HEIGHT // 1000 + 1) + "a")
    with pytest.raises(TranslationError, match=f"at most {MAX_HEIGHT}"):
        translate(deep)



def test_deep_expansions_get_the_recursion_they_need():
    import inspect
    import sys

    old = sys.getrecursionlimit()
    sys.setrecursionlimit(len(inspect.stack()) + 200)  # what F[0..60] a exceeds without
    try:
        assert translate("F[0..60] a").num_states == 63
    finally:
        sys.setrecursionlimit(old)
