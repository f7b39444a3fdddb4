"""Tasks given as automata (HOA files) in spec files: loading, checks, synthesis.

The shipped ``specs/patrol-automaton-1-agent.toml`` patrols by a hand-written Büchi
automaton; its closed loop visits both corners again and again and never enters the
obstacle (checked on the concrete states: the automaton task has no polarity, so this
is the adversarial labelling at work).  Edited copies of its automaton give each error:
not deterministic, several marks per state, not readable, unknown atoms; an incomplete
automaton is completed with a rejecting sink.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from spec_edits import SPECS

from mas_bdd.automata import AcceptanceKind, AutomatonError, for_games, from_hoa
from mas_bdd.cli import main
from mas_bdd.io import SpecError, load_spec
from mas_bdd.ltl import holds_on_lasso, parse
from mas_bdd.mas import Method, synthesize
from mas_bdd.sim import simulate

SPEC = SPECS / "patrol-automaton-1-agent.toml"
HOA = (SPECS / "automata" / "patrol.hoa").read_text()


def copy(tmp_path: Path, hoa: str, *edits: tuple[str, str]) -> Path:
    """The shipped spec and an edited automaton, side by side in ``tmp_path``."""
    text = SPEC.read_text()
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    (tmp_path / "automata").mkdir(exist_ok=True)
    (tmp_path / "automata" / "patrol.hoa").write_text(hoa)
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


def test_shipped_automaton_means_the_patrol_formula():
    aut = from_hoa(HOA)
    f = parse("G F a & G F b & G !obs")
    rng = np.random.default_rng(0)
    for _ in range(400):
        word = [{p for p, v in zip(aut.aps, rng.random(3) < [0.4, 0.4, 0.1], strict=True) if v}
                for _ in range(int(rng.integers(1, 6)))]
        cut = int(rng.integers(0, len(word)))
        prefix, loop = word[:cut], word[cut:]
        assert aut.accepts_lasso(prefix, loop) == holds_on_lasso(f, prefix, loop)


@pytest.mark.parametrize("method", list(Method))
def test_patrol_by_automaton(method):
    problem = load_spec(SPEC)
    (agent,) = problem.agents
    assert agent.automaton is not None and agent.formula == "automaton automata/patrol.hoa"
    result = synthesize(problem, method)
    assert result.realizable, result.message
    obs = next(r for r in agent.regions if r.name == "obs")
    for seed in range(2):
        sim = simulate(result, seed=seed, horizon=300)
        assert not obs.contains(sim.states[:, 0]).any()
        for name in ("a", "b"):
            region = next(r for r in agent.regions if r.name == name)
            inside = region.contains(sim.states[:, 0])
            assert int(np.sum(inside[1:] & ~inside[:-1])) >= 5


def test_incomplete_automaton_gets_a_rejecting_sink(tmp_path):
    # drop the edges on obs: a run that meets obs dies, i.e. rejects
    hoa = HOA.replace("[2] 3\n", "").replace("complete", "")
    aut = for_games(from_hoa(hoa))
    assert aut.is_complete() and aut.num_states == 5
    assert aut.acceptance.accepts(aut.marks[4]) is False
    assert aut.step(0, {"a": True, "b": False, "obs": True}) == 4
    problem = load_spec(copy(tmp_path, hoa))
    result = synthesize(problem)
    assert result.realizable
    sim = simulate(result, seed=0, horizon=100)
    obs = next(r for r in problem.agents[0].regions if r.name == "obs")
    assert not obs.contains(sim.states[:, 0]).any()


@pytest.mark.parametrize(("hoa", "words"), [
    (HOA.replace('State: 0 "wait a"\n', 'State: 0 "wait a"\n[0] 0\n')
        .replace(" deterministic", ""),
     "not deterministic: state 0 has two edges on the letter a & !obs"),
    (HOA.replace("Acceptance: 1 Inf(0)", "Acceptance: 4 (Fin(0) & Inf(1)) | (Fin(2) & Inf(3))")
        .replace("acc-name: Buchi\n", ""), "cannot be used yet"),
    (HOA.replace("States: 4", "States: four"), "line 3, column 9"),
    (HOA.replace('"obs"', '"rock"').replace("!obs", "!rock"), "'rock', which is not a region"),
])
def test_bad_automata_name_the_field(tmp_path, hoa, words):
    path = copy(tmp_path, hoa)
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert info.value.field == "agents[0].automaton"
    assert words in str(info.value)


GBA = """HOA: v1
name: "G F a & G F b & G !obs, generalized Büchi on transitions, as Spot writes it"
States: 2
Start: 0
AP: 3 "a" "b" "obs"
acc-name: generalized-Buchi 2
Acceptance: 2 Inf(0)&Inf(1)
properties: trans-labels explicit-labels trans-acc deterministic complete
--BODY--
State: 0
[0&1&!2] 0 {0 1}
[0&!1&!2] 0 {0}
[!0&1&!2] 0 {1}
[!0&!1&!2] 0
[2] 1
State: 1
[t] 1
--END--
"""


def test_patrol_by_generalized_buchi_automaton(tmp_path):
    # two Büchi sets of one agent: the game joins them by a round-robin counter
    problem = load_spec(copy(tmp_path, GBA))
    result = synthesize(problem)
    assert result.realizable, result.message
    assert result.memory is not None
    agent = problem.agents[0]
    sim = simulate(result, seed=0, horizon=300)
    obs = next(r for r in agent.regions if r.name == "obs")
    assert not obs.contains(sim.states[:, 0]).any()
    for name in ("a", "b"):
        region = next(r for r in agent.regions if r.name == name)
        inside = region.contains(sim.states[:, 0])
        assert int(np.sum(inside[1:] & ~inside[:-1])) >= 5


def test_several_marks_per_state_are_refused(tmp_path):
    """A parity automaton (read fine) with a state in two sets: no game takes it."""
    hoa = (HOA.replace("Acceptance: 1 Inf(0)", "Acceptance: 2 Inf(0) | Fin(1)")
           .replace("acc-name: Buchi", "acc-name: parity min even 2")
           .replace('State: 2 "round done" {0}', 'State: 2 "round done" {0 1}'))
    aut = from_hoa(hoa)
    assert aut.acceptance.kind is AcceptanceKind.PARITY_MIN_EVEN and aut.marks[2] == {0, 1}
    with pytest.raises(AutomatonError, match=r"state 2 is in the acceptance sets \[0, 1\]"):
        for_games(aut)
    del aut  # no automaton alive while the spec's error is raised
    with pytest.raises(SpecError, match="at most one set per state") as info:
        load_spec(copy(tmp_path, hoa))
    assert info.value.field == "agents[0].automaton"


@pytest.mark.parametrize(("edits", "words"), [
    ([('automaton = "automata/patrol.hoa"',
       'automaton = "automata/patrol.hoa"\ntask = "G F a"')], "exactly one of task"),
    ([('automaton = "automata/patrol.hoa"', "")], "missing: give the task"),
    ([('automata/patrol.hoa"', 'automata/missing.hoa"')], "no such file"),
])
def test_task_field_errors(tmp_path, capsys, edits, words):
    path = copy(tmp_path, HOA, *edits)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and words in err and f"{path}: field 'agents[0]." in err


def test_generalized_buchi_task_beside_a_reach_task(tmp_path):
    # the local game of the patroller carries a counter; it only prunes inputs for the
    # composition, and step 3 joins the tasks with a memory of its own
    path = copy(tmp_path, GBA)
    path.write_text(path.read_text() + """
[[agents]]
name = "reacher"
initial = [10, 0]
task = "F t & G !obs"

[barrier]
distance = 2
lipschitz = 2
gamma = 0.5
pairs = "all"
""")
    box = "b = [[-0.5, 1.5], [-0.5, 1.5]]"
    path.write_text(path.read_text().replace(box, box + "\nt = [[-0.5, 1.5], [8.5, 10.5]]"))
    problem = load_spec(path)
    result = synthesize(problem)
    assert result.realizable, result.message
    sim = simulate(result, seed=1, horizon=300)
    obs = next(r for r in problem.agents[0].regions if r.name == "obs")
    assert not obs.contains(sim.states[:, 0]).any() and sim.obstacle_hits == 0
    assert sim.reached["reacher"] and sim.min_distance >= 2
    a = next(r for r in problem.agents[0].regions if r.name == "a")
    inside = a.contains(sim.states[:, 0])
    assert int(np.sum(inside[1:] & ~inside[:-1])) >= 5
