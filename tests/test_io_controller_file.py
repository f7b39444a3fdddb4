"""Controller files: a saved controller, loaded in a fresh process on a fresh BDD manager,
allows exactly the inputs the live result allows (C = Ĉ∘Q) on random concrete states,
automaton states and memory values; its automata and memory advance alike in closed
loop; the CLI simulates it; a file of another spec, or a damaged one, is a clear error."""

from __future__ import annotations

import dataclasses
import itertools
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from spec_edits import altered

from mas_bdd.cli import main
from mas_bdd.io import ControllerFileError, load_controller, load_spec, save_controller
from mas_bdd.mas import Result, synthesize
from mas_bdd.sim import simulate
from mas_bdd.sim.closed_loop import simulate_refined
from mas_bdd.sim.refined import RefinedController

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "specs" / "paper-2-agents.toml"
PATROL = ROOT / "specs" / "patrol-2-agents.toml"  # a round-robin counter as memory
STATES = 10_000

# act on every state of a JSON list, in a process that never synthesised anything
ACT = """
import json, sys
import numpy as np
from mas_bdd.io import load_controller
c = load_controller(sys.argv[1])
states = json.loads(open(sys.argv[2]).read())
out = [c.act([np.array(x) for x in s["x"]], s["q"], s["m"]) for s in states]
open(sys.argv[3], "w").write(json.dumps(out))
"""


@dataclasses.dataclass
class Saved:
    spec: Path
    result: Result
    file: Path


@pytest.fixture(scope="module", params=[PAPER, PATROL], ids=["paper", "patrol"])
def saved(request, tmp_path_factory) -> Saved:
    result = synthesize(load_spec(request.param))
    assert result.realizable, result.message
    file = tmp_path_factory.mktemp("controllers") / f"{request.param.stem}.mbc"
    save_controller(result, file, request.param)
    return Saved(request.param, result, file)


def random_states(live: RefinedController, rng: np.random.Generator, n: int) -> list[dict]:
    """Concrete joint states anywhere on the grids (any point of any cell), any automaton
    states and any memory value."""
    out = []
    for _ in range(n):
        x = [a.grid.edge + rng.uniform(0, 1, a.grid.dim) * np.multiply(a.grid.shape, a.grid.eta)
             for a in live.agents]
        q = [int(rng.integers(a.q.card)) for a in live.agents]
        m = None if live.memory is None else int(rng.integers(live.memory.var.card))
        out.append({"x": [xi.tolist() for xi in x], "q": q, "m": m})
    return out


