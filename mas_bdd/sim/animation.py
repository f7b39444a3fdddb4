"""The closed loop as it moves: an animated GIF of the agents on the arena (matplotlib's
animation writer with Pillow), each agent with its trail and, where a barrier keeps it
apart from others, its safety square: the ∞-norm ball of radius d/2 around it (two
agents keep ‖p_i − p_j‖∞ ≥ d exactly when their squares do not overlap).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mas_bdd.files import atomic_path
from mas_bdd.mas import Problem
from mas_bdd.sim.closed_loop import Simulation
from mas_bdd.sim.figures import DPI, styled
from mas_bdd.sim.plots import Avoided, agent_path, arena_figure

MAX_FRAMES = 200  # longer runs are shown at evenly spaced instants
FPS = 8


def _radii(problem: Problem) -> dict[str, float]:
    """Half the largest required distance of each agent's barriers (0: none)."""
    out = dict.fromkeys((a.name for a in problem.agents), 0.0)
    for b in problem.barriers:
        for name in (b.first, b.second):
            out[name] = max(out[name], b.distance / 2)
    return out


def frames(steps: int, limit: int = MAX_FRAMES) -> np.ndarray:
    """The instants shown: every one, or ``limit`` evenly spaced (first and last kept)."""
    if steps + 1 <= limit:
        return np.arange(steps + 1)
    return np.unique(np.linspace(0, steps, limit).round().astype(int))


@styled
def animate(problem: Problem, sim: Simulation, path: Path,
            avoided: Avoided) -> None:
    """Write the animation of ``sim`` to ``path`` (a GIF, atomically)."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Rectangle

    fig, ax, palette = arena_figure(problem, avoided)
    radii = _radii(problem)
    samples = [agent_path(a, sim, i, flow=False) for i, a in enumerate(problem.agents)]
    trails, dots, squares = [], [], []
    for a, colour in zip(problem.agents, palette, strict=True):
        (trail,) = ax.plot([], [], "-", color=colour, linewidth=1.2, zorder=3)
        (dot,) = ax.plot([], [], "o", color=colour, markersize=7, markeredgecolor="black",
                         zorder=4, label=a.name)
        r = radii[a.name]
        square = Rectangle((0, 0), 2 * r, 2 * r, fill=True, alpha=0.15, color=colour,
                           visible=r > 0, zorder=2)
        ax.add_patch(square)
        trails.append(trail)
        dots.append(dot)
        squares.append(square)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1), borderaxespad=0)
    title = ax.set_title("")

    def instant(k: int) -> list:
        """The artists at instant ``k`` (the paths keep NaN breaks at periodic seams, so
        sample ``k`` is the ``k``-th finite point)."""
        for a, p, trail, dot, square in zip(problem.agents, samples, trails, dots, squares,
                                            strict=True):
            finite = np.flatnonzero(~np.isnan(p[:, 0]))
            end = finite[min(k, len(finite) - 1)]
            trail.set_data(p[:end + 1, 0], p[:end + 1, 1])
            x, y = p[end]
            dot.set_data([x], [y])
            r = radii[a.name]
            square.set_xy((x - r, y - r))
        title.set_text(f"{problem.name}: step {k} of {sim.steps}")
        return [*trails, *dots, *squares, title]

    instant(sim.steps)
    fig.tight_layout()  # once, for the last instant, and kept for every frame
    movie = FuncAnimation(fig, instant, frames=frames(sim.steps), blit=False)
    with atomic_path(path) as tmp:
        movie.save(tmp, writer=PillowWriter(fps=FPS), dpi=DPI * 2 // 3)
