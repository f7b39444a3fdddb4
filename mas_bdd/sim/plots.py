"""Figures like the paper's: the arena with regions and paths, and pairwise distances.

The trajectory plot draws the first two position dimensions of each agent: obstacles
(regions a task avoids) grey, each agent's targets in its colour, each path with a start
(circle) and end (square) marker, region names above the paths.  For continuous-time
models the path between two samples is the integrated flow under the held input, not the
chord (which may seem to cut through a wall the flow goes round).  The distance plot
shows every barrier's ∞-distance over time with the required distance ``d`` and the
distance ``d + L·η_max/2`` the barrier's safe set keeps between cell centres.

matplotlib is optional (the ``plot`` extra); :func:`available` tells whether it loads.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mas_bdd.abstraction import Continuous, Grid, Region
from mas_bdd.mas import Agent, Problem
from mas_bdd.sim.closed_loop import Simulation, pair_distance
from mas_bdd.sim.figures import available, figure, save, styled

__all__ = ["available", "plot_distances", "plot_trajectories"]

FLOW_POINTS = 8  # points drawn per sampling period of a continuous-time model
OBSTACLE = "0.55"  # grey


def colours(n: int) -> list[str]:
    """One colour per agent (matplotlib's default cycle, repeated)."""
    cycle = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
             "#7f7f7f", "#bcbd22", "#17becf"]
    return [cycle[k % len(cycle)] for k in range(n)]


def _copies(grid: Grid, d: int, lo: float) -> list[float]:
    """Where to draw a region's lower edge on dimension ``d``: as given, or on a periodic
    dimension at its copy in the grid's period and the copy one period before."""
    period = grid.periodic[d]
    if period is None:
        return [lo]
    first = grid.edge[d] + np.mod(lo - grid.edge[d], period)
    return [first, first - period]


def _unwound(grid: Grid, dims: tuple[int, ...], p: np.ndarray) -> np.ndarray:
    """Positions wrapped into the grid's period on periodic dimensions, with a break
    (NaN) wherever a step crosses the seam."""
    p = np.array(p, dtype=float)
    cross = np.zeros(len(p), dtype=bool)
    for k, d in enumerate(dims):
        period = grid.periodic[d]
        if period is not None:
            p[:, k] = grid.edge[d] + np.mod(p[:, k] - grid.edge[d], period)
            cross[1:] |= np.abs(np.diff(p[:, k])) > period / 2
    return np.insert(p, np.nonzero(cross)[0], np.nan, axis=0)


Box = tuple[float, float, float, float]  # x, y, width, height


def region_boxes(agent: Agent, region: Region,
                 limits: tuple[tuple[float, float], ...]) -> list[Box]:
    """(x, y, width, height) of every copy of ``region`` in the plane of ``agent``'s
    first two position dimensions (``limits``: the axes' ranges)."""
    starts, sizes = [], []
    for d, (low, high) in zip(agent.position_dims[:2], limits, strict=True):
        if d in region.dims:
            k = region.dims.index(d)
            starts.append(_copies(agent.grid, d, region.lo[k]))
            sizes.append(region.hi[k] - region.lo[k])
        else:  # the region does not constrain this axis
            starts.append([low])
            sizes.append(high - low)
    return [(x0, y0, *sizes) for x0, y0 in itertools.product(*starts)]


def arena_limits(agent: Agent) -> tuple[tuple[float, float], ...]:
    g = agent.grid
    return tuple((float(g.edge[d]), float(g.edge[d] + g.shape[d] * g.eta[d]))
                 for d in agent.position_dims[:2])


Avoided = Mapping[str, Iterable[str]] | Iterable[str]
"""The regions each agent's task avoids (by agent name), or the same for all."""


def _avoided_by(problem: Problem, avoided: Avoided
                ) -> dict[str, set[str]]:
    if isinstance(avoided, Mapping):
        return {a.name: set(avoided.get(a.name, ())) for a in problem.agents}
    shared = set(avoided)
    return {a.name: shared for a in problem.agents}


def draw_arena(ax: Any, problem: Problem,
               avoided: Avoided) -> list[str]:
    """Axes limits, labels and regions of the arena; the agents' colours."""
    from matplotlib.patches import Rectangle

    first = problem.agents[0]
    limits = arena_limits(first)
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    dx, dy = first.position_dims[:2]
    ax.set_xlabel(f"x{dx}")
    ax.set_ylabel(f"x{dy}")
    ax.set_aspect("equal")
    palette = colours(len(problem.agents))
    avoid = _avoided_by(problem, avoided)
    drawn: set[tuple[str, str]] = set()
    named: set[tuple[str, float, float]] = set()
    for a, colour in zip(problem.agents, palette, strict=True):
        for r in a.regions:
            fill = OBSTACLE if r.name in avoid[a.name] else colour
            if (r.name, fill) in drawn:
                continue
            drawn.add((r.name, fill))
            for x0, y0, w, h in region_boxes(a, r, limits):
                ax.add_patch(Rectangle((x0, y0), w, h, alpha=0.35, linewidth=0, color=fill))
                if (r.name, x0, y0) not in named:
                    named.add((r.name, x0, y0))
                    ax.annotate(r.name, (x0 + w / 2, y0 + h / 2), ha="center", va="center",
                                annotation_clip=True, zorder=5, fontsize=9,
                                bbox={"boxstyle": "round,pad=0.15", "facecolor": "white",
                                      "alpha": 0.7, "linewidth": 0})
    return palette


