"""Continuous-time models sampled at τ: growth-bound reach boxes against the flow itself.

The oracle is the concrete system: states drawn in cells (uniformly, and at the cell
corners where the reach set is widest) and constant disturbances drawn in their bounds are
integrated accurately (RK4 with 200 steps, itself checked against closed-form flows), and
the successor must lie in the reach box of its cell (feedback refinement soundness).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

import mas_bdd.abstraction.continuous as continuous
from mas_bdd.abstraction import (
    Continuous,
    Grid,
    dcdc,
    integrator,
    omnidirectional,
    successor_table,
    unicycle,
    vehicle,
)

FINE = 200  # RK4 steps of the oracle
TOL = 1e-9  # float noise allowed outside a box


def input_grid(*axes: np.ndarray) -> np.ndarray:
    return np.array(list(itertools.product(*axes)), dtype=float)


STEP3 = np.arange(-0.9, 0.91, 0.3)  # SCOTS's vehicle inputs, -0.9 .. 0.9 step 0.3
UNIT = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])
VEHICLE_GRID = Grid((0.0, 0.0, -3.6), (10.0, 10.0, 3.6), (0.2, 0.2, 0.2))
DCDC_GRID = Grid((1.15, 5.45), (1.55, 5.85), (2 / 4e3, 2 / 4e3))  # SCOTS's grid

CASES = {
    "vehicle": (vehicle(), VEHICLE_GRID, input_grid(STEP3, STEP3)),
    "vehicle-disturbed": (
        vehicle(disturbance=(0.05, 0.05, 0.02)), VEHICLE_GRID, input_grid(STEP3, STEP3)
    ),
    "unicycle": (unicycle(0.5), VEHICLE_GRID, input_grid(UNIT, UNIT)),
    "omnidirectional": (
        omnidirectional(0.4, disturbance=0.01), VEHICLE_GRID, input_grid(UNIT, UNIT, UNIT)
    ),
    "dcdc": (dcdc(), DCDC_GRID, np.array([[1.0], [2.0]])),
    "dcdc-disturbed": (dcdc(disturbance=(1e-3, 1e-3)), DCDC_GRID, np.array([[1.0], [2.0]])),
    "integrator": (
        integrator(0.4), Grid((0.0, 0.0), (10.0, 10.0), (0.5, 0.5)), input_grid(UNIT, UNIT)
    ),
    "integrator-3d-disturbed": (
        integrator(0.3, dim=3, disturbance=0.1),
        Grid((0.0, 0.0, 0.0), (4.0, 4.0, 4.0), (0.25, 0.5, 1.0)),
        input_grid(UNIT, UNIT, UNIT),
    ),
}


def flow(model: Continuous, x: np.ndarray, u: np.ndarray, d: np.ndarray | None = None):
    """The accurate successor of ``ẋ = f(x, u) + d`` after τ."""
    f = model.f if d is None else (lambda y, v: model.f(y, v) + d)
    return dataclasses.replace(model, f=f, substeps=FINE, affine=None).step(x, u)


def draw(rng: np.random.Generator, grid: Grid, inputs: np.ndarray, w: np.ndarray, size: int):
    """Random cells, inputs, states in the (half-open) cells and constant disturbances; a
    third of the states and disturbances at corners of their boxes (just below the open
    upper edges)."""
    index = rng.integers(0, grid.shape, (size, grid.dim))
    centres = grid.centre(index)
    offset = rng.uniform(-0.5, 0.5, centres.shape)
    sign = rng.choice([-1.0, 1.0], centres.shape)
    corner = rng.random(size) < 1 / 3
    offset[corner] = np.where(sign[corner] < 0, -0.5, 0.5 - 1e-7)
    x = centres + offset * np.asarray(grid.eta)
    d = rng.uniform(-1, 1, centres.shape)
    d[corner] = sign[corner]
    return centres, rng.integers(0, len(inputs), size), x, d * w


# ------------------------------------------------------------------------ soundness
@pytest.mark.parametrize("name", CASES)
def test_successors_lie_in_their_reach_boxes(name):
    model, grid, inputs = CASES[name]
    rng = np.random.default_rng(sorted(CASES).index(name))
    w = np.asarray(model.disturbance)
    centres, k, x, d = draw(rng, grid, inputs, w, 400)
    boxes = model.reach_boxes(centres, np.asarray(grid.eta), inputs)
    assert boxes.lo.shape == boxes.hi.shape == (len(inputs), len(centres), grid.dim)
    assert boxes.lo_closed.all()
    # open above exactly where a dimension evolves on its own, without disturbance
    bound = model.growth(inputs)
    alone = (np.abs(bound) * ~np.eye(grid.dim, dtype=bool)).sum(axis=-1) == 0
    alone &= w == 0
    assert np.array_equal(np.broadcast_to(boxes.hi_closed, (len(inputs), 1, grid.dim))[:, 0],
                          ~np.broadcast_to(alone, (len(inputs), grid.dim)))
    rows = np.arange(len(centres))
    lo, hi = boxes.lo[k, rows], boxes.hi[k, rows]
    succ = flow(model, x, inputs[k], d if w.any() else None)
    assert np.all(lo - TOL <= succ), np.max(lo - succ)
    assert np.all(succ <= hi + TOL), np.max(succ - hi)


def test_cell_of_a_successor_is_in_the_successor_table():
    grid = Grid((0.0, 0.0, -1.6), (3.0, 3.0, 1.6), (0.2, 0.2, 0.2))
    inputs = input_grid(STEP3, STEP3)
    model = vehicle()
    table = successor_table(grid, inputs, model)
    rng = np.random.default_rng(7)
    centres, k, x, _ = draw(rng, grid, inputs, np.zeros(3), 600)
    cell = np.ravel_multi_index(grid.cell_of(centres).T, grid.shape)
    ok = table.admissible[k, cell]
    assert ok.sum() > 100  # not vacuous
    target = grid.cell_of(flow(model, x[ok], inputs[k[ok]]))
    assert np.all(target >= table.lo[k[ok], cell[ok]])
    assert np.all(target <= table.hi[k[ok], cell[ok]])


# ------------------------------------------------------------------------ exact cases
def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential by its series (for small ‖a‖)."""
    out = term = np.eye(len(a))
    for i in range(1, 40):
        term = term @ a / i
        out = out + term
    return out


