"""The BDD context against explicit truth tables (numpy arrays as the oracle)."""

from __future__ import annotations

import itertools
import random

import numpy as np
import pytest

from mas_bdd.symbolic import Context, bits_needed

BACKENDS = ["cudd", "autoref"]
CARDS = [1, 2, 3, 4, 5, 6, 7, 8, 9, 12, 16, 17]


def random_vars(rng: random.Random, ctx: Context, nvars: int, primed: bool = True):
    """Declare ``nvars`` variables with random cards, in one block or several blocks,
    and return them in a random order (so tables are not always in level order)."""
    specs = [(f"v{i}", rng.choice(CARDS)) for i in range(nvars)]
    if rng.random() < 0.5:
        vs = ctx.declare_block(specs, primed=primed)
    else:
        vs = []
        for spec in specs:
            vs += ctx.declare_block([spec], primed=primed)
    rng.shuffle(vs)
    return vs


def random_table(rng: random.Random, vs, density: float | None = None) -> np.ndarray:
    density = rng.random() if density is None else density
    nrng = np.random.default_rng(rng.randrange(2**32))
    return nrng.random(tuple(v.card for v in vs)) < density


def as_set(truth: np.ndarray) -> set[tuple[int, ...]]:
    return {tuple(int(i) for i in idx) for idx in np.argwhere(truth)}


@pytest.fixture(params=BACKENDS)
def backend(request):
    return request.param


# ------------------------------------------------------------------------ declaring
def test_bits_needed():
    assert [bits_needed(c) for c in (1, 2, 3, 4, 5, 8, 9, 16, 17)] == [1, 1, 2, 2, 3, 3, 4, 4, 5]
    with pytest.raises(ValueError):
        bits_needed(0)


def test_block_interleaves_bits_msb_first_and_post_below_pre():
    ctx = Context()
    a, b = ctx.declare_block([("a", 8), ("b", 3)])
    levels = {name: ctx.bdd.level_of_var(name) for name in ctx.bdd.vars}
    # each post bit sits directly below its pre bit
    for v in (a, b):
        for pre, post in zip(v.bits, ctx.post(v).bits, strict=True):
            assert levels[post] == levels[pre] + 1
    # a's MSB first, then b's bits aligned on the least significant end
    order = sorted(levels, key=levels.get)
    assert order == ["a#0", "a'#0", "a#1", "a'#1", "b#0", "b'#0", "a#2", "a'#2", "b#1", "b'#1"]


def test_declare_twice_and_missing_post():
    ctx = Context()
    (x,) = ctx.declare_block([("x", 3)], primed=False)
    with pytest.raises(ValueError):
        ctx.declare_block([("x", 4)])
    with pytest.raises(ValueError):
        ctx.post(x)
    with pytest.raises(KeyError):
        ctx.var("nope")
    assert ctx.var("x") is x


# ------------------------------------------------------------------------ tables
@pytest.mark.parametrize("seed", range(150))
def test_table_round_trip(seed, backend):
    rng = random.Random(seed)
    ctx = Context(backend=backend)
    vs = random_vars(rng, ctx, rng.randint(1, 3))
    density = rng.choice([0.0, 1.0, None, None, None])
    truth = random_table(rng, vs, density)
    u = ctx.table(vs, truth)
    assert set(ctx.values(u, vs)) == as_set(truth)
    assert ctx.count(u, vs) == int(truth.sum())
    # the order of the variables in `values` is the caller's, not the level order
    perm = list(range(len(vs)))
    rng.shuffle(perm)
    pvs = [vs[i] for i in perm]
    assert set(ctx.values(u, pvs)) == as_set(np.transpose(truth, perm))
    # codes beyond card are false
    assert u & ~ctx.valid(vs) == ctx.false
    # equal tables give the same canonical node
    assert ctx.table(vs, truth.copy()) == u
    if truth.all():
        assert u == ctx.valid(vs)
    if not truth.any():
        assert u == ctx.false


