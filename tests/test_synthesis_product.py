"""The product of a symbolic model with a translated automaton, against an explicit product.

The explicit product reads the automaton with ``Automaton.step`` on the letters of the
successor cell (from the numpy label masks) and takes the model's transitions cell by
cell; the symbolic relation must hold on exactly these (x, q, u, x', q') tuples.  Atoms
are exact (one mask, the polarity rule) or ambiguous (inner and outer masks: on the
cells in between both values are possible letters).
"""

from __future__ import annotations

import dataclasses
import gc
import itertools

import networkx as nx
import numpy as np
import pytest
from oracles import ExplicitGame, buchi_winning, closed_loop_graph

from mas_bdd.abstraction import (
    Affine,
    Approximation,
    Grid,
    Region,
    SymbolicModel,
    cell_mask,
    declare_agent,
    single_integrator,
)
from mas_bdd.symbolic import Context
from mas_bdd.synthesis import Game, ProductAgent, buchi, progress, transfer_label
from mas_bdd.translate import translate

MOVES = np.array([(-1, 0), (1, 0), (0, -1), (0, 1), (0, 0)], dtype=float)

FORMULAS = [
    "F t & G !o",
    "!o U t",
    "G !o",
    "F t",
    "F (t & X t)",
    "G (t -> X !t)",
    "(F t & G !o) | G o",
    "F a & F b & G !o",
    "true",
]

REGIONS = {
    "t": Region("t", (2.5, 2.5), (3.5, 3.5)),
    "o": Region("o", (0.7, 1.2), (1.4, 2.1)),
    "a": Region("a", (-0.5, 2.5), (0.5, 3.5)),
    "b": Region("b", (2.5, -0.5), (3.5, 0.5)),
}


def arena(kind: str, q_first: bool, aut):
    """A 4 x 4 arena; ``kind`` picks exact single-integrator moves or a nondeterministic
    affine model (several successors per input)."""
    ctx = Context()
    grid = Grid((0.0, 0.0), (3.0, 3.0), (1.0, 1.0))
    if kind == "integrator":
        dyn, inputs = single_integrator(2), MOVES
    else:
        dyn = Affine([[0.8, 0.1], [-0.1, 0.9]], np.eye(2), [0.2, 0.1])
        inputs = MOVES * 0.7
    if q_first:
        (q,) = ctx.declare_block([("q", aut.num_states)])
    x, u = declare_agent(ctx, "a", grid, len(inputs))
    if not q_first:
        (q,) = ctx.declare_block([("q", aut.num_states)])
    model = SymbolicModel.build(ctx, grid, inputs, dyn, x, u)
    return ctx, grid, model, q


Masks = dict[str, tuple[np.ndarray, np.ndarray]]  # atom -> (must, may)


def masks_for(grid: Grid, aps, ambiguous: bool = False) -> Masks:
    # exact: "t", "a", "b" by inner, "o" by outer approximation (their polarity in most
    # specs); ambiguous: inner and outer for every atom
    how = {"o": Approximation.OUTER}
    out = {}
    for a in aps:
        if ambiguous:
            out[a] = (cell_mask(grid, REGIONS[a], Approximation.INNER),
                      cell_mask(grid, REGIONS[a], Approximation.OUTER))
        else:
            m = cell_mask(grid, REGIONS[a], how.get(a, Approximation.INNER))
            out[a] = (m, m)
    return out


def atoms_of(model, masks: Masks):
    return {a: (model.cell_predicate(must), model.cell_predicate(may))
            for a, (must, may) in masks.items()}


def build_product(formula: str, kind: str = "integrator", q_first: bool = False,
                  ambiguous: bool = False):
    aut = translate(formula)
    ctx, grid, model, q = arena(kind, q_first, aut)
    masks = masks_for(grid, aut.aps, ambiguous)
    prod = ProductAgent.build(model, aut, q, atoms_of(model, masks))
    return ctx, grid, model, q, aut, masks, prod


def letters(masks: Masks, cell) -> list[dict[str, bool]]:
    """Every letter possible in a cell."""
    values = [[True] if must[cell] else [False, True] if may[cell] else [False]
              for must, may in masks.values()]
    return [dict(zip(masks, v, strict=True)) for v in itertools.product(*values)]


def explicit_product(ctx, grid, model, aut, masks):
    """(x, q, u, x', q') tuples from the model's transitions and ``Automaton.step``."""
    model_trans = set(ctx.values(model.transitions, [*model.x, model.u, *model.x_post]))
    dim = grid.dim
    out = set()
    for t in model_trans:
        cell, k, nxt = t[:dim], t[dim], t[dim + 1:]
        for q in range(aut.num_states):
            for lt in letters(masks, nxt):
                out.add((*cell, q, k, *nxt, aut.step(q, lt)))
    return out, model_trans


CASES = [(f, kind, q_first) for f in FORMULAS for kind in ("integrator", "affine")
         for q_first in (False, True)]


