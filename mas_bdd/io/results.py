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
            "size": c.size(), "domain": domain_cells(result), "product_states": c.domain_size(),
            "bdd_nodes": c.bdd_nodes,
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


def domain_cells(result: Result) -> int:
    """Joint cells won from every automaton state the tasks can start in there (as SCOTS
    and Dionysos count a domain); other memory may take any value.  The controller's
    domain in product states (cells with automaton states) is ``domain_size``."""
    ctx, c = result.ctx, result.controller
    if c is None:
        return 0
    start = ctx.true
    for prod in result.agents:
        start &= prod.initial_states()
    qs = [prod.q for prod in result.agents]
    cells = [v for prod in result.agents for v in prod.model.x]
    won = ctx.forall(~start | c.domain(), qs)
    rest = [v for v in c.state if v not in cells and v not in qs]
    return ctx.count(ctx.exist(won, rest), cells)


def write_json(path: Path, data: Any) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
