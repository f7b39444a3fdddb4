"""Offset relations from diagrams against dense truth tables of integer arithmetic."""

from __future__ import annotations

import random

import numpy as np
import pytest

from mas_bdd.symbolic import Context
from mas_bdd.symbolic.offsets import Offsets, offset_relation

CARDS = [1, 2, 3, 4, 5, 7, 8, 9, 16]


@pytest.mark.parametrize("seed", range(60))
def test_offset_relation_is_the_arithmetic(seed):
    """``leaf real ∧ low ≤ y' − y ≤ high`` for one or two offset variables ``y``, each in
    the diagram or not, with random bounds per leaf (empty ones too) and leaves that are
    not real, under a random variable order: equal to the table of the arithmetic."""
    rng = random.Random(seed)
    nrng = np.random.default_rng(seed)
    ctx = Context()
    specs = [(f"v{i}", rng.choice(CARDS)) for i in range(rng.randint(2, 4))]
    if rng.random() < 0.5:
        vs = ctx.declare_block(specs)
    else:
        vs = [v for spec in specs for v in ctx.declare_block([spec])]
    rng.shuffle(vs)
    ys = vs[:rng.randint(1, 2)]
    over = [v for v in vs if v not in ys or rng.random() < 0.6]
    rng.shuffle(over)
    spread = max(v.card for v in vs)
    values = nrng.integers(-1, rng.randint(1, 6), tuple(v.card for v in over))
    diagram = ctx.tabulator(over).diagram(values, pad=-1)
    real = diagram.leaves >= 0
    offsets, bounds = [], []
    for y in ys:
        low = nrng.integers(-spread, spread, len(diagram.leaves))
        high = low + nrng.integers(-1, 4, len(diagram.leaves))
        offsets.append(Offsets(y, ctx.post(y), low, high))
        bounds.append(dict(zip(diagram.leaves.tolist(), zip(low, high, strict=True),
                               strict=True)))
    got = offset_relation(ctx, diagram, real, offsets)
    table_vars = [*over, *(y for y in ys if y not in over), *(ctx.post(y) for y in ys)]
    truth = np.zeros(tuple(v.card for v in table_vars), dtype=bool)
    for idx in np.ndindex(truth.shape):
        at = dict(zip(table_vars, idx, strict=True))
        leaf = int(values[tuple(at[v] for v in over)])
        truth[idx] = leaf >= 0 and all(
            b[leaf][0] <= at[ctx.post(y)] - at[y] <= b[leaf][1]
            for y, b in zip(ys, bounds, strict=True))
    assert ctx.valid_in(got, table_vars) == ctx.table(table_vars, truth)


def test_offset_relation_checks_its_variables():
    ctx = Context()
    (y,) = ctx.declare_block([("y", 4)])
    post = ctx.post(y)
    (w,) = ctx.declare_block([("w", 4)], primed=False)
    diagram = ctx.tabulator([w]).diagram(np.arange(4))
    with pytest.raises(ValueError, match="two variables"):
        offset_relation(ctx, diagram, np.ones(4, bool),
                        [Offsets(y, post, np.zeros(4), np.zeros(4))] * 2)
    with pytest.raises(ValueError, match="post variable"):
        offset_relation(ctx, diagram, np.ones(4, bool),
                        [Offsets(post, w, np.zeros(4), np.zeros(4))])
