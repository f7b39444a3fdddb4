"""HOA v1 reading and writing: round trips, hand-written Spot/Owl-style files, errors."""

import itertools
import random
from dataclasses import replace

import pytest
from lassos import random_lasso
from seeds import fresh

from mas_bdd.automata import (
    AccCondition,
    Acceptance,
    AcceptanceKind,
    Automaton,
    HOAError,
    acceptance_condition,
    from_hoa,
    new_manager,
    parse_acceptance,
    read_hoa_stream,
    to_hoa,
    write_hoa_stream,
)
from mas_bdd.ltl import is_safety_cosafety_combination, random_formula
from mas_bdd.translate import translate

K = AcceptanceKind
E = frozenset()
A, B, AB = frozenset({"a"}), frozenset({"b"}), frozenset({"a", "b"})

ACCEPTANCES = [
    Acceptance.all(),
    Acceptance(K.NONE, 0),
    Acceptance.buchi(),
    Acceptance(K.COBUCHI, 1),
    *(Acceptance(kind, n) for kind in K if kind.value.startswith("parity") for n in (1, 2, 3, 4)),
]


# ---------------------------------------------------------------------------------------
# Helpers shared with test_automata_export


def letters(aps):
    """Every letter over `aps`, as the set of true atoms."""
    return [frozenset(p for p, v in zip(aps, values, strict=True) if v)
            for values in itertools.product([False, True], repeat=len(aps))]


def same_function(bdd1, u, bdd2, v, aps):
    """u (of bdd1) and v (of bdd2) agree on every letter; the APs name the variables."""
    for letter in letters(aps):
        values = {p: p in letter for p in aps}
        x = bdd1.let(values, u) if aps else u
        y = bdd2.let(values, v) if aps else v
        if (x == bdd1.true) != (y == bdd2.true):
            return False
    return True


def assert_same_automaton(a, b):
    """Same APs, states, initial state, edges (in order, equal labels), marks, names and
    acceptance."""
    assert b.aps == a.aps and b.num_states == a.num_states and b.initial == a.initial
    assert b.acceptance == a.acceptance
    assert b.marks == a.marks
    assert b.state_names == a.state_names
    for q in range(a.num_states):
        assert [d for _, d in b.edges[q]] == [d for _, d in a.edges[q]], q
        for (u, _), (v, _) in zip(a.edges[q], b.edges[q], strict=True):
            assert same_function(a.bdd, u, b.bdd, v, a.aps), q




def random_automaton(rng, acceptance, aps=("a", "b"), complete=True):
    """A random deterministic automaton: each letter of each state picks a destination."""
    bdd = new_manager(aps)
    n = rng.randint(1, 5)
    edges = []
    for _ in range(n):
        by_dst = {}
        for letter in letters(aps):
            if not complete and rng.random() < 0.2:
                continue
            dst = rng.randrange(n)
            cube = bdd.cube({p: p in letter for p in aps})
            by_dst[dst] = by_dst.get(dst, bdd.false) | cube
        out = [(label, dst) for dst, label in by_dst.items()]
        rng.shuffle(out)
        edges.append(out)
    marks = [{i for i in range(acceptance.num_sets) if rng.random() < 0.4} for _ in range(n)]
    names = [f"q{q} \"{rng.randint(0, 9)}\"" for q in range(n)] if rng.random() < 0.5 else None
    return Automaton(aps, bdd, n, rng.randrange(n), edges, acceptance, marks, names)


def assert_same_language(a, b, rng, aps, lassos=30):
    for _ in range(lassos):
        prefix, loop = random_lasso(rng, aps)
        assert a.accepts_lasso(prefix, loop) == b.accepts_lasso(prefix, loop), (prefix, loop)


# ---------------------------------------------------------------------------------------
# Round trips


FORMULAS = [
    "G a", "F a", "a U b", "X a", "G a | F b", "F(a & X b)", "a W b", "G(a -> X b)",
    "F a & G b", "true", "false", "a R b", "!(a U b)", "G(a | X(b W c))",
    "F(a & F(b & F c))", "(a U b) | G c", "X X a | X !b", "G !a & F b",
]


@pytest.mark.parametrize("text", FORMULAS)
def test_translated_automata_round_trip(text):
    aut = translate(text)
    back = from_hoa(to_hoa(aut, name=text))
    assert_same_automaton(aut, back)
    assert_same_language(aut, back, random.Random(fresh(text)), aut.aps)


@pytest.mark.parametrize("text", ["GF a", "FG a | GF b", "G(a -> F b)", "GF a & GF b"])
def test_translated_liveness_automata_round_trip(text):
    aut = translate(text)
    back = from_hoa(to_hoa(aut, name=text))
    assert_same_automaton(aut, back)
    assert_same_language(aut, back, random.Random(fresh(text)), aut.aps)


def test_random_translated_formulas_round_trip():
    rng = random.Random(fresh(7))
    done = 0
    while done < 25:
        atoms = ["a", "b", "c"][: rng.randint(1, 3)]
        f = random_formula(rng, rng.randint(2, 10), atoms)
        if not is_safety_cosafety_combination(f):
            continue
        aut = translate(f)
        back = from_hoa(to_hoa(aut))
        assert_same_automaton(aut, back)
        assert_same_language(aut, back, rng, aut.aps, lassos=10)
        done += 1


@pytest.mark.parametrize("acceptance", ACCEPTANCES, ids=str)
def test_random_automata_round_trip(acceptance):
    rng = random.Random(fresh(str(acceptance)))
    for _ in range(6):
        aut = random_automaton(rng, acceptance, complete=rng.random() < 0.5)
        text = to_hoa(aut)
        back = from_hoa(text)
        assert_same_automaton(aut, back)
        assert_same_language(aut, back, rng, aut.aps)
        assert from_hoa(to_hoa(back)) is not None and to_hoa(back) == text


