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

from mas_bdd.ltl import conj, disj, holds_on_lasso, nnf, parse, random_formula, simplify
from mas_bdd.translate.dpa import _explicit, _Shared
from mas_bdd.translate.dpa_product import _kind_of, complement, conjunction, disjunction

ATOMS = ("a", "b", "c")


def _accepts(explicit, aps, prefix, loop):
    """Whether the explicit automaton (min-even colours on transitions) accepts the
    lasso: the least colour on the cycle its run ends in is even."""
    succ, colour, _ = explicit

    def index(letter):
        return sum(1 << k for k, p in enumerate(aps) if p in letter)

    q = 0
    for letter in prefix:
        q = succ[q][index(letter)]
    seen, steps = {}, []
    i = 0
    while (q, i) not in seen:
        seen[q, i] = len(steps)
        li = index(loop[i])
        steps.append(colour[q][li])
        q, i = succ[q][li], (i + 1) % len(loop)
    return min(steps[seen[q, i]:]) % 2 == 0


def _kinds(factors, dual):
    """The kinds `dpa_product` reads the factors (of the conjunction, or of the
    complemented factors for a disjunction) as, in its order of preference: one kind
    for all, else Büchi before co-Büchi, else (a parity factor) co-Büchi or parity."""
    factors = [(s, complement(c) if dual else c) for s, c, _ in factors]
    for kind in ("buchi", "cobuchi"):
        if all(_kind_of(s, c, (kind,))[0] == kind for s, c in factors):
            return [kind] * len(factors)
    read = [_kind_of(s, c, ("buchi", "cobuchi"))[0] for s, c in factors]
    if "parity" in read:
        read = [_kind_of(s, c, ("cobuchi",))[0] for s, c in factors]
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
