"""Pairwise control barrier functions on symbolic models: ``Ŝ`` and the pruning relation.

For ``B_ij(x) = ‖p_i − p_j‖∞ − d`` (on a periodic position dimension the gap the
shorter way round) the symbolic safe set is
``Ŝ_ij = {x̂ : B(c_x̂) − L·η_max/2 ≥ 0}`` and an input is kept at ``x̂ ∈ Ŝ`` iff every
successor satisfies ``B(c_x̂') − B(c_x̂) ≥ −α(B(c_x̂) − L·η_max/2)``.  On a grid the
distance of centres takes few values ``v``, so the violating pairs are a union over
``v`` of ``[N(x) = v] ∧ ∃x'. T ∧ [N(x') < thr(v)]``, each part built from comparators
on one coordinate of the two agents and quantified at once (never the (x, x') relation
of all agents).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mas_bdd.abstraction import SymbolicModel
from mas_bdd.abstraction.grid import PERIOD_TOL, wrapped_gap
from mas_bdd.mas.problem import Alpha, PairBarrier
from mas_bdd.symbolic import BDDNode

TOL = 1e-9


class BarrierError(ValueError):
    """An invalid barrier or class-K∞ function."""


@dataclass
class PairTerms:
    """The BDDs one pairwise barrier contributes: ``Ŝ_ij`` and the kept inputs."""

    barrier: PairBarrier
    safe: BDDNode  # over positions of i and j
    keep: BDDNode  # over x_i, x_j, u_i, u_j: every successor meets the condition


class _PairDistance:
    """Comparators on the ∞-distance of two agents' cell centres."""

    def __init__(self, mi: SymbolicModel, pi: tuple[int, ...], mj: SymbolicModel,
                 pj: tuple[int, ...]) -> None:
        if len(pi) != len(pj):
            raise BarrierError("the two agents of a barrier need the same number of position "
                               "dimensions")
        self.ctx = mi.ctx
        self.axes = []
        values: set[float] = set()
        for di, dj in zip(pi, pj, strict=True):
            period, other = mi.grid.periodic[di], mj.grid.periodic[dj]
            # a grid's period may differ from its cells' span as much as Grid allows
            tol = PERIOD_TOL * min(mi.grid.eta[di], mj.grid.eta[dj])
            if (period is None) != (other is None) or (
                    period is not None and abs(period - other) > tol):
                raise BarrierError(f"position dimensions {di} and {dj} of the barrier's agents "
                                   f"have different periods ({period} and "
                                   f"{other}), so their distance is undefined")
            ci = mi.grid.lower[di] + np.arange(mi.grid.shape[di]) * mi.grid.eta[di]
            cj = mj.grid.lower[dj] + np.arange(mj.grid.shape[dj]) * mj.grid.eta[dj]
            diff = wrapped_gap(ci[:, None] - cj[None, :], period)
            self.axes.append((mi.x[di], mj.x[dj], diff))
            values.update(np.unique(np.round(diff, 9)).tolist())  # few: a grid's gaps repeat
        self.values = sorted(values)

    def at_least(self, t: float, post: bool = False) -> BDDNode:
        """``N(c) ≥ t`` over pre (or post) positions."""
        u = self.ctx.false
        for vi, vj, diff in self.axes:
            a, b = (self.ctx.post(vi), self.ctx.post(vj)) if post else (vi, vj)
            u |= self.ctx.table([a, b], diff >= t - TOL)
        return u

    def equals(self, v: float) -> BDDNode:
        above = self.ctx.false
        for vi, vj, diff in self.axes:
            above |= self.ctx.table([vi, vj], diff > v + TOL)
        return self.at_least(v) & ~above


def pair_bytes(mi: SymbolicModel, pi: tuple[int, ...], mj: SymbolicModel,
               pj: tuple[int, ...]) -> int:
    """Array bytes of one pair's terms, for the memory cap: per position axis the table
    of centre gaps (n_i × n_j floats, rounded once more) and one comparator table over
    the two variables' codes at a time."""
    total = 0
    for di, dj in zip(pi, pj, strict=True):
        ni, nj = mi.grid.shape[di], mj.grid.shape[dj]
        codes = (1 << mi.x[di].nbits) * (1 << mj.x[dj].nbits)
        total += 24 * ni * nj + 16 * codes
    return total


def check_alpha(alpha: Alpha, radii: list[float]) -> None:
    """α must map ``r > 0`` into ``[0, r)`` (the invariance condition of the barrier)."""
    for r in radii:
        a = float(alpha(r))
        if not np.isfinite(a) or a < 0 or (r > TOL and a >= r):
            raise BarrierError(f"alpha({r:g}) = {a:g}, but alpha must satisfy 0 <= alpha(r) < r")


def pair_terms(barrier: PairBarrier, mi: SymbolicModel, pi: tuple[int, ...],
               mj: SymbolicModel, pj: tuple[int, ...], alpha: Alpha) -> PairTerms:
    """``Ŝ_ij`` and the inputs of (i, j) whose successors all satisfy the CBF condition."""
    if barrier.distance < 0 or barrier.lipschitz < 0:
        raise BarrierError("barrier distance and Lipschitz constant must be non-negative")
    ctx = mi.ctx
    dist = _PairDistance(mi, pi, mj, pj)
    eta_max = max([mi.grid.eta[d] for d in pi] + [mj.grid.eta[d] for d in pj])
    margin = barrier.distance + barrier.lipschitz * eta_max / 2
    safe = dist.at_least(margin)
    inside = [v for v in dist.values if v >= margin - TOL]
    check_alpha(alpha, [max(v - margin, 0.0) for v in inside])
    violating = ctx.false
    for v in inside:
        thr = v - float(alpha(max(v - margin, 0.0)))
        bad_post = ~dist.at_least(thr, post=True)
        succ_bad = ctx.and_exists(mj.transitions, bad_post, mj.x_post)
        succ_bad = ctx.and_exists(mi.transitions, succ_bad, mi.x_post)
        violating |= dist.equals(v) & succ_bad
    return PairTerms(barrier, safe, safe & ~violating)
