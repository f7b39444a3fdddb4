"""What the spec families share: the error, the paper's barrier and planar inputs, the
checks of the family arguments, and the layout of the TOML text they write."""

from __future__ import annotations

import numbers
from collections.abc import Sequence


class FamilyError(ValueError):
    """Family arguments that give no spec; the message names the argument."""


# the paper's barrier and cells: B(c) = ‖p_i − p_j‖∞ − d with Lipschitz constant L
DISTANCE, LIPSCHITZ, GAMMA, ETA = 3, 2, 0.5, 1
# starts closer than this lie outside the barrier's safe set B(c) − L·η/2 ≥ 0
MIN_GAP = DISTANCE + LIPSCHITZ * ETA / 2
# d + L·η (issue 13): one cell inside the safe set's boundary, where the arena has room
WIDE_GAP = DISTANCE + LIPSCHITZ * ETA
GAP_WHY = {MIN_GAP: "d + L·η/2, below which the barrier's safe set excludes the start",
           WIDE_GAP: "d + L·η, a cell inside the barrier's safe set"}
# the paper's planar moves: one or two cells along an axis, never standing still
INPUTS = ((-2, 0), (-1, 0), (1, 0), (2, 0), (0, -2), (0, -1), (0, 1), (0, 2))
MAX_SIZE = 256  # arena side: the generators' work grows with the arena's S² cells
CHAIN = 8  # operands of a flat ``|`` chain in a task; longer chains are grouped


def integer(value: object, option: str, least: int, most: int | None = None) -> int:
    """``value`` as a checked integer argument ``--option`` in ``least..most``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise FamilyError(f"--{option} must be an integer, got {value!r}")
    if value < least or (most is not None and value > most):
        span = f"at least {least}" if most is None else f"from {least} to {most}"
        raise FamilyError(f"--{option} must be {span}, got {value}")
    return int(value)


def agent_count(agents: object) -> int:
    """The number of agents, checked: barriers join pairs, so at least 2."""
    if isinstance(agents, bool) or not isinstance(agents, numbers.Integral):
        raise FamilyError(f"--agents: the number of agents must be an integer, got {agents!r}")
    if agents < 2:
        raise FamilyError(f"--agents: needs at least 2 agents (barriers join pairs), "
                          f"got {agents}")
    return int(agents)


def gap(p: Sequence[float], q: Sequence[float]) -> float:
    """The ∞-distance of two points."""
    return max(abs(a - b) for a, b in zip(p, q, strict=True))


def clash(points: Sequence[Sequence[float]], least: float) -> tuple[int, int, float] | None:
    """The first pair (i, j, ∞-distance) of points closer than ``least``, if any."""
    for i, p in enumerate(points):
        for j in range(i + 1, len(points)):
            d = gap(p, points[j])
            if d < least:
                return i, j, float(d)
    return None


def number(v: float) -> str:
    """A TOML number: the short form where it reads back exactly, else every digit."""
    short = f"{v:g}"
    return short if float(short) == v else repr(float(v))


def vector(values: Sequence[float]) -> str:
    return "[" + ", ".join(number(v) for v in values) + "]"


def vectors(*rows: Sequence[float]) -> str:
    return "[" + ", ".join(vector(r) for r in rows) + "]"


def square(centre: Sequence[float], half: float) -> str:
    """The region text of the box ``centre ± half`` in every position dimension."""
    return vectors(*((c - half, c + half) for c in centre))


def any_of(names: Sequence[str]) -> str:
    """``a | b | …`` with chains of at most :data:`CHAIN` operands, longer ones grouped in
    parentheses, so a task over many regions stays within the LTL parser's depth."""
    parts = list(names)
    while len(parts) > CHAIN:
        parts = [p[0] if len(p) == 1 else f"({' | '.join(p)})"
                 for p in (parts[k:k + CHAIN] for k in range(0, len(parts), CHAIN))]
    return " | ".join(parts)


def avoid_all(names: Sequence[str]) -> str:
    """The safety part of a task: ``G !o`` for one region, ``G !(o1 | …)`` for several."""
    if len(names) == 1:
        return f"G !{names[0]}"
    return f"G !({any_of(names)})"


def spec_text(comment: Sequence[str], name: str, arena: Sequence[str],
              regions: Sequence[tuple[str, str]], agents: Sequence[tuple[str, str]]) -> str:
    """The TOML text of a family member: comment lines, the name, ``[arena]`` lines,
    regions (name, box text), agents a1, a2, … (initial vector text, task) and the
    paper's barrier on all pairs."""
    lines = [*(f"# {c}" for c in comment), f'name = "{name}"', "", "[arena]", *arena, "",
             "[regions]", *(f"{r} = {box}" for r, box in regions)]
    for k, (initial, task) in enumerate(agents, 1):
        lines += ["", "[[agents]]", f'name = "a{k}"', f"initial = {initial}",
                  f'task = "{task}"']
    lines += ["", "[barrier]", f"distance = {DISTANCE}", f"lipschitz = {LIPSCHITZ}",
              f"gamma = {GAMMA}", 'pairs = "all"', ""]
    return "\n".join(lines)


def planar_arena(size: int) -> list[str]:
    """``[arena]`` lines of an S × S arena of unit cells (centres 0..S−1) with the
    paper's single-integrator moves."""
    return ["lower = [0, 0]", f"upper = [{size - 1}, {size - 1}]", f"eta = [{ETA}, {ETA}]",
            f"inputs = {vectors(*INPUTS)}", 'dynamics = "single_integrator"']