def test_written_header_spot_style():
    bdd = new_manager(["a"])
    a = bdd.var("a")
    aut = Automaton(("a",), bdd, 3, 0, [[(a, 1), (~a, 0)], [(a, 2), (~a, 0)], [(bdd.true, 2)]],
                    Acceptance(K.PARITY_MAX_ODD, 3), [{0}, {1}, {2}])
    text = to_hoa(aut, name='count "a"')
    assert text.splitlines()[:9] == [
        "HOA: v1",
        'name: "count \\"a\\""',
        "States: 3",
        "Start: 0",
        'AP: 1 "a"',
        "acc-name: parity max odd 3",
        "Acceptance: 3 Fin(2) & (Inf(1) | Fin(0))",
        "properties: trans-labels explicit-labels state-acc colored complete deterministic",
        "--BODY--",
    ]
    assert "State: 1 {1}\n[0] 2\n[!0] 0\n" in text and text.endswith("--END--\n")
    # Not complete, not deterministic, not colored.
    aut = Automaton(("a",), bdd, 1, 0, [[(a, 0), (bdd.true, 0)]], Acceptance.buchi(), [()])
    props = next(line for line in to_hoa(aut).splitlines() if line.startswith("properties"))
    assert props == "properties: trans-labels explicit-labels state-acc complete"
    aut = Automaton(("a",), bdd, 1, 0, [[(a, 0)]], Acceptance.buchi(), [{0}])
    assert "colored" in to_hoa(aut) and "complete" not in to_hoa(aut)


def test_labels_are_small_sums_of_products():
    bdd = new_manager(["a", "b", "c"])
    a, b, c = (bdd.var(p) for p in "abc")
    cases = [(a & ~b, "[0&!1]"), (a | c, "[0 | 2]"), (bdd.true, "[t]"), (bdd.false, "[f]"),
             ((a & ~b) | (~a & b), "[0&!1 | !0&1]")]
    for label, text in cases:
        aut = Automaton(("a", "b", "c"), bdd, 1, 0, [[(label, 0)]], Acceptance.all())
        written = to_hoa(aut)
        assert f"{text} 0" in written, written
        back = from_hoa(written)
        assert same_function(bdd, label, back.bdd, back.edges[0][0][0], aut.aps)


def test_ap_names_with_quotes_and_backslashes_round_trip():
    aps = ('x "quoted"', "back\\slash", "a[x] >= 2")
    bdd = new_manager(aps)
    u = bdd.var(aps[0]) & ~bdd.var(aps[2])
    aut = Automaton(aps, bdd, 1, 0, [[(u, 0), (~u, 0)]], Acceptance.buchi(), [{0}],
                    state_names=['name with "quotes" and \\'])
    text = to_hoa(aut)
    assert 'AP: 3 "x \\"quoted\\"" "back\\\\slash" "a[x] >= 2"' in text
    assert_same_automaton(aut, from_hoa(text))


def test_stream_round_trip_and_abort():
    auts = [translate(f) for f in ("G a", "a U b", "F c", "true")]
    text = write_hoa_stream(auts, names=["G a", "a U b", None, "true"])
    back = read_hoa_stream(text)
    assert len(back) == 4
    for a, b in zip(auts, back, strict=True):
        assert_same_automaton(a, b)
    # `ltl2tgba -F` output runs automata together; --ABORT-- drops a half-written one.
    aborted = "HOA: v1 States: 3 Start: 0 AP: 1 \"a\" --ABORT--\n"
    mixed = to_hoa(auts[0]) + aborted + to_hoa(auts[1]) + "/* done */\n"
    assert [b.num_states for b in read_hoa_stream(mixed)] == [2, 3]
    assert read_hoa_stream("") == [] and read_hoa_stream("  /* nothing */ ") == []
    with pytest.raises(ValueError, match="2 names for 1"):
        write_hoa_stream(auts[:1], names=["x", "y"])


def test_from_hoa_wants_exactly_one_automaton():
    text = write_hoa_stream([translate("G a"), translate("F a")])
    with pytest.raises(HOAError, match="second automaton") as err:
        from_hoa(text)
    assert (err.value.line, err.value.column) == (len(to_hoa(translate("G a")).splitlines()) + 1, 1)
    with pytest.raises(HOAError, match="no automaton"):
        from_hoa("/* empty */")


def test_whitespace_and_comments_are_only_separators():
    aut = replace(translate("a U b"), state_names=None)  # no strings with spaces
    one_line = " /* x /* nested */ y */ ".join(to_hoa(aut).split())
    assert "\n" not in one_line
    assert_same_automaton(aut, from_hoa(one_line))


# ---------------------------------------------------------------------------------------
# Acceptance conditions


@pytest.mark.parametrize(
    ("acc", "text"),
    [
        (Acceptance.all(), "t"),
        (Acceptance(K.NONE, 0), "f"),
        (Acceptance.buchi(), "Inf(0)"),
        (Acceptance(K.COBUCHI, 1), "Fin(0)"),
        (Acceptance(K.PARITY_MIN_EVEN, 3), "Inf(0) | (Fin(1) & Inf(2))"),
        (Acceptance(K.PARITY_MIN_ODD, 3), "Fin(0) & (Inf(1) | Fin(2))"),
        (Acceptance(K.PARITY_MAX_EVEN, 4), "Fin(3) & (Inf(2) | (Fin(1) & Inf(0)))"),
        (Acceptance(K.PARITY_MAX_ODD, 3), "Fin(2) & (Inf(1) | Fin(0))"),
        (Acceptance(K.PARITY_MAX_ODD, 5), "Fin(4) & (Inf(3) | (Fin(2) & (Inf(1) | Fin(0))))"),
    ],
)
def test_acceptance_formulas_as_spot_writes_them(acc, text):
    cond = acceptance_condition(acc)
    assert str(cond) == text
    assert parse_acceptance(text) == cond