METZLER = np.array([[-0.4, 0.5, 0.0], [0.2, 0.3, 0.1], [0.0, 0.6, -1.0]])


def linear(a: np.ndarray, tau: float, w: float = 0.0, substeps: int = 5) -> Continuous:
    n = len(a)
    return Continuous(lambda x, u: x @ a.T + u, lambda u: a, tau, n, n, w, substeps)


def test_growth_bound_of_a_metzler_linear_system_is_the_exact_radius():
    # e^{Aτ} ≥ 0 when A's off-diagonal entries are, so the hull of the image of a cell has
    # radius e^{Aτ} η/2: the growth bound with L = A is exact
    tau, eta = 0.8, np.array([0.2, 0.4, 0.1])
    exact = expm(METZLER * tau) @ (eta / 2)
    inputs = np.array([[0.0, 0.0, 0.0], [1.0, -1.0, 0.5]])
    assert np.allclose(linear(METZLER, tau).radius(eta, inputs), exact, rtol=1e-6, atol=0)
    fine = linear(METZLER, tau, substeps=50).radius(eta, inputs)
    assert np.allclose(fine, exact, rtol=1e-8, atol=0)
    # and the box is the hull of the images of the cell's corners
    centre = np.array([[1.0, -2.0, 0.5]])
    corners = centre + input_grid(*[(-h, h) for h in eta / 2])
    images = corners @ expm(METZLER * tau).T
    boxes = linear(METZLER, tau, substeps=50).reach_boxes(centre, eta, np.zeros((1, 3)))
    assert np.allclose(boxes.lo[0, 0], images.min(axis=0), rtol=0, atol=1e-8)
    assert np.allclose(boxes.hi[0, 0], images.max(axis=0), rtol=0, atol=1e-8)


