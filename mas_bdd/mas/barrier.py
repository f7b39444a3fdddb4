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

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mas_bdd.abstraction import SymbolicModel
from mas_bdd.abstraction.grid import PERIOD_TOL, wrapped_gap
from mas_bdd.mas.problem import Alpha, PairBarrier
from mas_bdd.symbolic import BDDNode
from mas_bdd.symbolic.context import Diagram

TOL = 1e-9


class BarrierError(ValueError):
    """An invalid barrier or class-K∞ function."""


@dataclass
class PairTerms:
    """The BDDs one pairwise barrier contributes: ``Ŝ_ij`` and the kept inputs."""

    barrier: PairBarrier
    safe: BDDNode  # over positions of i and j
    keep: BDDNode  # over x_i, x_j, u_i, u_j: every successor meets the condition


class PairDistance:
    """Comparators on the ∞-distance of two agents' cell centres (``values``: the
    distances that occur).  Each coordinate's gaps become one multi-terminal diagram
    over the two agents' variables (pre and post), so every comparator is a cheap
    reduction of those diagrams."""

    def __init__(self, mi: SymbolicModel, pi: tuple[int, ...], mj: SymbolicModel,
                 pj: tuple[int, ...]) -> None:
        if len(pi) != len(pj):
            raise BarrierError("the two agents of a barrier need the same number of position "
                               "dimensions")
        self.ctx = ctx = mi.ctx
        self.axes: list[tuple[np.ndarray, Diagram, Diagram]] = []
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
            gaps, codes = np.unique(diff, return_inverse=True)
            codes = codes.reshape(diff.shape)
            # codes beyond the variables' cards get -1, which satisfies no comparator
            vi, vj = mi.x[di], mj.x[dj]
            pre = ctx.tabulator([vi, vj]).diagram(codes, pad=-1)
            post = ctx.tabulator([ctx.post(vi), ctx.post(vj)]).diagram(codes, pad=-1)
            self.axes.append((gaps, pre, post))
            values.update(np.unique(np.round(diff, 9)).tolist())  # few: a grid's gaps repeat
        self.values = sorted(values)
        self._made: dict[tuple[str, float, bool], BDDNode] = {}

    def _any_axis(self, holds: Callable[[np.ndarray], np.ndarray], post: bool) -> BDDNode:
        """Codes where some coordinate's gap satisfies ``holds``."""
        u = self.ctx.false
        for gaps, pre, after in self.axes:
            diagram = after if post else pre
            leaves = diagram.leaves
            u |= diagram.bdd((leaves >= 0) & holds(gaps[np.maximum(leaves, 0)]))
        return u

    def at_least(self, t: float, post: bool = False) -> BDDNode:
        """``N(c) ≥ t`` over pre (or post) positions."""
        key = ("at_least", t, post)
        if key not in self._made:
            self._made[key] = self._any_axis(lambda g: g >= t - TOL, post)
        return self._made[key]

    def equals(self, v: float) -> BDDNode:
        """``N(c) = v`` over pre positions."""
        key = ("equals", v, False)
        if key not in self._made:
            above = self._any_axis(lambda g: g > v + TOL, False)
            self._made[key] = self.at_least(v) & ~above
        return self._made[key]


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


@dataclass
class PairGeometry:
    """One barrier on the cells of its two agents (``first``, ``second``): the distance
    comparators, the margin ``d + L·η_max/2`` of ``Ŝ`` and ``closing``, the most the
    distance of their cell centres can shrink in one step."""

    barrier: PairBarrier
    distance: PairDistance
    margin: float
    closing: float = np.inf

    def safe(self) -> BDDNode:
        """``Ŝ_ij = {B(c) − L·η_max/2 ≥ 0}`` over both agents' positions."""
        return self.distance.at_least(self.margin)

    def levels(self, alpha: Alpha) -> list[tuple[float, float]]:
        """``(v, thr(v))`` for every centre distance ``v`` inside ``Ŝ``: an input is kept
        at distance ``v`` iff every successor pair is at least ``thr(v) = v − α(v −
        margin)`` apart (``B(c') − B(c) ≥ −α(B(c) − L·η_max/2)``)."""
        inside = [v for v in self.distance.values if v >= self.margin - TOL]
        check_alpha(alpha, [max(v - self.margin, 0.0) for v in inside])
        # where α allows less than the distance can shrink at most, no successor breaks it
        return [(v, v - a) for v in inside
                if (a := float(alpha(max(v - self.margin, 0.0)))) < self.closing + TOL]


def displacement(model: SymbolicModel, dims: tuple[int, ...]) -> float:
    """The longest one-step move of a cell centre on the dimensions ``dims``, in the
    ∞-norm (the shorter way round on periodic ones), over every transition of
    ``model``."""
    ctx, grid = model.ctx, model.grid
    longest = 0.0
    for d in dims:
        x, post = model.x[d], ctx.post(model.x[d])
        keep = {x.name, post.name}
        moves = ctx.exist(model.transitions, [v for v in (*model.x, model.u, *model.x_post)
                                              if v.name not in keep])
        pairs = np.array(list(ctx.values(moves, [x, post])), dtype=float).reshape(-1, 2)
        if len(pairs):
            gaps = wrapped_gap((pairs[:, 0] - pairs[:, 1]) * grid.eta[d], grid.periodic[d])
            longest = max(longest, float(gaps.max()))
    return longest


def pair_geometry(barrier: PairBarrier, mi: SymbolicModel, pi: tuple[int, ...],
                  mj: SymbolicModel, pj: tuple[int, ...],
                  moves: tuple[float, float] | None = None) -> PairGeometry:
    """The barrier between agent ``i`` (model ``mi``, position dimensions ``pi``) and
    ``j``; η_max is the widest cell of either agent on a position dimension.  ``moves``:
    both agents' :func:`displacement` when the caller has them (one per agent, not one
    per pair: it reads every transition)."""
    if barrier.distance < 0 or barrier.lipschitz < 0:
        raise BarrierError("barrier distance and Lipschitz constant must be non-negative")
    dist = PairDistance(mi, pi, mj, pj)
    eta_max = max([mi.grid.eta[d] for d in pi] + [mj.grid.eta[d] for d in pj])
    move_i, move_j = (displacement(mi, pi), displacement(mj, pj)) if moves is None else moves
    return PairGeometry(barrier, dist, barrier.distance + barrier.lipschitz * eta_max / 2,
                        move_i + move_j)


def pair_terms(barrier: PairBarrier, mi: SymbolicModel, pi: tuple[int, ...],
               mj: SymbolicModel, pj: tuple[int, ...], alpha: Alpha) -> PairTerms:
    """``Ŝ_ij`` and the inputs of (i, j) whose successors all satisfy the CBF condition."""
    ctx = mi.ctx
    geometry = pair_geometry(barrier, mi, pi, mj, pj)
    dist = geometry.distance
    safe = geometry.safe()
    violating = ctx.false
    for v, thr in geometry.levels(alpha):
        bad_post = ~dist.at_least(thr, post=True)
        succ_bad = ctx.and_exists(mj.transitions, bad_post, mj.x_post)
        succ_bad = ctx.and_exists(mi.transitions, succ_bad, mi.x_post)
        violating |= dist.equals(v) & succ_bad
    return PairTerms(barrier, safe, safe & ~violating)