@pytest.mark.parametrize("acc", [a for a in ACCEPTANCES if a.num_sets], ids=str)
def test_acceptance_formula_has_the_meaning_of_the_kind(acc):
    cond = acceptance_condition(acc)
    for bits in range(1 << acc.num_sets):
        sets = frozenset(i for i in range(acc.num_sets) if bits >> i & 1)
        assert cond.holds(sets) == acc.accepts(sets), sets


def hoa_with_acceptance(acceptance_line, acc_name_line="", marks=("", "{0}")):
    return f"""HOA: v1
States: 2
Start: 0
AP: 1 "a"
{acc_name_line}
Acceptance: {acceptance_line}
--BODY--
State: 0 {marks[0]}
[0] 1
[!0] 0
State: 1 {marks[1]}
[0] 1
[!0] 0
--END--
"""


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("0 t", Acceptance.all()),
        ("0 f", Acceptance(K.NONE, 0)),
        ("1 Inf(0)", Acceptance.buchi()),
        ("1 Fin(0)", Acceptance(K.COBUCHI, 1)),
        ("2 Inf(0) | Fin(1)", Acceptance(K.PARITY_MIN_EVEN, 2)),
        ("3 (Fin(2) & (Inf(1) | Fin(0)))", Acceptance(K.PARITY_MAX_ODD, 3)),
        ("3 Fin(0) & (Inf(1) | Fin(2))", Acceptance(K.PARITY_MIN_ODD, 3)),
        ("3 Inf(2) | Fin(1) & Inf(0)", Acceptance(K.PARITY_MAX_EVEN, 3)),
        # written differently, same meaning
        ("3 Inf(0) | Fin(0) & Fin(1) & Inf(2)", Acceptance(K.PARITY_MIN_EVEN, 3)),
        ("2 Inf(0) & t | f", Acceptance.buchi()),
        ("1 Inf(0) | Inf(0)", Acceptance.buchi()),
        ("2 Fin(0) | Inf(0)", Acceptance.all()),
        ("2 Inf(0) & Inf(1)", Acceptance(K.GENERALIZED_BUCHI, 2)),
        ("3 Inf(1) & (Inf(2) & Inf(0))", Acceptance(K.GENERALIZED_BUCHI, 3)),
    ],
)
def test_acceptance_is_recognised_from_the_formula_alone(line, expected):
    marks = ("", "{0}") if expected.num_sets else ("", "")
    aut = from_hoa(hoa_with_acceptance(line, marks=marks))
    assert aut.acceptance == expected


def test_acc_name_breaks_ties_between_equivalent_kinds():
    aut = from_hoa(hoa_with_acceptance("1 Fin(0)", "acc-name: parity max odd 1"))
    assert aut.acceptance == Acceptance(K.PARITY_MAX_ODD, 1)
    aut = from_hoa(hoa_with_acceptance("1 Fin(0)", "acc-name: co-Buchi"))
    assert aut.acceptance == Acceptance(K.COBUCHI, 1)
    # The formula decides; a wrong acc-name is only a name.
    aut = from_hoa(hoa_with_acceptance("1 Inf(0)", "acc-name: co-Buchi"))
    assert aut.acceptance == Acceptance.buchi()


def test_buchi_on_another_set_is_renumbered():
    aut = from_hoa(hoa_with_acceptance("3 Inf(2)", marks=("{0 1}", "{1 2}")))
    assert aut.acceptance == Acceptance.buchi()
    assert aut.marks == (frozenset(), frozenset({0}))
    aut = from_hoa(hoa_with_acceptance("2 t", marks=("{0 1}", "{1}")))
    assert aut.acceptance == Acceptance.all() and aut.marks == (E, E)


def test_generalized_buchi_reads_writes_and_keeps_its_meaning():
    # Spot's default: transition-based marks, here two sets; split into states on reading
    text = """HOA: v1
States: 1
Start: 0
AP: 2 "a" "b"
acc-name: generalized-Buchi 2
Acceptance: 2 Inf(0)&Inf(1)
properties: trans-labels explicit-labels trans-acc deterministic complete
--BODY--
State: 0
[0&1] 0 {0 1}
[0&!1] 0 {0}
[!0&1] 0 {1}
[!0&!1] 0
--END--
"""
    aut = from_hoa(text)
    assert aut.acceptance == Acceptance(K.GENERALIZED_BUCHI, 2)
    back = from_hoa(to_hoa(aut))
    assert back.acceptance == aut.acceptance and back.num_states == aut.num_states
    a, b, ab = frozenset({"a"}), frozenset({"b"}), frozenset({"a", "b"})
    for loop, accepted in [([a, b], True), ([ab], True), ([a], False), ([b, E], False)]:
        assert aut.accepts_lasso([], loop) is accepted
        assert back.accepts_lasso([], loop) is accepted


def test_many_declared_sets_with_few_used():
    aut = from_hoa(hoa_with_acceptance("100 Inf(99)", marks=("{3}", "{99 5}")))
    assert aut.acceptance == Acceptance.buchi() and aut.marks == (E, frozenset({0}))
    with pytest.raises(HOAError, match="more than 12 acceptance sets"):
        from_hoa(hoa_with_acceptance("13 " + " & ".join(f"Inf({i})" for i in range(13))))


