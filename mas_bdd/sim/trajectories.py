"""A closed-loop run as data: ``trajectories.csv``, one row per (instant, agent).

Columns: ``step``, ``agent``, the state coordinates ``x0 … x{n-1}`` (empty beyond an
agent's own dimensions), ``q`` (the agent's automaton state after reading that state),
``input`` (the index of the input applied from that state; empty at the last instant) and
its vector ``u0 … u{m-1}``.  Floats are written in full (``repr``), so the file reads
back to the simulated values.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from mas_bdd.files import write_text
from mas_bdd.mas import Problem
from mas_bdd.sim.closed_loop import Simulation


def _cell(v: float) -> str:
    return "" if np.isnan(v) else repr(float(v))


def trajectory_csv(problem: Problem, sim: Simulation) -> str:
    """The CSV text of ``sim`` (see the module docstring)."""
    width = sim.states.shape[2]
    inputs = max(np.shape(a.inputs)[1] for a in problem.agents)
    out = io.StringIO()
    rows = csv.writer(out, lineterminator="\n")
    rows.writerow(["step", "agent", *(f"x{d}" for d in range(width)), "q", "input",
                   *(f"u{d}" for d in range(inputs))])
    for k in range(len(sim.states)):
        for i, a in enumerate(problem.agents):
            if k < sim.steps:
                index = int(sim.inputs[k, i])
                u = [repr(float(v)) for v in np.asarray(a.inputs)[index]]
                applied = [str(index), *u, *[""] * (inputs - len(u))]
            else:
                applied = [""] * (inputs + 1)
            rows.writerow([k, a.name, *(_cell(v) for v in sim.states[k, i]),
                           int(sim.memory[k, i]), *applied])
    return out.getvalue()


def write_trajectories(problem: Problem, sim: Simulation, path: Path) -> None:
    """Write :func:`trajectory_csv` to ``path`` (atomically)."""
    write_text(path, trajectory_csv(problem, sim))
