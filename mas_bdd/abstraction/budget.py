"""What abstracting one agent takes in memory, estimated before anything is allocated.

:meth:`SymbolicModel.build <mas_bdd.abstraction.model.SymbolicModel.build>` works in
blocks of (input, cell) codes (its ``chunk``), each a few numpy arrays per state
dimension; labelling tabulates each atom's cells over the grid's whole (padded) code
space.  The constants are measured with ``tracemalloc`` (Affine 2-D: about 133 bytes per
code of a block; the vehicle 3-D: 67; one cell predicate: 12 bytes per padded cell) and
rounded up.  Under a memory cap, :func:`abstraction_budget` picks the block size that
fits and reserves room for the larger of a block and the labelling
(:func:`mas_bdd.budget.reserve`), so a grid too large for the cap is an error
naming the estimate before its arrays exist.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from mas_bdd.abstraction.grid import Grid
from mas_bdd.abstraction.model import CHUNK
from mas_bdd.budget import reserve, resident_bytes
from mas_bdd.symbolic import bits_needed

PAIR_BASE, PAIR_PER_DIM = 16, 64  # bytes per (input, cell) code of a block
LABEL_BYTES = 16  # bytes per padded cell of one cell predicate
MIN_CHUNK = 1 << 12  # smaller blocks only slow the construction down
ARRAY_SHARE = 0.5  # of the room below the cap, what a block may take (the BDDs get the rest)


def _padded(n: int) -> int:
    """Codes of a variable with ``n`` values."""
    return 1 << bits_needed(n) if n > 1 else 1


def padded_cells(grid: Grid) -> int:
    """The grid's cell codes (each dimension padded to a power of two)."""
    return math.prod(_padded(n) for n in grid.shape)


def pair_bytes(grid: Grid) -> int:
    """Array bytes per (input, cell) code of a block."""
    return PAIR_BASE + PAIR_PER_DIM * grid.dim


def block_bytes(grid: Grid, num_inputs: int, chunk: int = CHUNK) -> int:
    """Array bytes of the largest block: ``chunk`` codes, or fewer if the agent has
    fewer, but at least one input on one row of cells (as the blocks are cut)."""
    codes = _padded(num_inputs) * padded_cells(grid)
    row = padded_cells(grid) // _padded(grid.shape[0])
    return max(min(chunk, codes), row) * pair_bytes(grid)


def labelling_bytes(grid: Grid, atoms: int) -> int:
    """Array bytes of labelling ``atoms`` atoms: two boolean masks each over the grid,
    and one cell predicate tabulated at a time."""
    if atoms == 0:
        return 0
    return 2 * atoms * grid.num_cells + LABEL_BYTES * padded_cells(grid)


def abstraction_bytes(grid: Grid, num_inputs: int, atoms: int, chunk: int = CHUNK) -> int:
    """The estimated peak of the arrays of abstracting and labelling one agent."""
    return max(block_bytes(grid, num_inputs, chunk), labelling_bytes(grid, atoms))


def chunk_within(grid: Grid, room: int) -> int:
    """The block size whose arrays take at most :data:`ARRAY_SHARE` of ``room`` bytes
    (between :data:`MIN_CHUNK` and the default :data:`~mas_bdd.abstraction.model.CHUNK`)."""
    return int(min(CHUNK, max(MIN_CHUNK, room * ARRAY_SHARE // pair_bytes(grid))))


@contextmanager
def abstraction_budget(ctx: Any, grid: Grid, num_inputs: int, atoms: int,
                       what: str) -> Iterator[int]:
    """The block size for abstracting an agent (``what`` names it in an error) on
    ``ctx``, with room for its arrays reserved while the block runs; without a memory cap
    the default.  Raises :class:`~mas_bdd.budget.CapReached` when the
    arrays cannot fit below the cap."""
    if ctx.max_memory is None:
        yield CHUNK
        return
    chunk = chunk_within(grid, ctx.max_memory - (resident_bytes() or 0))
    shape = " × ".join(f"{n:,}" for n in grid.shape)
    with reserve(ctx, abstraction_bytes(grid, num_inputs, atoms, chunk),
                 f"{what} ({shape} cells, {num_inputs:,} inputs)"):
        yield chunk