def test_hoa_spec_examples_of_parity_conditions():
    # The HOA document's examples; its "max odd" one rejects a run that sees no set, so it
    # becomes "max even" on sets shifted by one.
    min_even = parse_acceptance("Inf(0) | Fin(0)&Fin(1)&(Inf(2) | Fin(2)&Fin(3)&Inf(4))")
    max_odd = parse_acceptance(
        "Inf(5) | (Fin(5)&Fin(4)&Inf(3)) | (Fin(5)&Fin(4)&Fin(3)&Fin(2)&Inf(1))")
    for cond, sets, acc in [(min_even, 5, Acceptance(K.PARITY_MIN_EVEN, 5)),
                            (max_odd, 6, Acceptance(K.PARITY_MAX_EVEN, 7))]:
        text = hoa_with_acceptance(f"{sets} {cond}", marks=("{1}", "{4}"))
        aut = from_hoa(text)
        assert aut.acceptance == acc
        shift = acc.num_sets - sets
        assert aut.marks == (frozenset({1 + shift}), frozenset({4 + shift}))
        for bits in range(1 << sets):
            seen = frozenset(i for i in range(sets) if bits >> i & 1)
            assert acc.accepts(frozenset(i + shift for i in seen)) == cond.holds(seen)


@pytest.mark.parametrize(
    ("line", "words"),
    [
        ("2 Fin(0) | Fin(1)", "generalized co-Büchi with 2 sets"),
        ("4 (Fin(0) & Inf(1)) | (Fin(2) & Inf(3))", "Rabin 2"),
        ("4 (Fin(0) | Inf(1)) & (Fin(2) | Inf(3))", "general"),
        ("1 Fin(!0)", "complemented"),
    ],
)
def test_unsupported_acceptance_keeps_the_parsed_condition(line, words):
    acc_name = f"acc-name: {words}" if "Rabin" in words else ""
    with pytest.raises(HOAError, match="cannot be used yet") as err:
        from_hoa(hoa_with_acceptance(line, acc_name))
    e = err.value
    assert words in e.message
    assert e.condition == parse_acceptance(line.split(" ", 1)[1])
    assert (e.line, e.column) == (6, 15)  # the formula after `Acceptance: N`


def test_acc_condition_helpers():
    cond = parse_acceptance("(Inf(0) & Fin(!2)) | t & f")
    assert cond.sets() == {0, 2} and cond.has_complement()
    assert str(cond) == "(Inf(0) & Fin(!2)) | (t & f)"
    assert AccCondition.conj() == AccCondition.true()
    assert AccCondition.disj(AccCondition.inf(1)) == AccCondition.inf(1)
    with pytest.raises(ValueError, match="not decided"):
        parse_acceptance("Fin(!2)").holds(frozenset())
    assert parse_acceptance("Fin(0) & Inf(1)").holds(frozenset({1}))
    with pytest.raises(HOAError, match="set 3 is not declared"):
        parse_acceptance("Inf(3)", num_sets=2)
    with pytest.raises(HOAError, match="unexpected `Inf`"):
        parse_acceptance("Inf(0) Inf(1)")


# ---------------------------------------------------------------------------------------
# Hand-written files in the style of Spot and Owl


def verdicts(aut, lassos):
    return [aut.accepts_lasso(prefix, loop) for prefix, loop in lassos]


SPOT_DBA_GFA = """HOA: v1
name: "GFa"
States: 2
Start: 0
AP: 1 "a"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc complete
properties: deterministic stutter-invariant
--BODY--
State: 0 {0}
[0] 0
[!0] 1
State: 1
[0] 0
[!0] 1
--END--
"""


def test_spot_dba_for_gf_a():
    aut = from_hoa(SPOT_DBA_GFA)
    assert aut.aps == ("a",) and aut.num_states == 2 and aut.acceptance == Acceptance.buchi()
    assert aut.marks == (frozenset({0}), E) and aut.state_names is None
    assert aut.is_deterministic() and aut.is_complete()
    assert verdicts(aut, [([], [A]), ([], [E]), ([], [A, E]), ([A, A], [E]), ([E], [E, E, A])]) \
        == [True, False, True, False, True]


PARITY_FGA_OR_GFB = """HOA: v1
name: "FGa | GFb"
tool: "hand-written" "1.0"
States: 3
Start: 2
AP: 2 "a" "b"
acc-name: parity max odd 3
Acceptance: 3 Fin(2) & (Inf(1) | Fin(0))
properties: trans-labels explicit-labels state-acc complete deterministic
--BODY--
State: 0 "saw b" {1}
[1] 0
[!0&!1] 1
[0&!1] 2
State: 1 "saw !a & !b" {0}
[1] 0
[!0&!1] 1
[0&!1] 2
State: 2 "saw a & !b"
[1] 0
[!0&!1] 1
[0&!1] 2
--END--
"""
# FG a | GF b: b infinitely often (priority 1) wins, else !a infinitely often (0) loses.
PARITY_LASSOS = [([], [A]), ([], [E]), ([], [B, E]), ([], [A, E]), ([E, E], [A]), ([E], [AB]),
                 ([], [B, A]), ([B, B], [E, A])]
PARITY_VERDICTS = [True, False, True, False, True, True, True, False]


def test_parity_max_odd_automaton():
    aut = from_hoa(PARITY_FGA_OR_GFB)
    assert aut.acceptance == Acceptance(K.PARITY_MAX_ODD, 3) and aut.initial == 2
    assert aut.state_names == ("saw b", "saw !a & !b", "saw a & !b")
    assert verdicts(aut, PARITY_LASSOS) == PARITY_VERDICTS
    # Without acc-name the formula alone says parity max odd 3.
    bare = from_hoa(PARITY_FGA_OR_GFB.replace("acc-name: parity max odd 3\n", ""))
    assert bare.acceptance == aut.acceptance
    assert verdicts(bare, PARITY_LASSOS) == PARITY_VERDICTS