@pytest.mark.parametrize("seed", range(60))
def test_table_boolean_algebra(seed, backend):
    rng = random.Random(1000 + seed)
    ctx = Context(backend=backend)
    vs = random_vars(rng, ctx, rng.randint(1, 3))
    t1, t2 = random_table(rng, vs), random_table(rng, vs)
    u1, u2 = ctx.table(vs, t1), ctx.table(vs, t2)
    assert set(ctx.values(u1 & u2, vs)) == as_set(t1 & t2)
    assert set(ctx.values(u1 | u2, vs)) == as_set(t1 | t2)
    assert set(ctx.values(~u1, vs)) == as_set(~t1)  # invalid codes excluded by `values`
    assert ctx.count(~u1, vs) == int((~t1).sum())


def test_table_shape_and_duplicate_checks():
    ctx = Context()
    x, y = ctx.declare_block([("x", 3), ("y", 5)])
    with pytest.raises(ValueError):
        ctx.table([x, y], np.ones((5, 3), dtype=bool))
    with pytest.raises(ValueError):
        ctx.table([x, x], np.ones((3, 3), dtype=bool))
    assert ctx.table([], np.array(True)) == ctx.true
    assert ctx.table([], np.array(False)) == ctx.false


@pytest.mark.parametrize("card", CARDS)
def test_eq_in_set_valid(card, backend):
    ctx = Context(backend=backend)
    (x,) = ctx.declare_block([("x", card)])
    for value in range(card):
        assert list(ctx.values(ctx.eq(x, value), [x])) == [(value,)]
        assert ctx.count(ctx.eq(x, value), [x]) == 1
    with pytest.raises(ValueError):
        ctx.eq(x, card)
    with pytest.raises(ValueError):
        ctx.eq(x, -1)
    assert ctx.count(ctx.valid([x]), [x]) == card
    assert ctx.count(ctx.true, [x]) == card
    assert sorted(ctx.values(ctx.true, [x])) == [(v,) for v in range(card)]
    rng = random.Random(card)
    subset = [v for v in range(card) if rng.random() < 0.5]
    assert sorted(ctx.values(ctx.in_set(x, subset), [x])) == [(v,) for v in subset]
    assert ctx.in_set(x, []) == ctx.false
    # the post copy is a variable of its own
    xp = ctx.post(x)
    assert ctx.count(ctx.eq(xp, card - 1), [xp]) == 1


def test_valid_in_restricts_without_the_interleaved_valid_set():
    """Interleaved variables of card 3: their joint valid set has exponentially many
    nodes, a point restricted with ``valid_in`` stays a point, and both agree."""
    ctx = Context()
    vs = ctx.declare_block([(f"v{k}", 3) for k in range(10)], primed=False)
    assert ctx.nodes(ctx.valid(vs)) > 2 ** 9
    point = ctx.true
    for k, v in enumerate(vs):
        point &= ctx.eq(v, k % 3)
    half = ctx.in_set(vs[0], [0, 1]) | ctx.eq(vs[9], 2)
    for u in (point, half, ctx.true):
        assert ctx.valid_in(u, vs) == u & ctx.valid(vs)
    assert ctx.valid_in(point, vs) == point
    assert ctx.count(half, vs) == 2 * 3 ** 9 + 3 ** 9 - 2 * 3 ** 8  # v0 < 2 or v9 = 2
    assert ctx.count(ctx.true, vs) == 3 ** 10


def test_card_one_variable():
    ctx = Context()
    (x,) = ctx.declare_block([("x", 1)])
    assert x.nbits == 1
    assert ctx.count(ctx.true, [x]) == 1
    assert ctx.valid([x]) == ctx.eq(x, 0)
    assert ctx.table([x], np.array([True])) == ctx.eq(x, 0)
    assert ctx.table([x], np.array([False])) == ctx.false


# ------------------------------------------------------------------------ count / values
@pytest.mark.parametrize("seed", range(40))
def test_count_over_a_superset_of_the_support(seed):
    rng = random.Random(2000 + seed)
    ctx = Context()
    vs = random_vars(rng, ctx, 3)
    truth = random_table(rng, vs[:2])
    u = ctx.table(vs[:2], truth)
    assert ctx.count(u, vs) == int(truth.sum()) * vs[2].card
    expected = {(*t, k) for t in as_set(truth) for k in range(vs[2].card)}
    assert set(ctx.values(u, vs)) == expected


