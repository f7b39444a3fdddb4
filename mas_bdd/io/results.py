"""Result records: the ``summary.json`` of a run (from a synthesis result) or of a
simulation of a saved controller, written atomically."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mas_bdd.files import write_text
from mas_bdd.mas import STEPS, Problem, Result
from mas_bdd.sim import Simulation
from mas_bdd.sim.refined import RefinedController
from mas_bdd.synthesis.product import first_states


def _controller(refined: RefinedController) -> dict[str, int]:
    """Sizes: allowed (state, input) pairs, the domain in cells (see
    :func:`domain_cells`), product states (the controller's domain with automaton states
    and memory) and BDD nodes."""
    c = refined.controller
    return {"size": c.size(), "domain": domain_cells(refined),
            "product_states": c.domain_size(), "bdd_nodes": c.bdd_nodes}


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
        "controller": (None if result.controller is None
                       else _controller(RefinedController.of(result))),
        "simulation": _simulation(sim),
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


def simulation_summary(problem: Problem, method: str, refined: RefinedController,
                       sim: Simulation, spec: str, controller_file: str) -> dict[str, Any]:
    """The fields of :func:`summary` for a simulation of a saved controller: no
    synthesis, so no times (None), and the controller file it was read from."""
    return {
        **_point(problem, spec, method),
        "realizable": True,
        "controller_file": controller_file,
        "times": None,
        "controller": _controller(refined),
        "simulation": _simulation(sim),
        "backend": refined.controller.ctx.backend_name,
    }


def domain_cells(refined: RefinedController) -> int:
    """Joint cells won from every automaton state the tasks can start in there (as SCOTS
    and Dionysos count a domain); other memory may take any value.  The controller's
    domain in product states (cells with automaton states) is ``domain_size``."""
    c = refined.controller
    ctx = c.ctx
    # ∀q₁…qₙ (∧ₖ startₖ → won) one agent at a time: startₖ holds xₖ and qₖ alone, so the
    # implications nest, and no conjunction of every agent's start is ever built
    won = c.domain()
    for a in reversed(refined.agents):
        won = ctx.forall(~first_states(ctx, a.automaton, a.q, a.atoms) | won, [a.q])
    qs = [a.q for a in refined.agents]
    cells = [v for a in refined.agents for v in a.x]
    rest = [v for v in c.state if v not in cells and v not in qs]
    return ctx.count(ctx.exist(won, rest), cells)


def write_json(path: Path, data: Any) -> None:
    """``data`` as indented JSON in ``path`` (written atomically)."""
    write_text(path, json.dumps(data, indent=2) + "\n")
