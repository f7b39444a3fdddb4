"""The symbolic model Σ̂ of one agent: its transition relation over (x, u, x') as a BDD.

``x̂' ∈ F̂(x̂, û)`` iff cell ``x̂'`` meets the over-approximated reach set of ``x̂`` under
``û``; an input whose reach set leaves the grid is inadmissible at that cell (overflow).
On a periodic dimension the reach set wraps round instead and never makes an input
inadmissible.  With this construction ``Q = {(x, x̂) : x ∈ x̂}`` is a feedback
refinement relation (Reissig, Weber, Rungger, IEEE TAC 2017, Thm. VIII.4).

The relation is ``adm(x, u) ∧ ∧_d lo_d(x, u) ≤ x'_d ≤ hi_d(x, u)``.  On a dimension
that does not wrap, the range is taken as offsets ``x'_d − x_d`` (few values) over a
diagram built in bulk from numpy arrays, and its BDD is enumerated node by node from
that diagram (:mod:`mas_bdd.symbolic.offsets`); on a periodic one, the bounds become
bit-vectors of BDDs over (u, x) and ripple comparators tie them to ``x'_d``.  Nothing
is dense in the cells of ``x'``, and the work goes block by block over aligned ranges
of inputs and of the first state dimension, so memory stays bounded by :data:`CHUNK`
(input, cell) pairs whatever the grid (by one input on one row of cells, where a row
alone is larger).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace

import numpy as np

from mas_bdd.abstraction.dynamics import Dynamics
from mas_bdd.abstraction.grid import SNAP, Grid, quantise
from mas_bdd.abstraction.labelling import Region
from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.symbolic.context import Tabulator
from mas_bdd.symbolic.offsets import Offsets, offset_relation

CHUNK = 1 << 20
"""(input, cell) codes built at once: bounds the memory of the construction (a few
hundred bytes per pair for the reach sets) while keeping numpy's arrays long."""


PASS = 1 << 16
"""(input, cell) pairs whose reach boxes are computed and quantised at once: the
temporaries of a pass stay in the processor's cache (DC-DC's block of 641,601 cells
at once took about 15 % longer on a busy machine)."""


@dataclass(frozen=True)
class SuccessorTable:
    """Per (input, cell): the index range of successor cells per dimension and admissibility.

    On a periodic dimension the range is taken modulo the number of cells ``n`` there:
    ``lo <= hi`` is the run ``lo .. hi``, ``lo > hi`` wraps round (``lo .. n-1`` and
    ``0 .. hi``), and a reach set as long as the period gives ``0 .. n-1``.  The ranges
    are meaningful where the pair is admissible.
    """

    lo: np.ndarray  # (inputs, cells, dim) int32, a view of dimension-major storage
    hi: np.ndarray  # (inputs, cells, dim) int32, inclusive
    admissible: np.ndarray  # (inputs, cells) bool