def test_count_rejects_sets_outside_the_variables():
    ctx = Context()
    x, y = ctx.declare_block([("x", 3), ("y", 3)])
    with pytest.raises(ValueError):
        ctx.count(ctx.eq(x, 1) & ctx.eq(y, 2), [x])
    with pytest.raises(ValueError):
        ctx.count(ctx.eq(ctx.post(x), 1), [x])


# ------------------------------------------------------------------------ quantifiers
def _project(truth: np.ndarray, axes: tuple[int, ...], how) -> np.ndarray:
    return how(truth, axis=axes) if axes else truth


@pytest.mark.parametrize("seed", range(100))
def test_exist_forall_and_exists(seed, backend):
    rng = random.Random(3000 + seed)
    ctx = Context(backend=backend)
    vs = random_vars(rng, ctx, rng.randint(2, 3))
    t1, t2 = random_table(rng, vs), random_table(rng, vs)
    u1, u2 = ctx.table(vs, t1), ctx.table(vs, t2)
    k = rng.randint(1, len(vs))
    axes = tuple(sorted(rng.sample(range(len(vs)), k)))
    q = [vs[i] for i in axes]
    rest = [v for i, v in enumerate(vs) if i not in axes]
    ex = ctx.exist(u1, q)
    if rest:
        assert set(ctx.values(ex, rest)) == as_set(_project(t1, axes, np.any))
    else:
        assert ex == (ctx.true if t1.any() else ctx.false)
    # ∀ over the values (not the codes): quantify the implication valid -> u
    fa = ctx.forall(u1 | ~ctx.valid(q), q)
    if rest:
        assert set(ctx.values(fa, rest)) == as_set(_project(t1, axes, np.all))
    else:
        assert fa == (ctx.true if t1.all() else ctx.false)
    ae = ctx.and_exists(u1, u2, q)
    assert ae == ctx.exist(u1 & u2, q)
    if rest:
        assert set(ctx.values(ae, rest)) == as_set(_project(t1 & t2, axes, np.any))


# ------------------------------------------------------------------------ renaming
@pytest.mark.parametrize("seed", range(60))
def test_prime_unprime_round_trip(seed, backend):
    rng = random.Random(4000 + seed)
    ctx = Context(backend=backend)
    vs = random_vars(rng, ctx, rng.randint(1, 3))
    truth = random_table(rng, vs)
    u = ctx.table(vs, truth)
    up = ctx.prime(u, vs)
    posts = [ctx.post(v) for v in vs]
    assert ctx.support_vars(up) <= {p.name for p in posts}
    assert set(ctx.values(up, posts)) == as_set(truth)
    assert up == ctx.table(posts, truth)
    assert ctx.unprime(up, vs) == u
    # a relation over (v, v') swapped by renaming both ways at once
    v = vs[0]
    rel_t = random_table(rng, [v, ctx.post(v)])
    rel = ctx.table([v, ctx.post(v)], rel_t)
    swapped = ctx.rename(rel, {v: ctx.post(v), ctx.post(v): v})
    assert set(ctx.values(swapped, [v, ctx.post(v)])) == as_set(rel_t.T)


def test_rename_between_variables():
    ctx = Context()
    x, y = ctx.declare_block([("x", 5), ("y", 7)])
    (z,) = ctx.declare_block([("z", 3)])
    truth = np.zeros(5, dtype=bool)
    truth[[0, 3, 4]] = True
    u = ctx.table([x], truth)
    assert set(ctx.values(ctx.rename(u, {x: y}), [y])) == {(0,), (3,), (4,)}
    with pytest.raises(ValueError):
        ctx.rename(u, {x: z})  # 3 bits vs 2 bits
    assert ctx.rename(u, {}) == u


