"""The one-attractor solver for tasks that never return to acceptance agrees with the
nested Büchi fixpoint, on real products (single agents and the composed paper arena)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mas_bdd.abstraction import (
    Grid,
    Region,
    SymbolicModel,
    atom_labels,
    declare_agent,
    single_integrator,
)
from mas_bdd.io import load_spec
from mas_bdd.ltl import ap_polarities, parse
from mas_bdd.mas import Method, synthesize
from mas_bdd.symbolic import Context
from mas_bdd.synthesis import Game, ProductAgent, buchi, persistence
from mas_bdd.translate import translate

SPECS = Path(__file__).parents[1] / "specs"
INPUTS = np.array([(-2, 0), (-1, 0), (1, 0), (2, 0), (0, -2), (0, -1), (0, 1), (0, 2)])
REGIONS = (Region("a", (5.5, 5.5), (7.5, 7.5)), Region("b", (0.5, 5.5), (2.5, 7.5)),
           Region("o", (2.6, 2.6), (4.4, 7.4)))


@pytest.mark.parametrize("task", [
    "F a & G !o", "F(a & F b) & G !o", "!o U a", "G !o", "F a & F b", "(F a) | (G !o)",
    "G(a -> X !o) & F b",
])
def test_single_agent_persistence_equals_buchi(task):
    aut = translate(task)
    ctx = Context()
    grid = Grid((0, 0), (8, 8), (1, 1))
    (q,) = ctx.declare_block([("q", aut.num_states)])
    x, u = declare_agent(ctx, "a", grid, len(INPUTS))
    model = SymbolicModel.build(ctx, grid, INPUTS, single_integrator(), x, u)
    polarity = {k: p.name.lower() for k, p in ap_polarities(parse(task)).items()}
    labels = atom_labels(grid, [r for r in REGIONS if r.name in polarity], polarity)
    atoms = {k: (model.cell_predicate(lab.must), model.cell_predicate(lab.may))
             for k, lab in labels.items()}
    prod = ProductAgent.build(model, aut, q, atoms)
    game = Game(ctx, [prod.player()], [model.admissible])
    nested = buchi(game, prod.accepting)
    if aut.never_returns_to_acceptance():
        assert persistence(game, prod.accepting).winning == nested.winning
    else:  # persistence (◇□) is stronger than Büchi (□◇) in general
        assert (persistence(game, prod.accepting).winning & ~nested.winning) == ctx.false


def test_composed_paper_arena_persistence_equals_buchi():
    problem = load_spec(SPECS / "paper-2-agents.toml")
    for method in (Method.PROPOSED, Method.MONOLITHIC):  # the joint methods' games
        result = synthesize(problem, method)
        game = result.game
        accepting = result.ctx.true
        for p in result.agents:
            accepting &= p.accepting
        fast = persistence(game, accepting)
        nested = buchi(game, accepting)
        assert fast.winning == nested.winning