@pytest.mark.parametrize("ambiguous", [False, True])
@pytest.mark.parametrize(("formula", "kind", "q_first"), CASES)
def test_product_relation_matches_explicit_product(formula, kind, q_first, ambiguous):
    ctx, grid, model, q, aut, masks, prod = build_product(formula, kind, q_first, ambiguous)
    assert aut.is_deterministic() and aut.is_complete()
    qp = ctx.post(q)
    order = [*model.x, q, model.u, *model.x_post, qp]
    got = set(ctx.values(prod.transitions, order))
    want, model_trans = explicit_product(ctx, grid, model, aut, masks)
    assert got == want
    # the relation never mentions invalid automaton-state codes
    assert prod.transitions & ~ctx.valid([q, qp]) == ctx.false
    assert ctx.support_vars(prod.transitions) <= {v.name for v in order}
    if not ambiguous:  # nondeterminism only through the model: one q' per (x, q, u, x')
        assert len(got) == len(model_trans) * aut.num_states
    assert prod.state == (*model.x, q)
    player = prod.player()
    assert player.state == prod.state and player.inputs == (model.u,)
    assert set(ctx.values(prod.accepting, [q])) == {(s,) for s in aut.accepting_states()}
    # the player's admissible set, from the model's, is the quantified relation's
    exact = ctx.exist(prod.transitions, [*model.x_post, qp])
    assert player.admissible is None or player.admissible == exact
    # and its determinism, when given, is the counted one
    counted = dataclasses.replace(player, deterministic=None).is_deterministic(ctx)
    assert player.deterministic in (None, counted)


@pytest.mark.parametrize("ambiguous", [False, True])
@pytest.mark.parametrize("formula", FORMULAS)
def test_transfer_label_and_letters(formula, ambiguous):
    ctx, grid, model, q, aut, masks, prod = build_product(formula, ambiguous=ambiguous)
    cells_all = list(itertools.product(*(range(n) for n in grid.shape)))
    for src in range(aut.num_states):
        for label, _dst in aut.edges[src]:
            pred = transfer_label(aut.bdd, label, ctx, prod.atoms)
            cells = set(ctx.values(pred, list(model.x)))
            for cell in cells_all:
                sat = any((aut.bdd.let(lt, label) if aut.aps else label) == aut.bdd.true
                          for lt in letters(masks, cell))
                assert (cell in cells) == sat, (src, cell)
    for cell in cells_all:
        values = model.cell_values(cell)
        for point in (True, False):  # the concrete value decides where both are possible
            concrete = dict.fromkeys(aut.aps, point)
            lt = prod.letter(values, concrete)
            assert lt in letters(masks, cell)
            assert all(lt[a] == point for a, (must, may) in masks.items()
                       if may[cell] and not must[cell])
            assert prod.initial_q(values, concrete) == aut.step(aut.initial, lt)


def test_transfer_label_leaves_no_reference_cycles():
    aut = translate("!o U t")
    ctx, grid, model, q = arena("integrator", False, aut)
    atoms = atoms_of(model, masks_for(grid, aut.aps, ambiguous=True))
    label = aut.edges[aut.initial][0][0]
    gc.collect()
    gc.disable()
    try:
        transfer_label(aut.bdd, label, ctx, atoms)
        garbage = gc.collect()
    finally:
        gc.enable()
    assert garbage == 0


def test_build_checks_atoms_and_q_card():
    aut = translate("F t & G !o")
    ctx, grid, model, q = arena("integrator", False, aut)
    atoms = atoms_of(model, masks_for(grid, aut.aps))
    with pytest.raises(ValueError):
        ProductAgent.build(model, aut, q, {"t": atoms["t"]})
    (wrong,) = ctx.declare_block([("q2", aut.num_states + 1)])
    with pytest.raises(ValueError):
        ProductAgent.build(model, aut, wrong, atoms)


@pytest.mark.parametrize("ambiguous", [False, True])
@pytest.mark.parametrize("formula", ["F t & G !o", "!o U t", "F a & F b & G !o", "G !o"])
@pytest.mark.parametrize("kind", ["integrator", "affine"])
def test_buchi_on_product_matches_explicit(formula, kind, ambiguous):
    """Synthesis on the symbolic product equals the explicit Büchi solver on the explicit
    product, and the progress controller's closed loop keeps visiting accepting states."""
    ctx, grid, model, q, aut, masks, prod = build_product(formula, kind, ambiguous=ambiguous)
    game = Game(ctx, [prod.player()], [model.admissible])
    sol = buchi(game, prod.accepting)
    want, _ = explicit_product(ctx, grid, model, aut, masks)
    dim = grid.dim
    states = [(*c, s) for c in itertools.product(*(range(n) for n in grid.shape))
              for s in range(aut.num_states)]
    allowed: dict = {s: [] for s in states}
    succ: dict = {}
    for t in want:
        s, k, nxt = t[: dim + 1], t[dim + 1], t[dim + 2:]
        if k not in allowed[s]:
            allowed[s].append(k)
        succ.setdefault((s, k), set()).add(nxt)
    ex = ExplicitGame(states, allowed, {key: frozenset(v) for key, v in succ.items()})
    accepting = {s for s in states if s[-1] in aut.accepting_states()}
    expected = buchi_winning(ex, accepting)
    got = set(ctx.values(sol.winning, list(prod.state)))
    assert got == expected
    ctrl = progress(game, sol.attractor, stay=sol.winning)
    cmap = {}
    for s in states:
        inputs = [k for (k,) in ctrl.allowed_inputs(dict(zip(prod.state, s, strict=True)))]
        assert set(inputs) <= set(allowed[s])
        if inputs:
            cmap[s] = inputs
    assert set(cmap) == expected
    loop = closed_loop_graph(ex, cmap, expected)
    assert set(loop.nodes) == expected
    assert nx.is_directed_acyclic_graph(loop.subgraph(set(loop.nodes) - accepting))
    if formula == "F t & G !o" and kind == "integrator":
        # a sanity anchor: from the corner cell (0, 0) the task is realisable
        start = (0, 0, prod.initial_q(model.cell_values((0, 0)), dict.fromkeys(aut.aps, False)))
        assert start in expected