# ------------------------------------------------------------------------ restrict
@pytest.mark.parametrize("seed", range(80))
def test_restrict_is_the_cofactor(seed, backend):
    rng = random.Random(5000 + seed)
    ctx = Context(backend=backend)
    vs = random_vars(rng, ctx, rng.randint(1, 3))
    truth = random_table(rng, vs)
    u = ctx.table(vs, truth)
    k = rng.randint(1, len(vs))
    fixed_axes = sorted(rng.sample(range(len(vs)), k))
    values = {vs[i]: rng.randrange(vs[i].card) for i in fixed_axes}
    r = ctx.restrict(u, values)
    rest = [v for i, v in enumerate(vs) if i not in fixed_axes]
    index = tuple(values[v] if i in fixed_axes else slice(None) for i, v in enumerate(vs))
    sub = truth[index]
    if rest:
        assert ctx.support_vars(r) <= {v.name for v in rest}
        assert set(ctx.values(r, rest)) == as_set(sub)
    else:
        assert r == (ctx.true if bool(sub) else ctx.false)
    with pytest.raises(ValueError):
        ctx.restrict(u, {vs[0]: vs[0].card})


def test_values_enumerates_every_tuple_once():
    ctx = Context()
    x, y = ctx.declare_block([("x", 3), ("y", 6)])
    got = list(ctx.values(ctx.true, [x, y]))
    assert len(got) == len(set(got)) == 18
    assert set(got) == set(itertools.product(range(3), range(6)))


def test_nodes():
    ctx = Context()
    (x,) = ctx.declare_block([("x", 8)])
    assert ctx.nodes(ctx.eq(x, 5)) == ctx.nodes(ctx.eq(x, 2))
    assert ctx.nodes(ctx.eq(x, 5)) > ctx.nodes(ctx.true)
    # a cube over 3 bits has one node per bit plus the terminal(s)
    assert 3 < ctx.nodes(ctx.eq(x, 5)) <= 5


@pytest.mark.parametrize("seed", range(40))
def test_table_under_an_arbitrary_variable_order(seed, backend):
    """`table` builds bottom-up by level: it must stay correct after a reordering."""
    rng = random.Random(6000 + seed)
    ctx = Context(backend=backend)
    vs = random_vars(rng, ctx, rng.randint(1, 3))
    names = list(ctx.bdd.vars)
    rng.shuffle(names)
    ctx.bdd.reorder({n: i for i, n in enumerate(names)})
    assert [ctx.bdd.level_of_var(n) for n in names] == list(range(len(names)))
    truth = random_table(rng, vs)
    u = ctx.table(vs, truth)
    assert set(ctx.values(u, vs)) == as_set(truth)
    assert ctx.count(u, vs) == int(truth.sum())
    assert ctx.unprime(ctx.prime(u, vs), vs) == u


def test_declaring_a_name_that_clashes_with_a_post_copy_is_rejected():
    ctx = Context()
    (x,) = ctx.declare_block([("x", 4)])
    with pytest.raises(ValueError):
        ctx.declare_block([("x'", 4)])


# ------------------------------------------------------------------------ blocks and vectors
def random_block(rng: random.Random, vs) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """A random (start, shape) inside the values of each variable."""
    start, shape = [], []
    for v in vs:
        a = rng.randrange(v.card)
        b = rng.randrange(a, v.card)
        start.append(a)
        shape.append(b - a + 1)
    return tuple(start), tuple(shape)


def embed(vs, start, block: np.ndarray, fill=False) -> np.ndarray:
    """The array over all values of ``vs`` that holds ``block`` at ``start``."""
    full = np.full(tuple(v.card for v in vs), fill, dtype=block.dtype)
    full[tuple(slice(s, s + n) for s, n in zip(start, block.shape, strict=True))] = block
    return full


@pytest.mark.parametrize("seed", range(80))
def test_tabulator_block_table(seed, backend):
    """A table over a block is the full table that is false outside the block."""
    rng = random.Random(7000 + seed)
    ctx = Context(backend=backend)
    vs = random_vars(rng, ctx, rng.randint(1, 3))
    start, shape = random_block(rng, vs)
    nrng = np.random.default_rng(seed)
    truth = nrng.random(shape) < rng.random()
    tab = ctx.tabulator(vs, shape, start)
    assert tab.table(truth) == ctx.table(vs, embed(vs, start, truth))