def successor_table(
    grid: Grid, inputs: np.ndarray, dynamics: Dynamics, cells: slice = slice(None),
    centres: np.ndarray | None = None,
) -> SuccessorTable:
    """Successor cell ranges of every pair of an input and a cell of ``cells`` (a range of
    flat cell indices, all by default), computed with numpy :data:`PASS` pairs at a
    time; ``centres``: those cells' centres if already known."""
    if centres is None:
        centres = grid.centres_of(cells)
    if max(grid.shape) >= 1 << 30:
        raise ValueError(f"a grid of {max(grid.shape)} cells on one dimension is too large")
    shape = (grid.dim, len(inputs), len(centres))  # one contiguous array per dimension
    out_lo = np.empty(shape, dtype=np.int32)
    out_hi = np.empty(shape, dtype=np.int32)
    admissible = np.ones(shape[1:], dtype=bool)
    step = max(1, PASS // max(1, len(inputs)))
    for s in range(0, len(centres), step):
        part = slice(s, s + step)
        lo, hi = _reach_ranges(grid, inputs, dynamics, centres[part])
        for d in range(grid.dim):
            out_lo[d, :, part], out_hi[d, :, part], ok = _on_grid(grid, d, lo[..., d],
                                                                  hi[..., d])
            admissible[:, part] &= ok
    return SuccessorTable(lo=out_lo.transpose(1, 2, 0), hi=out_hi.transpose(1, 2, 0),
                          admissible=admissible)


def _reach_ranges(
    grid: Grid, inputs: np.ndarray, dynamics: Dynamics, centres: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The cells each reach box meets, as whole-number positions ``lo .. hi`` in cells
    from the grid's first edge (neither wrapped nor clipped), shape ``(inputs, cells,
    dim)``."""
    # the reach set of the quantiser's cell [k − SNAP, k + 1 − SNAP): shift the centres
    eta = np.asarray(grid.eta)
    boxes = dynamics.reach_boxes(centres - SNAP * eta, eta, inputs)
    if not (np.isfinite(boxes.lo).all() and np.isfinite(boxes.hi).all()):
        raise ValueError("the dynamics produced a non-finite reach set (NaN or infinity)")
    lo = quantise(grid.to_cells(boxes.lo))
    np.floor(lo, out=lo)
    hi = quantise(grid.to_cells(boxes.hi))
    closed = np.asarray(boxes.hi_closed)  # tested before broadcasting: small
    if closed.all():
        np.floor(hi, out=hi)
    elif not closed.any():  # open above: the cell below an edge the bound lies on
        np.ceil(hi, out=hi)
        hi -= 1
    else:
        hi = np.where(np.broadcast_to(closed, hi.shape), np.floor(hi), np.ceil(hi) - 1)
    np.maximum(hi, lo, out=hi)  # a degenerate open interval still contains its cell
    return lo, hi


def _on_grid(
    grid: Grid, d: int, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cell indices ``lo .. hi`` on dimension ``d`` (see :class:`SuccessorTable`) from
    whole-number positions, and where the range stays on the grid there."""
    n = grid.shape[d]
    if grid.periodic[d] is None:
        lo, hi = grid.index_on(d, lo), grid.index_on(d, hi)
        return lo, hi, (lo >= 0) & (hi < n)
    whole = hi - lo + 1 >= n  # covers the period: every cell
    lo, hi = grid.index_on(d, np.where(whole, 0, lo)), grid.index_on(d, np.where(whole, n - 1, hi))
    return lo, hi, np.ones(lo.shape, dtype=bool)


@dataclass
class SymbolicModel:
    """Σ̂ = (X̂, Û, F̂) of one agent on a shared :class:`Context`."""

    ctx: Context
    grid: Grid
    inputs: np.ndarray
    dynamics: Dynamics
    x: tuple[IntVar, ...]
    u: IntVar
    transitions: BDDNode  # over x, u, x'
    admissible: BDDNode  # over x, u: inputs with a successor inside the grid
    parts: tuple[tuple[BDDNode, tuple[IntVar, ...]], ...] = ()
    """Conjuncts of ``transitions``, each with the pre-state variables whose post-state
    copies no later conjunct mentions (an early-quantification schedule for
    predecessors); empty: ``transitions`` alone, with every ``x``."""
    deterministic: bool | None = None
    """Whether every admissible (cell, input) has one successor cell; None: not known
    (the game then counts)."""

    def schedule(self) -> tuple[tuple[BDDNode, tuple[IntVar, ...]], ...]:
        """:attr:`parts`, or ``transitions`` with all of ``x`` when there are none."""
        return self.parts or ((self.transitions, self.x),)

    @property
    def x_post(self) -> tuple[IntVar, ...]:
        return tuple(self.ctx.post(v) for v in self.x)

    @property
    def num_cells(self) -> int:
        return self.grid.num_cells

    def num_transitions(self) -> int:
        """Number of (x̂, û, x̂') triples of F̂."""
        return self.ctx.count(self.transitions, [*self.x, self.u, *self.x_post])

    def keeping_clear(self, regions: Sequence[Region]) -> SymbolicModel:
        """This model without the inputs whose flow tube over ``[0, τ]`` meets one of
        ``regions``: safety between sampling instants, not only at them."""
        if not regions:
            return self
        blocked = tube_blocked(self.grid, self.inputs, self.dynamics, regions)
        clear = self.ctx.tabulator([self.u, *self.x]).table(~blocked)
        return replace(self, transitions=self.transitions & clear,
                       admissible=self.admissible & clear,
                       parts=(*self.schedule(), (clear, ())),
                       deterministic=True if self.deterministic else None)

    def cell_predicate(self, mask: np.ndarray) -> BDDNode:
        """The set of cells where a boolean array of shape ``grid.shape`` is true."""
        return self.ctx.table(list(self.x), np.asarray(mask, dtype=bool))

    def cell_values(self, index: Sequence[int]) -> dict[IntVar, int]:
        return dict(zip(self.x, (int(i) for i in index), strict=True))

    @classmethod
    def build(
        cls,
        ctx: Context,
        grid: Grid,
        inputs: np.ndarray,
        dynamics: Dynamics,
        x: Sequence[IntVar],
        u: IntVar,
        chunk: int = CHUNK,
    ) -> SymbolicModel:
        """Abstract ``dynamics`` on ``grid`` over the already declared ``x`` and ``u``.

        ``chunk`` bounds the (input, cell) codes handled at once (see :data:`CHUNK`).
        """
        inputs = np.atleast_2d(np.asarray(inputs, dtype=float))
        if inputs.shape[1] != dynamics.input_dim:
            raise ValueError(
                f"inputs have {inputs.shape[1]} components, the dynamics expect "
                f"{dynamics.input_dim}"
            )
        if grid.dim != dynamics.state_dim:
            raise ValueError(
                f"grid has {grid.dim} dimensions, the dynamics have {dynamics.state_dim}"
            )
        if [v.card for v in x] != list(grid.shape) or u.card != len(inputs):
            raise ValueError("declared variables do not match the grid and input set")
        invariant = tuple(getattr(dynamics, "invariant", ()))
        if invariant:
            transitions, admissible, parts, single = _shift_invariant_relation(
                ctx, grid, inputs, dynamics, x, u, invariant)
            return cls(ctx, grid, inputs, dynamics, tuple(x), u, transitions, admissible, parts,
                       single)
        transitions = admissible = ctx.false
        deterministic = True
        row = grid.num_cells // grid.shape[0]
        centres: dict[tuple[int, int], np.ndarray] = {}  # of each row block, for every input
        for ks, rows in blocks(ctx, grid, x, u, chunk):
            span = (rows.start, rows.stop)
            if span not in centres:
                centres.clear()
                centres[span] = grid.centres_of(slice(rows.start * row, rows.stop * row))
            part, adm, single = _block_relation(ctx, grid, inputs, dynamics, x, u, ks, rows,
                                                centres[span])
            transitions |= part
            admissible |= adm
            deterministic &= single
        return cls(ctx, grid, inputs, dynamics, tuple(x), u, transitions, admissible,
                   deterministic=deterministic)


def blocks(
    ctx: Context, grid: Grid, x: Sequence[IntVar], u: IntVar, chunk: int,
) -> Iterator[tuple[slice, slice]]:
    """Blocks of aligned inputs and of aligned first-dimension cells ("rows") whose
    padded code space stays within ``chunk`` where it can (one input on one row at
    least): several inputs only where all rows fit beside them.

    The blocks fix the top bits of ``u`` and ``x[0]``: blocks that differ high in the
    order share no nodes, so joining their relations is cheap.  Fewer, larger blocks
    pay the fixed cost of a block (its diagrams) fewer times: on the 17 × 17 × 13
    vehicle with 49 inputs one block took 0.3 s, one block per input 2.6 s.
    """
    if chunk < 1:
        raise ValueError(f"chunk must be positive, got {chunk}")
    free = x[0].nbits  # bits of x[0] left free in a block
    space = 1 << sum(v.nbits for v in x)
    while space > chunk and free:
        free -= 1
        space >>= 1
    r_step = 1 << free
    k_step = 1  # inputs per block: as many aligned ones as fit beside whole rows
    while k_step < u.card and space * k_step * 2 <= chunk:
        k_step *= 2
    ks = [slice(k, min(k + k_step, u.card)) for k in range(0, u.card, k_step)]
    rows = [slice(r, min(r + r_step, grid.shape[0])) for r in range(0, grid.shape[0], r_step)]
    level = ctx.bdd.level_of_var
    if level(u.bits[0]) < level(x[0].bits[0]):
        yield from itertools.product(ks, rows)
    else:  # the rows first: their top bits lie above the inputs'
        yield from ((k, r) for r, k in itertools.product(rows, ks))


def _block_relation(
    ctx: Context,
    grid: Grid,
    inputs: np.ndarray,
    dynamics: Dynamics,
    x: Sequence[IntVar],
    u: IntVar,
    ks: slice,
    rows: slice,
    centres: np.ndarray | None = None,
) -> tuple[BDDNode, BDDNode, bool]:
    """F̂ and its admissible set on the inputs ``ks`` and the cells of ``rows``, and
    whether each admissible pair there has one successor.

    A dimension that does not wrap gets its range as offsets from the cell's own index
    (:func:`_offset_range`), which take few values where the cells move by a few cells;
    a periodic one as absolute bounds (:func:`_successor_range`).
    """
    row = grid.num_cells // grid.shape[0]
    table = successor_table(grid, inputs[ks], dynamics, slice(rows.start * row, rows.stop * row),
                            centres)
    shape = (ks.stop - ks.start, rows.stop - rows.start, *grid.shape[1:])
    start = (ks.start, rows.start, *(0,) * (grid.dim - 1))
    tab = ctx.tabulator([u, *x], shape, start)
    admissible = tab.cube
    parts = []
    wide = ctx.false
    for d, var in enumerate(x):
        lo, hi = (a[:, :, d].reshape(shape) for a in (table.lo, table.hi))  # views
        if grid.wraps[d]:
            lo, hi = (np.clip(a, 0, var.card - 1) for a in (lo, hi))
            part, more = _successor_range(ctx, tab, ctx.post(var), lo, hi, True)
            parts.append(part)
            wide |= more
            continue
        index = np.arange(start[1 + d], start[1 + d] + shape[1 + d], dtype=lo.dtype).reshape(
            (1,) * (1 + d) + (-1,) + (1,) * (grid.dim - 1 - d))
        ok = (lo >= 0) & (hi < var.card)
        lo -= index  # offsets, in the block's own table
        hi -= index
        inside, part, more = _offset_range(ctx, [u, *x], shape, start, var, lo, hi, ok)
        admissible &= inside
        parts.append(part)
        wide |= more
    if grid.wraps.all():  # nothing ruled out the codes outside the block
        admissible = tab.table(table.admissible.reshape(shape))
    else:  # a diagram over fewer variables is true beyond the block on the others
        for v, n, s in zip([u, *x], shape, start, strict=True):
            admissible &= ctx.tabulator([v], (n,), (s,)).table(np.ones(n, dtype=bool))
    single = (admissible & wide) == ctx.false  # no admissible pair with two cells on a dimension
    return _conjoin([admissible, *parts]), admissible, single


def _shift_invariant_relation(
    ctx: Context,
    grid: Grid,
    inputs: np.ndarray,
    dynamics: Dynamics,
    x: Sequence[IntVar],
    u: IntVar,
    invariant: Sequence[int],
) -> tuple[BDDNode, BDDNode, tuple[tuple[BDDNode, tuple[IntVar, ...]], ...], bool]:
    """F̂, its admissible set, its parts and whether it is deterministic, for dynamics
    that commute with shifts along the ``invariant`` dimensions: the reach boxes of the
    cells with index 0 there, moved by whole cells, are those of every cell.

    Each dimension's successor range then depends on the input, the other dimensions
    and (if invariant) its own cell only, so it is tabulated over those alone, and the
    relation is the conjunction of these small parts.  They are also returned as a
    quantification schedule: the other dimensions first (their parts are the smallest),
    then the invariant ones from the last, and the admissible set.
    """
    rest, rest_shape, index = _representatives(grid, invariant)
    lo, hi = _reach_ranges(grid, inputs, dynamics, grid.centre(index))
    parts: dict[int, BDDNode] = {}
    admissible = []
    wide = ctx.false
    for d, var in enumerate(x):
        low, high = (a[..., d].reshape(len(inputs), *rest_shape) for a in (lo, hi))
        over = [u, *(x[r] for r in rest)]
        if d in invariant:  # position k on d: the representative's range moved by k
            k = np.arange(grid.shape[d]).reshape(1, -1, *(1,) * len(rest))
            low, high = low[:, None] + k, high[:, None] + k
            over.insert(1, var)
        low, high, ok = _on_grid(grid, d, low, high)
        tab = ctx.tabulator(over)
        admissible.append(tab.table(ok))
        low, high = (np.clip(a, 0, var.card - 1) for a in (low, high))
        parts[d], more = _successor_range(ctx, tab, ctx.post(var), low, high,
                                          bool(grid.wraps[d]))
        wide |= more
    adm = _conjoin(admissible)
    order = [*rest, *reversed(invariant)]
    schedule = (*((parts[d], (x[d],)) for d in order), (adm, ()))
    single = (adm & wide) == ctx.false  # no admissible pair with two cells on a dimension
    return _conjoin([adm, *parts.values()]), adm, schedule, single


def _representatives(
    grid: Grid, invariant: Sequence[int]
) -> tuple[list[int], tuple[int, ...], np.ndarray]:
    """The dimensions not in ``invariant``, their cell counts, and the indices of the
    cells with index 0 on every invariant dimension (C order over the others)."""
    rest = [d for d in range(grid.dim) if d not in invariant]
    rest_shape = tuple(grid.shape[d] for d in rest)
    index = np.zeros((int(np.prod(rest_shape)), grid.dim), dtype=np.int64)
    if rest:
        index[:, rest] = np.stack(np.unravel_index(np.arange(len(index)), rest_shape), axis=-1)
    return rest, rest_shape, index


def tube_blocked(
    grid: Grid, inputs: np.ndarray, dynamics: Dynamics, regions: Sequence[Region]
) -> np.ndarray:
    """Whether the flow tube over ``[0, τ]`` of each (input, cell) meets one of
    ``regions`` (boolean, shape ``(inputs, *grid.shape)``); tubes are computed once per
    representative cell when the dynamics ignore some dimensions."""
    tube = getattr(dynamics, "tube", None)
    if tube is None:
        raise ValueError("safety between sampling instants needs continuous-time dynamics "
                         "(a flow over [0, tau]); this model is a discrete-time map")
    invariant = list(getattr(dynamics, "invariant", ()))
    rest, rest_shape, index = _representatives(grid, invariant)
    segments = zip(*tube(grid.centre(index), np.asarray(grid.eta), inputs), strict=True)
    k = len(inputs)
    axes = (k, *rest_shape, *(1,) * len(invariant))

    def along(a: np.ndarray, d: int) -> np.ndarray:
        """Bound on dimension ``d`` of every cell's tube (moved along ``d`` if invariant)."""
        v = a[..., d].reshape(axes)
        if d not in invariant:
            return v
        shift = [1] * v.ndim
        shift[1 + len(rest) + invariant.index(d)] = grid.shape[d]
        return v + (np.arange(grid.shape[d]) * grid.eta[d]).reshape(shift)

    blocked = np.zeros((k, *rest_shape, *(grid.shape[d] for d in invariant)), dtype=bool)
    for (lo, hi), region in itertools.product(segments, regions):
        meets = np.ones((1,) * blocked.ndim, dtype=bool)
        for a, b, d in zip(region.lo, region.hi, region.dims, strict=True):
            low, high = along(lo, d), along(hi, d)
            period = grid.periodic[d]
            if period is not None:  # the copy of [a, b] at or after low, the first that can meet
                shift = np.ceil((low - b) / period) * period
                a, b = a + shift, b + shift
            meets = meets & (low <= b) & (high >= a)
        blocked |= meets
    order = [0, *(1 + (rest.index(d) if d in rest else len(rest) + invariant.index(d))
                  for d in range(grid.dim))]
    return np.transpose(blocked, order)


def _conjoin(fs: list[BDDNode]) -> BDDNode:
    """The conjunction of ``fs`` as a balanced tree, which keeps the operands of similar
    size (faster than conjoining one by one into a growing result)."""
    while len(fs) > 1:
        fs = [fs[i] & fs[i + 1] if i + 1 < len(fs) else fs[i] for i in range(0, len(fs), 2)]
    return fs[0]


def _offset_range(
    ctx: Context, vars_: Sequence[IntVar], shape: Sequence[int], start: Sequence[int],
    var: IntVar, low: np.ndarray, high: np.ndarray, ok: np.ndarray,
) -> tuple[BDDNode, BDDNode, BDDNode]:
    """Where ``ok`` holds; where it holds and ``var' − var`` lies in ``low .. high``;
    and where it holds and ``low < high`` (offsets in cells, arrays over the block
    ``shape`` at ``start`` of ``vars_``; the codes beyond the block are left to the
    caller).  ``low`` is overwritten.

    One diagram of the offset pairs over (u, x) gives all three: the relation by
    :func:`~mas_bdd.symbolic.offsets.offset_relation`, node by node (no vector spells
    the absolute bounds, whose low bits are complex functions of the cell, and no
    comparator combines large operands).  The diagram leaves out the variables the
    offsets do not depend on (a dimension that moves on its own, as in DC-DC's first
    mode).
    """
    if not ok.any():
        return ctx.false, ctx.false, ctx.false
    top, bottom = np.iinfo(low.dtype).max, np.iinfo(low.dtype).min
    a_min, a_max = int(low.min(where=ok, initial=top)), int(low.max(where=ok, initial=bottom))
    b_min = int(high.min(where=ok, initial=top))
    b_max = int(high.max(where=ok, initial=bottom))
    width = b_max - b_min + 1
    key = low if (a_max - a_min + 1) * width < 1 << 31 else low.astype(np.int64)
    key -= a_min  # (low - a_min) * width + (high - b_min), in place
    key *= width
    key += high
    key -= b_min
    np.copyto(key, -1, where=~ok)
    kept = []
    for axis in range(key.ndim):
        n = key.shape[axis]
        first = key.take([0], axis=axis)
        if n > 1 and np.array_equal(first, key.take([n - 1], axis=axis)) \
                and (key == first).all():
            key = first
        else:
            kept.append(axis)
    key = key.reshape([key.shape[a] for a in kept])
    tab = ctx.tabulator([vars_[a] for a in kept], [shape[a] for a in kept],
                        [start[a] for a in kept])
    diagram = tab.diagram(key, pad=-1)
    real = diagram.leaves >= 0
    e_low, e_high = np.divmod(diagram.leaves, width)
    offsets = Offsets(var, ctx.post(var), e_low + a_min, e_high + b_min)
    return (diagram.bdd(real), offset_relation(ctx, diagram, real, [offsets]),
            diagram.bdd(real & (e_low + a_min != e_high + b_min)))


def _successor_range(
    ctx: Context, tab: Tabulator, post: IntVar, lo: np.ndarray, hi: np.ndarray, wraps: bool
) -> tuple[BDDNode, BDDNode]:
    """``post`` in the cells ``lo .. hi`` (wrapping round where ``lo > hi`` if ``wraps``),
    and where the range has more than one cell: one diagram of the pairs (lo, hi) over
    (u, x) gives both bounds as bit-vectors, and comparators tie them to ``post``."""
    n = post.card
    diagram = tab.diagram(lo.astype(np.int32 if n * n < 1 << 31 else np.int64) * n + hi)
    low, high = np.divmod(diagram.leaves, n)
    above = ctx.at_least(post, diagram.vector(low, post.nbits))
    below = ctx.at_most(post, diagram.vector(high, post.nbits))
    wide = diagram.bdd(low != high)
    if not wraps:
        return above & below, wide
    around = diagram.bdd(low > high)
    return ctx.bdd.ite(around, (above | below) & ctx.valid([post]), above & below), wide


def declare_agent(
    ctx: Context, name: str, grid: Grid, num_inputs: int
) -> tuple[list[IntVar], IntVar]:
    """Declare one agent's state (one variable per dimension) and input in one block."""
    specs = [(f"{name}.x{d}", c) for d, c in enumerate(grid.shape)]
    x = ctx.declare_block(specs)
    (u,) = ctx.declare_block([(f"{name}.u", num_inputs)], primed=False)
    return x, u

