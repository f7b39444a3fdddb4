"""DOT, SVG, networkx and JSON export of automata."""

import json
import random
import re
import shutil
import stat

import pytest
from test_automata_hoa import (
    ACCEPTANCES,
    PARITY_FGA_OR_GFB,
    assert_same_automaton,
    assert_same_language,
    random_automaton,
    same_function,
)

from mas_bdd.automata import (
    Acceptance,
    AcceptanceKind,
    Automaton,
    GraphvizNotFound,
    from_hoa,
    from_json,
    label_from_str,
    label_to_str,
    new_manager,
    repr_svg,
    to_dot,
    to_json,
    to_networkx,
    to_svg,
)
from mas_bdd.automata.bdd import label_cubes
from mas_bdd.translate import translate

K = AcceptanceKind


# ---------------------------------------------------------------------------------------
# Labels as text


def random_function(rng, bdd, names):
    u = bdd.false
    for _ in range(rng.randint(0, 4)):
        cube = {p: rng.random() < 0.5 for p in names if rng.random() < 0.6}
        u |= bdd.cube(cube)
    return u


def test_label_cover_is_exact_and_irredundant():
    names = ["a", "b", "c", "d"]
    bdd = new_manager(names)
    rng = random.Random(1)
    for _ in range(200):
        u = random_function(rng, bdd, names)
        cubes = [bdd.cube(c) for c in label_cubes(bdd, u)]
        cover = bdd.false
        for c in cubes:
            assert c & ~u == bdd.false  # each cube is an implicant
            cover |= c
        assert cover == u
        for i in range(len(cubes)):  # dropping any cube loses letters
            rest = bdd.false
            for c in cubes[:i] + cubes[i + 1:]:
                rest |= c
            assert rest != u
        assert label_from_str(bdd, label_to_str(bdd, u)) == u


def test_label_strings():
    aps = ["a", "b", "x > 2", "true"]
    bdd = new_manager(aps)
    a, b, x, t = (bdd.var(p) for p in aps)
    assert label_to_str(bdd, a & ~b) == "a & !b"
    assert label_to_str(bdd, (a & ~b) | (~a & b)) == "a & !b | !a & b"
    assert label_to_str(bdd, bdd.true) == "true" and label_to_str(bdd, bdd.false) == "false"
    assert label_to_str(bdd, x & ~t) == '"x > 2" & !"true"'
    assert label_from_str(bdd, '"x > 2" & !"true"') == x & ~t
    assert label_from_str(bdd, " !(a | b) & (true | false) ") == ~a & ~b
    for bad, words in [("a &", "expected a name"), ("a b", "unexpected text"),
                       ("(a", "expected `)`"), ("zzz", "unknown atomic proposition 'zzz'"),
                       ("a $ b", "unexpected character at position 2")]:
        with pytest.raises(ValueError, match=re.escape(words)):
            label_from_str(bdd, bad)


# ---------------------------------------------------------------------------------------
# DOT and SVG


def test_dot_has_every_state_and_edge():
    aut = translate("a U (b & X c)")
    dot = to_dot(aut)
    assert dot.startswith('digraph "automaton" {') and dot.endswith("}\n")
    assert f"  I -> {aut.initial}\n" in dot
    for q in range(aut.num_states):
        assert re.search(rf"^  {q} \[label=<{q}<br/>", dot, re.M), q
    edges = re.findall(r"^  (\d+) -> (\d+) \[label=\"([^\"]*)\"\]$", dot, re.M)
    assert len(edges) == sum(len(out) for out in aut.edges)
    expected = [(str(q), str(d), label_to_str(aut.bdd, label))
                for q, out in enumerate(aut.edges) for label, d in out]
    assert edges == expected
    # Büchi: the accepting states are double circles; names are HTML-escaped.
    accepting = [q for q in range(aut.num_states) if 0 in aut.marks[q]]
    assert dot.count('shape="doublecircle"') == len(accepting) > 0
    assert "b &amp; X c" in dot
    assert "[Buchi]" in dot


