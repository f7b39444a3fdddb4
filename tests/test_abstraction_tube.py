"""Safety between sampling instants: the flow tube over [0, τ] against dense simulation.

The oracle integrates states drawn in cells (a third at the cells' corners) with RK4 in
200 steps over τ and looks at every intermediate state: each must lie in the tube's box
of its substep, and an input the tube keeps clear of the walls must never touch one.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mas_bdd.abstraction import Grid, Region, dcdc, tube_blocked, unicycle, vehicle

FINE = 200
STEP3 = np.arange(-0.9, 0.91, 0.3)
VEHICLE_INPUTS = np.array([(a, b) for a in STEP3 for b in STEP3])
GRID = Grid((0.0, 0.0, -3.4), (4.0, 4.0, 3.4), (0.2, 0.2, 0.2))
WALLS = (Region("w1", (1.0, 0.0), (1.2, 2.5)), Region("w2", (2.2, 1.5), (3.0, 1.7)))


def dense(model, x, u):
    """States at the FINE steps over τ, shape (FINE + 1, points, n)."""
    step = dataclasses.replace(model, tau=model.tau / FINE, substeps=1, affine=None)
    out = [x]
    for _ in range(FINE):
        out.append(step.step(out[-1], u))
    return np.stack(out)


def points_in(rng, grid, index, n):
    """States in the half-open cells ``index``, a third of them at corners."""
    offset = rng.uniform(-0.5, 0.5, (n, grid.dim))
    corner = rng.random(n) < 1 / 3
    offset[corner] = np.where(rng.random((corner.sum(), grid.dim)) < 0.5, -0.5, 0.5 - 1e-9)
    return grid.centre(index) + offset * np.asarray(grid.eta)


@pytest.mark.parametrize("model, grid, inputs", [
    (vehicle(), GRID, VEHICLE_INPUTS),
    (unicycle(0.5), GRID, VEHICLE_INPUTS),
    (dcdc(), Grid((1.15, 5.45), (1.55, 5.85), (5e-4, 5e-4)), np.array([[1.0], [2.0]])),
])
def test_dense_trajectories_stay_in_the_tube(model, grid, inputs):
    rng = np.random.default_rng(3)
    index = rng.integers(0, grid.shape, (300, grid.dim))
    k = rng.integers(0, len(inputs), 300)
    lo, hi = model.tube(grid.centre(index), np.asarray(grid.eta), inputs)
    rows = np.arange(300)
    path = dense(model, points_in(rng, grid, index, 300), inputs[k])
    per = FINE // model.substeps
    for j in range(model.substeps):
        seg = path[j * per:(j + 1) * per + 1]
        assert np.all(seg >= lo[j, k, rows] - 1e-12), j
        assert np.all(seg <= hi[j, k, rows] + 1e-12), j


def test_inputs_kept_clear_never_touch_a_wall_between_samples():
    model = vehicle()
    blocked = tube_blocked(GRID, VEHICLE_INPUTS, model, WALLS)
    assert blocked.shape == (len(VEHICLE_INPUTS), *GRID.shape)
    rng = np.random.default_rng(5)
    index = rng.integers(0, GRID.shape, (4000, 3))
    k = rng.integers(0, len(VEHICLE_INPUTS), 4000)
    clear = ~blocked[(k, *index.T)]
    path = dense(model, points_in(rng, GRID, index, 4000), VEHICLE_INPUTS[k])
    hits = np.zeros(4000, dtype=bool)
    for wall in WALLS:
        hits |= wall.contains(path).any(axis=0)
    assert hits.sum() > 100  # the checker sees walls ...
    assert not (hits & clear).any()  # ... but never on an input kept clear
    # the walls' free ends are cut between samples by inputs whose sampled states miss
    # them: what a check at the sampling instants alone would let through
    ends = np.zeros(4000, dtype=bool)
    for wall in WALLS:
        ends |= wall.contains(path[::FINE]).any(axis=0)
    assert (hits & ~ends).any()


def test_blocked_pairs_equal_the_tube_of_every_cell():
    """The shifted tubes of the representative cells are those of every cell."""
    model = vehicle()
    small = Grid((0.0, 0.0, -3.4), (2.0, 2.0, 3.4), (0.2, 0.2, 0.2))
    inputs = VEHICLE_INPUTS[::5]
    wall = (Region("w", (0.9, 0.3), (1.1, 1.3)),)
    fast = tube_blocked(small, inputs, model, wall)
    slow = tube_blocked(small, inputs, dataclasses.replace(model, invariant=()), wall)
    assert fast.any() and not fast.all()
    assert np.array_equal(fast, slow)
