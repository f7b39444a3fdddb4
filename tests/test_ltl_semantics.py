"""Lasso semantics against hand-checked cases; NNF, simplification and classes against it."""

import random

import pytest
from lassos import is_nnf, random_lasso
from seeds import fresh

from mas_bdd.ltl import (
    Op,
    Polarity,
    ap_polarities,
    holds_on_lasso,
    is_safety_cosafety_combination,
    is_syntactically_cosafe,
    is_syntactically_safe,
    neg,
    nnf,
    parse,
    random_formula,
    simplify,
)

E = frozenset()
A, B, AB = frozenset("a"), frozenset("b"), frozenset("ab")


@pytest.mark.parametrize(
    ("text", "prefix", "loop", "expected"),
    [
        ("true", [], [E], True),
        ("false", [], [E], False),
        ("a", [A], [E], True),
        ("a", [], [E, A], False),
        ("!a", [], [E], True),
        ("X a", [E], [A], True),
        ("X a", [A], [E], False),
        ("X X a", [], [E, A], False),
        ("X X a", [], [A, E], True),  # positions 0, 1, 2 = A, E, A
        ("F a", [E, E], [B, A], True),
        ("F a", [A], [B], True),
        ("F a", [B], [E], False),
        ("G a", [A], [A], True),
        ("G a", [A, A], [A, E], False),
        ("G F a", [], [E, A], True),
        ("G F a", [A, A], [E], False),
        ("F G a", [], [E, A], False),
        ("F G a", [E, B], [A], True),
        ("a U b", [A, A], [B], True),
        ("a U b", [], [A], False),
        ("a U b", [B], [E], True),
        ("a U b", [A, E], [B], False),
        ("a W b", [], [A], True),
        ("a W b", [A, E], [B], False),
        ("a R b", [], [B], True),
        ("a R b", [B], [E], False),
        ("a R b", [B, AB], [E], True),
        ("a R b", [B, A], [E], False),  # a must hold together with b
        ("a M b", [], [B], False),
        ("a M b", [B, AB], [E], True),
        ("G(a -> X b)", [], [A, B], True),
        ("G(a -> X b)", [], [A], False),
        ("G(a -> X b)", [E, A, B], [E], True),
        ("F(a & X b) & G !c", [], [A, B], True),
        ("F(a & X b) & G !c", [A, B], [frozenset("c")], False),
        ("(a U b) U c", [A, B], [frozenset("c")], True),
        ("(a U b) U c", [A, B, A], [frozenset("c")], False),
        ("(a U b) U c", [A, E], [frozenset("c")], False),
        ("a xor b", [A], [E], True),
        ("a <-> b", [A], [E], False),
        ("a -> F b", [A], [E], False),
    ],
)
def test_hand_checked_lassos(text, prefix, loop, expected):
    assert holds_on_lasso(parse(text), prefix, loop) is expected


def test_letters_may_be_any_collection_and_extra_atoms_are_fine():
    assert holds_on_lasso(parse("F a"), [{"z"}, ["b"]], [("a", "q")])


def test_loop_must_be_nonempty():
    with pytest.raises(ValueError, match="non-empty"):
        holds_on_lasso(parse("a"), [A], [])






def test_nnf_and_simplify_preserve_semantics_on_random_lassos():
    rng = random.Random(fresh(11))
    atoms = ["a", "b", "c"]
    for _ in range(1500):
        f = random_formula(rng, rng.randint(1, 14), atoms)
        g, s = nnf(f), simplify(f)
        assert is_nnf(g), g
        assert is_nnf(simplify(g)), g
        assert s.size() <= f.size()
        for _ in range(4):
            prefix, loop = random_lasso(rng, atoms)
            expected = holds_on_lasso(f, prefix, loop)
            assert holds_on_lasso(g, prefix, loop) == expected, (f, g, prefix, loop)
            assert holds_on_lasso(s, prefix, loop) == expected, (f, s, prefix, loop)


def test_nnf_keeping_xor_is_linear_dual_and_equivalent():
    rng = random.Random(fresh(12))
    atoms = ["a", "b", "c"]
    for _ in range(1000):
        f = random_formula(rng, rng.randint(1, 14), atoms)
        g = nnf(f, keep_xor=True)
        dual = nnf(neg(g), keep_xor=True)
        for h in (g, dual):  # `!` only on atoms, no `->`, linear size
            assert all(s.args[0].op is Op.AP for s in subformulas(h) if s.op is Op.NOT), h
            assert all(s.op is not Op.IMPLIES for s in subformulas(h)), h
            assert h.size() <= 3 * f.size(), (f, h)
        assert nnf(neg(dual), keep_xor=True) == g, f
        for _ in range(3):
            prefix, loop = random_lasso(rng, atoms)
            expected = holds_on_lasso(f, prefix, loop)
            assert holds_on_lasso(g, prefix, loop) == expected, (f, g)
            assert holds_on_lasso(dual, prefix, loop) != expected, (f, dual)