def test_dot_shows_marks_as_coloured_balls():
    aut = from_hoa(PARITY_FGA_OR_GFB)
    dot = to_dot(aut, name="FGa | GFb")
    assert dot.startswith('digraph "FGa | GFb" {')
    assert "doublecircle" not in dot
    assert re.search(r'^  0 \[label=<0<br/>saw b<br/><font color="#[0-9A-F]{6}">\u2776</font>>\]',
                     dot, re.M)
    assert re.search(r'^  1 \[label=<1<br/>saw !a &amp; !b<br/><font color="#[0-9A-F]{6}">'
                     "\u24ff</font>>\\]", dot, re.M)
    assert "Fin(2) &amp; (Inf(1) | Fin(0))" not in dot  # the title is a plain string
    assert 'label="FGa | GFb\\nFin(2) & (Inf(1) | Fin(0))\\n[parity max odd 3]"' in dot
    assert '  2 -> 0 [label="b"]' in dot and '  2 -> 1 [label="!a & !b"]' in dot


def test_dot_quotes_odd_names():
    aps = ('say "hi"',)
    bdd = new_manager(aps)
    aut = Automaton(aps, bdd, 1, 0, [[(bdd.var(aps[0]), 0)]], Acceptance.all(),
                    state_names=["<&>"])
    dot = to_dot(aut)
    assert '0 -> 0 [label="\\"say \\\\\\"hi\\\\\\"\\""]' in dot
    assert "&lt;&amp;&gt;" in dot


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz `dot` is not installed")
def test_svg_with_graphviz():
    svg = to_svg(translate("G a"))
    assert "<svg" in svg and "</svg>" in svg
    assert repr_svg(translate("F a")).count("<svg") == 1


def fake_dot(tmp_path, script):
    path = tmp_path / "dot"
    path.write_text("#!/bin/sh\n" + script)
    path.chmod(path.stat().st_mode | stat.S_IEXEC)


def test_svg_runs_dot_from_path(tmp_path, monkeypatch):
    # A stand-in `dot` that counts the lines it is given.
    fake_dot(tmp_path, 'n=0\nwhile read -r line; do n=$((n+1)); done\n'
             'echo "<svg lines=$n>$1</svg>"\n')
    monkeypatch.setenv("PATH", str(tmp_path))
    aut = translate("G a")
    lines = len(to_dot(aut).splitlines())
    assert to_svg(aut) == f"<svg lines={lines}>-Tsvg</svg>\n"
    assert repr_svg(aut) == to_svg(aut)


def test_svg_reports_a_failing_dot(tmp_path, monkeypatch):
    fake_dot(tmp_path, 'echo "syntax error in line 1" >&2\nexit 3\n')
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(RuntimeError, match="exit code 3: syntax error in line 1"):
        to_svg(translate("G a"))