def test_disturbance_adds_the_integral_of_the_growth():
    # r(τ) = e^{Aτ} r0 + ∫₀^τ e^{As} w ds, the latter from the augmented exponential
    tau, w, eta = 0.6, 0.05, np.array([0.2, 0.2, 0.2])
    aug = np.zeros((4, 4))
    aug[:3, :3], aug[:3, 3] = METZLER, w
    e = expm(aug * tau)
    exact = e[:3, :3] @ (eta / 2) + e[:3, 3]
    got = linear(METZLER, tau, w, substeps=50).radius(eta, np.zeros((1, 3)))
    assert np.allclose(got, exact, rtol=1e-8, atol=0)


def test_integrator_box_is_the_moved_cell():
    model = integrator(0.4, disturbance=(0.0, 0.1))
    centres = np.array([[1.0, 2.0], [3.0, -1.0]])
    eta = np.array([0.5, 0.25])
    inputs = input_grid(UNIT, UNIT)
    boxes = model.reach_boxes(centres, eta, inputs)
    mid = centres[None] + 0.4 * inputs[:, None]
    radius = eta / 2 + 0.4 * np.array([0.0, 0.1])
    assert np.allclose(boxes.lo, mid - radius, rtol=0, atol=1e-12)
    assert np.allclose(boxes.hi, mid + radius, rtol=0, atol=1e-12)


def test_vehicle_radius_is_scots_closed_form():
    # SCOTS's vehicle: r_x = r_y = η/2 + c r_θ τ, c = |u1| sqrt(tan²(u2)/4 + 1), r_θ = η/2
    inputs = input_grid(STEP3, STEP3)
    eta = np.array([0.2, 0.2, 0.2])
    c = np.abs(inputs[:, 0]) * np.sqrt(np.tan(inputs[:, 1]) ** 2 / 4 + 1)
    r = vehicle().radius(eta, inputs)
    assert np.allclose(r[:, :2], (0.1 + c * 0.1 * 0.3)[:, None], rtol=0, atol=1e-14)
    assert np.allclose(r[:, 2], 0.1, rtol=0, atol=1e-15)


def test_dcdc_first_mode_is_diagonal_and_exact():
    eta = np.array([5e-4, 5e-4])
    a1 = np.diag([-0.05 / 3, -1 / (70 * 1.005)])
    r = dcdc().radius(eta, np.array([[1.0]]))
    assert np.allclose(r[0], expm(a1 * 0.5) @ (eta / 2), rtol=1e-12, atol=0)


def test_chunks_give_the_same_boxes(monkeypatch):
    model, grid, inputs = CASES["vehicle"]
    centres = grid.centres()[::97]
    whole = model.reach_boxes(centres, np.asarray(grid.eta), inputs)
    monkeypatch.setattr(continuous, "CHUNK_POINTS", 100)  # two cells per chunk
    parts = model.reach_boxes(centres, np.asarray(grid.eta), inputs)
    assert np.array_equal(whole.lo, parts.lo) and np.array_equal(whole.hi, parts.hi)


# ------------------------------------------------------------------------ step
def test_step_of_the_oracle_is_the_closed_form_unicycle_arc():
    rng = np.random.default_rng(3)
    x = rng.uniform(-3, 3, (50, 3))
    u = np.column_stack([rng.uniform(-1, 1, 50), rng.choice([-1.0, 1.0], 50) * 0.8])
    tau = 0.5
    v, om, th = u[:, 0], u[:, 1], x[:, 2]
    arc = x + np.column_stack([
        v / om * (np.sin(th + om * tau) - np.sin(th)),
        -v / om * (np.cos(th + om * tau) - np.cos(th)),
        om * tau,
    ])
    model = unicycle(tau)
    assert np.allclose(flow(model, x, u), arc, rtol=0, atol=1e-12)
    assert np.allclose(model.step(x, u), arc, rtol=0, atol=1e-7)