def subformulas(f):
    yield f
    for a in f.args:
        yield from subformulas(a)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a xor b", "a xor b"),
        ("!(a xor b)", "a <-> b"),
        ("!(a <-> F b)", "a xor F b"),
        ("!(!a xor b)", "!a <-> b"),
        ("G(a -> !(b <-> c))", "G(!a | (b xor c))"),
    ],
)
def test_nnf_keeping_xor_examples(text, expected):
    assert nnf(parse(text), keep_xor=True) == parse(expected)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("!X a", "X !a"),
        ("!F a", "G !a"),
        ("!G a", "F !a"),
        ("!(a U b)", "!a R !b"),
        ("!(a R b)", "!a U !b"),
        ("!(a W b)", "!a M !b"),
        ("!(a M b)", "!a W !b"),
        ("!(a & !b)", "!a | b"),
        ("a -> b", "!a | b"),
        ("!(a -> b)", "a & !b"),
        ("a <-> b", "a & b | !a & !b"),
        ("a xor b", "a & !b | !a & b"),
        ("!!a", "a"),
        ("!true", "false"),
    ],
)
def test_nnf_dualities(text, expected):
    assert nnf(parse(text)) == parse(expected)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("F F a", "F a"),
        ("G G a", "G a"),
        ("F G F a", "G F a"),
        ("G F G a", "F G a"),
        ("G(F(G(F(G(F a)))))", "G F a"),
        ("X true", "true"),
        ("X false", "false"),
        ("F true", "true"),
        ("G false", "false"),
        ("a & true", "a"),
        ("a & false", "false"),
        ("a | a", "a"),
        ("a & !a", "false"),
        ("a | !a", "true"),
        ("!!a", "a"),
        ("true U b", "F b"),
        ("false U b", "b"),
        ("a U false", "false"),
        ("false R b", "G b"),
        ("a W false", "G a"),
        ("true W b", "true"),
        ("a M true", "F a"),
        ("F(a U F b)", "F b"),
        ("G(a R G b)", "G b"),
        ("a -> false", "!a"),
        ("a <-> true", "a"),
        ("a xor true", "!a"),
        ("G F G G a & true", "F G a"),
    ],
)
def test_simplify_examples(text, expected):
    assert simplify(parse(text)) == parse(expected)


def test_polarities():
    P, N, Both = Polarity.POSITIVE, Polarity.NEGATIVE, Polarity.BOTH
    assert ap_polarities(parse("F t & G !(o1 | o2)")) == {"t": P, "o1": N, "o2": N}
    assert ap_polarities(parse("G(a -> X !b) & F c")) == {"a": N, "b": N, "c": P}
    assert ap_polarities(parse("!(a U !b)")) == {"a": N, "b": P}
    assert ap_polarities(parse("a <-> b")) == {"a": Both, "b": Both}
    assert ap_polarities(parse("a & F !a")) == {"a": Both}
    assert ap_polarities(parse("true")) == {}


@pytest.mark.parametrize(
    ("text", "safe", "cosafe", "combination"),
    [
        ("a & !b", True, True, True),
        ("G !o", True, False, True),
        ("G(a -> X b)", True, False, True),
        ("a W b", True, False, True),
        ("!(a U b)", True, False, True),
        ("F t", False, True, True),
        ("!o U t", False, True, True),
        ("F(a & F b)", False, True, True),
        ("!G a", False, True, True),
        ("F t & G !(o1 | o2)", False, False, True),
        ("F a | G b", False, False, True),
        ("(F a -> G b) & X c", True, False, True),
        ("(F a -> G b) & X F c", False, False, True),
        ("G F a", False, False, False),
        ("F G a", False, False, False),
        ("G(a -> F b)", False, False, False),
        ("a U G b", False, False, False),
        ("a <-> F b", False, False, True),
    ],
)
def test_syntactic_classes(text, safe, cosafe, combination):
    f = parse(text)
    assert is_syntactically_safe(f) is safe
    assert is_syntactically_cosafe(f) is cosafe
    assert is_safety_cosafety_combination(f) is combination


def test_random_formula_sizes_and_operators():
    rng = random.Random(fresh(5))
    for size in range(1, 15):
        f = random_formula(rng, size, ["p", "q"])
        assert f.size() == size and f.atoms() <= {"p", "q"}
    only = {Op.AND, Op.G}
    for _ in range(50):
        f = random_formula(rng, 9, ["p"], operators=only)
        stack = [f]
        while stack:
            g = stack.pop()
            assert g.op in only | {Op.AP}
            stack.extend(g.args)
    with pytest.raises(ValueError):
        random_formula(rng, 0, ["p"])