def test_svg_without_dot(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # an empty directory
    with pytest.raises(GraphvizNotFound, match="Graphviz's `dot` program"):
        to_svg(translate("G a"))
    assert repr_svg(translate("G a")) is None


# ---------------------------------------------------------------------------------------
# networkx


def test_networkx_graph():
    aut = from_hoa(PARITY_FGA_OR_GFB)
    g = to_networkx(aut)
    assert g.number_of_nodes() == 3 and g.number_of_edges() == 9
    assert g.graph["aps"] == ("a", "b") and g.graph["acceptance"] == aut.acceptance
    assert g.nodes[2] == {"initial": True, "marks": frozenset(), "name": "saw a & !b"}
    assert g.nodes[0]["marks"] == {1} and not g.nodes[0]["initial"]
    for q, out in enumerate(aut.edges):
        for i, (label, dst) in enumerate(out):
            data = g.edges[q, dst, i]
            assert set(data) == {"label"}
            assert label_from_str(aut.bdd, data["label"]) == label
    assert g.edges[0, 1, 1]["label"] == "!a & !b"


def test_networkx_on_translated_automata():
    for text in ("G a", "a U b", "F(a & X b) | G c", "true"):
        aut = translate(text)
        g = to_networkx(aut)
        assert g.number_of_nodes() == aut.num_states
        assert g.number_of_edges() == sum(len(out) for out in aut.edges)
        assert [q for q, init in g.nodes(data="initial") if init] == [aut.initial]
        assert all(g.nodes[q]["name"] == aut.state_names[q] for q in g)


# ---------------------------------------------------------------------------------------
# JSON


def test_json_document():
    aut = from_hoa(PARITY_FGA_OR_GFB)
    doc = json.loads(to_json(aut))
    assert doc["format"] == "mas_bdd.automaton" and doc["version"] == 1
    assert doc["aps"] == ["a", "b"] and doc["initial"] == 2
    assert doc["acceptance"] == {"kind": "parity max odd", "num_sets": 3}
    assert doc["states"][0] == {"id": 0, "name": "saw b", "marks": [1]}
    assert doc["edges"][:2] == [{"from": 0, "to": 0, "label": "b"},
                                {"from": 0, "to": 1, "label": "!a & !b"}]
    assert_same_automaton(aut, from_json(to_json(aut)))


@pytest.mark.parametrize("acceptance", ACCEPTANCES, ids=str)
def test_json_round_trip_preserves_language(acceptance):
    rng = random.Random(f"json {acceptance}")
    for _ in range(5):
        aps = rng.choice([("a", "b"), ("a", "b", "c d"), ()])
        aut = random_automaton(rng, acceptance, aps=aps, complete=rng.random() < 0.5)
        back = from_json(to_json(aut))
        assert_same_automaton(aut, back)
        assert_same_language(aut, back, rng, aps)


def test_json_round_trip_of_translated_automata():
    rng = random.Random(3)
    for text in ("G a", "a U b", "F(a & X b) | G c", "!(a W b)", "false"):
        aut = translate(text)
        back = from_json(to_json(aut))
        assert_same_automaton(aut, back)
        assert_same_language(aut, back, rng, aut.aps)
        for q in range(aut.num_states):
            for (u, _), (v, _) in zip(aut.edges[q], back.edges[q], strict=True):
                assert same_function(aut.bdd, u, back.bdd, v, aut.aps)


def edited(change):
    doc = json.loads(to_json(translate("a U b")))
    change(doc)
    return json.dumps(doc)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("{", "not JSON"),
        ("[]", "the document has no field 'format'"),
        (edited(lambda d: d.update(format="other")), "expected format 'mas_bdd.automaton'"),
        (edited(lambda d: d.pop("aps")), "no field 'aps'"),
        (edited(lambda d: d.update(aps=[1])), "aps must be a list of strings"),
        (edited(lambda d: d["acceptance"].update(kind="Rabin")), "unknown acceptance kind"),
        (edited(lambda d: d["acceptance"].update(num_sets=2)), "Buchi acceptance uses 1"),
        (edited(lambda d: d["states"][1].update(id=5)), "states[1].id must be 1"),
        (edited(lambda d: d["states"][1].update(marks=["x"])), "states[1].marks must be"),
        (edited(lambda d: d["states"][1].update(name=3)), "states[1].name must be str"),
        (edited(lambda d: d["edges"][2].update(label="a &")), "label 'a &'"),
        (edited(lambda d: d["edges"][2].update(label="c")), "unknown atomic proposition 'c'"),
        (edited(lambda d: d["edges"][2].update(to=9)), "goes to state 9"),
        (edited(lambda d: d["edges"][2].update({"from": -1})), "edges[2].from is -1"),
        (edited(lambda d: d.update(initial=True)), "initial must be int"),
        (edited(lambda d: d.update(states=[], edges=[])), "num_states must be a positive"),
    ],
)
def test_json_errors(text, words):
    with pytest.raises(ValueError, match=re.escape(words)):
        from_json(text)


def test_json_keeps_parity_marks_and_names():
    bdd = new_manager(["a"])
    a = bdd.var("a")
    aut = Automaton(("a",), bdd, 2, 1, [[(a, 1), (~a, 0)], [(bdd.true, 0)]],
                    Acceptance(K.PARITY_MIN_ODD, 3), [{0, 2}, ()], state_names=["", 'x "y"'])
    back = from_json(to_json(aut))
    assert_same_automaton(aut, back)
