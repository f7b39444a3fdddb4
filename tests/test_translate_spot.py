"""The Spot backend without Spot: reading HOA text of the shape Spot writes (and refusing
what is not deterministic and complete), the backend choice through a stand-in `spot`
module, and the Spot-like text interface of `Automaton` (`to_str`, `_repr_svg_`)."""

from __future__ import annotations

import itertools
import sys
import types

import pytest
from test_automata_export import fake_dot
from test_automata_hoa import letters

from mas_bdd.automata import AcceptanceKind, from_hoa, to_dot, to_hoa, to_json, to_svg
from mas_bdd.ltl import holds_on_lasso, parse
from mas_bdd.translate import TranslationError, translate, translate_native
from mas_bdd.translate.spot import SPOT_OPTIONS, automaton_from_spot_hoa

K = AcceptanceKind


def lassos(aps):
    """Every lasso over `aps` with a prefix of at most 2 and a loop of at most 3 letters."""
    def words(lengths):
        return [list(w) for n in lengths for w in itertools.product(letters(aps), repeat=n)]

    return [(p, loop) for p in words(range(3)) for loop in words(range(1, 4))]


def assert_means(aut, text):
    """`aut` accepts exactly the lassos of `lassos` on which the formula `text` holds."""
    f = parse(text)
    for prefix, loop in lassos(sorted(f.atoms() | set(aut.aps))):
        expected = holds_on_lasso(f, prefix, loop)
        assert aut.accepts_lasso(prefix, loop) == expected, (text, prefix, loop)


# ---------------------------------------------------------------------------------------
# HOA text as Spot writes it: `spot.translate(f, 'parity', 'deterministic', 'complete',
# 'sbacc').to_str('hoa')`, and (without 'sbacc') with marks on the edges.

HEAD = "HOA: v1\nname: \"{name}\"\nStates: {n}\nStart: 0\nAP: {aps}\n"

# F G !b & G F !a: the state after a letter records its kind (b; a & !b; !a & !b).
PARITY = HEAD.format(name="FG!b & GF!a", n=3, aps='2 "a" "b"') + """\
acc-name: parity max odd 3
Acceptance: 3 Fin(2) & (Inf(1) | Fin(0))
properties: trans-labels explicit-labels state-acc colored complete
properties: deterministic stutter-invariant
--BODY--
State: 0 {0}
[0&!1] 0
[1] 1
[!0&!1] 2
State: 1 {2}
[0&!1] 0
[1] 1
[!0&!1] 2
State: 2 {1}
[0&!1] 0
[1] 1
[!0&!1] 2
--END--
"""

BUCHI = HEAD.format(name="G(a -> Fb)", n=2, aps='2 "a" "b"') + """\
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc deterministic complete
--BODY--
State: 0 {0}
[!0 | 1] 0
[0&!1] 1
State: 1
[1] 0
[!1] 1
--END--
"""

COBUCHI = HEAD.format(name="FGa", n=2, aps='1 "a"') + """\
acc-name: co-Buchi
Acceptance: 1 Fin(0)
properties: trans-labels explicit-labels state-acc deterministic complete
--BODY--
State: 0
[0] 0
[!0] 1
State: 1 {0}
[0] 0
[!0] 1
--END--
"""

# Transition-based acceptance (Spot without 'sbacc'): one state, the marks on the edges.
TRANS_PARITY = HEAD.format(name="FG!b & GF!a", n=1, aps='2 "a" "b"') + """\
acc-name: parity max odd 3
Acceptance: 3 Fin(2) & (Inf(1) | Fin(0))
properties: trans-labels explicit-labels trans-acc colored complete deterministic
--BODY--
State: 0
[0&!1] 0 {0}
[1] 0 {2}
[!0&!1] 0 {1}
--END--
"""

TRANS_BUCHI = HEAD.format(name="GFa", n=1, aps='1 "a"') + """\
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels trans-acc complete deterministic
--BODY--
State: 0
[0] 0 {0}
[!0] 0
--END--
"""