@pytest.mark.parametrize("name", ["vehicle", "omnidirectional", "dcdc"])
def test_step_matches_the_fine_integration(name):
    model, grid, inputs = CASES[name]
    rng = np.random.default_rng(11)
    _, k, x, _ = draw(rng, grid, inputs, np.zeros(grid.dim), 100)
    assert np.allclose(model.step(x, inputs[k]), flow(model, x, inputs[k]), rtol=0, atol=1e-6)


def test_step_broadcasts_and_takes_single_vectors():
    model = vehicle()
    one = model.step(np.array([5.0, 5.0, 0.3]), np.array([0.6, -0.3]))
    assert one.shape == (3,)
    many = model.step(np.tile([5.0, 5.0, 0.3], (4, 1)), np.array([0.6, -0.3]))
    assert many.shape == (4, 3) and np.allclose(many, one)
    per_input = model.step([5.0, 5.0, 0.3], input_grid(STEP3, STEP3))
    assert per_input.shape == (49, 3)
    assert np.allclose(per_input[2 * 7 + 2], model.step([5.0, 5.0, 0.3], [-0.3, -0.3]))


# ------------------------------------------------------------------------ validation
def zero_bound(u: np.ndarray) -> np.ndarray:
    return np.zeros((*u.shape[:-1], 2, 2))


def plain(**changes) -> Continuous:
    fields = dict(f=lambda x, u: x * 0 + u, growth=zero_bound, tau=0.5, state_dim=2,
                  input_dim=2)
    return Continuous(**{**fields, **changes})


@pytest.mark.parametrize(
    "changes, words",
    [
        ({"tau": 0.0}, "tau"),
        ({"tau": -0.1}, "tau"),
        ({"tau": float("nan")}, "tau"),
        ({"substeps": 0}, "substeps"),
        ({"substeps": 2.5}, "substeps"),
        ({"substeps": True}, "substeps"),
        ({"state_dim": 0}, "state_dim"),
        ({"disturbance": -0.1}, "disturbance"),
        ({"disturbance": (0.1, 0.1, 0.1)}, "disturbance"),
        ({"disturbance": float("inf")}, "disturbance"),
        ({"f": "x"}, "callable"),
    ],
)
def test_bad_parameters_are_refused(changes, words):
    with pytest.raises(ValueError, match=words):
        plain(**changes)


ETA = np.array([0.5, 0.5])
U = np.array([[1.0, 0.0], [0.0, 1.0]])


@pytest.mark.parametrize(
    "growth, words",
    [
        (lambda u: np.array([[0.0, -1.0], [0.0, 0.0]]), "negative off-diagonal"),
        (lambda u: np.zeros((3, 3)), "growth returned shape"),
        (lambda u: np.zeros((len(u) + 1, 2, 2)), "growth returned shape"),
        (lambda u: np.full((2, 2), np.nan), "NaN"),
        # stiff: RK4 with one step over τ overshoots into negative radii
        (lambda u: np.array([[-100.0, 50.0], [50.0, -100.0]]), "increase substeps"),
    ],
)
def test_bad_growth_bounds_are_refused(growth, words):
    model = plain(growth=growth, tau=1.0, substeps=1)
    with pytest.raises(ValueError, match=words):
        model.reach_boxes(np.zeros((3, 2)), np.array([1.0, 0.1]), U)


@pytest.mark.parametrize(
    "f, words",
    [
        (lambda x, u: x * np.nan, "NaN or infinity"),
        (lambda x, u: 1 / (x[..., :1] * 0) + 0 * x, "NaN or infinity"),
        (lambda x, u: np.zeros(3), "f returned shape"),
        (lambda x, u: np.zeros((*x.shape[:-1], 3)), "f returned shape"),
    ],
)
def test_bad_vector_fields_are_refused(f, words):
    model = plain(f=f)
    with np.errstate(all="ignore"):
        with pytest.raises(ValueError, match=words):
            model.reach_boxes(np.zeros((3, 2)), ETA, U)
        with pytest.raises(ValueError, match=words):
            model.step(np.zeros(2), U[0])


