"""The paper's theorem on γ, on the paper's 2-agent spec (the benchmark's γ grid).

The kept inputs satisfy ``min B(x') − B(x) ≥ −γ·(B(x) − L·η_max/2)`` with
``B(x) − L·η_max/2 ≥ 0`` on the safe set, so a larger γ only weakens the condition:
the pruned safety controller Ĉ_S can only grow, and with it the winning domain of the
final controller (the game's allowed inputs grow).  Both are asserted as sets.  The
final controller Ĉ_B itself (a progress controller) is not promised to grow, so its
size is not asserted.
"""

from __future__ import annotations

import bisect
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mas_bdd.io import load_spec
from mas_bdd.mas import Result, synthesize

SPEC = Path(__file__).parents[1] / "specs" / "paper-2-agents.toml"
GRID = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95)


@pytest.fixture(scope="module")
def problem():
    return load_spec(SPEC)


def run(problem, gamma: float) -> Result:
    """The proposed method at ``gamma`` (realisable on this spec at every γ here)."""
    r = synthesize(problem.with_gamma(gamma), "proposed")
    assert r.realizable, (gamma, r.failed_step, r.message)
    return r


def included(small: Result, big: Result) -> tuple[bool, bool]:
    """Whether Ĉ_S and dom Ĉ_B of ``small`` lie inside those of ``big`` (compared in
    ``big``'s manager; both runs declare the same variable names)."""
    ctx = big.ctx
    cs = small.ctx.bdd.copy(small.safety_controller().relation, ctx.bdd)
    dom = small.ctx.bdd.copy(small.controller.domain(), ctx.bdd)
    return ((cs & ~big.safety_controller().relation) == ctx.false,
            (dom & ~big.controller.domain()) == ctx.false)


@pytest.fixture(scope="module")
def on_grid(problem) -> list[Result]:
    return [run(problem, g) for g in GRID]


def test_growing_on_the_grid(on_grid):
    for k, (low, high) in enumerate(zip(on_grid, on_grid[1:], strict=False)):
        assert included(low, high) == (True, True), (GRID[k], GRID[k + 1])
    # not vacuous: the barrier prunes more at small γ on this spec (the domain is the
    # same at every γ here, so only its inclusion is checked)
    assert on_grid[0].safety_controller().size() < on_grid[-1].safety_controller().size()


@settings(max_examples=8, deadline=None)
@given(gamma=st.floats(0.01, 0.99).filter(lambda g: g not in GRID))
def test_between_grid_neighbours(problem, on_grid, gamma):
    """Off the grid, Ĉ_S and the domain lie between those of the neighbouring grid
    points; with the grid test this makes them grow over every drawn γ too."""
    here = run(problem, gamma)
    k = bisect.bisect(GRID, gamma)
    if k > 0:
        assert included(on_grid[k - 1], here) == (True, True), (GRID[k - 1], gamma)
    if k < len(GRID):
        assert included(here, on_grid[k]) == (True, True), (gamma, GRID[k])
