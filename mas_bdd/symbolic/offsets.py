"""Relations ``a(leaf) ≤ y' − y ≤ b(leaf)`` on integer variables, built straight from a
multi-terminal :class:`~mas_bdd.symbolic.context.Diagram` over other bits.

A successor range given as offsets from the cell (``x'_d − x_d`` between two integers
that depend on the cell and the input) is such a relation.  Built from bit-vectors and
comparators it costs BDD operations whose operands are large; here its nodes are
enumerated instead, level by level in the manager's order, as pairs of a node of the
diagram and the partial differences ``Σ post bits − Σ pre bits`` read so far
(:func:`offset_relation`).  A pair whose difference can no longer reach the offsets of
any leaf below it is false and dropped, so the pairs stay few (about the diagram's
nodes times the offsets' spread over the weight of the bit); going back up, pairs with
the same two children are one node, and only those become BDD nodes (one call each).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mas_bdd.symbolic.context import BDDNode, Context, Diagram, IntVar, _distinct

_BIG = np.iinfo(np.int64).max // 4  # an offset bound no difference reaches


@dataclass(frozen=True)
class Offsets:
    """``low[leaf] ≤ post − pre ≤ high[leaf]``, one bound per leaf of a diagram."""

    pre: IntVar
    post: IntVar
    low: np.ndarray
    high: np.ndarray


@dataclass(frozen=True)
class _Level:
    """One bit of the relation: where it sits in the diagram (``None``: not a diagram
    bit), and the weight it adds to (post) or takes from (pre) each difference."""

    name: str
    depth: int | None
    step: np.ndarray  # (m,) int64: +weight for a post bit, −weight for a pre bit, else 0


def offset_relation(ctx: Context, diagram: Diagram, real: np.ndarray,
                    offsets: Sequence[Offsets]) -> BDDNode:
    """The codes where the diagram's leaf is ``real`` and every difference ``post −
    pre`` lies within that leaf's bounds of ``offsets``.

    The pre variables may or may not be bits of the diagram; the post variables must not.
    """
    real = np.asarray(real, dtype=bool)
    levels = _levels(ctx, diagram, offsets)
    m = len(offsets)
    # per diagram depth (0 = root), the loosest bounds over the real leaves below a node
    lows = np.stack([np.where(real, o.low, _BIG) for o in offsets]).astype(np.int64)
    highs = np.stack([np.where(real, o.high, -_BIG) for o in offsets]).astype(np.int64)
    bounds = [(lows, highs)]
    for lo, hi in diagram.levels:
        lows = np.minimum(lows[:, lo], lows[:, hi])
        highs = np.maximum(highs[:, lo], highs[:, hi])
        bounds.append((lows, highs))
    bounds.reverse()
    # what the bits not yet read can still add (post) or take away (pre)
    steps = np.array([lv.step for lv in levels], dtype=np.int64).reshape(-1, m)
    gain = np.cumsum(np.maximum(steps, 0)[::-1], axis=0)[::-1]
    loss = np.cumsum(np.maximum(-steps, 0)[::-1], axis=0)[::-1]
    # down: the live (node, differences) pairs before each level and their two children
    node = np.zeros(1, dtype=np.int64)
    diff = np.zeros((m, 1), dtype=np.int64)
    depth = 0
    children = []
    for i, lv in enumerate(levels):
        if lv.depth is None:
            kids = np.concatenate([node, node])
        else:
            lo, hi = diagram.levels[len(diagram.levels) - 1 - depth]
            kids = np.concatenate([lo[node], hi[node]])
            depth += 1
        kid_diff = np.concatenate([diff, diff + lv.step[:, None]], axis=1)
        low, high = bounds[depth]
        rest = i + 1 < len(levels)
        up = gain[i + 1][:, None] if rest else 0
        down = loss[i + 1][:, None] if rest else 0
        live = ((kid_diff + up >= low[:, kids]) & (kid_diff - down <= high[:, kids])).all(axis=0)
        node, diff, inverse = _distinct_states(kids[live], kid_diff[:, live])
        which = np.full(kids.shape, -1, dtype=np.int64)
        which[live] = inverse
        children.append(which.reshape(2, -1))
    # up: at the bottom every live pair is true (its leaf's bounds hold exactly there);
    # each level's distinct functions as a list, false last (a dropped child's, -1)
    bdd = ctx.bdd
    funcs = [ctx.true, ctx.false]
    fid = np.zeros(len(node), dtype=np.int64)
    for lv, which in zip(reversed(levels), reversed(children), strict=True):
        k = len(funcs)
        fid = np.append(fid, k - 1)
        uniq, fid = _distinct(fid[which[0]] * k + fid[which[1]], k * k)
        var = bdd.var(lv.name)
        funcs = [funcs[a] if a == b else bdd.ite(var, funcs[b], funcs[a])
                 for a, b in zip(*(w.tolist() for w in np.divmod(uniq, k)), strict=True)]
        funcs.append(ctx.false)
    return funcs[int(fid[0])]


def _levels(ctx: Context, diagram: Diagram, offsets: Sequence[Offsets]) -> list[_Level]:
    """The diagram's bits and the pre and post bits of ``offsets``, in level order."""
    m = len(offsets)
    depth = {name: i for i, name in enumerate(diagram.names)}
    step: dict[str, np.ndarray] = {}
    for j, o in enumerate(offsets):
        for var, sign in ((o.pre, -1), (o.post, 1)):
            for k, name in enumerate(var.bits):
                if name in step:
                    raise ValueError(f"bit {name!r} is in two variables of the offsets")
                if sign > 0 and name in depth:
                    raise ValueError(f"the post variable {o.post.name!r} is in the diagram")
                step[name] = np.zeros(m, dtype=np.int64)
                step[name][j] = sign << (var.nbits - 1 - k)
    names = sorted({*depth, *step}, key=ctx.bdd.level_of_var)
    return [_Level(name, depth.get(name), step.get(name, np.zeros(m, dtype=np.int64)))
            for name in names]


def _distinct_states(node: np.ndarray, diff: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The distinct (node, differences) pairs, as a node and a differences array, and
    the index of every pair among them: by one integer key per pair where the keys fit
    in 62 bits."""
    if not node.size:
        return node, diff, node
    bases = diff.min(axis=1)
    spans = (diff.max(axis=1) - bases + 1).tolist()
    space = (int(node.max()) + 1) * math.prod(spans)
    if space >= 1 << 62:
        rows = np.concatenate([node[:, None], diff.T], axis=1)
        uniq, inverse = np.unique(rows, axis=0, return_inverse=True)
        return uniq[:, 0], uniq[:, 1:].T, inverse.reshape(-1)
    key = node.copy()
    for row, base, span in zip(diff, bases, spans, strict=True):
        key *= span
        key += row - base
    uniq, inverse = _distinct(key, space)
    out = np.empty((len(spans), len(uniq)), dtype=np.int64)
    for j in range(len(spans) - 1, -1, -1):
        uniq, out[j] = np.divmod(uniq, spans[j])
        out[j] += bases[j]
    return uniq, out, inverse
