"""Agents with different state spaces, inputs and dynamics in one problem: the shipped
mecanum + omnidirectional spec, with both methods, is realisable and its closed loops
(the omnidirectional robot's ODE integrated by RK4, not its abstraction) reach both
targets, never enter an obstacle and keep the barrier distance on the positions."""

from __future__ import annotations

import numpy as np
import pytest
from spec_edits import SPECS

from mas_bdd.io import load_spec
from mas_bdd.mas import Method, synthesize
from mas_bdd.sim import simulate


@pytest.mark.parametrize("method", list(Method))
def test_mecanum_and_omnidirectional_cross_the_arena(method):
    problem = load_spec(SPECS / "heterogeneous-2-agents.toml")
    mecanum, omni = problem.agents
    assert (mecanum.grid.dim, omni.grid.dim) == (2, 3)
    assert (mecanum.inputs.shape[1], omni.inputs.shape[1]) == (2, 3)
    result = synthesize(problem, method)
    assert result.realizable, result.message
    (barrier,) = problem.barriers
    for seed in range(3):
        sim = simulate(result, seed=seed)
        assert all(sim.reached.values())
        assert sim.min_distance >= barrier.distance
        assert np.isnan(sim.states[:, 0, 2]).all()  # the mecanum robot has no heading
        heading = sim.states[:, 1, 2]
        assert (np.abs(heading) < 0.5).all()
        for k, agent in enumerate(problem.agents):
            for r in agent.regions:
                if r.name.startswith("obs"):
                    assert not r.contains(sim.states[:, k]).any(), (agent.name, r.name)
            target = next(r for r in agent.regions if r.name.startswith("t"))
            assert target.contains(sim.states[:, k]).any()


def test_interleaved_layout_with_a_heading_gives_the_same_controller():
    """The interleaved order with a state dimension that is no position (the heading,
    declared after the position blocks, the inputs between them) is another order of the
    same BDDs: the controller relations are equal."""
    problem = load_spec(SPECS / "heterogeneous-2-agents.toml")
    agents = synthesize(problem, "monolithic")
    inter = synthesize(problem, "monolithic", layout="interleaved")
    assert agents.realizable and inter.realizable
    levels = [inter.ctx.bdd.level_of_var(b) for b in ("mecanum.x0#0", "mecanum.u#0",
                                                      "mecanum.x1#0", "omni.x2#0")]
    assert levels == sorted(levels)  # x block, inputs, y block, heading
    moved = inter.ctx.bdd.copy(inter.controller.relation, agents.ctx.bdd)
    assert moved == agents.controller.relation
