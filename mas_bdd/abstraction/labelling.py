"""Atomic propositions from box regions, approximated so that guarantees transfer.

Each atom gets two cell sets: where it *must* hold (every point of the cell is in the
region) and where it *may* hold (some point is).  An atom that occurs only positively in
the specification is taken to hold exactly on the cells inside its region (inner
approximation), one that occurs only negatively on the cells that meet it (outer): then
whenever the abstract labels satisfy the specification, so do the labels of every
concrete point in the cells.  Otherwise (both polarities, or a task given as an
automaton) the cells between the two approximations have both values, and the game lets
the adversary choose — sound for any task, at the price of a nondeterministic product.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np

from mas_bdd.abstraction.grid import NOISE, Grid, quantise, snap

SLACK = 1e-10  # cells: float noise of a box's copies whole periods away stays below it


class Approximation(Enum):
    INNER = "inner"
    OUTER = "outer"


@dataclass(frozen=True)
class Region:
    """A closed box ``[lo, hi]`` over the given state dimensions; on a periodic
    dimension it stands for all its copies a whole number of periods apart, so it may
    cross the period's end (``[3, 3.5]`` on an angle in ``[-π, π)`` takes in
    ``[-π, 3.5 − 2π]``)."""

    name: str
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    dims: tuple[int, ...] = (0, 1)

    def __post_init__(self) -> None:
        if not (len(self.lo) == len(self.hi) == len(self.dims)) or not self.lo:
            raise ValueError(f"region {self.name!r}: lo, hi and dims need the same length")
        for a, b in zip(self.lo, self.hi, strict=True):
            if not (np.isfinite(a) and np.isfinite(b)) or a > b:
                raise ValueError(f"region {self.name!r}: bounds [{a}, {b}] are not an interval")

    def contains(self, points: np.ndarray,
                 periods: Sequence[float | None] | None = None) -> np.ndarray:
        """Whether concrete points (last axis = full state) lie in the region; on a
        dimension with a period (``periods`` per state dimension, as ``Grid.periodic``) a
        point lies in it when one of its copies a whole number of periods away does."""
        p = np.asarray(points, dtype=float)[..., list(self.dims)]
        lo, hi = np.asarray(self.lo), np.asarray(self.hi)
        if periods is not None:
            for axis, d in enumerate(self.dims):
                period = periods[d]
                if period is not None:
                    shift = np.floor((p[..., axis] - lo[axis]) / period) * period
                    p[..., axis] -= shift  # the copy at or just above lo
        return np.all((p >= lo) & (p <= hi), axis=-1)


class LabellingError(ValueError):
    """A region cannot be labelled soundly (e.g. mixed polarity on a misaligned box)."""


def cell_mask(grid: Grid, region: Region, how: Approximation) -> np.ndarray:
    """Boolean array over ``grid.shape``: cells inside (INNER) or meeting (OUTER) the box."""
    if max(region.dims) >= grid.dim:
        raise LabellingError(
            f"region {region.name!r} names dimension {max(region.dims)} but the grid has "
            f"{grid.dim}"
        )
    mask = np.ones(grid.shape, dtype=bool)
    for axis, d in enumerate(region.dims):
        e = grid.eta[d]
        k = np.arange(grid.shape[d])
        # cell k spans [edge + k e, edge + (k+1) e) in cell units [k, k+1)
        lo, hi = (np.array([region.lo[axis], region.hi[axis]]) - grid.edge[d]) / e
        if how is Approximation.OUTER:
            # the cells the quantiser puts some point within SLACK of the box in
            a, b = float(quantise(lo - SLACK)), float(quantise(hi + SLACK))
        else:
            # a lower end just above an edge stays above it: the quantiser puts the edge
            # into the cell; just below, a point counts as on the edge (grid.quantise)
            a, b = max(float(snap(lo)), float(snap(lo, NOISE))), float(snap(hi))
        n = grid.shape[d]
        if grid.periodic[d] is None:
            ok = _covered(k, a, b, how)
        elif b - a >= n:  # the box goes all the way round
            ok = np.ones(n, dtype=bool)
        else:  # the box from the copy of its lower end in the first period, maybe past it
            shift = np.floor(a / n) * n
            ok = _covered(k, a - shift, b - shift, how) | _covered(k + n, a - shift,
                                                                    b - shift, how)
        shape = [1] * grid.dim
        shape[d] = grid.shape[d]
        mask &= ok.reshape(shape)
    return mask


def _covered(k: np.ndarray, a: float, b: float, how: Approximation) -> np.ndarray:
    """Cells ``[k, k+1)`` (in cell units) inside, or meeting, ``[a, b]``."""
    if how is Approximation.INNER:
        return (k >= a) & (k + 1 <= b)
    return (k <= b) & (k + 1 > a)


@dataclass(frozen=True)
class AtomLabel:
    """Cells where an atom surely holds (``must``) and possibly holds (``may``)."""

    must: np.ndarray
    may: np.ndarray

    @property
    def exact(self) -> bool:
        return bool(np.array_equal(self.must, self.may))


def atom_labels(
    grid: Grid, regions: Sequence[Region], polarity: dict[str, str]
) -> dict[str, AtomLabel]:
    """The labels of the atoms in ``polarity`` ("positive", "negative" or "both")."""
    by_name = {r.name: r for r in regions}
    labels: dict[str, AtomLabel] = {}
    for atom, how in polarity.items():
        region = by_name[atom]
        inner = cell_mask(grid, region, Approximation.INNER)
        outer = inner if how == "positive" else cell_mask(grid, region, Approximation.OUTER)
        labels[atom] = AtomLabel(outer if how == "negative" else inner, outer)
    return labels
