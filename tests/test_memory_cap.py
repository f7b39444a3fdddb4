"""A memory cap ends a run as a result naming its step, never as a crash, and leaves
bad input an error: ``synthesize(max_memory=...)``, ``Context(max_memory=...)`` and
``mas-bdd run --memory``."""

import dataclasses
from pathlib import Path

import pytest

from mas_bdd.cli import main
from mas_bdd.io import load_spec
from mas_bdd.mas import ProblemError, synthesize
from mas_bdd.symbolic import Context

SPEC = Path(__file__).resolve().parents[1] / "specs" / "paper-2-agents.toml"
TIGHT = 20 * 2**20  # below what the monolithic product of paper-2-agents needs (~40 MiB)

pytestmark = pytest.mark.skipif(Context().backend_name != "dd.cudd",
                                reason="the cap is CUDD's")


@pytest.fixture(autouse=True)
def nothing_else_resident(monkeypatch):
    """The cap is the whole process's, and the BDD manager gets what the rest of the
    process leaves; here the rest counts as nothing, so these tests see the manager's cap
    alone whatever the test process holds (test_memory_budget.py caps fresh processes)."""
    monkeypatch.setattr("mas_bdd.budget.resident_bytes", lambda pid="self": 0)


def test_a_run_at_the_cap_is_a_result_naming_the_step():
    problem = load_spec(SPEC)
    r = synthesize(problem, "monolithic", max_memory=TIGHT)
    assert r.out_of_memory and not r.realizable and r.controller is None
    assert r.failed_step == "global"
    assert r.message.startswith("out of memory at step 'global'")
    assert r.ctx.out_of_memory()
    # the same problem without the cap is realisable: the cap, not the task, stopped it
    free = synthesize(problem, "monolithic")
    assert free.realizable and not free.out_of_memory


def test_the_cap_leaves_room_for_a_small_run_and_bad_input_stays_an_error():
    problem = load_spec(SPEC)
    r = synthesize(problem, "proposed", max_memory=2**30)
    assert r.realizable and not r.out_of_memory
    agents = (dataclasses.replace(problem.agents[0], formula="F nowhere"), *problem.agents[1:])
    broken = dataclasses.replace(problem, agents=agents)
    with pytest.raises(ProblemError):
        synthesize(broken, "proposed", max_memory=TIGHT)
    with pytest.raises(ValueError, match="max_memory must be positive"):
        Context(max_memory=0)
    with pytest.raises(ValueError, match="new context"):
        synthesize(problem, ctx=Context(), max_memory=TIGHT)


def test_cli_exit_3_with_the_step(tmp_path, capsys):
    rc = main(["run", str(SPEC), "--method", "monolithic", "--memory", str(TIGHT / 2**30),
               "--out", str(tmp_path), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 3
    assert "out of memory at step 'global'" in err
    assert main(["run", str(SPEC), "--memory", "0"]) == 2
    assert "the memory cap must be positive" in capsys.readouterr().err
