"""``random-swap``: random box obstacles, starts and targets on an S × S arena, seeded.

The arena is the ring-swap one (S × S unit cells, centres 0..S−1, the paper's
single-integrator moves and barrier).  One draw from ``numpy.random.default_rng(seed)``:

- K obstacles, each a box of 1..:data:`OBSTACLE_MAX` cells per side anywhere on the
  arena (they may overlap), written as ``[i − 0.4, i + w − 0.6]`` so that exactly its
  cells meet it;
- N starts, one after another, uniformly among the free cells not touching an obstacle
  (their 3×3 neighbourhood is free) and at least d + L·η from every start drawn before;
- N targets, the 3×3 cells around a centre drawn the same way among the cells whose 5×5
  neighbourhood is free (the target does not touch an obstacle), at least d + L·η from
  every target drawn before, not holding the agent's own start, and reachable from it:
  a breadth-first search from the start over the free cells with the spec's moves.

A draw that runs out of places starts over with new obstacles (the generator goes on),
at most :data:`DRAWS` times, so the same arguments always give the same file.  Each
agent's task is ``F t_k & G !(o1 | o2 | …)`` (chains grouped to stay within the LTL
parser's depth).
"""

from __future__ import annotations

import math

import numpy as np

from mas_bdd.io.families.common import (
    INPUTS,
    MAX_SIZE,
    WIDE_GAP,
    FamilyError,
    agent_count,
    avoid_all,
    integer,
    planar_arena,
    spec_text,
    square,
    vector,
    vectors,
)

SIZE, OBSTACLES, SEED = 21, 4, 0  # the defaults
OBSTACLE_MAX = 4  # cells per side of an obstacle at most
DRAWS = 100  # whole arenas drawn before giving up
MIN_SIZE = 2 * math.ceil(WIDE_GAP)  # two starts d + L·η apart, and a target between


def _eroded(free: np.ndarray, reach: int) -> np.ndarray:
    """The cells whose neighbourhood of ∞-radius ``reach`` is free (outside the arena
    counts as free: the border is no obstacle)."""
    s = free.shape[0]
    padded = np.pad(free, reach, constant_values=True)
    out = np.ones_like(free)
    for dx in range(2 * reach + 1):
        for dy in range(2 * reach + 1):
            out &= padded[dx:dx + s, dy:dy + s]
    return out


def reachable(free: np.ndarray, start: tuple[int, int],
              moves: tuple[tuple[int, int], ...] = INPUTS) -> np.ndarray:
    """The free cells reachable from ``start`` with ``moves`` (a breadth-first search,
    a layer of the frontier at a time)."""
    s = free.shape[0]
    seen = np.zeros_like(free)
    seen[start] = True
    frontier = seen.copy()
    while frontier.any():
        step = np.zeros_like(free)
        for dx, dy in moves:
            src = frontier[max(0, -dx):s - max(0, dx), max(0, -dy):s - max(0, dy)]
            step[max(0, dx):s - max(0, -dx), max(0, dy):s - max(0, -dy)] |= src
        frontier = step & free & ~seen
        seen |= frontier
    return seen


def _near(cell: tuple[int, int], within: float, size: int) -> np.ndarray:
    """The cells at ∞-distance less than ``within`` from ``cell``."""
    r = math.ceil(within) - 1
    out = np.zeros((size, size), dtype=bool)
    out[max(0, cell[0] - r):cell[0] + r + 1, max(0, cell[1] - r):cell[1] + r + 1] = True
    return out


def _pick(rng: np.random.Generator, allowed: np.ndarray) -> tuple[int, int] | None:
    cells = np.argwhere(allowed)
    if not len(cells):
        return None
    i, j = cells[rng.integers(len(cells))]
    return int(i), int(j)


Arena = tuple[list[tuple[int, int, int, int]], list[tuple[int, int]], list[tuple[int, int]]]


def _draw(rng: np.random.Generator, agents: int, size: int, obstacles: int) -> Arena | None:
    """One arena: obstacles (lower cell, width, height), starts and target centres; None
    when the agents found no place."""
    boxes = []
    free = np.ones((size, size), dtype=bool)
    for _ in range(obstacles):
        w, h = (int(v) for v in rng.integers(1, OBSTACLE_MAX + 1, size=2))
        i, j = int(rng.integers(size - w + 1)), int(rng.integers(size - h + 1))
        boxes.append((i, j, w, h))
        free[i:i + w, j:j + h] = False
    allowed = _eroded(free, 1)
    starts = []
    for _ in range(agents):
        start = _pick(rng, allowed)
        if start is None:
            return None
        starts.append(start)
        allowed &= ~_near(start, WIDE_GAP, size)
    allowed = _eroded(free, 2)
    allowed[[0, -1], :] = allowed[:, [0, -1]] = False  # the 3×3 target inside the arena
    targets = []
    for start in starts:
        target = _pick(rng, allowed & reachable(free, start) & ~_near(start, 2, size))
        if target is None:
            return None
        targets.append(target)
        allowed &= ~_near(target, WIDE_GAP, size)
    return boxes, starts, targets


def random_arena(agents: int, size: int, obstacles: int, seed: int) -> tuple[Arena, int]:
    """The first arena that fits from ``seed``, and the number of draws it took."""
    rng = np.random.default_rng(seed)
    for draw in range(1, DRAWS + 1):
        arena = _draw(rng, agents, size, obstacles)
        if arena is not None:
            return arena, draw
    raise FamilyError(f"could not place {agents} agents on the {size} × {size} arena with "
                      f"{obstacles} obstacles after {DRAWS} draws; use a larger --size or "
                      "fewer --obstacles")


def random_swap(agents: int, size: int = SIZE, obstacles: int = OBSTACLES,
                seed: int = SEED) -> str:
    """TOML text of random-swap; raises :class:`FamilyError` naming the argument out of
    range, or when no arena of ``DRAWS`` draws fits the agents."""
    agents = agent_count(agents)
    size = integer(size, "size", MIN_SIZE, MAX_SIZE)
    obstacles = integer(obstacles, "obstacles", 0)
    seed = integer(seed, "seed", 0)
    most = (math.floor((size - 1) / WIDE_GAP) + 1) ** 2  # of an S × S grid, that far apart
    if agents > most:
        raise FamilyError(f"--agents: {agents} agents do not fit on the {size} × {size} "
                          f"arena: at most {most} starts lie d + L·η = {WIDE_GAP:g} apart "
                          "(use a larger --size)")
    (boxes, starts, targets), draw = random_arena(agents, size, obstacles, seed)
    names = [f"o{k}" for k in range(1, len(boxes) + 1)]
    regions = [(n, vectors(*((round(a - 0.4, 1), round(a + b - 0.6, 1)) for a, b in
                             ((i, w), (j, h)))))
               for n, (i, j, w, h) in zip(names, boxes, strict=True)]
    regions += [(f"t{k}", square(t, 1.5)) for k, t in enumerate(targets, 1)]
    safety = f" & {avoid_all(names)}" if names else ""
    return spec_text(
        [f"Generated by `mas-bdd gen random-swap --agents {agents} --size {size} "
         f"--obstacles {obstacles} --seed {seed}`:",
         "random box obstacles, starts and targets (at least d + L·η apart) on a "
         f"{size} × {size} arena, draw {draw} from the seed."],
        f"random-swap-{agents}-agents-{size}x{size}-{obstacles}-obstacles-seed-{seed}",
        planar_arena(size), regions,
        [(vector(s), f"F t{k}{safety}") for k, s in enumerate(starts, 1)])