def test_bad_shapes_are_refused():
    model = plain()
    with pytest.raises(ValueError, match="state vectors need 2"):
        model.step(np.zeros(3), U[0])
    with pytest.raises(ValueError, match="input vectors need 2"):
        model.step(np.zeros(2), np.zeros(1))
    with pytest.raises(ValueError, match="cell centre"):
        model.reach_boxes(np.zeros((3, 3)), ETA, U)
    with pytest.raises(ValueError, match="reach_boxes needs"):
        model.reach_boxes(np.zeros((3, 2)), np.array([0.5]), U)
    with pytest.raises(ValueError, match="eta"):
        model.radius(np.array([0.5, -0.5]), U)


def test_dcdc_takes_only_its_two_modes():
    with pytest.raises(ValueError, match="mode number 1 or 2"):
        dcdc().step(np.array([1.2, 5.6]), np.array([3.0]))
    with pytest.raises(ValueError, match="mode number 1 or 2"):
        dcdc().reach_boxes(np.array([[1.2, 5.6]]), np.array([5e-4, 5e-4]), np.array([[1.5]]))


def test_a_dimension_on_its_own_does_not_spill_into_the_next_cell():
    # u1 = 0: the vehicle stands still, every dimension keeps its cell exactly; the
    # closed box would touch the next cell at its upper edges
    grid = Grid((0.0, 0.0, -1.6), (3.0, 3.0, 1.6), (0.2, 0.2, 0.2))
    inputs = np.array([[0.0, 0.3], [0.6, 0.0]])
    table = successor_table(grid, inputs, vehicle())
    inside = table.admissible[0]
    assert inside.any()
    assert np.array_equal(table.lo[0][inside], table.hi[0][inside])
    # moving straight ahead, the heading still keeps its cell; x and y are coupled to it
    inside = table.admissible[1]
    assert np.array_equal(table.lo[1][inside][:, 2], table.hi[1][inside][:, 2])
    assert (table.hi[1][inside][:, 0] > table.lo[1][inside][:, 0]).any()


@pytest.mark.parametrize("name", ["vehicle", "unicycle", "omnidirectional", "integrator"])
def test_declared_invariance_holds_and_a_false_one_is_refuted(name):
    model, grid, inputs = CASES[name]
    box = (grid.edge, grid.edge + np.asarray(grid.eta) * grid.shape)
    assert model.invariant and model.refute_invariance(*box, inputs) is None
    if name != "integrator":  # the heading is read by every robot
        d, x, u, shift = dataclasses.replace(model, invariant=(2,)).refute_invariance(*box, inputs)
        moved = x.copy()
        moved[2] += shift
        assert d == 2 and not np.allclose(model.f(moved, u), model.f(x, u))


def test_exact_affine_flow_agrees_with_fine_rk4():
    model, grid, inputs = CASES["dcdc"]
    x = grid.centre(np.array([[0, 0], [400, 400], [800, 17]]))
    for u in inputs:
        rk4 = dataclasses.replace(model, affine=None, substeps=FINE).step(x, u)
        assert np.allclose(model.step(x, u), rk4, rtol=0, atol=1e-12)


def test_grid_positions_per_column_equal_numpy_broadcasting():
    """to_cells and centre work a column at a time; on any shape they give what the
    broadcasting formula gives (points of the grid's dimension, other last axes too)."""
    rng = np.random.default_rng(5)
    for grid in (Grid((0.0,), (3.0,), (1.0,)), Grid((0.0, -1.0), (2.0, 1.0), (0.5, 1.0))):
        edge, eta, lower = grid.edge, np.asarray(grid.eta), np.asarray(grid.lower)
        for shape in ((grid.dim,), (4, grid.dim), (2, 3, grid.dim), (3,), (3, 1), ()):
            points = rng.normal(size=shape) * 3
            index = rng.integers(-2, 5, size=shape)
            try:
                cells, centres = (points - edge) / eta, lower + index * eta
            except ValueError:  # shapes that do not broadcast are refused
                for method, arg in ((grid.to_cells, points), (grid.centre, index)):
                    with pytest.raises(ValueError):
                        method(arg)
                continue
            assert np.array_equal(grid.to_cells(points), cells)
            assert np.array_equal(grid.centre(index), centres)
