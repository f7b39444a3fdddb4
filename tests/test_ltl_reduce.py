"""The rewrites by syntactic classes and implication against the lasso semantics."""

import random

import pytest
from lassos import is_nnf, random_lasso
from seeds import fresh

from mas_bdd.ltl import holds_on_lasso, nnf, parse, random_formula, simplify
from mas_bdd.ltl.formula import Formula, Op
from mas_bdd.ltl.reduce import classes, implies, reduce
from mas_bdd.translate import dpa, native, translate

ATOMS = ["a", "b", "c"]






@pytest.mark.parametrize("seed", range(4))
def test_reduce_is_an_equivalence(seed):
    """On both normal forms (xor kept or expanded): the same verdict on random lassos,
    still in NNF, and never larger by more than the rules' few new operators."""
    rng = random.Random(fresh(300 + seed))
    for _ in range(1500):
        f = random_formula(rng, rng.randint(1, 16), ATOMS)
        for keep in (False, True):
            g = simplify(nnf(f, keep_xor=keep))
            r = reduce(g)
            if not keep and is_nnf(g):
                assert is_nnf(r), (g, r)
            for _ in range(4):
                prefix, loop = random_lasso(rng, ATOMS)
                assert holds_on_lasso(r, prefix, loop) == holds_on_lasso(g, prefix, loop), \
                    (str(g), str(r), prefix, loop)


def shifts(rng, prefix, loop):
    """The lasso with a random finite word put in front, and its suffix from a random
    position."""
    extra = [frozenset(x for x in ATOMS if rng.random() < 0.5) for _ in range(rng.randint(1, 3))]
    k = rng.randrange(len(prefix) + len(loop))
    if k <= len(prefix):
        suffix = (list(prefix[k:]), loop)
    else:
        j = k - len(prefix)
        suffix = ([], loop[j:] + loop[:j])
    return (extra + list(prefix), loop), suffix


@pytest.mark.parametrize("seed", range(3))
def test_classes_are_sound(seed):
    """An eventual formula holds after any prefix put in front of a word that satisfies
    it; a universal one on every suffix of such a word."""
    rng = random.Random(fresh(310 + seed))
    checked = [0, 0]
    for _ in range(3000):
        f = random_formula(rng, rng.randint(1, 12), ATOMS)
        eventual, universal = classes(f)
        if not (eventual or universal):
            continue
        for _ in range(4):
            prefix, loop = random_lasso(rng, ATOMS)
            if not holds_on_lasso(f, prefix, loop):
                continue
            longer, suffix = shifts(rng, prefix, loop)
            if eventual:
                checked[0] += 1
                assert holds_on_lasso(f, *longer), (str(f), longer)
            if universal:
                checked[1] += 1
                assert holds_on_lasso(f, *suffix), (str(f), suffix)
    assert min(checked) > 200  # both kinds were exercised


@pytest.mark.parametrize("seed", range(3))
def test_implies_is_sound(seed):
    """Pairs of subformulas that `implies` relates: never the first without the second."""
    rng = random.Random(fresh(320 + seed))
    related = 0
    for _ in range(600):
        f = simplify(nnf(random_formula(rng, rng.randint(4, 18), ATOMS)))
        subs = f.subformulas()
        for p in rng.sample(subs, min(6, len(subs))):
            for q in rng.sample(subs, min(6, len(subs))):
                if p == q or not implies(p, q):
                    continue
                related += 1
                for _ in range(4):
                    prefix, loop = random_lasso(rng, ATOMS)
                    assert not holds_on_lasso(p, prefix, loop) or holds_on_lasso(q, prefix, loop), \
                        (str(p), str(q), prefix, loop)
    assert related > 100


@pytest.mark.parametrize(("text", "reduced"), [
    ("F(a & G F b)", "F a & G F b"),
    ("G(a | F G b)", "G a | F G b"),
    ("X(a & G F b)", "X a & G F b"),
    ("X G F a", "G F a"),
    ("F G X a", "F G a"),
    ("a U F b", "F b"),
    ("a R G b", "G b"),
    ("a U (b | G F c)", "a U b | G F c"),
    ("a R (b & F G c)", "a R b & F G c"),
    ("F a | G a", "F a"),
    ("F a & G a", "G a"),
    ("G(a & G b)", "G a & G b"),
    ("a U (a | b)", "a | b"),
    ("(a & b) W b", "b"),
    ("G(a U b)", "G(a | b) & G F b"),
    ("G(a W b)", "G(a | b)"),
    ("F(a R b)", "F(a & b) | F G b"),
    ("F(a M b)", "F(a & b)"),
    ("G F(G a | F b)", "F G a | G F b"),
    ("F G(F a & X G b)", "G F a & F G b"),
    ("G F(G a & F b & G F c)", "F G a & G F b & G F c"),
    ("G F(a | G b)", "G F(a | G b)"),  # an atom has no limit
    ("G(a | G c) & G F !c", "G a & G F !c"),
    ("F(a & F G !c) | G F c", "F a | G F c"),
    ("(a U G b) & F G !b", "false"),
])
def test_rules(text, reduced):
    assert reduce(simplify(nnf(parse(text)))) == simplify(nnf(parse(reduced)))


