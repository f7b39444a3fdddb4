"""What a multi-agent synthesis problem is made of, independent of any file format."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from mas_bdd.abstraction import Dynamics, Grid, Region
from mas_bdd.automata import Automaton


@dataclass(frozen=True)
class Agent:
    """One agent: its dynamics on a grid, finite inputs, local task and start.

    The task is an LTL ``formula`` or, when ``automaton`` is given, that automaton over
    the region names (``formula`` then only describes it, e.g. the file it came from).
    """

    name: str
    grid: Grid
    inputs: np.ndarray
    dynamics: Dynamics
    formula: str
    regions: tuple[Region, ...]
    initial: tuple[float, ...]
    position_dims: tuple[int, ...] = (0, 1)
    automaton: Automaton | None = None
    between_samples: bool = False  # keep out of avoided regions over [0, τ], not only at τ

    def regions_at(self, point: np.ndarray) -> dict[str, bool]:
        """Which of the agent's regions contain a concrete state."""
        return {r.name: bool(r.contains(point, self.grid.periodic)) for r in self.regions}


@dataclass(frozen=True)
class PairBarrier:
    """``B_ij(x) = ‖p_i − p_j‖∞ − d`` with Lipschitz constant ``lipschitz`` (2 for the
    ∞-norm of the joint state)."""

    first: str
    second: str
    distance: float
    lipschitz: float = 2.0


Alpha = Callable[[float], float]


@dataclass(frozen=True)
class Problem:
    """Agents, pairwise barriers and the class-K∞ function α of the barrier condition.

    ``alpha`` defaults to ``α(r) = γ·r``; any function with ``0 ≤ α(r) < r`` for
    ``r > 0`` is accepted.  ``priority`` (every agent's name once) is the order in which
    the sequential method plans the agents; None is the agents' order.
    """

    name: str
    agents: tuple[Agent, ...]
    barriers: tuple[PairBarrier, ...] = ()
    gamma: float = 0.5
    alpha: Alpha | None = field(default=None, compare=False)
    priority: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        names = [a.name for a in self.agents]
        if len(set(names)) != len(names):
            raise ValueError(f"agent names must be distinct, got {names}")
        if not 0 < self.gamma < 1:
            raise ValueError(f"gamma must lie in (0, 1), got {self.gamma}")
        for b in self.barriers:
            for n in (b.first, b.second):
                if n not in names:
                    raise ValueError(f"barrier names unknown agent {n!r}")
            if b.first == b.second:
                raise ValueError(f"a barrier needs two different agents, got {b.first!r} twice")
        if self.priority is not None:
            check_priority(self.priority, names)

    def alpha_fn(self) -> Alpha:
        if self.alpha is not None:
            return self.alpha
        gamma = self.gamma
        return lambda r: gamma * r

    def agent(self, name: str) -> Agent:
        for a in self.agents:
            if a.name == name:
                return a
        raise KeyError(name)

    def with_gamma(self, gamma: float) -> Problem:
        return dataclasses.replace(self, gamma=gamma, alpha=None)


def check_priority(priority: Sequence[str], names: Sequence[str]) -> None:
    """A priority order must name every agent exactly once (ValueError says how not)."""
    unknown = [n for n in priority if n not in names]
    if unknown:
        raise ValueError(f"priority names {unknown[0]!r}, which is not an agent (agents: "
                         f"{', '.join(names)})")
    twice = sorted({n for n in priority if list(priority).count(n) > 1})
    if twice:
        raise ValueError(f"priority names {twice[0]!r} more than once")
    missing = [n for n in names if n not in priority]
    if missing:
        raise ValueError(f"priority leaves out {', '.join(map(repr, missing))}: it must "
                         "name every agent once")


def all_pairs(
    names: Sequence[str], distance: float, lipschitz: float = 2.0
) -> tuple[PairBarrier, ...]:
    """One barrier for every unordered pair of agents."""
    return tuple(
        PairBarrier(a, b, distance, lipschitz)
        for k, a in enumerate(names)
        for b in names[k + 1 :]
    )