COBUCHI_FGA = """HOA: v1
name: "FGa"
States: 2
Start: 0
AP: 1 "a"
acc-name: co-Buchi
Acceptance: 1 Fin(0)
properties: trans-labels explicit-labels state-acc complete deterministic
--BODY--
State: 0
[0] 0
[!0] 1
State: 1 {0}
[0] 0
[!0] 1
--END--
"""


def test_cobuchi_automaton():
    aut = from_hoa(COBUCHI_FGA)
    assert aut.acceptance == Acceptance(K.COBUCHI, 1)
    assert verdicts(aut, [([], [A]), ([], [A, E]), ([], [E]), ([E, E, E], [A])]) \
        == [True, False, False, True]


def test_true_and_false_acceptance():
    always_a = """HOA: v1 name: "Ga" States: 1 Start: 0 AP: 1 "a" acc-name: all
    Acceptance: 0 t properties: trans-labels explicit-labels state-acc deterministic
    --BODY-- State: 0 [0] 0 --END--"""
    aut = from_hoa(always_a)
    assert aut.acceptance == Acceptance.all() and not aut.is_complete()
    assert verdicts(aut, [([], [A]), ([A], [A, E]), ([A, E], [A])]) == [True, False, False]
    nothing = """HOA: v1 States: 1 Start: 0 AP: 1 "a" acc-name: none Acceptance: 0 f
    --BODY-- State: 0 [t] 0 --END--"""
    aut = from_hoa(nothing)
    assert aut.acceptance == Acceptance(K.NONE, 0)
    assert verdicts(aut, [([], [A]), ([], [E]), ([A], [E, A])]) == [False] * 3


ALIASES = """HOA: v1
name: "GF(a & b)"
States: 2
Start: 0
AP: 2 "a" "b"
Alias: @a 0
Alias: @b 1
Alias: @ab @a & @b
acc-name: Buchi
Acceptance: 1 Inf(0)
--BODY--
State: 0
[!@ab] 0
[@ab] 1
State: 1 {0}
[!@ab] 0
[@ab] 1
--END--
"""


def test_aliases():
    aut = from_hoa(ALIASES)
    assert same_function(aut.bdd, aut.edges[0][1][0], aut.bdd,
                         aut.bdd.var("a") & aut.bdd.var("b"), aut.aps)
    assert verdicts(aut, [([], [AB]), ([], [A]), ([], [A, B, AB]), ([], [A, B])]) \
        == [True, False, True, False]


IMPLICIT = """HOA: v1
name: "GF(a & !b)"
States: 2
Start: 0
AP: 2 "a" "b"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: implicit-labels state-acc complete deterministic
--BODY--
State: 0
0 1 0 0   /* !a&!b, a&!b, !a&b, a&b: AP 0 is the least significant bit */
State: 1 {0}
0 1 0 0
--END--
"""


def test_implicit_labels():
    aut = from_hoa(IMPLICIT)
    bdd = aut.bdd
    a, b = bdd.var("a"), bdd.var("b")
    assert [label for label, _ in aut.edges[0]] == [~a & ~b, a & ~b, ~a & b, a & b]
    assert aut.is_deterministic() and aut.is_complete()
    assert verdicts(aut, [([], [A]), ([], [AB]), ([], [E]), ([], [A, B])]) \
        == [True, False, False, True]
    no_aps = "HOA: v1 States: 1 Start: 0 Acceptance: 1 Inf(0) --BODY-- State: 0 {0} 0 --END--"
    aut = from_hoa(no_aps)
    assert aut.aps == () and aut.edges[0][0][0] == aut.bdd.true


STATE_LABELS = """HOA: v1
name: "a & G(a <-> X!a)"
States: 2
Start: 0
AP: 1 "a"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: state-labels explicit-labels state-acc deterministic
--BODY--
State: [0] 0 {0}
1
State: [!0] 1
0
--END--
"""


def test_state_labels():
    aut = from_hoa(STATE_LABELS)
    assert aut.is_deterministic() and not aut.is_complete()
    assert aut.edges[0][0] == (aut.bdd.var("a"), 1)
    assert verdicts(aut, [([], [A, E]), ([], [A]), ([], [E, A]), ([A, E, A], [E, A])]) \
        == [True, False, False, True]


WRING_GFA = """HOA: v1
name: "GFa"
States: 2
Start: 0
Start: 1
acc-name: Buchi
Acceptance: 1 Inf(0)
AP: 1 "a"
--BODY--
State: [0] 0 {0}
  0 1
State: [!0] 1
  0 1
--END--
"""


def test_several_initial_states_get_a_fresh_initial_state():
    aut = from_hoa(WRING_GFA)
    assert aut.num_states == 3 and aut.initial == 2 and aut.marks[2] == E
    a = aut.bdd.var("a")
    assert aut.edges[2] == ((a, 0), (a, 1), (~a, 0), (~a, 1))
    assert not aut.is_deterministic() and not aut.is_complete()
    # Both initial states deterministic on disjoint letters: the result stays deterministic
    # (HOA's `deterministic` allows one initial state, so the header no longer says it).
    text = STATE_LABELS.replace("Start: 0", "Start: 0\nStart: 1").replace(" deterministic", "")
    aut = from_hoa(text)
    assert aut.initial == 2 and aut.is_deterministic()
    assert verdicts(aut, [([], [A, E]), ([], [E, A]), ([], [A])]) == [True, True, False]


