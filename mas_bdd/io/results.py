"""Result records: the ``summary.json`` of a run (from a synthesis result) or of a
simulation of a saved controller, written atomically."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mas_bdd.files import write_text
from mas_bdd.mas import STEPS, Problem, Result
from mas_bdd.sim import Simulation
from mas_bdd.synthesis import Controller


def _controller(c: Controller | None) -> dict[str, int] | None:
    return None if c is None else {"size": c.size(), "domain": c.domain_size(),
                                   "bdd_nodes": c.bdd_nodes}


def _simulation(sim: Simulation | None) -> dict[str, Any] | None:
    if sim is None:
        return None
    return {
        "steps": sim.steps,
        "min_distance": None if sim.min_distance == float("inf") else sim.min_distance,
        "reached": sim.reached,
        "obstacle_hits": sim.obstacle_hits,
        "visits": sim.visits,
    }


def _point(problem: Problem, spec: str, method: str) -> dict[str, Any]:
    return {"spec": spec, "method": method, "agents": [a.name for a in problem.agents],
            "gamma": problem.gamma,
            "eta": {a.name: list(a.grid.eta) for a in problem.agents}}


def summary(result: Result, sim: Simulation | None, spec: str) -> dict[str, Any]:
    """The fields a user reads after a run (times in seconds)."""
    out: dict[str, Any] = {
        **_point(result.problem, spec, result.method.value),
        "realizable": result.realizable,
        "layout": result.layout.value,
        "reordering": result.ctx.reordering,
        "times": {**{s: round(result.times[s], 6) for s in STEPS},
                  "total": round(result.times["total"], 6)},
        "controller": _controller(result.controller),
        "simulation": _simulation(sim),
        "backend": result.ctx.backend_name,
    }
    if not result.realizable:
        out["failed_step"] = result.failed_step
        out["message"] = result.message
    return out


def simulation_summary(problem: Problem, method: str, controller: Controller,
                       sim: Simulation, spec: str, controller_file: str) -> dict[str, Any]:
    """The fields of :func:`summary` for a simulation of a saved controller: no
    synthesis, so no times (None), and the controller file it was read from."""
    return {
        **_point(problem, spec, method),
        "realizable": True,
        "controller_file": controller_file,
        "times": None,
        "controller": _controller(controller),
        "simulation": _simulation(sim),
        "backend": controller.ctx.backend_name,
    }


def write_json(path: Path, data: Any) -> None:
    """``data`` as indented JSON in ``path`` (written atomically)."""
    write_text(path, json.dumps(data, indent=2) + "\n")