@pytest.mark.parametrize("seed", range(80))
def test_diagram_vector_spells_the_values_on_the_block(seed, backend):
    rng = random.Random(8000 + seed)
    ctx = Context(backend=backend)
    vs = random_vars(rng, ctx, rng.randint(1, 3))
    start, shape = random_block(rng, vs) if rng.random() < 0.6 else ((0,) * len(vs), None)
    tab = ctx.tabulator(vs, shape, start)
    nbits = rng.randint(1, 6)
    nrng = np.random.default_rng(seed)
    values = nrng.integers(0, 1 << nbits, tab.shape)
    if rng.random() < 0.3:  # few distinct values, smooth along the last axis
        values = np.sort(values % 3, axis=-1)
    diagram = tab.diagram(values)
    bits = diagram.vector(diagram.leaves, nbits)
    assert len(bits) == nbits
    block = tab.table(np.ones(tab.shape, dtype=bool))
    for j, b in enumerate(bits):
        spelled = ((values >> (nbits - 1 - j)) & 1).astype(bool)
        assert b & block == ctx.table(vs, embed(vs, start, spelled))


@pytest.mark.parametrize("seed", range(60))
def test_comparators_against_tables(seed, backend):
    rng = random.Random(9000 + seed)
    ctx = Context(backend=backend)
    vs = random_vars(rng, ctx, rng.randint(1, 2))
    y = ctx.post(vs[0]) if rng.random() < 0.5 else ctx.declare_block([("y", rng.choice(CARDS))],
                                                                      primed=False)[0]
    nrng = np.random.default_rng(seed)
    values = nrng.integers(0, 1 << y.nbits, tuple(v.card for v in vs))
    diagram = ctx.tabulator(vs).diagram(values)
    bits = diagram.vector(diagram.leaves, y.nbits)
    k = np.arange(y.card)
    ge = values[..., None] <= k
    le = values[..., None] >= k
    valid = ctx.valid(vs)
    assert ctx.at_least(y, bits) & valid & ctx.valid([y]) == ctx.table([*vs, y], ge)
    assert ctx.at_most(y, bits) & valid & ctx.valid([y]) == ctx.table([*vs, y], le)
    with pytest.raises(ValueError):
        ctx.at_least(y, bits[1:])


def test_tabulator_checks():
    ctx = Context()
    x, y = ctx.declare_block([("x", 5), ("y", 3)])
    with pytest.raises(ValueError):
        ctx.tabulator([x, y], (3, 3), (3, 0))  # 3..5 leaves 0..4
    with pytest.raises(ValueError):
        ctx.tabulator([x, y], (0, 3))
    with pytest.raises(ValueError):
        ctx.tabulator([x, y], (2,), (0,))
    tab = ctx.tabulator([x, y], (2, 3), (3, 0))
    with pytest.raises(ValueError):
        tab.table(np.ones((3, 3), dtype=bool))
    with pytest.raises(ValueError):
        tab.diagram(np.full((3, 3), 1))
    with pytest.raises(ValueError):
        tab.diagram(np.full((2, 3), 1.0))
    diagram = tab.diagram(np.arange(6).reshape(2, 3) - 2)
    assert diagram.leaves.tolist() == list(range(-2, 4))
    with pytest.raises(ValueError):
        diagram.vector(diagram.leaves + 2, 2)  # 5 needs three bits
    with pytest.raises(ValueError):
        diagram.vector(diagram.leaves, 3)  # negative
    with pytest.raises(ValueError):
        diagram.bdd(np.ones(3, dtype=bool))
    # x in 3..4 (011, 100) is no aligned run below all eight codes: nothing is fixed
    assert tab.cube == ctx.true
    assert tab.table(np.ones((2, 3), dtype=bool)) == ctx.in_set(x, [3, 4]) & ctx.valid([y])
    # x in 2..3 (010, 011) fixes the top two bits of x
    tab = ctx.tabulator([x, y], (2, 3), (2, 0))
    assert tab.cube == ~ctx.bdd.var(x.bits[0]) & ctx.bdd.var(x.bits[1])
    assert tab.table(np.ones((2, 3), dtype=bool)) == ctx.in_set(x, [2, 3]) & ctx.valid([y])
