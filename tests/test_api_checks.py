"""Library calls refuse wrong arguments at the call, naming the parameter (a wrong name
lists the valid ones, a wrong type points to the function to call first); act()'s input
indices turn back into input vectors; specs that silently do less than they seem to ask
warn, and HOA files with two initial states are refused in plain words."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from mas_bdd.cli import main
from mas_bdd.io import SpecError, load_spec
from mas_bdd.mas import synthesize
from mas_bdd.sim import simulate
from mas_bdd.sim.refined import RefinedController

ROOT = Path(__file__).resolve().parent.parent
PATROL = ROOT / "specs" / "patrol-1-agent.toml"
PAPER = ROOT / "specs" / "paper-2-agents.toml"


@pytest.fixture(scope="module")
def patrol():
    problem = load_spec(PATROL)
    return problem, synthesize(problem)


@pytest.mark.parametrize(("kwargs", "kind", "words"), [
    ({"method": "fast"}, ValueError, "method must be one of 'proposed', 'monolithic', "
                                     "'sequential', got 'fast'"),
    ({"local": "lazy"}, ValueError, "local must be one of 'permissive', 'progress'"),
    ({"layout": "rows"}, ValueError, "layout must be one of 'agents', 'interleaved'"),
    ({"max_memory": "1GB"}, ValueError, "max_memory must be a positive whole number of bytes"),
    ({"max_memory": 0}, ValueError, "max_memory must be a positive whole number of bytes"),
    ({"progress": 1}, TypeError, "progress must be a callable"),
    ({"reordering": "yes"}, TypeError, "reordering must be True or False"),
])
def test_synthesize_names_the_parameter(patrol, kwargs, kind, words):
    with pytest.raises(kind, match=words):
        synthesize(patrol[0], **kwargs)


def test_synthesize_and_simulate_point_to_the_step_before(patrol):
    problem, result = patrol
    with pytest.raises(TypeError, match="takes a Problem .a spec file: load it first with "
                                        "mas_bdd.io.load_spec."):
        synthesize(str(PATROL))
    with pytest.raises(TypeError, match="takes a Problem"):
        synthesize(PATROL)
    with pytest.raises(TypeError, match=r"simulate\(\) takes the Result of "
                                        r"synthesize\(problem, ...\), got a Problem"):
        simulate(problem)


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"horizon": -5}, "horizon must be a non-negative whole number, got -5"),
    ({"seed": -1}, "seed must be a non-negative whole number, got -1"),
    ({"seed": 1.5}, "seed must be a non-negative whole number"),
    ({"max_steps": -1}, "max_steps must be"),
])
def test_simulate_names_the_parameter(patrol, kwargs, words):
    with pytest.raises(ValueError, match=words):
        simulate(patrol[1], **kwargs)


def test_act_results_become_input_vectors(patrol):
    problem, result = patrol
    refined = RefinedController.of(result)
    x = [np.asarray(problem.agents[0].initial)]
    allowed = refined.act(x)
    assert allowed
    for choice in allowed:
        (u,) = refined.inputs(choice)
        assert u.tolist() == problem.agents[0].inputs[choice[0]].tolist()
        # the input moves the agent as the dynamics say
        step = problem.agents[0].dynamics.step(x[0], u)
        assert np.allclose(step, x[0] + u)
    with pytest.raises(ValueError, match="has inputs 0..7, got 8"):
        refined.inputs((8,))
    with pytest.raises(ValueError, match="one index per agent"):
        refined.inputs((0, 1))


def test_a_loaded_controller_gives_input_vectors_too(patrol, tmp_path):
    from mas_bdd.io import load_controller, save_controller

    problem, result = patrol
    save_controller(result, tmp_path / "c.mbc", PATROL)
    loaded = load_controller(tmp_path / "c.mbc", problem, PATROL)
    x = [np.asarray(problem.agents[0].initial)]
    assert [loaded.inputs(c)[0].tolist() for c in loaded.act(x)] == [
        RefinedController.of(result).inputs(c)[0].tolist() for c in loaded.act(x)]


# --- item 5: specs that do less than asked --------------------------------------------

def test_agents_without_a_barrier_warn(tmp_path, capsys):
    text = PAPER.read_text()
    cut = text[:text.index("[barrier]")]
    path = tmp_path / "nobarrier.toml"
    path.write_text(cut)
    with pytest.warns(UserWarning, match=r"nobarrier.toml: field 'barrier': 2 agents and no "
                                         r"\[barrier\] table: nothing keeps them apart"):
        problem = load_spec(path)
    assert problem.barriers == ()
    assert main(["run", str(path), "--quiet", "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert err.startswith("mas-bdd: warning: ") and "pairs = []" in err
    path.write_text(cut + "[barrier]\npairs = []\n")  # meant: no warning, no distance needed
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_spec(path).barriers == ()
    one = tmp_path / "one.toml"
    one.write_text(PATROL.read_text())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_spec(one)  # one agent needs no barrier


TWO_STARTS = """HOA: v1
States: 2
Start: 0
Start: 1
AP: 1 "t1"
acc-name: Buchi
Acceptance: 1 Inf(0)
--BODY--
State: 0 {0}
[0] 0
[!0] 1
State: 1
[0] 0
[!0] 1
--END--
"""


def test_two_initial_states_are_named_as_such(tmp_path, capsys):
    hoa = tmp_path / "two.hoa"
    hoa.write_text(TWO_STARTS)
    spec = tmp_path / "spec.toml"
    spec.write_text(PATROL.read_text().replace('task = "G F a & G F b & G !(obs1 | obs2)"',
                                               'automaton = "two.hoa"')
                    .replace('t1', 'a').replace('"t1"', '"a"'))
    hoa.write_text(TWO_STARTS.replace('"t1"', '"a"'))
    with pytest.raises(SpecError) as e:
        load_spec(spec)
    assert "a second initial state (0 and 1); a deterministic automaton has one" in str(e.value)
    assert "line 4" in str(e.value) and "state 2" not in str(e.value)
    assert main(["automaton", str(hoa), "--format", "hoa"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "a second initial state" in err  # no state is invented
