"""Parser and printer: operators, aliases, Spot's precedences, atoms, round trip, errors."""

import random
import re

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
        ('"open', 1, 1, "unclosed double quote"),
        ("10", 1, 2, "unexpected '0'"),
        ("a xorb", 1, 3, "unexpected 'xorb'"),
        ("true Ub", 1, 6, "unexpected 'Ub'"),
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
    # Spot's prefix rule: F, G, X not followed by a digit is an operator
    ("GFa", "G F a"), ("Fb", "F b"), ("Xc", "X c"), ("G!(a | b)", "G !(a | b)"),
    ("Fab", "F ab"), ("FGXa1", "F G X a1"), ("F1", '"F1"'), ("GX0b", "G \"X0b\""),
    ("FALSE", "false"), ("Ftrue", "F true"), ("Falsey", "false & y"),
    # after an operand a word starting with U, R, V, W, M is that operator
    ("a Ub", "a U b"), ("(a)Rb", "a R b"), ("a Vb", "a R b"), ("a W1", "a W true"),
    ("a UFb", "a U F b"), ("aUb", '"aUb"'), ("Ub U Ma", '"Ub" U "Ma"'),
    # other spellings Spot reads
    ("~a * b + c", "!a & b | c"), ("a /\\ b \\/ c", "a & b | c"), ("a --> b", "a -> b"),
    ("a <--> b", "a <-> b"), ("()a", "X a"), ("X[]a", "X G a"), ("X[!]a", "X a"),
    ("¬a ∧ □◇b → ○c", "!a & G F b -> X c"),
    ("a | b * c", "a | (b & c)"), ("a * b U c", "a & (b U c)"),
])
def test_words_read_as_in_spot(text, expected):
    if "Falsey" in text:  # `False` then `y`: two operands
        with pytest.raises(LTLSyntaxError, match="unexpected 'y'"):
            parse(text)
        return
    assert parse(text) == parse(expected)


@pytest.mark.parametrize(("text", "expected"), [
    ("X[3] a", "X X X a"), ("X[0] a", "a"), ("X [2] a", "X X a"),
    ("F[2..4] a", "X X (a | X (a | X a))"), ("G[2..4] a", "X X (a & X (a & X a))"),
    ("F[0..0] a", "a"), ("F[1,2] a", "X(a | X a)"), ("G[1:2] a", "X(a & X a)"),
    ("F[1 to 2] a", "X(a | X a)"), ("F[2..] a", "X X F a"), ("G[2..] a", "X X G a"),
    ("F[2..$] a", "X X F a"), ("G[1..inf] a", "X G a"), ("F[1..2!] a", "X(a | X a)"),
    # bounded operators take the precedence of F, G and X
    ("F[1..2] a U b", "(X(a | X a)) U b"), ("!X[2] a & b", "(!X X a) & b"),
    ("G[0..1] F[1..] a", "G[0..1](X F a)"),
])
def test_bounded_operators_expand_as_in_spot(text, expected):
    assert parse(text) == parse(expected)


@pytest.mark.parametrize(("text", "column", "words"), [
    ("F[3..2] a", 1, "lower bound 3 is above the upper bound 2"),
    ("a & G[-1..2] a", 7, "whole number from 0 to 1000, found '-'"),
    ("X[1001] a", 3, "over 1000"),
    ("F[2..1001] a", 6, "over 1000"),
    ("F[2] a", 1, "takes two bounds"),
    ("X[1..2] a", 4, "one bound"),
    ("G[1..2 a", 8, "expected ']'"),
    ("{a;b}[]-> c", 1, "SEREs are not supported (LTL only)"),
    ("a & {a;b}", 5, "SEREs are not supported (LTL only)"),
    ("a[*2] U b", 2, "SEREs are not supported (LTL only)"),
    ("G(a |-> b)", 5, "SEREs are not supported (LTL only)"),
    ("G(a ##1 b)", 5, "SEREs are not supported (LTL only)"),
    ("first_match(a)", 1, "SEREs are not supported (LTL only)"),
    ("F[*2] a", 2, "SEREs are not supported (LTL only)"),
])
def test_bad_bounds_and_seres_name_the_column(text, column, words):
    e = _error(text)
    assert (e.line, e.column) == (1, column)
    assert words in e.message


def test_chains_take_no_nesting_level():
    from mas_bdd.ltl.parser import MAX_DEPTH

    walls = " | ".join(f"o{i}" for i in range(1000))
    f = parse(f"G !({walls}) & F t")
    assert len(f.atoms()) == 1001
    assert parse(str(f)) == f
    assert parse("X" * 5000 + " a").size() == 5001
    nested = "a"
    for _ in range(MAX_DEPTH):
        nested = f"G(a & {nested})"
    parse(nested)
    with pytest.raises(LTLSyntaxError, match=f"more than {MAX_DEPTH} levels"):
        parse(f"({nested})")


def test_closed_levels_are_not_counted():
    # 150 closed parentheses and right operands in a row are one level each, not 150
    responses = " & ".join(f"(p{i} -> F q{i})" for i in range(150))
    assert len(parse(responses).atoms()) == 300
    assert parse(" | ".join(["a U b R c"] * 150)).size() == 150 * 5 + 149