SPOT_TGBA_GFA = """HOA: v1
name: "GFa"
States: 1
Start: 0
AP: 1 "a"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels trans-acc complete
properties: deterministic stutter-invariant
--BODY--
State: 0
[0] 0 {0}
[!0] 0
--END--
"""

OWL_STYLE_PARITY = """HOA: v1
tool: "owl ltl2dpa" "21.0"
name: "FGa | GFb"
States: 1
Start: 0
acc-name: parity min even 3
Acceptance: 3 Inf(0) | (Fin(1) & Inf(2))
properties: trans-acc trans-labels explicit-labels colored complete deterministic
AP: 2 "a" "b"
--BODY--
State: 0
[1] 0 {0}
[!0 & !1] 0 {1}
[0 & !1] 0 {2}
--END--
"""


def test_transition_based_acceptance_stays_on_the_edges():
    tgba = from_hoa(SPOT_TGBA_GFA)
    assert tgba.num_states == 1 and sorted(tgba.edge_marks[0], key=len) == [E, {0}]
    split = tgba.state_based()  # what games take: states split by their entering marks
    assert split.num_states == 2 and split.marks == (E, frozenset({0}))
    lassos = [([], [A]), ([], [E]), ([], [E, A]), ([A], [E])]
    for aut in (tgba, split):
        assert aut.is_deterministic() and aut.is_complete()
        assert verdicts(aut, lassos) == [True, False, True, False]
    parity = from_hoa(OWL_STYLE_PARITY)
    assert parity.acceptance == Acceptance(K.PARITY_MIN_EVEN, 3)
    assert parity.num_states == 1 and parity.transition_based
    split = parity.state_based()
    assert split.num_states == 4 and split.is_deterministic()
    assert sorted(split.marks, key=sorted) == [E, {0}, {1}, {2}]
    for aut in (parity, split):
        assert verdicts(aut, PARITY_LASSOS) == PARITY_VERDICTS
    assert to_hoa(from_hoa(to_hoa(parity))) == to_hoa(parity)  # a round trip keeps it


def test_state_marks_are_shared_by_outgoing_edges():
    # The HOA document's example: `State: 1 {1}  [0] 2  [!0] 3 {0}` is
    # `State: 1  [0] 2 {1}  [!0] 3 {0 1}`; both read the same.
    body_a = "State: 0 {1}\n[0] 0\n[!0] 0 {0}\n"
    body_b = "State: 0\n[0] 0 {1}\n[!0] 0 {0 1}\n"
    head = 'HOA: v1\nStates: 1\nStart: 0\nAP: 1 "a"\nAcceptance: 2 Inf(0) | Fin(1)\n--BODY--\n'
    a1, a2 = from_hoa(head + body_a + "--END--"), from_hoa(head + body_b + "--END--")
    assert_same_automaton(a1, a2)
    assert a1.acceptance == Acceptance(K.PARITY_MIN_EVEN, 2)
    assert verdicts(a1, [([], [A]), ([], [E]), ([], [A, E])]) == [False, True, True]
    # Edge marks stay on the edges, also where they agree within each state; the
    # state-based form then needs no split.
    same = head + "State: 0\n[0] 0 {1}\n[!0] 0 {1}\n--END--"
    aut = from_hoa(same)
    assert aut.num_states == 1 and aut.edge_marks == ((frozenset({1}),) * 2,)
    assert aut.state_based().num_states == 1 and aut.state_based().marks == (frozenset({1}),)


def tgba_lasso(edges, acceptance, prefix, loop):
    """Oracle: the run of an explicit deterministic automaton with marks on its edges.

    `edges[q]` maps letters to (destination, marks); a missing letter blocks the run.
    """
    q = 0
    for letter in prefix:
        if letter not in edges[q]:
            return False
        q = edges[q][letter][0]
    seen, trail, j = {}, [], 0
    while (q, j) not in seen:
        seen[(q, j)] = len(trail)
        if loop[j] not in edges[q]:
            return False
        dst, marks = edges[q][loop[j]]
        trail.append(marks)
        q, j = dst, (j + 1) % len(loop)
    return acceptance.accepts(frozenset().union(*trail[seen[(q, j)]:]))


@pytest.mark.parametrize("seed", range(6))
def test_random_transition_based_automata_against_an_oracle(seed):
    rng = random.Random(fresh(seed))
    aps = ("a", "b")
    for _ in range(5):
        acc = rng.choice([a for a in ACCEPTANCES if a.num_sets])
        n = rng.randint(1, 4)
        edges = [{} for _ in range(n)]
        lines = []
        for q in range(n):
            lines.append(f"State: {q}")
            same = frozenset(i for i in range(acc.num_sets) if rng.random() < 0.4)
            uniform = rng.random() < 0.5  # every edge of q with the marks `same`
            for k in range(4):
                letter = frozenset(p for i, p in enumerate(aps) if k >> i & 1)
                if rng.random() < 0.1:
                    continue
                dst = rng.randrange(n)
                marks = same if uniform else frozenset(
                    i for i in range(acc.num_sets) if rng.random() < 0.4)
                edges[q][letter] = (dst, marks)
                cube = "&".join(("" if k >> i & 1 else "!") + str(i) for i in range(2))
                sig = " {" + " ".join(map(str, sorted(marks))) + "}" if marks else ""
                lines.append(f"[{cube}] {dst}{sig}")
        text = "\n".join([
            "HOA: v1", f"States: {n}", "Start: 0", 'AP: 2 "a" "b"',
            f"Acceptance: {acc.num_sets} {acceptance_condition(acc)}",
            "properties: trans-labels explicit-labels trans-acc", "--BODY--",
            *lines, "--END--"])
        aut = from_hoa(text)
        split = aut.state_based()  # uniform states keep their marks, the others split
        assert aut.is_deterministic() and split.is_deterministic()
        if acc.kind.value.startswith("parity"):  # one colour per state, for games
            assert all(len(m) <= 1 for m in split.marks), text
        split_all = sum(len({(d, m) for d, m in out.values()}) for out in edges) + 1
        assert split.num_states <= split_all
        for _ in range(30):
            prefix, loop = random_lasso(rng, aps)
            expected = tgba_lasso(edges, aut.acceptance, prefix, loop)
            assert aut.accepts_lasso(prefix, loop) == expected, (text, prefix, loop)
            assert split.accepts_lasso(prefix, loop) == expected, (text, prefix, loop)


