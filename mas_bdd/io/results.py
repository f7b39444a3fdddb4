"""Result records: the ``summary.json`` of a run, built from a synthesis result."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mas_bdd.mas import STEPS, Result
from mas_bdd.sim import Simulation


def summary(result: Result, sim: Simulation | None, spec: str) -> dict[str, Any]:
    """The fields a user reads after a run (times in seconds)."""
    c = result.controller
    out: dict[str, Any] = {
        "spec": spec,
        "method": result.method.value,
        "agents": [a.name for a in result.problem.agents],
        "realizable": result.realizable,
        "gamma": result.problem.gamma,
        "eta": {a.name: list(a.grid.eta) for a in result.problem.agents},
        "layout": result.layout.value,
        "reordering": result.ctx.reordering,
        "times": {**{s: round(result.times[s], 6) for s in STEPS},
                  "total": round(result.times["total"], 6)},
        "controller": None if c is None else {
            "size": c.size(), "domain": c.domain_size(), "bdd_nodes": c.bdd_nodes,
        },
        "simulation": None if sim is None else {
            "steps": sim.steps,
            "min_distance": None if sim.min_distance == float("inf") else sim.min_distance,
            "reached": sim.reached,
            "obstacle_hits": sim.obstacle_hits,
            "visits": sim.visits,
        },
        "backend": result.ctx.backend_name,
    }
    if result.ordering is not None:
        o = result.ordering
        out["sequential"] = {
            "condition": o.condition.value, "order": list(o.order),
            "orders_tried": [list(t) for t in o.tried],
            "plans": [{"agent": p.name, "prefix": p.prefix, "period": p.period,
                       "clock": p.clock, "widest_tube": p.widest} for p in o.plans],
        }
    if not result.realizable:
        out["failed_step"] = result.failed_step
        out["message"] = result.message
    return out


def write_json(path: Path, data: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
