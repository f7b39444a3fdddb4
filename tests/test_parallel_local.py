"""Step 1 of the proposed method in worker processes (``synthesize(workers=K)``): the
local controllers come back through DDDMP and equal the sequential ones node for node in
one manager, the results are the sequential results (unrealisable ones included), and
whatever cannot go to a worker is solved in the parent.

The full comparison on paper-3-agents (its step 3 takes about 30 s per run) runs with
``MAS_BDD_SLOW_TESTS=1``; without it, paper-3-agents is compared on step 1 only, which
is what the workers change."""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import shutil
from pathlib import Path

import pytest
from spec_edits import SPECS, altered

from mas_bdd.abstraction import Continuous
from mas_bdd.cli import main
from mas_bdd.io import load_spec
from mas_bdd.mas import STEPS, Layout, Problem, synthesize
from mas_bdd.mas import local as local_mod
from mas_bdd.mas.setup import Clock, build_agents, translate_tasks
from mas_bdd.progress import Reporter
from mas_bdd.symbolic import Context
from mas_bdd.synthesis import ControllerKind

pytestmark = pytest.mark.skipif(Context().backend_name != "dd.cudd",
                                reason="workers send BDDs as DDDMP, which needs dd.cudd")

MODELS = Path(__file__).parent / "models" / "user_models.py"
T1 = "t1 = [[8.5, 10.5], [8.5, 10.5]]"
T2 = "t2 = [[-0.5, 1.5], [8.5, 10.5]]"
# a region inside one cell labels no cell (inner approximation): F t can never hold
NO_T1 = (T1, "t1 = [[8.6, 9.4], [8.6, 9.4]]")
NO_T2 = (T2, "t2 = [[0.6, 1.4], [8.6, 9.4]]")


def step_one(problem: Problem, workers: int, kind=ControllerKind.PERMISSIVE,
             layout=Layout.AGENTS, ctx: Context | None = None):
    """The local relations of step 1 on ``ctx`` (set up there once)."""
    clock = Clock(Reporter(None))
    tasks = translate_tasks(problem, clock)
    products, initial, _ = build_agents(problem, tasks, clock, ctx, layout)
    return local_mod.local_controllers(problem, tasks, products, initial, ctx, kind, layout,
                                       clock, None, workers)


def same_local_relations(problem: Problem, **kw) -> None:
    ctx = Context()
    one = step_one(problem, 1, ctx=ctx, **kw)
    two = step_one(problem, 2, ctx=ctx, **kw)  # declares nothing new: same variables
    assert len(one) == len(two) == len(problem.agents)
    for a, b in zip(one, two, strict=True):
        assert a is not None and a != ctx.false
        assert a == b  # the same node of one manager: the same function


@pytest.mark.parametrize("spec", ["paper-2-agents", "paper-3-agents"])
def test_local_relations_equal_the_sequential_ones(spec):
    same_local_relations(load_spec(SPECS / f"{spec}.toml"))


def test_local_relations_with_memory_progress_and_interleaved_layout():
    # Büchi tasks (a local memory, projected out in the worker as in the parent), the
    # progress kind of controller and the other variable order
    patrol = load_spec(SPECS / "patrol-2-agents.toml")
    same_local_relations(patrol)
    same_local_relations(patrol, kind=ControllerKind.PROGRESS)
    same_local_relations(load_spec(SPECS / "paper-3-agents.toml"), layout=Layout.INTERLEAVED)


def same_result(problem: Problem, workers: int, **kw):
    one = synthesize(problem, "proposed", **kw)
    many = synthesize(problem, "proposed", workers=workers, **kw)
    assert set(many.times) == {*STEPS, "total"}
    assert (many.realizable, many.failed_step, many.message) == (
        one.realizable, one.failed_step, one.message)
    if one.realizable:
        for attr in ("size", "domain_size"):
            assert getattr(many.controller, attr)() == getattr(one.controller, attr)()
        assert many.controller.bdd_nodes == one.controller.bdd_nodes
        # the composed system of step 2: the local controllers and the kept pairs
        src, dst = many.ctx.bdd, one.ctx.bdd
        for a, b in zip(many.game.constraints, one.game.constraints, strict=True):
            assert src.copy(a, dst) == b
    return one, many


