"""Agents on a ring swapping to their antipodes past a central obstacle, on an S × S arena.

The arena has S × S unit cells with centres 0..S−1 in x and y (S = 21: centres 0..20).
Its centre is c = (S − 1)/2; N agents start at the cell centres nearest to N points evenly
spaced on the circle of radius c − inset around it (the first at angle 0), and each is to
reach the box ``antipode ± target_half``, its start reflected through the centre.  The
obstacle is the square ``c ± (k + 0.4)`` with k = max(1, round(radius / 9)) cells: the
2k + 1 central cells in each direction (2k + 2 for an even S), one at the radius 9 of
S = 21, growing with the arena.  The targets keep their size, so neighbours' targets on a
dense ring stay apart.  ``ring-swap`` (:func:`ring_swap`) is this on the paper's
single-integrator cells.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from mas_bdd.io.families.common import (
    GAP_WHY,
    MAX_SIZE,
    MIN_GAP,
    FamilyError,
    agent_count,
    clash,
    gap,
    integer,
    planar_arena,
    spec_text,
    square,
    vector,
    vectors,
)

SIZE = 21  # ring-swap's default arena side: cell centres 0..20, the paper's scale


@dataclass(frozen=True)
class Ring:
    """The geometry of a ring family on an S × S arena."""

    size: int  # S: cells per side, centres 0..S−1
    inset: int  # cells between the ring and the arena's border
    least: float  # the least ∞-distance between two starts (so between two targets)
    target_half: float  # a target is its antipode ± this
    lane: int  # free cells at least between a target (so a start) and the obstacle

    @property
    def centre(self) -> float:
        return (self.size - 1) / 2

    @property
    def radius(self) -> float:
        return self.centre - self.inset

    @property
    def obstacle(self) -> tuple[float, float]:
        """The central obstacle's interval in x and in y."""
        half = max(1, math.floor(self.radius / 9 + 0.5)) + 0.4
        return round(self.centre - half, 1), round(self.centre + half, 1)

    def points(self, agents: int) -> list[tuple[int, int]]:
        """Cell centres nearest to ``agents`` points evenly spaced on the circle."""
        def near(v: float) -> int:
            return math.floor(v + 0.5)

        c, r = self.centre, self.radius
        return [(near(c + r * math.cos(2 * math.pi * k / agents)),
                 near(c + r * math.sin(2 * math.pi * k / agents))) for k in range(agents)]

    def antipode(self, p: tuple[int, int]) -> tuple[int, int]:
        """``p`` reflected through the centre: a cell centre again."""
        return round(2 * self.centre - p[0]), round(2 * self.centre - p[1])

    def problem(self, agents: int) -> str | None:
        """Why ``agents`` starts do not fit, or None."""
        starts = self.points(agents)
        found = clash(starts, self.least)
        if found is not None:
            i, j, d = found
            return (f"a{i + 1} and a{j + 1} would start at {starts[i]} and {starts[j]}, "
                    f"∞-distance {d:g} < {self.least:g} ({GAP_WHY[self.least]})")
        room = self.obstacle[1] - self.centre + self.target_half + self.lane
        for k, p in enumerate(starts, 1):
            if gap(p, (self.centre, self.centre)) < room:
                return (f"a{k}'s target around {self.antipode(p)} would leave fewer than "
                        f"{self.lane} free cell(s) between it and the central obstacle")
        return None

    def capacity(self) -> int:
        """The largest M such that every ring of 2..M agents fits (1: none fits)."""
        return _capacity(self)

    def starts(self, agents: int) -> list[tuple[int, int]]:
        """The agents' start cells, refused (naming why) when they do not fit."""
        agents = agent_count(agents)
        cells = self.size ** 2
        if agents > cells:
            raise FamilyError(f"--agents: {agents} agents are more than the {cells} cells "
                              f"of the arena; at most {self.capacity()} agents fit on the "
                              "ring")
        why = self.problem(agents)
        if why is not None:
            raise FamilyError(f"--agents: {agents} agents do not fit on the ring of the "
                              f"{self.size} × {self.size} arena: {why}; at most "
                              f"{self.capacity()} agents fit (a larger --size holds more)")
        return self.points(agents)


@functools.cache
def _capacity(ring: Ring) -> int:
    n = 1
    while n + 1 <= ring.size ** 2 and ring.problem(n + 1) is None:
        n += 1
    return n


def ring_of(size: object, inset: int, least: float, target_half: float, lane: int) -> Ring:
    """The ring on an arena of side ``size`` (checked: at most :data:`MAX_SIZE`, and
    large enough for 2 agents)."""
    size = integer(size, "size", 1)
    smallest = _smallest(inset, least, target_half, lane)
    if not smallest <= size <= MAX_SIZE:
        raise FamilyError(f"--size must be from {smallest} to {MAX_SIZE} (a smaller arena "
                          f"holds no ring of 2 agents around the obstacle), got {size}")
    return Ring(size, inset, least, target_half, lane)


@functools.cache
def _smallest(inset: int, least: float, target_half: float, lane: int) -> int:
    """The least arena side whose ring holds 2 agents."""
    return next(s for s in range(2 * inset + 1, MAX_SIZE + 1)
                if Ring(s, inset, least, target_half, lane).problem(2) is None)


RING_SWAP = dict(inset=1, least=MIN_GAP, target_half=1.5, lane=1)  # radius 9 at S = 21


def ring_capacity(size: int = SIZE) -> int:
    """The largest M such that every ring-swap of 2..M agents fits an S × S arena."""
    return ring_of(size, **RING_SWAP).capacity()


def ring_swap(agents: int, size: int = SIZE) -> str:
    """TOML text of ring-swap with ``agents`` agents on a ``size`` × ``size`` arena;
    raises :class:`FamilyError` for fewer than 2 agents, a size out of range, or more
    agents than fit with starts d + L·η/2 apart."""
    ring = ring_of(size, **RING_SWAP)
    starts = ring.starts(agents)
    option = "" if size == SIZE else f" --size {size}"
    c, obstacle = ring.centre, ring.obstacle
    regions = [("obs", vectors(obstacle, obstacle))]
    regions += [(f"t{k}", square(ring.antipode(p), ring.target_half))
                for k, p in enumerate(starts, 1)]
    return spec_text(
        [f"Generated by `mas-bdd gen ring-swap --agents {agents}{option}`: agents evenly "
         "spaced on the circle",
         f"of radius {ring.radius:g} around ({c:g}, {c:g}) swap to their antipodes past a "
         "central obstacle."],
        f"ring-swap-{agents}-agents" + ("" if size == SIZE else f"-{size}x{size}"),
        planar_arena(size), regions,
        [(vector(p), f"F t{k} & G !obs") for k, p in enumerate(starts, 1)])