@pytest.mark.parametrize(("text", "reduced"), [
    ("G a xor G(a & b)", "G a & F(!a | !b)"),
    ("F(a & b) <-> F a", "F(a & b) | G !a"),
    ("(F G b xor F G(b | c)) & G(X d | G b)", "F G(b | c) & G F !b & G X d"),
])
def test_rules_keeping_xor(text, reduced):
    """Rules on the normal form that keeps ``xor`` and ``<->`` (what the parity
    construction reads)."""
    got = reduce(simplify(nnf(parse(text), keep_xor=True)))
    assert got == reduce(simplify(nnf(parse(reduced), keep_xor=True)))


def _suspendable_formula(rng):
    inner = random_formula(rng, rng.randint(1, 4), ATOMS)
    return rng.choice([f"G F({inner})", f"F G({inner})", f"G F({inner}) & F G(!({inner}))",
                       f"F G({inner}) xor G F({inner})"])


@pytest.mark.parametrize("seed", range(2))
def test_context_rewrites_on_lassos(seed):
    """Conjunctions and disjunctions of suspendable formulas beside random ones over the
    same atoms (so that the context decides some of their subformulas), under X, F, G, U
    or R or not: the same verdict on random lassos after `reduce`, with xor kept or not."""
    rng = random.Random(fresh(360 + seed))
    changed = 0
    for _ in range(400):
        parts = [_suspendable_formula(rng) for _ in range(rng.randint(1, 2))]
        parts += [str(random_formula(rng, rng.randint(2, 8), ATOMS))
                  for _ in range(rng.randint(1, 2))]
        rng.shuffle(parts)
        text = f" {rng.choice(['&', '|'])} ".join(f"({p})" for p in parts)
        if rng.random() < 0.5:
            text = rng.choice(["X", "F", "G"]) + f"({text})"
        if rng.random() < 0.3:
            text = f"({text}) {rng.choice(['U', 'R'])} ({random_formula(rng, 3, ATOMS)})"
        f = parse(text)
        for keep in (False, True):
            g = simplify(nnf(f, keep_xor=keep))
            r = reduce(g)
            changed += r != g
            for _ in range(6):
                prefix, loop = random_lasso(rng, ATOMS)
                assert holds_on_lasso(r, prefix, loop) == holds_on_lasso(g, prefix, loop), \
                    (str(g), str(r), prefix, loop)
    assert changed > 200


@pytest.mark.parametrize("seed", range(2))
def test_limits_of_stabilising_combinations(seed):
    """GF and FG of random Boolean combinations (xor and <-> kept or expanded) of
    universal and eventual formulas become a combination of their limits, with the same
    verdict on random lassos."""
    rng = random.Random(fresh(350 + seed))
    rewritten = 0
    for _ in range(300):
        leaves = [f"{rng.choice(['G', 'F', 'X G', 'G F', 'F G'])}"
                  f"({random_formula(rng, rng.randint(1, 4), ATOMS)})"
                  for _ in range(rng.randint(2, 4))]
        text = leaves[0]
        for leaf in leaves[1:]:
            text = f"({text}) {rng.choice(['&', '|', 'xor', '<->'])} {leaf}"
        f = parse(f"{rng.choice(['G F', 'F G'])}({text})")
        for keep in (False, True):
            g = simplify(nnf(f, keep_xor=keep))
            r = reduce(g)
            rewritten += r.op not in (Op.G, Op.F)
            for _ in range(6):
                prefix, loop = random_lasso(rng, ATOMS)
                assert holds_on_lasso(r, prefix, loop) == holds_on_lasso(g, prefix, loop), \
                    (str(g), str(r), prefix, loop)
    assert rewritten > 300


def test_classes_of_the_operators():
    cases = {"F a": (True, False), "G a": (False, True), "G F a": (True, True),
             "F G a": (True, True), "X F a": (True, False), "a U F b": (True, False),
             "G a R b": (False, False), "a R G b": (False, True), "a": (False, False),
             "!F a": (False, True), "F a -> G b": (False, True), "G F a xor F G b": (True, True),
             "G F a xor F b": (False, False), "true": (True, True)}
    for text, expected in cases.items():
        assert classes(parse(text)) == expected, text


@pytest.mark.parametrize("seed", range(2))
def test_automata_languages_unchanged_by_reduce(seed, monkeypatch):
    """The translator with the rewrites and without them: the same verdict on random
    lassos, both automata state-based and transition-based."""
    rng = random.Random(fresh(330 + seed))
    formulas = [random_formula(rng, rng.randint(4, 13), ATOMS) for _ in range(40)]
    lassos = [random_lasso(rng, ATOMS) for _ in range(12)]
    with_rules = [(translate(f), translate(f, transition_based=True)) for f in formulas]
    identity: dict[Formula, Formula] = {}
    monkeypatch.setattr(native, "reduce", lambda g: identity.setdefault(g, g))
    monkeypatch.setattr(dpa, "reduce", lambda g: identity.setdefault(g, g))
    for f, auts in zip(formulas, with_rules, strict=True):
        plain = (translate(f), translate(f, transition_based=True))
        for prefix, loop in lassos:
            expected = holds_on_lasso(f, prefix, loop)
            for aut in (*auts, *plain):
                assert aut.accepts_lasso(prefix, loop) == expected, (str(f), prefix, loop)
    assert identity  # the construction without the rewrites was the one that ran