@pytest.mark.parametrize("workers", [2, 8])  # 8: capped at the two agents
def test_paper_2_agents_same_controller(workers):
    one, many = same_result(load_spec(SPECS / "paper-2-agents.toml"), workers)
    assert one.realizable and one.controller.size() == many.controller.size()


@pytest.mark.skipif(os.environ.get("MAS_BDD_SLOW_TESTS") != "1",
                    reason="about a minute: set MAS_BDD_SLOW_TESTS=1")
def test_paper_3_agents_same_controller():
    one, _ = same_result(load_spec(SPECS / "paper-3-agents.toml"), 2)
    assert one.realizable


@pytest.mark.parametrize(("edits", "agent"), [((NO_T2,), "a2"), ((NO_T1,), "a1"),
                                              ((NO_T1, NO_T2), "a1")])
def test_unrealisable_local_task_same_failure(tmp_path, edits, agent):
    # the first agent in order whose start is outside its local domain, as sequentially
    one, many = same_result(load_spec(altered(tmp_path, *edits)), 2)
    assert not many.realizable and many.controller is None
    assert many.failed_step == "local"
    assert many.message.startswith(f"agent {agent!r}: its initial state is outside")


def test_autoref_solves_sequentially(monkeypatch):
    problem = load_spec(SPECS / "paper-2-agents.toml")

    def no_pool(*args, **kwargs):
        raise AssertionError("no process pool without DDDMP")

    monkeypatch.setattr(local_mod, "ProcessPoolExecutor", no_pool)
    r = synthesize(problem, "proposed", ctx=Context(backend="autoref"), workers=2)
    assert r.realizable and r.ctx.backend_name == "dd.autoref"
    assert r.controller.size() == synthesize(problem, "proposed").controller.size()


def test_an_unpicklable_agent_is_solved_here(monkeypatch):
    problem = load_spec(SPECS / "paper-2-agents.toml")
    a = problem.agents[0]
    # a continuous model with lambdas, which pickle cannot send to a process
    drift = Continuous(lambda x, u: u + 0 * x, lambda u: 0 * u[..., None], 1.0, 2, 2)
    problem = dataclasses.replace(problem, agents=(dataclasses.replace(a, dynamics=drift),
                                                   *problem.agents[1:]))
    monkeypatch.setattr(local_mod, "ProcessPoolExecutor", None)  # not even started
    one = synthesize(problem, "proposed")
    many = synthesize(problem, "proposed", workers=2)
    assert one.realizable and many.controller.size() == one.controller.size()


def test_a_model_the_workers_cannot_import_is_solved_here(tmp_path, caplog):
    # user_models is imported from the spec's folder, which the workers do not search
    shutil.copy(MODELS, tmp_path / "user_models.py")
    spec = altered(tmp_path, ('dynamics = "single_integrator"',
                              'dynamics = { type = "python", f = "user_models:drift", '
                              'growth = "user_models:drift_bound", tau = 1.0, '
                              'substeps = 2 }'))
    with caplog.at_level(logging.INFO, logger=local_mod.__name__):
        one, many = same_result(load_spec(spec), 2)
    assert one.realizable
    assert sum("solved here" in m for m in caplog.messages) == 2


def test_workers_must_be_positive():
    problem = load_spec(SPECS / "paper-2-agents.toml")
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="workers"):
            synthesize(problem, workers=bad)


def test_cli_workers(tmp_path, capsys):
    spec = SPECS / "paper-2-agents.toml"
    assert main(["run", str(spec), "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err
    assert main(["run", str(spec), "--workers", "2", "--quiet", "--out",
                 str(tmp_path / "out")]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["controller"]["size"] == synthesize(load_spec(spec)).controller.size()
