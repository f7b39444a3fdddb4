"""Parser and printer: operators, aliases, Spot's precedences, atoms, round trip, errors."""

import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mas_bdd.ltl import (
    FALSE,
    OPERATORS,
    TRUE,
    Formula,
    LTLSyntaxError,
    Op,
    always,
    ap,
    conj,
    disj,
    equiv,
    eventually,
    implies,
    neg,
    next_,
    parse,
    random_formula,
    release,
    strong_release,
    until,
    weak_until,
    xor,
)

a, b, c, d = ap("a"), ap("b"), ap("c"), ap("d")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("true", TRUE), ("1", TRUE), ("TRUE", TRUE), ("True", TRUE),
        ("false", FALSE), ("0", FALSE), ("FALSE", FALSE),
        ("!a", neg(a)),
        ("a & b", conj(a, b)), ("a && b", conj(a, b)),
        ("a | b", disj(a, b)), ("a || b", disj(a, b)),
        ("a -> b", implies(a, b)), ("a => b", implies(a, b)),
        ("a <-> b", equiv(a, b)), ("a <=> b", equiv(a, b)),
        ("a xor b", xor(a, b)), ("a ^ b", xor(a, b)),
        ("X a", next_(a)),
        ("F a", eventually(a)), ("<> a", eventually(a)), ("<>a", eventually(a)),
        ("G a", always(a)), ("[] a", always(a)), ("[]a", always(a)),
        ("a U b", until(a, b)),
        ("a R b", release(a, b)), ("a V b", release(a, b)),
        ("a W b", weak_until(a, b)),
        ("a M b", strong_release(a, b)),
        ("(a)", a), ("((a))", a),
        ("[]<>a", always(eventually(a))),
    ],
)
def test_operators_and_aliases(text, expected):
    assert parse(text) == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a U b U c", until(a, until(b, c))),
        ("a R b W c M d", release(a, weak_until(b, strong_release(c, d)))),
        ("!a U b", until(neg(a), b)),
        ("F a U b", until(eventually(a), b)),
        ("X a U G b", until(next_(a), always(b))),
        ("a U b & c", conj(until(a, b), c)),
        ("a & b U c", conj(a, until(b, c))),
        ("a & b | c", disj(conj(a, b), c)),
        ("a | b & c", disj(a, conj(b, c))),
        ("a & b & c", conj(conj(a, b), c)),
        ("a | b | c", disj(disj(a, b), c)),
        ("a -> b -> c", implies(a, implies(b, c))),
        ("a <-> b <-> c", equiv(a, equiv(b, c))),
        ("a -> b <-> c", implies(a, equiv(b, c))),
        ("a <-> b -> c", equiv(a, implies(b, c))),
        ("a | b -> c", implies(disj(a, b), c)),
        ("a -> b | c", implies(a, disj(b, c))),
        # Spot puts xor between | and &.
        ("a | b xor c", disj(a, xor(b, c))),
        ("a xor b & c", xor(a, conj(b, c))),
        ("a xor b xor c", xor(xor(a, b), c)),
        ("a xor b -> c", implies(xor(a, b), c)),
        ("!F G a", neg(eventually(always(a)))),
        ("G !(a | b)", always(neg(disj(a, b)))),
    ],
)
def test_precedence_and_associativity(text, expected):
    assert parse(text) == expected


def test_lowercase_letters_and_longer_names_are_atoms():
    for name in ["u", "r", "w", "m", "f", "g", "x", "v", "aUb", "Ub", "Wait", "Mode", "R2",
                 "X0", "F1", "G2x", "o_1", "a.b", "_x", "xor2"]:
        assert parse(name) == ap(name)
    assert parse("u U r") == until(ap("u"), ap("r"))
    assert parse("a U\tb\n") == until(a, b)


def test_quoted_atoms():
    assert parse('"any text"') == ap("any text")
    assert parse('F "GFa"') == eventually(ap("GFa"))
    assert parse(r'"say \"hi\" \\ bye"') == ap('say "hi" \\ bye')
    assert parse('"U" U "true"') == until(ap("U"), ap("true"))
    assert parse('"a"') == a


def test_atoms_that_need_quotes_are_printed_quoted():
    for name in ["Fa", "GFa", "U", "V", "xor", "true", "False", "two words", "1x", 'q"t',
                 "back\\slash", "Xy"]:
        f = eventually(ap(name))
        assert str(f).startswith('F "'), name
        assert parse(str(f)) == f


@pytest.mark.parametrize(
    ("formula", "text"),
    [
        (until(until(a, b), c), "(a U b) U c"),
        (until(a, until(b, c)), "a U b U c"),
        (conj(a, conj(b, c)), "a & (b & c)"),
        (disj(conj(a, b), c), "a & b | c"),
        (conj(disj(a, b), c), "(a | b) & c"),
        (implies(implies(a, b), c), "(a -> b) -> c"),
        (neg(until(a, b)), "!(a U b)"),
        (until(neg(a), b), "!a U b"),
        (always(neg(disj(a, b))), "G !(a | b)"),
        (eventually(disj(a, b)), "F(a | b)"),
        (always(eventually(a)), "G F a"),
        (xor(a, conj(b, c)), "a xor b & c"),
        (conj(xor(a, b), c), "(a xor b) & c"),
    ],
)
def test_minimal_parentheses(formula, text):
    assert str(formula) == text
    assert parse(text) == formula