# What Spot gives for F G a when determinism is not asked for: state 0 guesses.
NONDETERMINISTIC = HEAD.format(name="FGa", n=2, aps='1 "a"') + """\
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc stutter-invariant
--BODY--
State: 0
[t] 0
[0] 1
State: 1 {0}
[0] 1
--END--
"""

INCOMPLETE = HEAD.format(name="Ga", n=1, aps='1 "a"') + """\
acc-name: all
Acceptance: 0 t
properties: trans-labels explicit-labels state-acc deterministic
--BODY--
State: 0
[0] 0
--END--
"""


@pytest.mark.parametrize(
    ("text", "formula", "kind", "states"),
    [
        (PARITY, "F G !b & G F !a", K.PARITY_MAX_ODD, 3),
        (BUCHI, "G (a -> F b)", K.BUCHI, 2),
        (COBUCHI, "F G a", K.COBUCHI, 2),
        # marks on the edges, as Spot wrote them
        (TRANS_PARITY, "F G !b & G F !a", K.PARITY_MAX_ODD, 1),
        (TRANS_BUCHI, "G F a", K.BUCHI, 1),
    ],
)
def test_spot_hoa_becomes_an_automaton_of_the_formula(text, formula, kind, states):
    aut = automaton_from_spot_hoa(text, formula)
    assert aut.acceptance.kind is kind and aut.num_states == states
    assert aut.is_deterministic() and aut.is_complete()
    assert_means(aut, formula)


def test_nondeterministic_spot_automaton_is_refused():
    with pytest.raises(TranslationError, match=r"nondeterministic automaton for `F G a` "
                       r"\(for Spot 'deterministic' is a preference"):
        automaton_from_spot_hoa(NONDETERMINISTIC, "F G a")


def test_incomplete_spot_automaton_is_refused():
    assert from_hoa(INCOMPLETE).is_deterministic()
    with pytest.raises(TranslationError, match="automaton for `G a` is not complete"):
        automaton_from_spot_hoa(INCOMPLETE, "G a")


def test_unreadable_spot_output_is_a_translation_error():
    with pytest.raises(TranslationError, match="automaton for `F a` cannot be read: .*line 1"):
        automaton_from_spot_hoa("HOA: v2\n", "F a")


# ---------------------------------------------------------------------------------------
# The backend choice, through a stand-in `spot` module


class SpotAutomaton:
    """What the stand-in `spot.translate` returns: an object with `to_str('hoa')`."""

    def __init__(self, text: str) -> None:
        self.text = text

    def to_str(self, fmt: str) -> str:
        assert fmt == "hoa"
        return self.text


def fake_spot(monkeypatch, answer, is_deterministic=None):
    """Install a module `spot` whose `translate(text, *options)` returns `answer(text)`;
    `is_deterministic` defaults to reading the HOA text. Returns the calls made."""
    calls = []
    spot = types.ModuleType("spot")

    def translate(text, *options):
        calls.append((text, options))
        return answer(text)

    spot.translate = translate
    spot.is_deterministic = is_deterministic or (
        lambda aut: from_hoa(aut.to_str("hoa")).is_deterministic())
    monkeypatch.setitem(sys.modules, "spot", spot)
    return calls


def no_spot(monkeypatch):
    monkeypatch.setitem(sys.modules, "spot", None)  # `import spot` raises ImportError


def test_spot_backend_asks_spot_for_a_deterministic_parity_automaton(monkeypatch):
    calls = fake_spot(monkeypatch, lambda _: SpotAutomaton(PARITY))
    aut = translate("F G !b & G F !a", backend="spot")
    assert calls == [("F G !b & G F !a", SPOT_OPTIONS)]
    assert SPOT_OPTIONS == ("parity", "deterministic", "complete", "sbacc")
    assert aut.acceptance.kind is K.PARITY_MAX_ODD
    assert_means(aut, "F G !b & G F !a")


def test_transition_based_asks_spot_without_sbacc(monkeypatch):
    calls = fake_spot(monkeypatch, lambda _: SpotAutomaton(PARITY))
    translate("F G !b & G F !a", backend="spot", transition_based=True)
    assert calls == [("F G !b & G F !a", ("parity", "deterministic", "complete"))]


