"""One run of a sweep, in this (fresh) process: ``python -m mas_bdd.bench.worker``.

The parent (:mod:`mas_bdd.bench.isolate`) writes ``{"task": …, "memory_bytes": …}`` as
JSON to standard input.  This process caps its address space (``RLIMIT_AS``) when asked,
loads the spec, synthesises (with a progress callback, and synthesize's memory cap below
the address-space cap so that the library names the step it ran out of memory in), measures
the controller, simulates, and writes lines ``MARK + json`` to standard output:
``{"event": …}`` as the run moves through its steps (so a parent that kills it knows
where it was), then ``{"result": …}`` with the run's fields.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from mas_bdd.bench.orphans import exit_with_parent
from mas_bdd.progress import ProgressEvent

MARK = "MAS-BDD-BENCH "
EVENT_INTERVAL = 0.2  # seconds between fixpoint-iteration events sent to the parent
BDD_SHARE = 0.7  # of a run's cap for synthesize's resident-memory cap (BDDs and arrays),
# below the address-space cap, which counts mapped but unused memory too


def emit(message: dict[str, Any]) -> None:
    sys.stdout.write(MARK + json.dumps(message) + "\n")
    sys.stdout.flush()


class Tracker:
    """The step the run is in, sent to the parent as it changes (iterations throttled),
    and the largest fixpoint iterate so far (``peak``, BDD nodes)."""

    def __init__(self) -> None:
        self.step: str | None = None
        self.agent: str | None = None
        self.sent = 0.0
        self.peak = 0

    def enter(self, step: str, agent: str | None = None) -> None:
        self.step, self.agent = step, agent
        emit({"event": {"step": step, "agent": agent, "peak": self.peak}})

    def __call__(self, event: ProgressEvent) -> None:
        step, agent = event.step, event.agent
        self.peak = max(self.peak, event.nodes)
        if (step, agent) != (self.step, self.agent):
            self.enter(step, agent)
            return
        now = time.monotonic()
        if now - self.sent >= EVENT_INTERVAL:
            self.sent = now
            emit({"event": {"step": step, "agent": agent, "phase": event.phase,
                            "iteration": event.iteration, "nodes": event.nodes,
                            "peak": self.peak}})


def peak_rss_mb() -> float:
    import resource

    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return rss / 2**20 if sys.platform == "darwin" else rss / 1024  # bytes / KiB


OOM_WORDS = ("out of memory", "cannot allocate memory", "failed to map segment", "bad_alloc")
"""What failures under an address-space cap say (CUDD, the C library, the loader)."""


def _out_of_memory(e: BaseException, limited: bool) -> bool:
    text = str(e).lower()
    return isinstance(e, MemoryError) or (limited and any(w in text for w in OOM_WORDS))


def _spec_path(task: dict[str, Any], tmp: Path) -> Path:
    """The spec file; its text in a temporary file where there is none (generated specs,
    or a worker on a machine that does not see the file)."""
    if task["path"] and Path(task["path"]).is_file():
        return Path(task["path"])
    path = tmp / "spec.toml"
    path.write_text(task["text"], encoding="utf-8")
    return path


def execute(task: dict[str, Any], tracker: Tracker, memory: int | None = None
            ) -> dict[str, Any]:
    """The measured fields of one run (see :data:`mas_bdd.bench.records.FIELDS`); with
    ``memory`` (bytes, the address-space cap) synthesize is capped below it, so the
    library reports the step it ran out of memory in."""
    from mas_bdd.io import load_spec, spec_error
    from mas_bdd.io.results import domain_cells
    from mas_bdd.mas import STEPS, ProblemError, synthesize, verify
    from mas_bdd.sim import simulate
    from mas_bdd.sim.refined import RefinedController

    out: dict[str, Any] = {"status": "ok", "step": None, "message": ""}
    with tempfile.TemporaryDirectory(prefix="mas-bdd-bench-") as tmp:
        tracker.enter("load")
        path = _spec_path(task, Path(tmp))
        problem = load_spec(path, gamma=task["gamma"], eta=task["eta"])
        tracker.enter("synthesis")
        cap = None if memory is None else int(memory * BDD_SHARE)
        try:
            result = synthesize(problem, task["method"], layout=task["layout"],
                                condition=task["condition"] or "keep", progress=tracker,
                                max_memory=cap, reordering=task["reordering"])
        except ProblemError as e:
            shown = task["path"] or f"{task['source']} --agents {task['agents']}"
            return {**out, "status": "error", "step": tracker.step,
                    "peak_iterate_nodes": tracker.peak or None,
                    "message": str(spec_error(shown, problem, e))}
    out.update({f"time_{k}": result.times[k] for k in (*STEPS, "total")})
    if result.ordering is not None:  # the sequential method: the orders it planned in
        out["orders"] = len(result.ordering.tried)
    out.update(peak_iterate_nodes=tracker.peak or None,
               peak_live_nodes=result.ctx.peak_live_nodes())
    if result.out_of_memory:
        return {**out, "status": "out-of-memory", "step": result.failed_step,
                "message": result.message}
    if not result.realizable:
        return {**out, "status": "unrealisable", "step": result.failed_step,
                "message": result.message}
    tracker.enter("measure")
    c = result.controller
    out.update(size=c.size(), domain=domain_cells(RefinedController.of(result)),
               product_states=c.domain_size(), bdd_nodes=c.bdd_nodes,
               safety_size=None if result.game is None else result.safety_controller().size())
    if task["simulate"]:
        tracker.enter("simulate")
        t = time.perf_counter()
        sim = simulate(result, seed=task["seed"])
        out["time_simulate"] = time.perf_counter() - t
        out["min_distance"] = None if sim.min_distance == float("inf") else sim.min_distance
        out["all_reached"] = all(sim.reached.values())
    if task["verify"]:
        tracker.enter("verify")
        v = verify(result)
        out.update(verified=v.verified, time_verify=v.seconds)
    return out


def _limit_memory(limit: int | None) -> None:
    if limit:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def main() -> None:
    exit_with_parent()  # a killed supervisor leaves no run behind
    payload = json.loads(sys.stdin.read())
    tracker = Tracker()
    try:
        _limit_memory(payload.get("memory_bytes"))
        out = execute(payload["task"], tracker, payload.get("memory_bytes"))
    except BaseException as e:  # every failure is a record; the parent sees the exit
        if isinstance(e, KeyboardInterrupt | SystemExit):
            raise
        status = ("out-of-memory" if _out_of_memory(e, bool(payload.get("memory_bytes")))
                  else "error")
        out = {"status": status, "step": tracker.step, "peak_iterate_nodes": tracker.peak or None,
               "message": f"{type(e).__name__}: {e}".strip().splitlines()[0][:500]}
    out["peak_rss_mb"] = peak_rss_mb()
    emit({"result": out})
    os._exit(0)  # skip tearing down large BDDs: the record is out


if __name__ == "__main__":
    main()
