"""Progress events: every step reported in order, fixpoint iterations with BDD sizes,
and the same result with or without a listener; ``run --quiet`` writes nothing to
standard error."""

from collections.abc import Callable
from pathlib import Path

from mas_bdd.cli import main
from mas_bdd.io import load_spec
from mas_bdd.mas import STEPS, Result, synthesize
from mas_bdd.symbolic import BDDNode

SPEC = Path(__file__).resolve().parents[1] / "specs" / "paper-2-agents.toml"


def same_relation(a: Result, b: Result, part: Callable[[Result], BDDNode]) -> bool:
    """Whether ``part`` of two runs (two managers, the same variable names) is one set."""
    return a.ctx.bdd.copy(part(a), b.ctx.bdd) == part(b)


def test_events_cover_the_steps_and_leave_the_result_alone():
    problem = load_spec(SPEC)
    events = []
    with_events = synthesize(problem, "proposed", progress=events.append)
    without = synthesize(problem, "proposed")
    assert same_relation(with_events, without, lambda r: r.controller.relation)
    assert same_relation(with_events, without, lambda r: r.safety_controller().relation)
    steps = [e.step for e in events]
    assert steps[-1] == "done"
    assert [s for s in STEPS if s in steps] == list(STEPS)
    local = [e for e in events if e.step == "local" and e.iteration]
    assert {e.agent for e in local} == {"a1", "a2"}
    glob = [e for e in events if e.step == "global" and e.phase == "reach"]
    assert [e.iteration for e in glob] == list(range(1, len(glob) + 1))
    assert all(e.nodes >= 1 for e in glob)


def test_quiet_run_writes_no_progress(tmp_path, capsys):
    assert main(["run", str(SPEC), "--out", str(tmp_path), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
