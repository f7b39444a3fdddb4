"""Products of explicit automata (`dpa_product`) against the lasso semantics of LTL.

The factors are the translator's own transition-based automata of random operands; each
product is checked on its own (the translator would keep the smaller of it and the
monolithic automaton), for every combination of kinds that `dpa_product` combines.
"""

import random
from collections import Counter

import pytest
from lassos import random_lasso
from seeds import fresh

from mas_bdd.automata.digraph import sccs
from mas_bdd.ltl import conj, disj, holds_on_lasso, nnf, parse, random_formula, simplify
from mas_bdd.translate.dpa import _explicit, _Shared
from mas_bdd.translate.dpa_product import _as_kind, complement, conjunction, disjunction

ATOMS = ("a", "b", "c")


def _accepts(explicit, aps, prefix, loop):
    """Whether the explicit automaton (min-even colours on transitions) accepts the
    lasso of letters (sets of atoms)."""

    def index(letter):
        return sum(1 << k for k, p in enumerate(aps) if p in letter)

    return _accepts_indices(explicit, [index(a) for a in prefix], [index(a) for a in loop])


def _accepts_indices(explicit, prefix, loop):
    """The same on letter numbers: the least colour on the cycle the run ends in is
    even."""
    succ, colour, _ = explicit
    q = 0
    for li in prefix:
        q = succ[q][li]
    seen, steps = {}, []
    i = 0
    while (q, i) not in seen:
        seen[q, i] = len(steps)
        steps.append(colour[q][loop[i]])
        q, i = succ[q][loop[i]], (i + 1) % len(loop)
    return min(steps[seen[q, i]:]) % 2 == 0


def _kinds(factors, dual):
    """The kinds `dpa_product` reads the factors (of the conjunction, or of the
    complemented factors for a disjunction) as, in its order of preference: one kind
    for all, else Büchi before co-Büchi, else (a parity factor) co-Büchi or parity."""
    factors = [(s, complement(c) if dual else c) for s, c, _ in factors]
    can = [{k for k in ("buchi", "cobuchi") if _as_kind(s, c, k) is not None}
           for s, c in factors]
    for kind in ("buchi", "cobuchi"):
        if all(kind in ks for ks in can):
            return [kind] * len(factors)
    read = [min(ks) if ks else "parity" for ks in can]  # "buchi" < "cobuchi"
    if "parity" in read:
        read = ["cobuchi" if "cobuchi" in ks else "parity" for ks in can]
    return read


def _operand(rng):
    """A random formula, often under GF or FG (random small formulas are mostly weak)."""
    f = random_formula(rng, rng.randint(2, 5), ATOMS)
    shape = rng.choice(["{}", "G F({})", "F G({})", "G F({}) | F G({})"])
    text = shape.format(f, random_formula(rng, 2, ATOMS))
    return simplify(nnf(parse(text), keep_xor=True))


@pytest.mark.parametrize("op", ["&", "|"])
def test_products_of_every_kind_accept_the_words_of_the_formula(op):
    rng = random.Random(fresh(f"product {op}"))
    aps = ATOMS
    tried: Counter = Counter()
    for _ in range(150):
        parts = [_operand(rng) for _ in range(rng.randint(2, 3))]
        shared = _Shared(aps)
        factors = [_explicit(p, shared, 5_000, True) for p in parts]
        product = (conjunction if op == "&" else disjunction)(factors, 20_000, lambda *n: None)
        whole = conj(*parts) if op == "&" else disj(*parts)
        read = _kinds(factors, op == "|")
        if product is None:  # two parity factors (or parity and Büchi) are not combined
            assert read.count("parity") > 1, (str(whole), read)
            continue
        kinds = tuple(sorted(set(read)))
        tried[kinds] += 1
        for _ in range(12):
            prefix, loop = random_lasso(rng, aps)
            assert _accepts(product, aps, prefix, loop) == holds_on_lasso(whole, prefix, loop), (
                str(whole), kinds, prefix, loop)
    # every combination the module takes was met often enough to matter
    for kinds in [("buchi",), ("cobuchi",), ("buchi", "cobuchi"), ("cobuchi", "parity")]:
        assert tried[kinds] >= 5, (kinds, dict(tried))


def _random_factor(rng, kind, letters):
    """A random complete automaton of `kind` over `letters` letters, its colours shifted
    up by an even number; a weak one has one colour inside each SCC (of any of five) and
    any colours on the edges between SCCs."""
    n = rng.randint(1, 5)
    succ = [[rng.randrange(n) for _ in range(letters)] for _ in range(n)]
    shift = rng.choice([0, 2, 4])
    if kind == "weak":
        where = {}
        for k, comp in enumerate(sccs(succ)):
            for q in comp:
                where[q] = k
        inside = {k: rng.randrange(5) for k in set(where.values())}
        colour = [[inside[where[q]] if where[q] == where[d] else rng.randrange(5)
                   for d in row] for q, row in enumerate(succ)]
    else:
        palette = {"buchi": [0, 1], "cobuchi": [1, 2], "parity": [0, 1, 2, 3, 4]}[kind]
        colour = [[rng.choice(palette) for _ in row] for row in succ]
    return succ, [[c + shift for c in row] for row in colour], [None] * n


@pytest.mark.parametrize("op", ["&", "|"])
def test_products_of_hand_made_factors(op):
    """Products of random automata of every kind (weak ones with stray colours between
    their SCCs, colours not starting at 0, up to four factors) against their factors'
    runs on every short lasso."""
    rng = random.Random(fresh(f"hand-made product {op}"))
    combine = conjunction if op == "&" else disjunction
    decide = all if op == "&" else any
    built = 0
    for _ in range(300):
        letters = rng.randint(1, 3)
        kinds = [rng.choice(["buchi", "cobuchi", "parity", "weak"])
                 for _ in range(rng.randint(2, 4))]
        factors = [_random_factor(rng, kind, letters) for kind in kinds]
        product = combine(factors, 10_000, lambda *n: None)
        if product is None:
            continue
        built += 1
        for _ in range(30):
            prefix = [rng.randrange(letters) for _ in range(rng.randint(0, 3))]
            loop = [rng.randrange(letters) for _ in range(rng.randint(1, 4))]
            expected = decide(_accepts_indices(f, prefix, loop) for f in factors)
            assert _accepts_indices(product, prefix, loop) == expected, (kinds, factors)
    assert built >= 100, built
