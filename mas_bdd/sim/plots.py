"""Figures like the paper's: the arena with regions and paths, and pairwise distances.

matplotlib is optional (the ``plot`` extra); :func:`available` tells whether it loads.
"""

from __future__ import annotations

import importlib.util
import itertools
from pathlib import Path

import numpy as np

from mas_bdd.abstraction import Grid
from mas_bdd.mas import Problem
from mas_bdd.sim.closed_loop import Simulation, pair_distance


def available() -> bool:
    return importlib.util.find_spec("matplotlib") is not None


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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


def plot_trajectories(problem: Problem, sim: Simulation, path: Path, avoided: set[str]) -> None:
    """Arena, regions (``avoided`` ones grey) and every agent's path (2-D positions)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 6))
    first = problem.agents[0]
    g = first.grid
    dx, dy = first.position_dims[:2]
    ax.set_xlim(g.edge[dx], g.edge[dx] + g.shape[dx] * g.eta[dx])
    ax.set_ylim(g.edge[dy], g.edge[dy] + g.shape[dy] * g.eta[dy])
    limits = (ax.get_xlim(), ax.get_ylim())
    seen = set()
    for a in problem.agents:
        for r in a.regions:
            if r.name in seen:
                continue
            seen.add(r.name)
            starts, sizes = [], []  # per plotted axis: where to draw, and the extent
            for d, (low, high) in zip(a.position_dims[:2], limits, strict=True):
                if d in r.dims:
                    k = r.dims.index(d)
                    starts.append(_copies(a.grid, d, r.lo[k]))
                    sizes.append(r.hi[k] - r.lo[k])
                else:  # the region does not constrain this axis
                    starts.append([low])
                    sizes.append(high - low)
            w, h = sizes
            for x0, y0 in itertools.product(*starts):
                ax.add_patch(plt.Rectangle((x0, y0), w, h, alpha=0.3,
                                           color="grey" if r.name in avoided else "green"))
                ax.annotate(r.name, (x0 + w / 2, y0 + h / 2), ha="center", va="center",
                            annotation_clip=True)
    for i, a in enumerate(problem.agents):
        p = _unwound(a.grid, a.position_dims[:2], sim.states[:, i][:, list(a.position_dims[:2])])
        ax.plot(p[:, 0], p[:, 1], "o-", label=a.name, markersize=3)
    ax.set_aspect("equal")
    ax.legend()
    ax.set_title(f"{problem.name}: closed-loop trajectories")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def plot_distances(problem: Problem, sim: Simulation, path: Path) -> None:
    """Pairwise ∞-distances over time, with the required distance as a line."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for b in problem.barriers:
        ax.plot(pair_distance(problem, b, sim.states), label=f"{b.first}–{b.second}")
        ax.axhline(b.distance, color="grey", linestyle="--")
    ax.set_xlabel("step")
    ax.set_ylabel("∞-distance")
    ax.legend()
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
