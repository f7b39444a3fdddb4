"""Grids, symbolic models and labelling against concrete points of the dynamics.

The oracle is the concrete system itself: points sampled in cells are pushed through
``f`` and quantised, and the symbolic model must contain every such step (feedback
refinement soundness); labelling masks are checked against sampled points of cells and
regions.  The transition relation built block by block is also compared with the dense
construction it replaced (:func:`dense_transitions`, kept here as the oracle).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from mas_bdd.abstraction import (
    Affine,
    Approximation,
    Continuous,
    Grid,
    LabellingError,
    Region,
    SymbolicModel,
    atom_labels,
    cell_mask,
    declare_agent,
    integrator,
    single_integrator,
    successor_table,
    vehicle,
)
from mas_bdd.abstraction.model import _offset_range
from mas_bdd.symbolic import Context

PAPER_INPUTS = np.array(
    [(-2, 0), (-1, 0), (1, 0), (2, 0), (0, -2), (0, -1), (0, 1), (0, 2)], dtype=float
)


def build(grid: Grid, inputs: np.ndarray, dynamics, name: str = "a", **options):
    ctx = Context()
    x, u = declare_agent(ctx, name, grid, len(inputs))
    return ctx, SymbolicModel.build(ctx, grid, inputs, dynamics, x, u, **options)


def dense_transitions(ctx: Context, grid: Grid, inputs: np.ndarray, dynamics, x, u):
    """F̂ from one dense table over (u, x, x'_d) per dimension: the construction the
    block-wise one replaced, memory (inputs × cells × cells of a dimension)."""
    table = successor_table(grid, inputs, dynamics)
    m = len(inputs)
    transitions = ctx.table([u, *x], table.admissible.reshape((m, *grid.shape)))
    for d, var in enumerate(x):
        k = np.arange(grid.shape[d])
        lo, hi = table.lo[:, :, d, None], table.hi[:, :, d, None]
        inside = np.where(lo <= hi, (lo <= k) & (k <= hi), (lo <= k) | (k <= hi))
        inside &= table.admissible[:, :, None]
        rel = inside.reshape((m, *grid.shape, grid.shape[d]))
        transitions &= ctx.table([u, *x, ctx.post(var)], rel)
    return transitions


def successors(ctx: Context, model: SymbolicModel, cell, k: int) -> set[tuple[int, ...]]:
    fixed = {**model.cell_values(cell), model.u: k}
    return set(ctx.values(ctx.restrict(model.transitions, fixed), list(model.x_post)))


def is_admissible(ctx: Context, model: SymbolicModel, cell, k: int) -> bool:
    fixed = {**model.cell_values(cell), model.u: k}
    r = ctx.restrict(model.admissible, fixed)
    assert r in (ctx.true, ctx.false)
    return r == ctx.true


# ------------------------------------------------------------------------ grid
def test_grid_shape_and_centres():
    g = Grid((0.0, -1.0), (2.0, 1.0), (0.5, 1.0))
    assert g.shape == (5, 3)
    assert g.num_cells == 15
    c = g.centres()
    assert c.shape == (15, 2)
    assert np.allclose(c[0], (0.0, -1.0)) and np.allclose(c[-1], (2.0, 1.0))
    assert np.allclose(c[1], (0.0, 0.0))  # C order: last dimension fastest
    assert np.array_equal(g.cell_of(c), np.indices(g.shape).reshape(2, -1).T)
    with pytest.raises(ValueError):
        Grid((0.0,), (1.0,), (0.3,))
    with pytest.raises(ValueError):
        Grid((0.0,), (1.0,), (0.0,))
    with pytest.raises(ValueError):
        Grid((1.0,), (0.0,), (0.5,))


@pytest.mark.parametrize("seed", range(40))
def test_cells_are_half_open(seed):
    rng = np.random.default_rng(seed)
    dim = int(rng.integers(1, 3))
    eta = rng.uniform(0.1, 2.0, dim)
    lower = rng.uniform(-5, 5, dim)
    shape = rng.integers(1, 7, dim)
    g = Grid(tuple(lower), tuple(lower + (shape - 1) * eta), tuple(eta))
    assert g.shape == tuple(int(s) for s in shape)
    index = np.indices(g.shape).reshape(dim, -1).T
    centre = g.centre(index)
    # a point exactly on a cell's lower edge belongs to that cell
    assert np.array_equal(g.cell_of(centre - eta / 2), index)
    # points strictly inside
    t = rng.uniform(-0.5, 0.5 - 1e-6, centre.shape)
    assert np.array_equal(g.cell_of(centre + t * eta), index)
    # the upper edge belongs to the next cell (or lies outside the last one)
    up = g.cell_of(centre + eta / 2)
    for d in range(dim):
        bump = np.zeros(dim, dtype=int)
        bump[d] = 1
        pts = centre + bump * eta / 2
        idx = g.cell_of(pts)
        nxt = index + bump
        inside = nxt[:, d] < g.shape[d]
        assert np.array_equal(idx[inside], nxt[inside])
        assert np.all(idx[~inside] == -1)
    assert up.shape == index.shape
    # outside the covered box
    assert np.all(g.cell_of(g.edge - 1e-3 * eta) == -1)
    assert not g.contains(g.edge - 1e-3 * eta)
    assert g.contains(g.edge)


# ------------------------------------------------------------------------ paper arena
@pytest.fixture(scope="module")
def paper():
    grid = Grid((0.0, 0.0), (10.0, 10.0), (1.0, 1.0))
    ctx, model = build(grid, PAPER_INPUTS, single_integrator(2))
    return ctx, model


def test_paper_arena_counts(paper):
    ctx, model = paper
    assert model.num_cells == 121
    assert model.num_transitions() == 836
    assert ctx.count(model.admissible, [*model.x, model.u]) == 836


def test_paper_arena_transitions_are_exact(paper):
    ctx, model = paper
    grid = model.grid
    found = set(ctx.values(model.transitions, [*model.x, model.u, *model.x_post]))
    expected = set()
    for cell in itertools.product(*(range(n) for n in grid.shape)):
        centre = grid.centre(np.array(cell))
        for k, u in enumerate(PAPER_INPUTS):
            nxt = grid.cell_of(centre + u)
            if np.all(nxt >= 0):
                expected.add((*cell, k, *(int(i) for i in nxt)))
            else:
                assert not is_admissible(ctx, model, cell, k)
    assert found == expected
    # ∃x'. F̂ is exactly the admissible set
    assert ctx.exist(model.transitions, model.x_post) == model.admissible


def test_build_rejects_mismatched_variables():
    grid = Grid((0.0, 0.0), (2.0, 2.0), (1.0, 1.0))
    ctx = Context()
    x, u = declare_agent(ctx, "a", grid, 3)
    with pytest.raises(ValueError):
        SymbolicModel.build(ctx, grid, PAPER_INPUTS, single_integrator(2), x, u)
    with pytest.raises(ValueError):
        SymbolicModel.build(ctx, grid, PAPER_INPUTS[:3], single_integrator(1), x, u)


# ------------------------------------------------------------------------ soundness
def random_affine_case(rng: np.random.Generator):
    """Random affine dynamics on a random small grid.  In "aligned" cases A and B have
    whole entries, η is dyadic, c and the inputs are multiples of 1/4 and the grid is
    centred, so images of cell corners land exactly on cell edges (where open and closed
    bounds of the reach sets matter)."""
    dim = int(rng.integers(1, 3))
    m = int(rng.integers(1, 3))
    aligned = rng.random() < 0.4
    A = rng.uniform(-1.2, 1.2, (dim, dim))
    B = rng.uniform(-1, 1, (dim, m))
    A[rng.random((dim, dim)) < 0.2] = 0.0
    shape = rng.integers(2, 7, dim)
    ninputs = int(rng.integers(1, 5))
    if aligned:
        A, B = np.round(A), np.round(B)
        c = rng.integers(-2, 3, dim) / 4
        eta = rng.choice([0.25, 0.5, 1.0], dim)
        inputs = rng.integers(-4, 5, (ninputs, m)) / 4
        lower = -((shape - 1) * eta) / 2
    else:
        c = rng.uniform(-0.5, 0.5, dim) if rng.random() < 0.7 else np.zeros(dim)
        eta = rng.uniform(0.2, 1.5, dim)
        inputs = rng.uniform(-1, 1, (ninputs, m))
        lower = -((shape - 1) * eta) / 2 + rng.uniform(-0.5, 0.5, dim)
    grid = Grid(tuple(lower), tuple(lower + (shape - 1) * eta), tuple(eta))
    return grid, Affine(A, B, c), inputs


@pytest.mark.parametrize("batch", range(10))
def test_feedback_refinement_soundness(batch):
    """Every concrete step from an admissible (cell, input) is a symbolic transition."""
    rng = np.random.default_rng(100 + batch)
    checked = admissible_seen = 0
    for _ in range(40):  # 400 random systems in all
        grid, dyn, inputs = random_affine_case(rng)
        ctx, model = build(grid, inputs, dyn)
        table = successor_table(grid, inputs, dyn)
        eta = np.asarray(grid.eta)
        cells = list(itertools.product(*(range(n) for n in grid.shape)))
        for cell in cells:
            centre = grid.centre(np.array(cell))
            # uniform points, the lower corner, and points just below the upper edges
            pts = centre + eta * rng.uniform(-0.5, 0.5, (6, grid.dim))
            pts = np.vstack([pts, centre - eta / 2, centre + eta * (0.5 - 1e-7)])
            assert np.all(grid.cell_of(pts) == np.array(cell))
            for k, u in enumerate(inputs):
                adm = is_admissible(ctx, model, cell, k)
                flat = int(np.ravel_multi_index(cell, grid.shape))
                assert adm == bool(table.admissible[k, flat])
                succ = successors(ctx, model, cell, k)
                if not adm:
                    assert succ == set()
                    continue
                admissible_seen += 1
                assert succ, "an admissible input has a successor"
                images = dyn.step(pts, np.broadcast_to(u, (len(pts), len(u))))
                assert np.all(grid.contains(images)), (cell, k, images)
                for img in grid.cell_of(images):
                    checked += 1
                    assert tuple(int(i) for i in img) in succ, (cell, k, img, succ)
    # the test is not vacuous
    assert admissible_seen > 200 and checked > 1000


@pytest.mark.parametrize("batch", range(4))
def test_successors_form_the_box_of_the_table(batch):
    """F̂(x̂, û) is the product of the per-dimension index ranges of `successor_table`."""
    rng = np.random.default_rng(500 + batch)
    for _ in range(25):
        grid, dyn, inputs = random_affine_case(rng)
        ctx, model = build(grid, inputs, dyn)
        table = successor_table(grid, inputs, dyn)
        for flat, cell in enumerate(itertools.product(*(range(n) for n in grid.shape))):
            for k in range(len(inputs)):
                if not table.admissible[k, flat]:
                    continue
                box = set(itertools.product(*(
                    range(int(table.lo[k, flat, d]), int(table.hi[k, flat, d]) + 1)
                    for d in range(grid.dim)
                )))
                assert successors(ctx, model, cell, k) == box


def test_single_integrator_reach_set_is_one_cell_on_edges():
    # x+ = x + u with u a whole number of cells: the image of [c-η/2, c+η/2) is exactly
    # the cell c+u, and the open upper edge must not add the neighbour cell
    grid = Grid((0.0,), (4.0,), (0.5,))
    inputs = np.array([[0.5], [1.0], [-1.5]])
    ctx, model = build(grid, inputs, single_integrator(1))
    for cell in range(grid.shape[0]):
        for k, u in enumerate(inputs[:, 0]):
            target = cell + int(round(u / 0.5))
            exp = {(target,)} if 0 <= target < grid.shape[0] else set()
            assert successors(ctx, model, (cell,), k) == exp


def test_contracting_dynamics_negative_entries():
    # x+ = -x: the image of [l, h) is (-h, -l], open below and closed above, so the
    # attained upper end -l lies on the lower edge of the next cell, which is a successor
    grid = Grid((-2.0,), (2.0,), (1.0,))  # cells [-2.5, -1.5), ..., [1.5, 2.5)
    ctx, model = build(grid, np.array([[0.0]]), Affine([[-1.0]], [[1.0]]))
    # cell 0 contains -2.5, whose image 2.5 leaves the grid
    assert not is_admissible(ctx, model, (0,), 0)
    assert successors(ctx, model, (0,), 0) == set()
    for cell in range(1, 5):
        assert successors(ctx, model, (cell,), 0) == {(4 - cell,), (5 - cell,)}


# ------------------------------------------------------------------------ labelling
def random_dyadic_grid(rng: np.random.Generator):
    """A grid whose centres, edges and quarter points are exact binary floats."""
    dim = int(rng.integers(1, 3))
    eta = rng.choice([0.5, 1.0, 2.0], dim)
    shape = rng.integers(1, 7, dim)
    lower = rng.integers(-8, 8, dim) * 0.25
    return Grid(tuple(lower), tuple(lower + (shape - 1) * eta), tuple(eta))


def cell_samples(grid: Grid, cell) -> np.ndarray:
    """Points of a half-open cell on its eighth lattice, plus one just below the top."""
    axes = []
    for d, i in enumerate(cell):
        lo = grid.edge[d] + i * grid.eta[d]
        ts = [j / 8 for j in range(8)] + [1 - 1e-6]
        axes.append([lo + t * grid.eta[d] for t in ts])
    return np.array(list(itertools.product(*axes)))


def region_samples(grid: Grid, region: Region, rng: np.random.Generator) -> np.ndarray:
    """Points of a closed box region (its corners, a lattice, random points), as full
    states (other dimensions at random inside the grid)."""
    n = 200
    full = np.empty((n, grid.dim))
    for d in range(grid.dim):
        full[:, d] = rng.uniform(grid.edge[d], grid.edge[d] + grid.shape[d] * grid.eta[d], n)
    for axis, d in enumerate(region.dims):
        lo, hi = region.lo[axis], region.hi[axis]
        lattice = np.linspace(lo, hi, 9)
        pts = np.concatenate([[lo, hi], lattice, rng.uniform(lo, hi, n)])
        full[:, d] = rng.choice(pts, n)
        full[:2, d] = [lo, hi]
    return full


def random_region(grid: Grid, rng: np.random.Generator, aligned: bool) -> Region:
    # a random subset of the dimensions, in random order
    dims = tuple(rng.choice(grid.dim, int(rng.integers(1, grid.dim + 1)), replace=False).tolist())
    lo, hi = [], []
    for d in dims:
        span = grid.shape[d] * grid.eta[d]
        if aligned:
            # bounds on the quarter-cell lattice, sometimes beyond the grid
            a, b = sorted(rng.integers(-2, 4 * grid.shape[d] + 3, 2).tolist())
            lo.append(grid.edge[d] + a / 4 * grid.eta[d])
            hi.append(grid.edge[d] + b / 4 * grid.eta[d])
        else:
            a, b = sorted(rng.uniform(grid.edge[d] - 0.3 * span, grid.edge[d] + 1.3 * span, 2))
            lo.append(float(a))
            hi.append(float(b))
    return Region("r", tuple(lo), tuple(hi), dims)


def copies_contain(grid: Grid, region: Region, pts: np.ndarray) -> np.ndarray:
    """Oracle: whether some copy of each point, up to three periods away on the periodic
    dimensions, lies in the plain box."""
    dims = list(region.dims)
    period = np.array([grid.periodic[d] or 0.0 for d in dims])
    inside = np.zeros(len(pts), dtype=bool)
    for ms in itertools.product(*([range(-3, 4) if grid.periodic[d] else [0] for d in dims])):
        q = pts[:, dims] + np.array(ms) * period
        inside |= np.all((q >= np.array(region.lo)) & (q <= np.array(region.hi)), axis=1)
    return inside


def periodic_case(rng: np.random.Generator, aligned: bool) -> tuple[Grid, Region]:
    """A grid with some dimensions periodic, and a region moved whole periods away on
    them (up to two), sometimes longer than a period."""
    grid = random_periodic(rng, random_dyadic_grid(rng))
    region = random_region(grid, rng, aligned)
    lo, hi = list(region.lo), list(region.hi)
    for axis, d in enumerate(region.dims):
        if grid.periodic[d]:
            shift = int(rng.integers(-2, 3)) * grid.periodic[d]
            lo[axis] += shift
            hi[axis] = min(hi[axis] + shift, lo[axis] + 1.25 * grid.periodic[d])
    return grid, Region("r", tuple(lo), tuple(hi), region.dims)


@pytest.mark.parametrize("seed", range(230))
def test_inner_and_outer_masks(seed):
    """Seeds from 150 on: periodic dimensions, where a region takes in every copy."""
    rng = np.random.default_rng(seed)
    aligned = seed % 3 != 0
    if seed < 150:
        grid = random_dyadic_grid(rng)
        region = random_region(grid, rng, aligned)
    else:
        grid, region = periodic_case(rng, aligned)
    inner = cell_mask(grid, region, Approximation.INNER)
    outer = cell_mask(grid, region, Approximation.OUTER)
    assert inner.shape == outer.shape == grid.shape
    assert not np.any(inner & ~outer)
    for cell in itertools.product(*(range(n) for n in grid.shape)):
        pts = cell_samples(grid, cell)
        assert np.all(grid.cell_of(pts) == np.array(cell))
        inside = region.contains(pts, grid.periodic)
        assert np.array_equal(inside, copies_contain(grid, region, pts)), (cell, region)
        if inner[cell]:
            assert inside.all(), (cell, region)
        if inside.any():
            assert outer[cell], (cell, region)
        if aligned:  # the samples decide exactly on quarter-lattice regions
            assert inner[cell] == inside.all(), (cell, region)
            assert outer[cell] == inside.any(), (cell, region)
    # every sampled point of the region that lies in the grid is in an outer cell
    pts = region_samples(grid, region, rng)
    assert region.contains(pts, grid.periodic).all()
    for idx in grid.cell_of(pts):
        if np.all(idx >= 0):
            assert outer[tuple(idx)], (idx, region)


def test_outer_includes_the_cell_whose_lower_edge_the_region_touches():
    grid = Grid((0.0,), (3.0,), (1.0,))  # cells [-0.5, 0.5), [0.5, 1.5), ...
    region = Region("r", (-0.2,), (0.5,), (0,))  # touches cell 1 only at its lower edge
    assert cell_mask(grid, region, Approximation.OUTER).tolist() == [True, True, False, False]
    assert cell_mask(grid, region, Approximation.INNER).tolist() == [False] * 4
    region = Region("r", (-0.5,), (1.5,), (0,))  # closed: the point 1.5 lies in cell 2
    assert cell_mask(grid, region, Approximation.INNER).tolist() == [True, True, False, False]
    assert cell_mask(grid, region, Approximation.OUTER).tolist() == [True, True, True, False]


def test_outer_takes_the_cell_the_quantiser_puts_the_upper_end_in():
    """An upper end exactly one snap band below an edge lies in the next cell for the
    quantiser; the outer approximation must take that cell too (float noise decides)."""
    grid = Grid((0.0,), (1.0,), (0.25,))
    region = Region("r", (0.0,), (0.62499999975,), (0,))
    (cell,) = grid.cell_of(np.array([region.hi]))
    assert cell[0] == 3
    assert cell_mask(grid, region, Approximation.OUTER)[3]


def test_inner_starts_above_a_lower_end_just_above_an_edge():
    """1e-10 of a cell above an edge: the edge point is in the cell and outside the box."""
    grid = Grid((0.0,), (1.0,), (0.25,))
    region = Region("r", (0.375 + 1e-10,), (0.9,), (0,))
    assert grid.cell_of(np.array([[0.375]]))[0, 0] == 2 and not region.contains(np.array([0.375]))
    assert cell_mask(grid, region, Approximation.INNER).tolist() == [False, False, False, True,
                                                                     False]


def test_outer_covers_a_copy_one_period_away_despite_float_noise():
    """The copy one period back lands in one more cell by float noise of 1e-15 cells."""
    grid = Grid((0.0,), (0.9,), (0.1,), periodic=(1.0,))
    region = Region("r", (-0.8499999999000001,), (-0.7500000001001002,), (0,))
    outer = cell_mask(grid, region, Approximation.OUTER)
    for j in range(-3, 4):
        pts = np.linspace(region.lo[0], region.hi[0], 101)[:, None] + j * 1.0
        assert outer[grid.cell_of(pts)[:, 0]].all(), j


def test_atom_labels_polarity():
    grid = Grid((0.0, 0.0), (3.0, 3.0), (1.0, 1.0))
    # aligned with cell edges and reaching the far edge of the grid: a union of cells
    aligned = Region("a", (1.5, 2.5), (3.5, 3.5), (0, 1))
    loose = Region("b", (0.0, 0.0), (2.0, 2.0), (0, 1))
    inner = cell_mask(grid, loose, Approximation.INNER)
    outer = cell_mask(grid, loose, Approximation.OUTER)
    assert (outer & ~inner).any()
    labels = atom_labels(grid, [aligned, loose], {"a": "both", "b": "positive"})
    assert labels["a"].exact
    assert np.array_equal(labels["a"].must, cell_mask(grid, aligned, Approximation.INNER))
    assert np.array_equal(labels["b"].must, inner) and labels["b"].exact
    labels = atom_labels(grid, [loose], {"b": "negative"})
    assert np.array_equal(labels["b"].must, outer) and labels["b"].exact
    # both polarities on a misaligned box: the cells in between may go either way
    labels = atom_labels(grid, [loose], {"b": "both"})
    assert np.array_equal(labels["b"].must, inner) and np.array_equal(labels["b"].may, outer)
    assert not labels["b"].exact
    with pytest.raises(LabellingError):
        cell_mask(grid, Region("c", (0.0,), (1.0,), (2,)), Approximation.INNER)


def test_closed_box_meets_the_next_half_open_cell():
    grid = Grid((0.0, 0.0), (3.0, 3.0), (1.0, 1.0))
    # the closed box [-0.5, 1.5] x [-0.5, 0.5] contains the point (1.5, 0), which lies in the
    # half-open cell (2, 0): that cell is partly in, partly out
    box = Region("a", (-0.5, -0.5), (1.5, 0.5), (0, 1))
    label = atom_labels(grid, [box], {"a": "both"})["a"]
    assert label.may[2, 0] and not label.must[2, 0]
    # ending at the grid's outer edges, the box is a union of cells
    corner = Region("a", (1.5, 2.5), (3.5, 3.5), (0, 1))
    label = atom_labels(grid, [corner], {"a": "both"})["a"]
    expected = np.zeros(grid.shape, dtype=bool)
    expected[2:4, 3] = True
    assert label.exact and np.array_equal(label.must, expected)


def test_quantiser_snapping_is_sound_under_contraction():
    grid = Grid((0.0,), (4.0,), (1.0,))  # cell 0 = [-0.5, 0.5)
    dyn = Affine([[0.5]], [[1.0]])  # image of cell 0 under u = 0.25: [0, 0.5), open above
    inputs = np.array([[0.25]])
    ctx, model = build(grid, inputs, dyn)
    assert (0,) in successors(ctx, model, (0,), 0)
    x = np.array([0.5 - 1.5e-9])  # 1.5e-9 cells below the edge: not snapped, in cell 0
    assert grid.cell_of(x).tolist() == [0]
    fx = dyn.step(x, inputs[0])  # 0.75e-9 below the edge 0.5: snapped into cell 1
    assert tuple(grid.cell_of(fx).tolist()) in successors(ctx, model, (0,), 0)


# ------------------------------------------------------------------------ block-wise build
def declare(ctx: Context, grid: Grid, ninputs: int, inputs_first: bool):
    """The agent's variables with the input above (as in an interleaved layout) or below
    the state (as in :func:`declare_agent`)."""
    if not inputs_first:
        return declare_agent(ctx, "a", grid, ninputs)
    (u,) = ctx.declare_block([("a.u", ninputs)], primed=False)
    x = ctx.declare_block([(f"a.x{d}", n) for d, n in enumerate(grid.shape)])
    return x, u


def random_periodic(rng: np.random.Generator, grid: Grid) -> Grid:
    """The same cells with a random subset of the dimensions made periodic."""
    periods = [float(n * e) if rng.random() < 0.5 else None
               for n, e in zip(grid.shape, grid.eta, strict=True)]
    return Grid(grid.lower, grid.upper, grid.eta, periodic=tuple(periods))


@pytest.mark.parametrize("batch", range(6))
def test_blockwise_relation_equals_the_dense_one(batch):
    """Same BDD as the dense construction, for any chunk size and either layout, on random
    affine systems (some with periodic dimensions) and grids of several sizes."""
    rng = np.random.default_rng(700 + batch)
    for case in range(12):
        grid, dyn, inputs = random_affine_case(rng)
        if case % 3 == 0:  # a larger grid, where blocks split rows
            shape = np.asarray(grid.shape) * 3 + rng.integers(0, 3, grid.dim)
            grid = Grid(grid.lower, tuple(np.asarray(grid.lower) + (shape - 1) * grid.eta),
                        grid.eta)
        if case % 2:
            grid = random_periodic(rng, grid)
        ctx = Context()
        x, u = declare(ctx, grid, len(inputs), inputs_first=bool(rng.random() < 0.5))
        dense = dense_transitions(ctx, grid, inputs, dyn, x, u)
        for chunk in (1, 16, int(rng.integers(2, 200)), 1 << 20):
            model = SymbolicModel.build(ctx, grid, inputs, dyn, x, u, chunk=chunk)
            assert model.transitions == dense, (case, chunk)
            assert model.admissible == ctx.exist(dense, model.x_post)
    with pytest.raises(ValueError):
        SymbolicModel.build(ctx, grid, inputs, dyn, x, u, chunk=0)


def random_nonlinear_case(rng: np.random.Generator):
    """A random nonlinear field ``ẋ = s · tanh(W x + V u) − a x`` (no declared
    invariance, so the relation is built block by block) on a random small grid, some
    dimensions periodic; its growth bound ``s |W| − a I`` (soundness is not what is
    compared here)."""
    dim = int(rng.integers(1, 4))
    m = int(rng.integers(1, 3))
    W, V = rng.uniform(-1, 1, (dim, dim)), rng.uniform(-1, 1, (dim, m))
    scale, a = rng.uniform(0.2, 1, dim), rng.uniform(0, 0.8, dim)

    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return scale * np.tanh(x @ W.T + u @ V.T) - a * x

    def growth(u: np.ndarray) -> np.ndarray:
        bound = scale[:, None] * np.abs(W) - np.diag(a)
        return np.broadcast_to(bound, (*u.shape[:-1], dim, dim))

    shape = rng.integers(3, 10 if dim < 3 else 6, dim)
    eta = rng.uniform(0.15, 0.5, dim)
    lower = -((shape - 1) * eta) / 2
    grid = random_periodic(rng, Grid(tuple(lower), tuple(lower + (shape - 1) * eta), tuple(eta)))
    inputs = rng.uniform(-1, 1, (int(rng.integers(1, 5)), m))
    return grid, Continuous(f, growth, float(rng.uniform(0.1, 0.5)), dim, m, substeps=2), inputs


@pytest.mark.parametrize("batch", range(4))
def test_blockwise_relation_of_nonlinear_models_equals_the_dense_one(batch):
    """Same BDD as the dense per-cell construction on random nonlinear fields, and on the
    vehicle (periodic heading) with its invariance not declared, for several chunks."""
    rng = np.random.default_rng(800 + batch)
    for case in range(8):
        if case == 0:
            grid = Grid((0.0, 0.0, -np.pi + np.pi / 8), (1.2, 0.9, np.pi - np.pi / 8),
                        (0.3, 0.3, np.pi / 4), periodic=(None, None, 2 * np.pi))
            dyn = dataclasses.replace(vehicle(), invariant=())
            inputs = np.array([(a, b) for a in (-1.0, 0.6) for b in (-0.7, 0.0, 0.5)])
        else:
            grid, dyn, inputs = random_nonlinear_case(rng)
        ctx = Context()
        x, u = declare(ctx, grid, len(inputs), inputs_first=bool(rng.random() < 0.5))
        dense = dense_transitions(ctx, grid, inputs, dyn, x, u)
        for chunk in (1, int(rng.integers(2, 100)), 1 << 20):
            model = SymbolicModel.build(ctx, grid, inputs, dyn, x, u, chunk=chunk)
            assert model.transitions == dense, (case, chunk)
            assert model.admissible == ctx.exist(dense, model.x_post)


@pytest.mark.parametrize("batch", range(3))
def test_model_knows_whether_it_is_deterministic(batch):
    """The determinism the model reads off its tables (blocks, or shift-invariant parts)
    is the one counted from its relation."""
    from mas_bdd.synthesis.game import Player

    rng = np.random.default_rng(900 + batch)
    for case in range(12):
        if case % 2:
            grid, dyn, inputs = random_affine_case(rng)
        else:
            grid = Grid((0.0, 0.0), (3.0, 3.0), (1.0, 1.0))
            inputs = rng.integers(-2, 3, (3, 2)) * rng.choice([0.5, 1.0])
            dyn = integrator(1.0)
        ctx, model = build(grid, inputs, dyn)
        counted = Player(model.x, (model.u,), model.transitions).is_deterministic(ctx)
        assert model.deterministic in (None, counted), case
        assert model.deterministic is not None


# ------------------------------------------------------------------------ periodic dimensions
def angle_grid(n: int) -> Grid:
    """``n`` cells covering one turn ``[-π, π)``."""
    eta = 2 * np.pi / n
    return Grid((-np.pi + eta / 2,), (np.pi - eta / 2,), (eta,), periodic=(2 * np.pi,))


def test_periodic_grid_validation_and_wrapping():
    g = angle_grid(8)
    assert g.periodic == (2 * np.pi,) and g.wraps.tolist() == [True]
    assert Grid((0.0,), (1.0,), (1.0,)).periodic == (None,)
    # a point one or more turns away lies in the same cell; nothing lies outside
    pts = np.array([[-np.pi], [0.1], [np.pi], [4 * np.pi + 0.1], [-5 * np.pi], [1e6]])
    idx = g.cell_of(pts)
    assert idx[:, 0].tolist()[:5] == [0, 4, 0, 4, 0]
    assert np.array_equal(g.cell_of(pts + 2 * np.pi), idx)
    assert g.contains(pts).all()
    assert g.cell_of(np.array([[np.nan]])).tolist() == [[-1]]
    # just below the top edge snaps to it, which is the first cell again
    assert g.cell_of(np.array([[np.pi - 1e-12]])).tolist() == [[0]]
    assert g.cell_of(np.array([[np.pi - 1e-6]])).tolist() == [[7]]
    mixed = Grid((0.0, 0.0), (3.0, 3.0), (1.0, 1.0), periodic=(None, 4.0))
    assert mixed.cell_of(np.array([[1.0, 5.2], [4.0, 1.0]])).tolist() == [[1, 1], [-1, -1]]
    with pytest.raises(ValueError, match="period"):
        Grid((0.0,), (3.0,), (1.0,), periodic=(3.0,))  # four cells of 1 cover 4, not 3
    with pytest.raises(ValueError, match="one entry per dimension"):
        Grid((0.0,), (3.0,), (1.0,), periodic=(4.0, None))
    with pytest.raises(ValueError, match="positive"):
        Grid((0.0,), (3.0,), (1.0,), periodic=(-4.0,))


def test_angle_rotated_past_pi_wraps_round():
    g = angle_grid(8)  # cells of π/4, cell 7 = [3π/4, π)
    eta = g.eta[0]
    inputs = np.array([[eta / 2], [2 * eta], [-eta], [9 * eta]])
    ctx, model = build(g, inputs, single_integrator(1))
    # half a cell: [3π/4, π) -> [7π/8, 9π/8): cells 7 and 0 (past π)
    assert successors(ctx, model, (7,), 0) == {(7,), (0,)}
    assert successors(ctx, model, (6,), 1) == {(0,)}  # two cells on from 6
    assert successors(ctx, model, (0,), 2) == {(7,)}  # one back from the first cell
    assert successors(ctx, model, (5,), 3) == {(6,)}  # nine cells on: one turn and one
    table = successor_table(g, inputs, single_integrator(1))
    assert table.admissible.all()
    assert (table.lo[0, 7, 0], table.hi[0, 7, 0]) == (7, 0)
    # stretched eight times, a cell's image is as long as the period: every cell
    ctx, model = build(g, np.zeros((1, 1)), Affine([[8.0]], [[1.0]]))
    assert all(successors(ctx, model, (c,), 0) == {(k,) for k in range(8)} for c in range(8))
    table = successor_table(g, np.zeros((1, 1)), Affine([[8.0]], [[1.0]]))
    assert (table.lo == 0).all() and (table.hi == 7).all()


@pytest.mark.parametrize("batch", range(4))
def test_periodic_soundness(batch):
    """Every concrete step, wrapped, is a symbolic transition; only the dimensions that are
    not periodic can make an input inadmissible."""
    rng = np.random.default_rng(900 + batch)
    checked = 0
    for _ in range(25):
        plain, dyn, inputs = random_affine_case(rng)
        grid = random_periodic(rng, plain)
        ctx, model = build(grid, inputs, dyn, chunk=int(rng.integers(1, 64)))
        table = successor_table(grid, inputs, dyn)
        unwrapped = successor_table(plain, inputs, dyn)
        in_range = (unwrapped.lo >= 0) & (unwrapped.hi < np.asarray(grid.shape))
        assert np.array_equal(table.admissible, np.all(in_range[..., ~grid.wraps], axis=-1))
        eta = np.asarray(grid.eta)
        for flat, cell in enumerate(itertools.product(*(range(n) for n in grid.shape))):
            centre = grid.centre(np.array(cell))
            pts = centre + eta * rng.uniform(-0.5, 0.5, (6, grid.dim))
            pts = np.vstack([pts, centre - eta / 2, centre + eta * (0.5 - 1e-7)])
            for k, u in enumerate(inputs):
                if not table.admissible[k, flat]:
                    continue
                images = dyn.step(pts, np.broadcast_to(u, (len(pts), len(u))))
                assert grid.contains(images).all()
                succ = successors(ctx, model, cell, k)
                for img in grid.cell_of(images):
                    checked += 1
                    assert tuple(int(i) for i in img) in succ, (cell, k, img, succ)
    assert checked > 1000


@pytest.mark.parametrize("make", [lambda: vehicle(), lambda: integrator(0.4, dim=3)])
def test_shift_invariant_relation_equals_the_one_of_every_cell(make):
    """Tabulating the invariant dimensions from shifted representatives gives the
    relation (and its transition count) of integrating every cell."""
    model = make()
    grid = Grid((0.0, 0.0, -1.6), (3.0, 3.0, 1.6), (0.2, 0.2, 0.4))
    inputs = np.array([(a, b) for a in (-0.9, 0.0, 0.6) for b in (-0.6, 0.3)])
    if model.input_dim == 3:
        inputs = np.array([(a, b, a * b) for a, b in inputs])
    ctx = Context()
    x, u = declare_agent(ctx, "a", grid, len(inputs))
    fast = SymbolicModel.build(ctx, grid, inputs, model, x, u)
    slow = SymbolicModel.build(ctx, grid, inputs, dataclasses.replace(model, invariant=()),
                               x, u)
    assert fast.parts and not slow.parts
    assert fast.num_transitions() == slow.num_transitions() > 0
    assert fast.transitions == slow.transitions and fast.admissible == slow.admissible


def test_offset_range_with_a_key_wider_than_int32():
    """Offsets spread over 60,001 values with ranges up to 50,001 cells wide: their
    (low, high) keys pass 2**31, so they are built in 64 bits (not wrapped round)."""
    ctx = Context()
    (x,) = ctx.declare_block([("x", 1 << 17)])
    (u,) = ctx.declare_block([("u", 1)], primed=False)
    low = np.array([[0, 60_000, 0, 60_000]], dtype=np.int32)
    high = low + np.array([[0, 0, 50_000, 50_000]], dtype=np.int32)
    inside, part, wide = _offset_range(ctx, [u, x], (1, 4), (0, 0), x, low.copy(), high,
                                       np.ones((1, 4), dtype=bool))
    post = ctx.post(x)
    for c in range(4):
        at = part & ctx.eq(x, c)
        assert ctx.count(at, [u, x, post]) == high[0, c] - low[0, c] + 1
        for y, member in ((c + low[0, c], True), (c + high[0, c], True),
                          (c + low[0, c] - 1, False), (c + high[0, c] + 1, False)):
            if 0 <= y < post.card:
                assert (at & ctx.eq(post, y) != ctx.false) == member
    block = ctx.in_set(x, range(4))  # the block; codes beyond it are the caller's
    assert ctx.count(wide & inside & block, [u, x]) == 2