def arena_figure(problem: Problem, avoided: Avoided) -> tuple[Any, Any, list[str]]:
    """A figure with one axes showing the arena (:func:`draw_arena`), and the agents'
    colours."""
    fig = figure(figsize=(6.5, 6))
    ax = fig.add_subplot()
    return fig, ax, draw_arena(ax, problem, avoided)


def flow_path(agent: Agent, states: np.ndarray, inputs: np.ndarray | None) -> np.ndarray:
    """The agent's states with, for a continuous-time model, :data:`FLOW_POINTS` points
    of the integrated flow within each sampling period (``inputs``: the indices held)."""
    dyn = agent.dynamics
    if inputs is None or not isinstance(dyn, Continuous) or len(states) < 2:
        return states
    part = dataclasses.replace(dyn, tau=dyn.tau / FLOW_POINTS,
                               substeps=max(1, math.ceil(dyn.substeps / FLOW_POINTS)))
    u = np.asarray(agent.inputs, dtype=float)[np.asarray(inputs, dtype=int)]
    points = [states[:1]]
    x = states[:-1]
    for _ in range(FLOW_POINTS - 1):
        x = part.step(x, u)
        points.append(x)
    points.append(states[1:])
    # interleave: for each step k, its FLOW_POINTS - 1 intermediate points, then x_{k+1}
    inner = np.stack(points[1:], axis=1).reshape(-1, states.shape[1])
    return np.concatenate([states[:1], inner])


def agent_path(agent: Agent, sim: Simulation, i: int, flow: bool = True) -> np.ndarray:
    """Agent ``i``'s first two position coordinates along ``sim`` (the flow between
    samples with ``flow``), wrapped on periodic dimensions."""
    states = sim.states[:, i, :agent.grid.dim]
    inputs = getattr(sim, "inputs", None)
    if flow and inputs is not None:
        states = flow_path(agent, states, inputs[:, i])
    dims = agent.position_dims[:2]
    return _unwound(agent.grid, dims, states[:, list(dims)])


@styled
def plot_trajectories(problem: Problem, sim: Simulation, path: Path,
                      avoided: Avoided) -> None:
    """Arena, regions (``avoided``, per agent or for all: grey) and every agent's path."""
    fig, ax, palette = arena_figure(problem, avoided)
    for i, (a, colour) in enumerate(zip(problem.agents, palette, strict=True)):
        p = agent_path(a, sim, i)
        ax.plot(p[:, 0], p[:, 1], "-", color=colour, linewidth=1.5, label=a.name, zorder=3)
        samples = agent_path(a, sim, i, flow=False)
        ax.plot(samples[:, 0], samples[:, 1], "o", color=colour, markersize=2.5, zorder=3)
        ax.plot(*samples[0], "o", color=colour, markersize=8, markeredgecolor="black",
                zorder=4)
        ax.plot(*samples[-1], "s", color=colour, markersize=8, markeredgecolor="black",
                zorder=4)
    ax.plot([], [], "o", color="white", markeredgecolor="black", label="start")
    ax.plot([], [], "s", color="white", markeredgecolor="black", label="end")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1), borderaxespad=0)
    ax.set_title(f"{problem.name}: closed-loop trajectories")
    save(fig, path)


@styled
def plot_distances(problem: Problem, sim: Simulation, path: Path) -> None:
    """Pairwise ∞-distances over time, with the required distance ``d`` and the
    distance ``d + L·η_max/2`` that the barrier's safe set keeps between cell centres."""
    fig = figure(figsize=(7.5, 4))
    ax = fig.add_subplot()
    index = {a.name: a for a in problem.agents}
    levels: dict[float, str] = {}
    for b in problem.barriers:
        ax.plot(pair_distance(problem, b, sim.states), label=f"{b.first}–{b.second}")
        first, second = index[b.first], index[b.second]
        eta = max([first.grid.eta[d] for d in first.position_dims]
                  + [second.grid.eta[d] for d in second.position_dims])
        levels.setdefault(b.distance, f"d = {b.distance:g} (required)")
        margin = b.distance + b.lipschitz * eta / 2
        levels.setdefault(margin, f"d + L·η_max/2 = {margin:g} (cell centres, Ŝ)")
    for (level, label), style in zip(sorted(levels.items()), itertools.cycle(("--", ":")),
                                     strict=False):
        ax.axhline(level, color="grey", linestyle=style, label=label)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("step")
    ax.set_ylabel("∞-distance")
    ax.set_title(f"{problem.name}: pairwise distances")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1), borderaxespad=0)
    save(fig, path)