def test_a_fresh_process_allows_what_the_live_controller_allows(saved, tmp_path):
    live = RefinedController.of(saved.result)
    assert (live.memory is not None) == (saved.spec == PATROL)
    states = random_states(live, np.random.default_rng(7), STATES)
    (tmp_path / "states.json").write_text(json.dumps(states))
    child = subprocess.Popen([sys.executable, "-c", ACT, str(saved.file), "states.json",
                              "acts.json"], cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    expected = [live.act([np.array(x) for x in s["x"]], s["q"], s["m"]) for s in states]
    _, err = child.communicate(timeout=300)
    assert child.returncode == 0, err
    assert "Traceback" not in err and "referenced" not in err, err
    got = [[tuple(u) for u in allowed] for allowed in json.loads((tmp_path / "acts.json")
                                                                 .read_text())]
    assert got == expected
    # the comparison means something: many states have inputs, and not always the same
    assert sum(map(bool, expected)) > STATES // 10
    assert len({tuple(a) for a in expected}) > 100


def test_automata_and_memory_advance_as_in_the_live_closed_loop(saved):
    loaded = load_controller(saved.file, saved.result.problem, saved.spec)
    live = simulate(saved.result, seed=3, horizon=40)
    again = simulate_refined(saved.result.problem, loaded.refined, loaded.avoided, seed=3,
                             horizon=40)
    np.testing.assert_array_equal(again.states, live.states)
    np.testing.assert_array_equal(again.inputs, live.inputs)
    np.testing.assert_array_equal(again.memory, live.memory)
    assert (again.reached, again.visits) == (live.reached, live.visits)
    # replayed along the run, the joint memory takes every value (the patrol's counter wraps)
    q, m = loaded.refined.start(list(live.states[0]))
    seen = {m}
    for k in range(live.steps):
        q, m = loaded.refined.advance(list(live.states[k]), q, m, list(live.states[k + 1]))
        assert list(q) == list(live.memory[k + 1])
        seen.add(m)
    memory = saved.result.memory
    assert seen == ({None} if memory is None else set(range(memory.var.card)))
    for a, p in zip(loaded.refined.agents, saved.result.agents, strict=True):
        aut = p.automaton
        assert (a.automaton.num_states, a.automaton.initial) == (aut.num_states, aut.initial)
        for q in range(aut.num_states):
            for values in itertools.product((False, True), repeat=len(aut.aps)):
                letter = dict(zip(aut.aps, values, strict=True))
                assert a.automaton.step(q, letter) == aut.step(q, letter)


def test_act_without_automaton_states_starts_them_from_the_concrete_state(saved):
    loaded = load_controller(saved.file)
    x0 = [np.asarray(a.initial, dtype=float) for a in saved.result.problem.agents]
    q0, m0 = loaded.refined.start(x0)
    assert q0 == tuple(saved.result.initial[p.q] for p in saved.result.agents)
    if saved.result.memory is not None:
        assert m0 == saved.result.initial[saved.result.memory.var]
    allowed = saved.result.controller.allowed_inputs(saved.result.initial)
    assert loaded.act(x0) == loaded.act(x0, q0, m0) == allowed != []


def test_act_rejects_a_state_of_the_wrong_shape(saved):
    loaded = load_controller(saved.file)
    x0 = [np.asarray(a.initial, dtype=float) for a in saved.result.problem.agents]
    with pytest.raises(ValueError, match="one state per agent"):
        loaded.act(x0[:1])
    with pytest.raises(ValueError, match="2 components"):
        loaded.act([x0[0], np.zeros(3)])
    with pytest.raises(ValueError, match="automaton states for"):
        loaded.act(x0, [0])


def run(capsys, *argv: str | Path) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Exception ignored" not in err, err
    return rc, out, err


def sim_line(out: str, method: str) -> str:
    return next(s for s in out.splitlines() if s.startswith(f"{method}: reached"))


def test_cli_saves_and_simulates_a_controller(capsys, tmp_path):
    """``simulate`` prints the table (no times: no synthesis) and the line of ``run``,
    and writes the same summary.json and files."""
    file = tmp_path / "paper.mbc"
    rc, out, err = run(capsys, "run", PAPER, "--out", tmp_path / "run", "--seed", 4,
                       "--save-controller", file)
    assert rc == 0, err
    assert out.rstrip().endswith(f"wrote {file}")
    ran = out.splitlines()
    rc, out, err = run(capsys, "simulate", PAPER, "--controller", file, "--seed", 4,
                       "--out", tmp_path / "sim")
    assert (rc, err) == (0, "")
    assert sim_line(out, "proposed") == sim_line("\n".join(ran), "proposed")
    head, row = out.splitlines()[:2]
    assert head == ran[0] and row.split()[-5:] == ran[1].split()[-5:]  # size … min dist
    assert set(row.split()[1:7]) == {"-"}  # no step was timed
    summaries = [json.loads((tmp_path / d / "summary.json").read_text()) for d in ("run", "sim")]
    assert summaries[1]["simulation"] == summaries[0]["simulation"]
    assert summaries[1]["controller"] == summaries[0]["controller"]
    assert summaries[1]["times"] is None and summaries[1]["controller_file"] == str(file)
    written = sorted(p.name for p in (tmp_path / "sim").iterdir())
    assert written == sorted(p.name for p in (tmp_path / "run").iterdir())
    rc, out, err = run(capsys, "simulate", PAPER, "--controller", file, "--seed", 4,
                       "--horizon", 3, "--out", tmp_path / "sim", "--quiet")
    assert rc == 0 and "proposed: reached {'a1': False, 'a2': False}" in out


def test_cli_simulates_a_controller_of_refined_cells(capsys, tmp_path):
    """A controller synthesised with --eta is simulated with the same --eta; without it
    the grid differs from the file's, which is named."""
    file = tmp_path / "fine.mbc"
    rc, out, err = run(capsys, "run", PAPER, "--eta", "0.5", "--quiet", "--out",
                       tmp_path / "out", "--method", "monolithic", "--save-controller", file)
    assert rc == 0, err
    line = sim_line(out, "monolithic")
    rc, out, err = run(capsys, "simulate", PAPER, "--eta", "0.5", "--controller", file,
                       "--out", tmp_path / "sim")
    assert (rc, err, sim_line(out, "monolithic")) == (0, "", line)
    rc, out, err = run(capsys, "simulate", PAPER, "--controller", file)
    assert (rc, out) == (2, "")
    assert err == (f"mas-bdd: controller file {file} was made for a different spec: it was "
                   "made with the cell width eta 0.5 for agent 'a1', and this run has 1 (give "
                   "simulate the --eta of the run that saved it)\n"), err


def test_cli_rejects_saving_two_controllers(capsys, tmp_path):
    rc, out, err = run(capsys, "run", PAPER, "--method", "both", "--save-controller",
                       tmp_path / "c.mbc")
    assert (rc, out) == (2, "")
    assert err == ("mas-bdd: --save-controller saves one controller; choose --method "
                   "proposed, monolithic or sequential\n")


def test_cli_rejects_a_controller_of_another_spec(capsys, saved, tmp_path):
    others = [PATROL if saved.spec == PAPER else PAPER]
    if saved.spec == PAPER:  # the same spec with one more comment is another text
        others.append(altered(tmp_path, ("gamma = 0.5", "gamma = 0.5  # edited")))
    with zipfile.ZipFile(saved.file) as z:
        recorded = json.loads(z.read("controller.json"))["spec_sha256"]
    for spec in others:
        rc, out, err = run(capsys, "simulate", spec, "--controller", saved.file)
        assert (rc, out) == (2, "")
        assert err.count("\n") == 1
        assert err.startswith(f"mas-bdd: controller file {saved.file} was made for a "
                              f"different spec (hash {recorded[:12]}…; {spec} hashes to "), err


def test_a_different_problem_is_named_where_it_differs(saved):
    problem = saved.result.problem
    with pytest.raises(ControllerFileError, match=r"was made for a different spec: it was "
                       r"made with gamma 0\.5, and this run has gamma 0\.25 \(give simulate "
                       r"the --gamma of the run that saved it\)"):
        load_controller(saved.file, problem.with_gamma(0.25))
    moved = dataclasses.replace(problem.agents[1], initial=(1.0, 1.0))
    other = dataclasses.replace(problem, agents=(problem.agents[0], moved))
    x, y = problem.agents[1].initial
    with pytest.raises(ControllerFileError, match=rf"made with the initial state \({x:g}, {y:g}\) "
                       rf"for agent '{moved.name}', and the spec has \(1, 1\)"):
        load_controller(saved.file, other)
    assert load_controller(saved.file, problem).method == "proposed"


def test_a_file_saved_without_its_spec_cannot_be_checked_against_one(saved, tmp_path):
    file = tmp_path / "c.mbc"
    save_controller(saved.result, file)
    assert load_controller(file, saved.result.problem).spec_sha256 is None
    with pytest.raises(ControllerFileError, match="records no spec hash"):
        load_controller(file, spec_path=saved.spec)


def test_an_unrealisable_result_has_nothing_to_save(saved, tmp_path):
    with pytest.raises(ValueError, match="unrealisable"):
        save_controller(dataclasses.replace(saved.result, controller=None), tmp_path / "c")
    assert not (tmp_path / "c").exists()


def rewrite(src: Path, dst: Path, edit) -> Path:
    """A copy of a controller file whose members ``edit`` changes (a valid zip)."""
    with zipfile.ZipFile(src) as z:
        members = {n: z.read(n) for n in z.namelist()}
    meta = json.loads(members.pop("controller.json"))
    edit(meta, members)
    with zipfile.ZipFile(dst, "w") as z:
        z.writestr("controller.json", json.dumps(meta))
        for n, data in members.items():
            z.writestr(n, data)
    return dst


def swap_bdds(meta, members):
    """Two BDDs exchanged with their hashes: each file well-formed, meanings wrong."""
    a, b = "bdd/f0.dddmp", "bdd/f1.dddmp"
    members[a], members[b] = members[b], members[a]
    bdds = meta["bdds"]
    bdds["f0"]["sha256"], bdds["f1"]["sha256"] = bdds["f1"]["sha256"], bdds["f0"]["sha256"]


def flip_a_byte(meta, members):
    data = bytearray(members["bdd/f0.dddmp"])
    data[len(data) // 2] ^= 1
    members["bdd/f0.dddmp"] = bytes(data)


@pytest.mark.parametrize(("damage", "words"), [
    (lambda m, b: b.update({"bdd/f0.dddmp": b"x"}),
     "is damaged: BDD f0 (bdd/f0.dddmp) does not match its hash"),
    (flip_a_byte, "is damaged: BDD f0 (bdd/f0.dddmp) does not match its hash"),
    (swap_bdds, "is damaged: BDD f0 (bdd/f0.dddmp) does not read back as saved"),
    (lambda m, b: m.pop("variables"),
     "is damaged: controller.json lacks 'variables' (the variables)"),
    (lambda m, b: b.pop("bdd/f2.dddmp"), "is damaged: bdd/f2.dddmp is missing"),
    (lambda m, b: m["agents"][0].update(automaton="HOA: v1\n"),
     "is damaged: the automaton of agent 0 cannot be read"),
    (lambda m, b: m["agents"][0].update(x=7), "is damaged: agent 0 cannot be read"),
    (lambda m, b: m.update(version=99), "is not a version-1 mas-bdd controller file (it "
     "says version 99)"),
])
def test_a_damaged_file_is_a_clear_error(saved, tmp_path, damage, words):
    file = rewrite(saved.file, tmp_path / "damaged.mbc", damage)
    with pytest.raises(ControllerFileError) as e:
        load_controller(file)
    assert str(e.value).startswith(f"controller file {file} ")
    assert words in str(e.value)
    assert "Error" not in str(e.value)  # plain words, no exception's repr


def test_a_truncated_or_missing_file_is_a_clear_error(capsys, saved, tmp_path):
    cut = tmp_path / "cut.mbc"
    cut.write_bytes(saved.file.read_bytes()[:5000])
    text = tmp_path / "text.mbc"
    text.write_text("not a controller\n")
    for file, words in ((cut, "is not a controller file, or is damaged: it is not a whole zip"),
                        (text, "is not a controller file, or is damaged"),
                        (tmp_path / "nothing.mbc", "does not exist")):
        rc, out, err = run(capsys, "simulate", saved.spec, "--controller", file)
        assert (rc, out) == (2, "")
        assert err.count("\n") == 1 and err.startswith(f"mas-bdd: controller file {file} "
                                                       f"{words}"), err