def test_quoted_strings_and_comments():
    text = r"""HOA: v1 /* a /* nested */ comment */
name: "with \"escapes\" \\ and /* no comment */"
States: 1 Start: 0
AP: 2 "say \"hi\"" "tab\there"
Acceptance: 1 Inf(0) /* trailing */
--BODY--
State: 0 "s\\0" {0} /* state */ [0 & /* inside a label */ !1] 0 [!0 | 1] 0
--END--"""
    aut = from_hoa(text)
    assert aut.aps == ('say "hi"', "tab\there")
    assert aut.state_names == ("s\\0",)
    assert len(aut.edges[0]) == 2


def test_unknown_lower_case_headers_and_properties_are_ignored():
    text = SPOT_DBA_GFA.replace(
        "--BODY--",
        'spot-state-player: 0 1\ncontrollable-AP: 0\nproperties: weak inherently-weak\n'
        'spot.highlight.edges: 1 2\nnote: "x" t 3 foo\n--BODY--')
    assert from_hoa(text).num_states == 2
    without_states = SPOT_DBA_GFA.replace("States: 2\n", "")
    assert from_hoa(without_states).num_states == 2


# ---------------------------------------------------------------------------------------
# Malformed input


def error_of(text):
    with pytest.raises(HOAError) as err:
        from_hoa(text)
    return err.value


GOOD = """HOA: v1
States: 2
Start: 0
AP: 2 "a" "b"
Acceptance: 1 Inf(0)
--BODY--
State: 0 {0}
[0 & !1] 1
[!0 | 1] 0
State: 1
[t] 0
--END--
"""


@pytest.mark.parametrize(
    ("old", "new", "line", "column", "words"),
    [
        ("--BODY--\n", "", 6, 1, "missing `--BODY--` before the first `State:`"),
        ("[0 & !1] 1", "[0 & !2] 1", 8, 7, "atomic proposition 2 is not declared"),
        ("Inf(0)", "Inf(0) &", 6, 1, "expected `Inf(..)`"),
        ("Inf(0)", "Inf 0", 5, 19, "expected `(` after `Inf`"),
        ("Inf(0)", "Buchi", 5, 15, "found `Buchi`"),
        ("Inf(0)", "Inf(1)", 5, 19, "acceptance set 1 is not declared"),
        ("[t] 0", "[t] 5", 11, 5, "state 5 is not declared"),
        ("State: 1\n", "State: 2\n", 10, 8, "state 2 is not declared"),
        ("Start: 0", "Start: 0 #", 3, 10, "unexpected character '#'"),
        ("[t] 0", "[t] 0 junk", 11, 7, "expected `State:` or `--END--`, found `junk`"),
        ("[t] 0", "[t $] 0", 11, 4, "unexpected character '$'"),
        ("[t] 0", "[t 0", 11, 4, "expected `]` closing the label"),
        ("--END--\n", "", 12, 1, "missing `--END--`"),
        ("HOA: v1", "HOA: v2", 1, 6, "version v2 is not supported"),
        ("HOA: v1", "HAO: v1", 1, 1, "expected `HOA:`"),
        ("States: 2", "States: 2 States: 2", 2, 11, "given twice"),
        ('"a" "b"', '"a"', 4, 5, "announces 2 atomic propositions but names 1"),
        ('"a" "b"', '"a" "a"', 4, 11, "declared twice"),
        ("Start: 0", "Start: 0&1", 3, 9, "universal branching"),
        ("[t] 0", "[t] 0&1", 11, 6, "universal branching"),
        ("State: 1\n", "State: 0\n", 10, 8, "state 0 is defined twice"),
        ("{0}", "{3}", 7, 11, "acceptance set 3 is not declared"),
        ("Start: 0", "Start: 0\nFoo: 1", 4, 1, "`Foo:` is not supported"),
        ("Start: 0\n", "", 1, 1, "no initial state"),
        ("States: 2", "States: 0", 7, 8, "`States: 0` declares no states"),
        ('"b"', '"b', 4, 11, "unterminated string"),
        ("Inf(0)", "Inf(0) /* oops", 5, 22, "unterminated comment"),
        ("[t] 0", "[@x] 0", 11, 2, "alias @x is not defined"),
        ("[!0 | 1] 0", "0", 9, 1, "without a label"),
        ("State: 1\n[t] 0", "State: [0] 1\n[t] 0", 11, 1, "cannot have labels"),
        ("State: 1\n[t] 0", "State: 1\n0 0 0", 10, 8, "implicit labels need exactly 2^2 = 4"),
        ("[t] 0", "[t] 0 {0 x}", 11, 10, "expected an acceptance set number or `}`"),
    ],
)
def test_malformed_hoa(old, new, line, column, words):
    assert old in GOOD
    e = error_of(GOOD.replace(old, new, 1))
    assert words in e.message, e.message
    assert (e.line, e.column) == (line, column), str(e)


def declaring(prop: str, old: str = "", new: str = "") -> str:
    """GOOD with ``properties: prop`` (line 6) and ``old`` in the body replaced by ``new``."""
    assert old in GOOD
    text = GOOD.replace(old, new, 1) if old else GOOD
    return text.replace("--BODY--", f"properties: {prop}\n--BODY--")


