"""A uniform grid of half-open cells ``c + [-η/2, η/2)`` over a box of centres.

A dimension may be periodic (an angle): its cells then cover exactly one period and
points anywhere on the real line are wrapped into it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SNAP = 1e-9  # band (in cells) below an edge that the quantiser counts as on the edge
NOISE = 1e-12  # float noise (in cells) cleaned off computed positions
PERIOD_TOL = 1e-6  # cells: how far a period may lie from its cells' span


def snap(cells: np.ndarray, tol: float = SNAP) -> np.ndarray:
    """Round positions measured in cells to the nearest edge when within ``tol`` (a
    fresh array; two passes of temporaries, as these arrays hold every reach box)."""
    cells = np.asarray(cells, dtype=float)
    nearest = np.round(cells, out=np.empty_like(cells))
    gap = np.subtract(cells, nearest, out=np.empty_like(cells))
    np.abs(gap, out=gap)
    np.copyto(nearest, cells, where=~(gap < tol))
    return nearest


def wrapped_gap(diff: np.ndarray, period: float | None) -> np.ndarray:
    """``|diff|`` on a line, or the shorter way round a circle of length ``period``."""
    gap = np.abs(np.asarray(diff, dtype=float))
    if period is None:
        return gap
    gap = np.mod(gap, period)
    return np.minimum(gap, period - gap)


def quantise(cells: np.ndarray) -> np.ndarray:
    """Positions in cells as the quantiser sees them: a point less than ``SNAP`` below an
    edge counts as on it, so cell k is ``[k − SNAP, k + 1 − SNAP)`` in cell units."""
    return snap(np.asarray(cells) + SNAP, NOISE)


@dataclass(frozen=True)
class Grid:
    """Cell centres from ``lower`` to ``upper`` in steps of ``eta`` in every dimension.

    Cells are half-open, ``c + [-η/2, η/2)``, so every point of the covered box lies in
    exactly one cell and the quantiser ``Q`` is a function.

    ``periodic`` gives the period of each dimension, ``None`` where it is not periodic
    (the default: none is).  A periodic dimension's cells must cover exactly one period,
    ``upper - lower + eta == period``; a point ``p`` there lies in the cell of
    ``p mod period`` (taken from the first cell's lower edge), so the dynamics must be
    periodic in it too.
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    eta: tuple[float, ...]
    periodic: tuple[float | None, ...] | None = None

    def __post_init__(self) -> None:
        lower = tuple(float(v) for v in self.lower)
        upper = tuple(float(v) for v in self.upper)
        eta = tuple(float(v) for v in self.eta)
        if not (len(lower) == len(upper) == len(eta)) or not lower:
            raise ValueError("grid lower, upper and eta need the same positive length")
        for d, (lo, hi, e) in enumerate(zip(lower, upper, eta, strict=True)):
            if not np.isfinite([lo, hi, e]).all():
                raise ValueError(f"grid dimension {d}: bounds and eta must be finite numbers")
            if e <= 0:
                raise ValueError(f"grid dimension {d}: eta must be positive, got {e}")
            if hi < lo:
                raise ValueError(f"grid dimension {d}: upper centre {hi} is below lower {lo}")
            steps = (hi - lo) / e
            if abs(steps - round(steps)) > 1e-6:
                raise ValueError(
                    f"grid dimension {d}: (upper - lower) / eta = {steps:g} is not a whole "
                    "number of cells"
                )
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "eta", eta)
        object.__setattr__(self, "periodic", self._periods())

    def _periods(self) -> tuple[float | None, ...]:
        """The checked periods, one per dimension."""
        if self.periodic is None:
            return (None,) * self.dim
        periods = tuple(None if p is None else float(p) for p in self.periodic)
        if len(periods) != self.dim:
            raise ValueError(f"periodic needs one entry per dimension ({self.dim}), got "
                             f"{len(periods)}")
        for d, p in enumerate(periods):
            if p is None:
                continue
            span = self.upper[d] - self.lower[d] + self.eta[d]
            if not np.isfinite(p) or p <= 0:
                raise ValueError(f"grid dimension {d}: the period must be a positive number, "
                                 f"got {p}")
            if abs(span - p) > PERIOD_TOL * self.eta[d]:
                raise ValueError(
                    f"grid dimension {d}: the cells cover upper - lower + eta = {span!r}, "
                    f"not one period {p!r}"
                )
        return periods

    @property
    def dim(self) -> int:
        return len(self.eta)

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of cells per dimension."""
        return tuple(
            int(round((hi - lo) / e)) + 1
            for lo, hi, e in zip(self.lower, self.upper, self.eta, strict=True)
        )

    @property
    def num_cells(self) -> int:
        return math.prod(self.shape)

    @property
    def wraps(self) -> np.ndarray:
        """Whether each dimension is periodic (boolean array of shape ``(dim,)``)."""
        return np.array([p is not None for p in self.periodic], dtype=bool)

    @property
    def edge(self) -> np.ndarray:
        """Lower edge of the first cell in each dimension."""
        return np.asarray(self.lower) - np.asarray(self.eta) / 2

    def centres(self) -> np.ndarray:
        """Centres of all cells, shape ``(num_cells, dim)``, C order over ``shape``."""
        return self.centres_of(slice(None))

    def centres_of(self, cells: slice) -> np.ndarray:
        """Centres of a range of cells (flat indices in C order), shape ``(cells, dim)``."""
        flat = np.arange(*cells.indices(self.num_cells))  # never all cells for a block
        return self.centre(np.stack(np.unravel_index(flat, self.shape), axis=-1))

    def centre(self, index: np.ndarray) -> np.ndarray:
        """Centre of the cells with integer ``index`` (last axis = dimension)."""
        index = np.asarray(index)
        if index.ndim == 0 or index.shape[-1] != self.dim:  # numpy's broadcasting
            return np.asarray(self.lower) + index * np.asarray(self.eta)
        out = np.empty(index.shape)
        for d in range(self.dim):  # a column at a time (see to_cells)
            np.multiply(index[..., d], self.eta[d], out=out[..., d])
            out[..., d] += self.lower[d]
        return out

    def to_cells(self, points: np.ndarray) -> np.ndarray:
        """Positions measured in cells from the first edge (not wrapped).

        One dimension at a time: broadcasting a ``(dim,)`` vector runs numpy's inner
        loop over the short last axis, several times slower on these large arrays.
        """
        points = np.asarray(points, dtype=float)
        if points.ndim == 0 or points.shape[-1] != self.dim:  # numpy's broadcasting
            return (points - self.edge) / np.asarray(self.eta)
        cells = np.empty(points.shape)
        edge = self.edge
        for d in range(self.dim):
            np.subtract(points[..., d], edge[d], out=cells[..., d])
            cells[..., d] /= self.eta[d]
        return cells

    def cell_of(self, points: np.ndarray) -> np.ndarray:
        """Integer cell index of each point (last axis = dimension); -1 where outside.

        Periodic dimensions wrap: only non-finite coordinates lie outside them.
        """
        cells = quantise(self.to_cells(points))
        finite = np.isfinite(cells)
        idx = self.index(np.floor(np.where(finite, cells, -1.0)))
        inside = np.all(finite & (idx >= 0) & (idx < np.asarray(self.shape)), axis=-1)
        return np.where(inside[..., None], idx, -1)

    def index(self, cells: np.ndarray) -> np.ndarray:
        """Whole-number cell positions (floats, last axis = dimension) as integer indices:
        wrapped into the period on periodic dimensions, clipped to ``-1 .. shape`` on the
        others (so far-off positions stay outside without overflowing)."""
        out = np.empty(np.shape(cells), dtype=np.int64)
        for d in range(self.dim):
            out[..., d] = self.index_on(d, cells[..., d])
        return out

    def index_on(self, d: int, cells: np.ndarray) -> np.ndarray:
        """:meth:`index` of whole-number positions on dimension ``d`` alone."""
        n = self.shape[d]
        col = np.mod(cells, n) if self.periodic[d] is not None else np.clip(cells, -1, n)
        return np.asarray(col).astype(np.int64)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether each point lies in a cell of the grid."""
        return np.all(self.cell_of(points) >= 0, axis=-1)