def test_formula_goes_to_spot_in_spot_syntax(monkeypatch):
    # Atoms that Spot's lexer would read as operators (`Fa` is `F a` there) are quoted.
    calls = fake_spot(monkeypatch, lambda _: SpotAutomaton(TRANS_BUCHI))
    translate(parse('"Fa" U X "x y" | "xor" & X1'), backend="spot")
    assert calls[0][0] == '"Fa" U X "x y" | "xor" & X1'


def test_auto_picks_spot_when_it_imports(monkeypatch):
    calls = fake_spot(monkeypatch, lambda _: SpotAutomaton(COBUCHI))
    aut = translate("F G a", backend="auto")
    assert len(calls) == 1 and aut.acceptance.kind is K.COBUCHI


def test_auto_is_native_without_spot(monkeypatch):
    no_spot(monkeypatch)
    aut = translate("F G a", backend="auto")
    assert aut.to_str() == translate_native(parse("F G a")).to_str()
    with pytest.raises(TranslationError, match=r"`import spot` failed .*backend='native'"):
        translate("F G a", backend="spot")


def test_spot_saying_nondeterministic_is_refused(monkeypatch):
    fake_spot(monkeypatch, lambda _: SpotAutomaton(COBUCHI), is_deterministic=lambda aut: False)
    for backend in ("spot", "auto"):
        with pytest.raises(TranslationError, match="nondeterministic automaton for `F G a`"):
            translate("F G a", backend=backend)


def test_nondeterministic_text_is_refused_even_if_spot_says_otherwise(monkeypatch):
    fake_spot(monkeypatch, lambda _: SpotAutomaton(NONDETERMINISTIC),
              is_deterministic=lambda aut: True)
    with pytest.raises(TranslationError, match="nondeterministic"):
        translate("F G a", backend="spot")


def test_spot_failure_is_a_translation_error(monkeypatch):
    def fail(_):
        raise RuntimeError("too many acceptance sets used")

    fake_spot(monkeypatch, fail)
    with pytest.raises(TranslationError, match="Spot could not translate `F a`: too many"):
        translate("F a", backend="spot")


@pytest.mark.parametrize("text", ["G F a -> G F b", "F G a | G F b", "a U X b", "G a"])
def test_our_automata_can_stand_in_for_spots(monkeypatch, text):
    # Automaton.to_str('hoa') is what the backend reads from Spot's automata.
    fake_spot(monkeypatch, lambda t: translate_native(parse(t)))
    aut = translate(text, backend="spot")
    assert_means(aut, text)


@pytest.mark.parametrize("text", ["F a & G !b", "G F a -> G F b", "F G a | G F b",
                                  "a U X b", "G (a -> X F b)"])
def test_real_spot(text):
    pytest.importorskip("spot", reason="Spot's Python bindings are not installed")
    aut = translate(text, backend="spot")
    assert aut.is_deterministic() and aut.is_complete()
    assert_means(aut, text)


# ---------------------------------------------------------------------------------------
# Automaton's text interface, as Spot's automata have it


def test_to_str_formats():
    aut = translate("a U b")
    assert aut.to_str() == aut.to_str("hoa") == to_hoa(aut)
    assert aut.to_str("dot") == to_dot(aut)
    assert aut.to_str("json") == to_json(aut)
    with pytest.raises(ValueError, match="unknown format 'svg'; choose one of hoa, dot, json"):
        aut.to_str("svg")


def test_repr_svg_without_graphviz_is_none(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # no `dot` here
    assert translate("G a")._repr_svg_() is None


def test_repr_svg_with_graphviz(tmp_path, monkeypatch):
    fake_dot(tmp_path, 'n=0\nwhile read -r line; do n=$((n+1)); done\necho "<svg n=$n/>"\n')
    monkeypatch.setenv("PATH", str(tmp_path))
    aut = translate("G a")
    assert aut._repr_svg_() == to_svg(aut) == f"<svg n={len(to_dot(aut).splitlines())}/>\n"