@pytest.mark.parametrize(("prop", "edit", "where", "words"), [
    # state 1 (line 11) has no marks: not every state is in exactly one set
    ("colored", ("", ""), (11, 8), "state 1 is in 0 acceptance sets, but `properties:` "
     "declares `colored` (line 6)"),
    # with edge marks, every edge: state 0's first edge (line 9) is in no set
    ("colored", ("State: 0 {0}\n[0 & !1] 1\n[!0 | 1] 0\nState: 1\n[t] 0",
                 "State: 0\n[0 & !1] 1\n[!0 | 1] 0\nState: 1\n[t] 0 {0}"), (9, 1),
     "this edge of state 0 is in 0 acceptance sets"),
    ("state-acc", ("[t] 0", "[t] 0 {0}"), (12, 1), "declares `state-acc` (line 6)"),
    # the edges of state 0 cover every letter, [t] too: make a hole, then an overlap
    ("complete", ("[!0 | 1] 0", "[!0] 0"), (8, 8), "state 0 has no edge for some letter"),
    ("deterministic", ("[!0 | 1] 0", "[t] 0"), (8, 8), "two edges of state 0 share a letter"),
])
def test_declared_properties_that_lie_are_refused(prop, edit, where, words):
    e = error_of(declaring(prop, *edit))
    assert words in e.message, e.message
    assert (e.line, e.column) == where, str(e)


@pytest.mark.parametrize("prop", ["complete", "deterministic", "state-acc"])
def test_declared_properties_that_hold_are_read(prop):
    aut = from_hoa(declaring(prop))
    assert aut.is_complete() and aut.is_deterministic()


def test_second_initial_state_is_not_deterministic():
    e = error_of(declaring("deterministic", "Start: 0", "Start: 0\nStart: 1"))
    assert "a second initial state" in e.message and (e.line, e.column) == (4, 8), str(e)
    # a repeated Start: 0 is one initial state: the error points at Start: 1
    e = error_of(declaring("deterministic", "Start: 0", "Start: 0\nStart: 0\nStart: 1"))
    assert "a second initial state" in e.message and (e.line, e.column) == (5, 8), str(e)
    assert from_hoa(declaring("deterministic", "Start: 0", "Start: 0\nStart: 0")).initial == 0


def test_colored_is_written_only_when_every_state_has_one_mark():
    """Some states marked, others not: no `colored` (written, then read back with its
    properties checked); every state or edge in one set: `colored`."""
    bdd = new_manager(["a"])
    a = bdd.var("a")
    edges = [[(a, 1), (~a, 0)], [(bdd.true, 0)]]
    for marks, colored in [([{0}, ()], False), ([(), {0}], False), ([{0}, {0}], True)]:
        text = to_hoa(Automaton(("a",), bdd, 2, 0, edges, Acceptance.buchi(), marks))
        assert ("colored" in text.split("\n")[6]) == colored, text
        assert from_hoa(text).marks == tuple(frozenset(m) for m in marks)
    parity = Acceptance(K.PARITY_MIN_EVEN, 2)
    text = to_hoa(Automaton(("a",), bdd, 2, 0, edges, parity, [{1}, {0}]))
    assert text.splitlines()[6] == ("properties: trans-labels explicit-labels state-acc "
                                    "colored complete deterministic")
    text = to_hoa(Automaton(("a",), bdd, 2, 0, edges, parity, [{1}, ()]))
    assert text.splitlines()[6] == ("properties: trans-labels explicit-labels state-acc "
                                    "complete deterministic")


def test_colored_transition_marks_are_checked_per_edge():
    assert from_hoa(OWL_STYLE_PARITY).transition_based  # colored: every edge in one set
    # (no automaton alive while an error is raised: a cycle through the traceback may
    # free its manager before its nodes)
    e = error_of(OWL_STYLE_PARITY.replace("[1] 0 {0}", "[1] 0"))
    assert "this edge of state 0 is in 0 acceptance sets" in e.message
    assert (e.line, e.column) == (12, 1), str(e)


def test_error_shows_the_line_with_a_caret():
    e = error_of(GOOD.replace("[t] 0", "[t] 7"))
    assert str(e) == (
        "HOA error at line 11, column 5: state 7 is not declared (`States: 2` declares "
        "states 0..1)\n"
        "  [t] 7\n"
        "      ^"
    )
    assert isinstance(e, ValueError)


def test_alias_errors():
    text = GOOD.replace("Acceptance", "Alias: @x @y\nAlias: @y 0\nAcceptance")
    e = error_of(text)
    assert (e.line, e.column) == (5, 11) and "alias @y is not defined" in e.message
    text = GOOD.replace("Acceptance", "Alias: @x 0\nAlias: @x 1\nAcceptance")
    assert "defined twice" in error_of(text).message
    text = GOOD.replace("Acceptance", "Alias: @x 3\nAcceptance")
    assert "atomic proposition 3" in error_of(text).message


def test_states_zero_is_an_error():
    e = error_of("HOA: v1\nStates: 0\nAcceptance: 0 t\n--BODY--\n--END--\n")
    assert "no states" in e.message and (e.line, e.column) == (1, 1)


@pytest.mark.parametrize("header", ["States: 1048577\n", ""])
def test_more_states_than_the_reader_takes(header):
    text = (f"HOA: v1\n{header}Start: 0\nAP: 1 \"a\"\nAcceptance: 0 t\n--BODY--\n"
            "State: 0\n[t] 1048576\n--END--\n")
    with pytest.raises(HOAError, match="more .*than this reader takes"):
        from_hoa(text)
