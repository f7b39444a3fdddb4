"""Formulas as Spot prints them, and our printed formulas as Spot reads them.

`data/spot_formulas.tsv` was made once with Spot's command-line tools, outside the
repository (`benchmarks/spot_corpus.py`); the tests need no Spot. Each line holds a
formula's text and Spot's reading of it in LBT's prefix notation, which has no precedence
or lexical rules to get wrong: `spot` lines are texts Spot printed (randltl, genltl), `ours`
lines are texts our printer wrote. Both readings must have the same atoms and agree on
random lassos (Spot rewrites trivial identities while parsing, so the trees may differ and
atoms may vanish).
"""

import random
from pathlib import Path

import pytest
from lassos import random_lasso

from mas_bdd.ltl import FALSE, TRUE, Formula, Op, ap, holds_on_lasso, parse

CORPUS = Path(__file__).parent / "data" / "spot_formulas.tsv"
_LBT_BINARY = {"&": Op.AND, "|": Op.OR, "i": Op.IMPLIES, "e": Op.EQUIV, "^": Op.XOR,
               "U": Op.U, "V": Op.R, "R": Op.R, "W": Op.W, "M": Op.M}
_LBT_UNARY = {"!": Op.NOT, "X": Op.X, "F": Op.F, "G": Op.G}


def lbt_tokens(text):
    out, i = [], 0
    while i < len(text):
        if text[i].isspace():
            i += 1
        elif text[i] == '"':
            j = i + 1
            while text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append(("atom", text[i + 1:j].replace('\\"', '"').replace("\\\\", "\\")))
            i = j + 1
        else:
            j = i
            while j < len(text) and not text[j].isspace():
                j += 1
            out.append(("word", text[i:j]))
            i = j
    return out


def from_lbt(text):
    """LBT's prefix notation (as `ltlfilt --lbt` writes it), read without recursion."""
    toks = lbt_tokens(text)
    stack = []
    for kind, word in reversed(toks):
        if kind == "atom":
            stack.append(ap(word))
        elif word in ("t", "f"):
            stack.append(TRUE if word == "t" else FALSE)
        elif word in _LBT_UNARY:
            stack.append(Formula(_LBT_UNARY[word], (stack.pop(),)))
        elif word in _LBT_BINARY:
            left, right = stack.pop(), stack.pop()
            stack.append(Formula(_LBT_BINARY[word], (left, right)))
        else:
            stack.append(ap(word))
    assert len(stack) == 1, text
    return stack[0]


def corpus():
    rows = []
    for line in CORPUS.read_text(encoding="utf-8").splitlines():
        if line and not line.startswith("#"):
            origin, text, lbt = line.split("\t")
            rows.append((origin, text, lbt))
    return rows




def test_the_corpus_has_both_directions():
    origins = [origin for origin, _, _ in corpus()]
    assert origins.count("spot") >= 300 and origins.count("ours") >= 300


@pytest.mark.parametrize("origin", ["spot", "ours"])
def test_we_read_what_spot_reads(origin):
    rng = random.Random(origin)
    for o, text, lbt in corpus():
        if o != origin:
            continue
        mine, spots = parse(text), from_lbt(lbt)
        # Spot may drop atoms by a trivial identity (`X(a <-> a)` is `true`), never add one
        assert spots.atoms() <= mine.atoms(), (text, lbt)
        atoms = sorted(mine.atoms())
        for _ in range(12):
            prefix, loop = random_lasso(rng, atoms, longest=3)
            assert holds_on_lasso(mine, prefix, loop) == holds_on_lasso(spots, prefix, loop), \
                (text, lbt, prefix, loop)


def test_the_lbt_reader_and_the_check_can_fail():
    assert from_lbt('U "a" G p1') == parse('a U G p1')
    # `Fab` read as one atom (our old reading of such words) differs from Spot's `F ab`
    assert parse("Fab").atoms() != {"Fab"}
    assert from_lbt("F ab") == parse("Fab")
    assert from_lbt("& a b") != parse("a | b")
