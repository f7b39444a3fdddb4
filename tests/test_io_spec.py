"""Spec files: what loads, and what each kind of bad input says (file, field, expectation)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from spec_edits import altered

from mas_bdd.io import SpecError, load_spec, spec_error
from mas_bdd.mas import Method, synthesize
from mas_bdd.translate import TranslationError

SPECS = Path(__file__).resolve().parent.parent / "specs"


def spec_error_of(path: Path, **kwargs) -> SpecError:
    with pytest.raises(SpecError) as info:
        load_spec(path, **kwargs)
    e = info.value
    assert str(e).startswith(str(path)), str(e)
    return e


TASK1 = 'task = "F t1 & G !(obs1 | obs2)"'
AGENT2 = '[[agents]]\nname = "a2"\ninitial = [10, 0]\ntask = "F t2 & G !(obs1 | obs2)"\n'


def test_the_paper_specs_load():
    p2 = load_spec(SPECS / "paper-2-agents.toml")
    p3 = load_spec(SPECS / "paper-3-agents.toml")
    assert [a.name for a in p2.agents] == ["a1", "a2"]
    assert [a.name for a in p3.agents] == ["a1", "a2", "a3"]
    assert len(p2.barriers) == 1 and len(p3.barriers) == 3
    assert p2.gamma == p3.gamma == 0.5
    a1 = p2.agents[0]
    assert a1.grid.shape == (11, 11) and a1.inputs.shape == (8, 2)
    assert a1.initial == (0.0, 0.0) and a1.position_dims == (0, 1)
    assert {r.name for r in a1.regions} == {"t1", "obs1", "obs2"}
    assert p2.barriers[0].distance == 3 and p2.barriers[0].lipschitz == 2


def test_scalar_eta_means_the_same_width_in_every_dimension(tmp_path):
    p = load_spec(altered(tmp_path, ("eta = [1, 1]", "eta = 1")))
    assert p.agents[0].grid == load_spec(SPECS / "paper-2-agents.toml").agents[0].grid


def test_gamma_override_and_affine_dynamics(tmp_path):
    path = altered(tmp_path, ('dynamics = "single_integrator"',
                              'dynamics = { type = "affine", A = [[1, 0], [0, 1]], '
                              'B = [[1, 0], [0, 1]] }'))
    p = load_spec(path, gamma=0.25)
    assert p.gamma == 0.25
    np.testing.assert_array_equal(p.agents[0].dynamics.A, np.eye(2))
    with pytest.raises(ValueError, match=r"\(0, 1\)"):
        load_spec(path, gamma=1.0)


def test_eta_override_sets_every_grid(tmp_path):
    """The override replaces the arena's and each agent's own eta; a width that does not
    divide the bounds is an error naming the override."""
    path = altered(tmp_path, ('name = "a1"', 'name = "a1"\neta = [2, 2]'))
    p = load_spec(path, eta=0.5)
    for a in p.agents:
        assert a.grid.eta == (0.5, 0.5) and a.grid.shape == (21, 21)
        assert (a.grid.lower, a.grid.upper) == ((0.0, 0.0), (10.0, 10.0))
    with pytest.raises(SpecError, match=r"the eta override 0.3 does not fit the grid of "
                       r"agents\[0\]: .*not a whole number of cells"):
        load_spec(path, eta=0.3)
    for bad in (0, -1.0, float("nan"), True, "1"):
        with pytest.raises(ValueError, match="the eta override must be a positive number"):
            load_spec(path, eta=bad)


def test_an_agent_overrides_an_arena_field(tmp_path):
    path = altered(tmp_path, ('name = "a1"', 'name = "a1"\neta = [2, 2]'))
    p = load_spec(path)
    assert p.agents[0].grid.eta == (2.0, 2.0) and p.agents[1].grid.eta == (1.0, 1.0)
    e = spec_error_of(altered(tmp_path, ('name = "a1"', 'name = "a1"\neta = [0, 2]')))
    assert e.field == "agents[0].eta[0]"


@pytest.mark.parametrize(
    ("edits", "field", "words"),
    [
        # unknown fields, with a suggestion when one is close
        ([('name = "paper-2-agents"', 'name = "paper-2-agents"\ncolour = 1')], "colour",
         "unknown field"),
        ([('name = "paper-2-agents"', 'nmae = "paper-2-agents"')], "nmae", "did you mean 'name'"),
        ([("eta = [1, 1]", "eta = [1, 1]\nspeed = 2")], "arena.speed", "unknown field"),
        ([("initial = [0, 0]", "initial = [0, 0]\nspeed = 2")], "agents[0].speed",
         "unknown field"),
        ([("gamma = 0.5", "gamma = 0.5\ngama = 0.5")], "barrier.gama", "did you mean 'gamma'"),
        ([('dynamics = "single_integrator"',
           'dynamics = { type = "affine", A = [[1]], B = [[1]], D = 1 }')],
         "arena.dynamics.D", "unknown field"),
        # agents
        ([("[[agents]]", "[[agentz]]"), ("[[agents]]", "[[agentz]]")], "agentz",
         "did you mean 'agents'"),
        ([(f'[[agents]]\nname = "a1"\ninitial = [0, 0]\n{TASK1}\n', ""), (AGENT2, ""),
          ('pairs = "all"', "")], "agents", "at least one [[agents]] table"),
        ([('name = "a2"', 'name = "a1"')], "agents[1].name", "must be distinct"),
        ([('task = "F t2 & G !(obs1 | obs2)"', "")], "agents[1].task", "missing"),
        ([('name = "a2"', 'name = 2')], "agents[1].name", "expected a non-empty string"),
        ([("initial = [0, 0]", "initial = [0, 0, 0]")], "agents[0].initial", "expected 2 numbers"),
        ([("initial = [0, 0]", 'initial = [0, "0"]')], "agents[0].initial[1]",
         "expected a number"),
        # wrong types
        ([("distance = 3 ", 'distance = "3" ')], "barrier.distance",
         "expected a number, got the string '3'"),
        ([("lipschitz = 2", "lipschitz = true")], "barrier.lipschitz",
         "expected a number, got the boolean true"),
        ([("distance = 3 ", "# distance = 3 ")], "barrier.distance", "missing"),
        # eta
        ([("eta = [1, 1]", "eta = 0")], "arena.eta", "must be positive, got 0"),
        ([("eta = [1, 1]", "eta = -1")], "arena.eta", "must be positive, got -1"),
        ([("eta = [1, 1]", 'eta = "one"')], "arena.eta",
         "expected a positive number or a list of 2 positive numbers, got the string 'one'"),
        ([("eta = [1, 1]", "eta = [0, 1]")], "arena.eta[0]", "must be positive"),
        ([("eta = [1, 1]", "eta = [1, -1]")], "arena.eta[1]", "must be positive"),
        ([("eta = [1, 1]", "eta = [1, 1, 1]")], "arena.eta", "expected 2 numbers"),
        ([("eta = [1, 1]", "eta = 0.3")], "arena.eta", "not a whole number of cells"),
        ([("eta = [1, 1]", "eta = nan")], "arena.eta", "finite"),
        # grid, inputs, dynamics
        ([("upper = [10, 10]", "upper = [-10, 10]")], "arena.upper", "below lower"),
        ([("upper = [10, 10]", "upper = [10]")], "arena.upper", "expected 2 numbers"),
        ([("inputs = [[-2, 0], [-1, 0]", "inputs = [[-2, 0], [-1]")], "arena.inputs[1]",
          "expected 2 numbers"),
        ([("inputs = [[-2, 0], [-1, 0], [1, 0], [2, 0], [0, -2], [0, -1], [0, 1], [0, 2]]",
           "inputs = [[1, 0, 0], [0, 1, 0]]")], "arena.dynamics",
         "do not fit"),
        ([('dynamics = "single_integrator"', 'dynamics = "double_integrator"')],
         "arena.dynamics", "unknown dynamics 'double_integrator'"),
        ([('dynamics = "single_integrator"', "dynamics = 3")], "arena.dynamics",
         "expected a dynamics name or table, got 3"),
        ([('dynamics = "single_integrator"',
           'dynamics = { type = "affine", A = [[1, 0], [0, 1]] }')],
         "arena.dynamics.B", "missing"),
        ([('dynamics = "single_integrator"',
           'dynamics = { type = "affine", A = [[1, 0]], B = [[1, 0], [0, 1]] }')],
         "arena.dynamics", "square"),
        ([('dynamics = "single_integrator"', 'dynamics = { type = "linear" }')],
         "arena.dynamics.type", "expected one of 'affine', 'vehicle'"),
        ([("eta = [1, 1]", "eta = [1, 1]\nposition_dims = [true]")], "arena.position_dims",
         "distinct dimensions in 0..1"),
        ([("eta = [1, 1]", "eta = [1, 1]\nposition_dims = [0, 0]")], "arena.position_dims",
         "distinct"),
        ([("eta = [1, 1]", "eta = [1, 1]\nposition_dims = [[0]]")], "arena.position_dims",
         "distinct"),
        # regions
        ([("obs1 = [[2.6, 4.4]", "obs1 = [[4.4, 2.6]")], "regions.obs1[0]",
         "lower bound 4.4 exceeds upper bound 2.6"),
        ([("obs1 = [[2.6, 4.4], [2.6, 7.4]]", "obs1 = [[2.6, 4.4]]")], "regions.obs1",
         "has 1 intervals but agent 'a1' has 2 position dimensions"),
        ([("obs1 = [[2.6, 4.4], [2.6, 7.4]]", "obs1 = [[2.6, 4.4, 5], [2.6, 7.4]]")],
         "regions.obs1[0]", "expected 2 numbers [lo, hi]"),
        ([("obs1 = [[2.6, 4.4], [2.6, 7.4]]", 'obs1 = "left"')], "regions.obs1",
         "expected a list of [lo, hi] intervals"),
        # tasks
        ([(TASK1, 'task = "F t9 & G !(obs1 | obs2)"')], "agents[0].task",
         "names 't9', which is not a region"),
        ([(TASK1, 'task = "F t1 & G !(obs1 | "')], "agents[0].task",
         "LTL syntax error at line 1, column 18"),
        # barrier
        ([("gamma = 0.5", "gamma = 1.5")], "barrier.gamma", "must lie in (0, 1), got 1.5"),
        ([("gamma = 0.5", "gamma = 0")], "barrier.gamma", "must lie in (0, 1), got 0"),
        ([("gamma = 0.5", "gamma = 1")], "barrier.gamma", "must lie in (0, 1)"),
        ([("gamma = 0.5", 'gamma = "half"')], "barrier.gamma", "expected a number"),
        ([("distance = 3 ", "distance = -3 ")], "barrier.distance", "non-negative"),
        ([('pairs = "all"', 'pairs = [["a1", "a9"]]')], "barrier.pairs[0]",
         "expected two different agent names from 'a1', 'a2', got ['a1', 'a9']"),
        ([('pairs = "all"', 'pairs = [["a1", "a1"]]')], "barrier.pairs[0]", "two different"),
        ([('pairs = "all"', 'pairs = "some"')], "barrier.pairs", "expected \"all\""),
    ],
)
def test_bad_fields_are_named(tmp_path, edits, field, words):
    e = spec_error_of(altered(tmp_path, *edits))
    assert e.field == field
    assert f"field {field!r}" in str(e)
    assert words in e.message
    assert "\n" not in str(e) or "LTL syntax error" in str(e)


def test_ltl_syntax_error_shows_line_column_and_caret(tmp_path):
    e = spec_error_of(altered(tmp_path, (TASK1, 'task = "F t1 & G !(obs1 | "')))
    head, source, caret = str(e).split("\n")
    assert head.endswith("LTL syntax error at line 1, column 18: unexpected end of formula, "
                         "expected a formula")
    assert source == "  F t1 & G !(obs1 | "
    assert caret == "  " + " " * 17 + "^"


def test_toml_syntax_error_names_the_line(tmp_path):
    path = altered(tmp_path, ("distance = 3 ", "distance = = 3 "))
    e = spec_error_of(path)
    head, source, caret = str(e).split("\n")
    assert head == f"{path}: line 30, column 12: not valid TOML: Invalid value"
    assert source.strip().startswith("distance = = 3")
    assert caret.index("^") == source.index("= 3")


def test_unreadable_files(tmp_path):
    assert str(spec_error_of(tmp_path / "nope.toml")).endswith("no such file")
    assert "cannot read" in str(spec_error_of(tmp_path))
    bad = tmp_path / "latin1.toml"
    bad.write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    assert "not UTF-8" in str(spec_error_of(bad))


@pytest.mark.parametrize(
    ("edits", "field", "words"),
    [
        ([("initial = [10, 0]", "initial = [20, 0]")], "agents[1].initial", "outside the grid"),
        ([("initial = [0, 0]", "initial = [3, 3]")], "agents[0].initial", "region 'obs1'"),
    ],
)
def test_errors_found_by_the_pipeline_name_the_field(tmp_path, edits, field, words):
    path = altered(tmp_path, *edits)
    problem = load_spec(path)
    with pytest.raises((ValueError, TranslationError)) as info:  # ProblemError, LabellingError
        synthesize(problem, Method.PROPOSED)
    e = spec_error(path, problem, info.value)
    assert e.field == field and words in str(e)
    assert str(e).startswith(f"{path}: field {field!r}: ")


INPUTS = "inputs = [[-2, 0], [-1, 0], [1, 0], [2, 0], [0, -2], [0, -1], [0, 1], [0, 2]]"


def test_inputs_as_a_grid_over_a_box(tmp_path):
    path = altered(tmp_path, (INPUTS, "inputs = { lower = [-1, -2], upper = [1, 2], "
                                      "eta = [1, 2] }"))
    inputs = load_spec(path).agents[0].inputs
    assert inputs.shape == (9, 2)
    assert {tuple(u) for u in inputs.round(12)} == {(a, b) for a in (-1, 0, 1)
                                                    for b in (-2, 0, 2)}


@pytest.mark.parametrize(("table", "field", "words"), [
    ("{ lower = [-1, -1], upper = [1, 1] }", "arena.inputs.eta", "missing"),
    ("{ lower = [-1, -1], upper = [1, 1], eta = [0, 1] }", "arena.inputs.eta[0]",
     "must be positive"),
    ("{ lower = [-1, -1], upper = [1, 1], eta = [0.7, 1] }", "arena.inputs",
     "not a whole number"),
    ("{ lower = [-1, -1], upper = [1], eta = [1, 1] }", "arena.inputs.upper", "expected 2"),
    ("{ lower = [-1, -1], upper = [1, 1], eta = [1, 1], mu = 2 }", "arena.inputs.mu",
     "unknown field"),
])
def test_bad_input_grids_name_the_field(tmp_path, table, field, words):
    with pytest.raises(SpecError) as info:
        load_spec(altered(tmp_path, (INPUTS, f"inputs = {table}")))
    assert info.value.field == field and words in info.value.message