names = st.sampled_from(["a", "b", "c_1", "x.y", "X0", "Fa", "U", "TRUE", "with space",
                         'q"uote', "back\\slash", "G"])
leaves = st.one_of(names.map(ap), st.sampled_from([TRUE, FALSE]))
unary = [Op.NOT, Op.X, Op.F, Op.G]
binary = sorted(OPERATORS - {Op.TRUE, Op.FALSE, *unary}, key=lambda op: op.name)
formulas = st.recursive(
    leaves,
    lambda sub: st.one_of(
        st.builds(lambda op, x: Formula(op, (x,)), st.sampled_from(unary), sub),
        st.builds(lambda op, x, y: Formula(op, (x, y)), st.sampled_from(binary), sub, sub),
    ),
    max_leaves=12,
)


@settings(max_examples=400, deadline=None)
@given(formulas)
def test_round_trip_hypothesis(f):
    assert parse(str(f)) == f


def test_round_trip_random_formulas():
    rng = random.Random(2024)
    for _ in range(1500):
        f = random_formula(rng, rng.randint(1, 20), ["a", "b", "c"])
        assert parse(str(f)) == f


def test_formula_is_hashable_and_immutable():
    f, g = parse("F a & G b"), parse("(F a) && [] b")
    assert f == g and hash(f) == hash(g) and len({f, g}) == 1
    assert f != parse("F a & G c")
    with pytest.raises(AttributeError):
        f.op = Op.OR
    assert parse("F t & G !(o1 | o2)").atoms() == {"t", "o1", "o2"}
    assert parse("F t & G !(o1 | o2)").size() == 8
    assert TRUE.atoms() == frozenset() and TRUE.size() == 1


def test_formula_checks_arity():
    with pytest.raises(ValueError, match="takes 2"):
        Formula(Op.U, (a,))
    with pytest.raises(ValueError, match="name"):
        Formula(Op.AP, ())


def _error(text):
    with pytest.raises(LTLSyntaxError) as info:
        parse(text)
    return info.value


def test_syntax_error_shows_line_column_and_caret():
    e = _error("F t &) G o")
    assert (e.line, e.column) == (1, 6)
    assert e.text == "F t &) G o"
    assert "unexpected ')'" in e.message
    lines = str(e).splitlines()
    assert lines[0].startswith("LTL syntax error at line 1, column 6: unexpected ')'")
    assert lines[1] == "  F t &) G o"
    assert lines[2] == "       ^"


def test_syntax_error_on_later_line():
    e = _error("G(a ->\n  X b) &\n  F (c | )")
    assert (e.line, e.column) == (3, 10)
    lines = str(e).splitlines()
    assert lines[1] == "    F (c | )"
    assert lines[2].index("^") == lines[1].index(")")


def test_syntax_error_caret_follows_tabs():
    e = _error("a\t& )")
    lines = str(e).splitlines()
    assert lines[2] == "  " + " \t  ^"


@pytest.mark.parametrize(
    ("text", "line", "column", "words"),
    [
        ("", 1, 1, "end of formula"),
        ("F (a", 1, 5, "expected ')'"),
        ("a U", 1, 4, "expected a formula"),
        ("a b", 1, 3, "unexpected 'b'"),
        ("(a))", 1, 4, "unexpected ')'"),
        ("a $ b", 1, 3, "unexpected character '$'"),
        ('""', 1, 1, "empty atom"),
        ('"open', 1, 1, "unexpected character"),
        ("GFa", 1, 1, "Spot reads it as `G F a`"),
        ("a & Fb", 1, 5, '"Fb"'),
        ("10", 1, 2, "unexpected '0'"),
    ],
)
def test_syntax_errors(text, line, column, words):
    e = _error(text)
    assert (e.line, e.column) == (line, column)
    assert words in str(e)


def test_syntax_error_is_a_value_error_and_picklable():
    import pickle

    e = _error("a &")
    assert isinstance(e, ValueError)
    copy = pickle.loads(pickle.dumps(e))
    assert str(copy) == str(e)


@pytest.mark.parametrize(("text", "expected"), [
    ("GF a", "G F a"), ("FG(a | b)", "F G (a | b)"), ("XXF !a", "X X F !a"),
    ("GF a & GF b", "(G F a) & (G F b)"), ("a U GF b", "a U (G F b)"),
])
def test_standalone_operator_runs_read_as_in_spot(text, expected):
    assert parse(text) == parse(expected)


def test_depth_limit_is_what_the_translator_takes():
    from mas_bdd.ltl.parser import MAX_DEPTH, _depth
    from mas_bdd.translate import translate

    def chain(n: int) -> str:
        return " & ".join(f"(X a{i % 4})" for i in range(n))

    deepest = parse(chain(MAX_DEPTH - 1))
    assert _depth(deepest) == MAX_DEPTH
    assert translate(deepest).num_states == 4  # no RecursionError at the limit
    with pytest.raises(LTLSyntaxError, match=f"nested {MAX_DEPTH + 1} levels deep"):
        parse(chain(MAX_DEPTH))