def test_equal_formulas_are_one_object():
    f = parse("G(a -> F b)")
    assert f is parse("[](a => <>b)")
    assert f is always(implies(a, eventually(ap("b"))))
    import pickle

    assert pickle.loads(pickle.dumps(f)) is f


# Spot's documented lexical rule for atoms (its manual, "Spot's syntax for LTL"): an
# atomic proposition is a word of letters, digits, `_` and `.` not starting with a digit,
# and not starting with F, G or X unless a digit follows; `true`, `false` (any case),
# `xor`, and the one-letter U, R, V, W, M are keywords; anything else is double-quoted.
_SPOT_ATOM = re.compile(r"(?:[a-zA-EH-WYZ_.]|[FGX][0-9])[a-zA-Z0-9_.]*\Z")
_SPOT_KEYWORDS = {"xor", "U", "R", "V", "W", "M", "F", "G", "X", "first_match"}
_WORD_OR_QUOTED = re.compile(r'"(?:\\.|[^"\\])*"|[A-Za-z0-9_.]+')


def _atoms_in_print_order(f):
    if f.op is Op.AP:
        return [f.name]
    return [n for a in f.args for n in _atoms_in_print_order(a)]


def _spot_reads(word):
    """What Spot's documented rule makes of a bare word: ("atom", name), ("op", word),
    ("const", word), or None when it would not be one token."""
    if word in ("0", "1") or word.lower() in ("true", "false"):
        return ("const", word)
    if word in _SPOT_KEYWORDS:
        return ("op", word)
    if _SPOT_ATOM.match(word):
        return ("atom", word)
    return None


@settings(max_examples=300, deadline=None)
@given(formulas)
def test_printed_words_are_read_by_spots_documented_rule_as_meant(f):
    text = str(f)
    atoms = []
    for word in _WORD_OR_QUOTED.findall(text):
        if word.startswith('"'):
            atoms.append(word[1:-1].replace('\\"', '"').replace("\\\\", "\\"))
            continue
        kind = _spot_reads(word)
        assert kind is not None, (text, word)
        if kind[0] == "atom":
            atoms.append(word)
        else:  # an operator or constant word is never glued to another word
            assert kind[1] in _SPOT_KEYWORDS | {"true", "false"}, (text, word)
    assert atoms == _atoms_in_print_order(f), text


def test_the_parser_tables_are_cached_and_a_damaged_cache_is_rebuilt(monkeypatch, tmp_path):
    import os

    from mas_bdd.ltl import lalr

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    text = "G (a -> F[1..2] b) & (c U d)"
    built = []
    real_init = lalr.Lark.__init__

    def counted(self, *args, **kwargs):
        built.append(1)
        real_init(self, *args, **kwargs)

    monkeypatch.setattr(lalr.Lark, "__init__", counted)
    try:
        lalr._parser.cache_clear()
        first = parse(text)
        (saved,) = (tmp_path / "mas_bdd").iterdir()
        assert built == [1] and oct(saved.stat().st_mode & 0o777) == "0o600"
        lalr._parser.cache_clear()
        assert parse(text) == first and built == [1]  # loaded, not built
        with pytest.raises(LTLSyntaxError, match="nested more than"):
            parse("(" * 200 + "a" + ")" * 200)  # the loaded parser counts levels too
        saved.write_bytes(b"not a pickle")
        lalr._parser.cache_clear()
        assert parse(text) == first and built == [1, 1]  # rebuilt, and saved again
        lalr._parser.cache_clear()
        assert parse(text) == first and built == [1, 1]
        os.chmod(saved, 0o666)  # a file others could have written is not loaded
        lalr._parser.cache_clear()
        assert parse(text) == first and built == [1, 1, 1]
        assert sorted(p.name for p in saved.parent.iterdir()) == [saved.name]  # no leftovers
    finally:
        lalr._parser.cache_clear()


def test_shared_subformulas_print_as_unshared_ones():
    """`_print` makes the text of a repeated subformula once and reuses it: formulas with
    heavy sharing (nests of g = x & g | !x & g, as state names have) print as the
    concatenation rule says and read back as themselves, also when deep."""
    a, b = parse("a U b"), parse("F c")
    g = a
    for k in range(6):
        x = parse(f"p{k}")
        g = Formula(Op.OR, (Formula(Op.AND, (x, g)), Formula(Op.AND, (Formula(Op.NOT, (x,)), g))))
    assert str(g).count("a U b") == 2 ** 6
    assert parse(str(g)) is g
    shared = Formula(Op.AND, (Formula(Op.X, (a,)), Formula(Op.G, (Formula(Op.X, (a,)),))))
    assert str(shared) == "X(a U b) & G X(a U b)"
    deep, text = b, "F c"
    for _ in range(3000):
        deep, text = Formula(Op.X, (Formula(Op.AND, (deep, b)),)), f"X({text} & F c)"
    assert str(deep) == text


def test_tokens_have_every_field_of_larks_tokens():
    """`lexer._token` sets lark's token fields itself (lark's constructor is slow): none
    may be left unset, whatever lark version declares them."""
    import lark

    from mas_bdd.ltl.lexer import tokens

    for tok in tokens('F[1..2] "x y" U !b'):
        for field in lark.Token.__slots__:
            getattr(tok, field)  # AttributeError if left unset
        assert tok.value == str(tok)
