"""Agents with recurrence, persistence and parity tasks side by side.

The closed loops of the shipped two-agent specs (one patroller and one reacher; two
patrollers, joined by a round-robin counter) visit every patrol region again and again,
reach every target, never touch an obstacle and keep the barrier distance; a
persistence task beside a patrol settles; a parity task beside a reach task is solved,
and the class of each task is what its automaton says.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from spec_edits import SPECS, altered

from mas_bdd.io import load_spec
from mas_bdd.io.results import domain_cells
from mas_bdd.mas import Method, synthesize
from mas_bdd.sim import simulate
from mas_bdd.sim.refined import RefinedController
from mas_bdd.synthesis import Conjunct, TaskClass, conjuncts_of

HORIZON = 300
PATROL = {"patrol-reach-2-agents": {"patroller": ("a", "b")},
          "patrol-2-agents": {"p1": ("ne", "sw"), "p2": ("nw", "se")}}


def distance(problem) -> float:
    (barrier,) = problem.barriers
    return barrier.distance


@pytest.mark.parametrize("method", list(Method))
@pytest.mark.parametrize("name", sorted(PATROL))
def test_patrols_beside_other_agents(name, method):
    problem = load_spec(SPECS / f"{name}.toml")
    result = synthesize(problem, method)
    assert result.realizable, result.message
    counters = sum(t.task is TaskClass.BUCHI for t in conjuncts(result))
    # the joint methods join two recurrences by a counter; the sequential method's
    # memory is its clock, whatever the tasks
    clock = method is Method.SEQUENTIAL
    assert (result.memory is not None) == (clock or counters >= 2)
    if result.memory is not None:
        assert result.memory.var in result.controller.state
    for seed in range(2):
        sim = simulate(result, seed=seed, horizon=HORIZON)
        assert sim.steps == HORIZON and sim.obstacle_hits == 0
        assert all(sim.reached.values())
        assert sim.min_distance >= distance(problem)
        for agent, regions in PATROL[name].items():
            k = sim.agents.index(agent)
            # a visit is an entry: count the instants that enter the region
            for r in regions:
                region = next(x for x in problem.agents[k].regions if x.name == r)
                inside = region.contains(sim.states[:, k])
                entries = int(np.sum(inside[1:] & ~inside[:-1]))
                assert entries >= 5, (agent, r, entries)


def conjuncts(result) -> list[Conjunct]:
    return [c for a, p in zip(result.problem.agents, result.agents, strict=True)
            for c in conjuncts_of(a.name, p)]


def test_persistence_beside_a_patrol(tmp_path: Path):
    # a1 settles in t1 for ever (co-Büchi) while a2 patrols t2 and t3 (Büchi): a parity
    # game with colour 1 on a1's bad states, 2 on a2's accepting ones, 3 elsewhere
    path = altered(tmp_path, ('task = "F t1 & G !(obs1 | obs2)"', 'task = "F G t1"'),
                   ('task = "F t2 & G !(obs1 | obs2)"',
                    'task = "G F t2 & G F t3 & G !(obs1 | obs2)"'))
    problem = load_spec(path)
    result = synthesize(problem)
    assert result.realizable, result.message
    assert [c.task for c in conjuncts(result)] == [TaskClass.COBUCHI, TaskClass.BUCHI]
    assert result.memory is None
    t1 = next(r for r in problem.agents[0].regions if r.name == "t1")
    sim = simulate(result, seed=1, horizon=HORIZON)
    assert sim.obstacle_hits == 0 and sim.min_distance >= distance(problem)
    assert t1.contains(sim.states[:, 0])[-HORIZON // 3:].all()
    for r in ("t2", "t3"):
        assert sim.visits["a2"][r] >= 5


def test_parity_task_beside_a_reach_task(tmp_path: Path):
    path = altered(tmp_path, ('task = "F t1 & G !(obs1 | obs2)"',
                              'task = "(G F t1 | F G t3) & G !(obs1 | obs2)"'))
    problem = load_spec(path)
    result = synthesize(problem, Method.MONOLITHIC)
    assert result.realizable, result.message
    assert [c.task for c in conjuncts(result)] == [TaskClass.PARITY, TaskClass.WEAK]
    sim = simulate(result, seed=0, horizon=HORIZON)
    assert sim.obstacle_hits == 0 and sim.reached["a2"]
    regions = {r.name: r for r in problem.agents[0].regions}
    late = sim.states[-HORIZON // 3:, 0]
    # the parity task: t1 again and again, or t3 for ever, in the last third
    assert regions["t1"].contains(late).sum() >= 3 or regions["t3"].contains(late).all()


def test_parity_task_beside_a_patrol(tmp_path: Path):
    # a Streett condition: a1's parity pair and a2's Büchi pair through an appearance
    # record, carried as memory by the controller and the simulation
    path = altered(tmp_path, ('task = "F t1 & G !(obs1 | obs2)"',
                              'task = "(G F t1 | F G t3) & G !(obs1 | obs2)"'),
                   ('task = "F t2 & G !(obs1 | obs2)"', 'task = "G F t2 & G !(obs1 | obs2)"'))
    problem = load_spec(path)
    result = synthesize(problem)
    assert result.realizable, result.message
    assert [c.task for c in conjuncts(result)] == [TaskClass.PARITY, TaskClass.BUCHI]
    assert result.memory is not None and result.memory.var in result.controller.state
    sim = simulate(result, seed=2, horizon=HORIZON)
    assert sim.obstacle_hits == 0 and sim.min_distance >= distance(problem)
    regions = {r.name: r for r in problem.agents[0].regions}
    late = sim.states[-HORIZON // 3:, 0]
    assert regions["t1"].contains(late).sum() >= 3 or regions["t3"].contains(late).all()
    t2 = next(r for r in problem.agents[1].regions if r.name == "t2")
    inside = t2.contains(sim.states[:, 1])
    assert int(np.sum(inside[1:] & ~inside[:-1])) >= 5


def test_atom_of_both_polarities_on_a_misaligned_region(tmp_path: Path):
    # r is visited and left again and again; its box cuts cells, which then carry both
    # values (the adversary's choice), so the concrete closed loop must alternate too
    path = altered(tmp_path, ("t3 = [[3.5, 6.5], [-0.5, 1.5]]",
                              "t3 = [[3.5, 6.5], [-0.5, 1.5]]\nr = [[4.5, 6.8], [-0.5, 1.3]]"),
                   ('task = "F t1 & G !(obs1 | obs2)"',
                    'task = "G F r & G F !r & G !(obs1 | obs2)"'))
    problem = load_spec(path)
    result = synthesize(problem)
    assert result.realizable, result.message
    assert not result.agents[0].player().is_deterministic(result.ctx)
    r = next(x for x in problem.agents[0].regions if x.name == "r")
    for seed in range(3):
        sim = simulate(result, seed=seed, horizon=HORIZON)
        assert sim.obstacle_hits == 0 and sim.reached["a2"]
        inside = r.contains(sim.states[:, 0])
        assert int(np.sum(inside[1:] & ~inside[:-1])) >= 5
        assert int(np.sum(~inside[1:] & inside[:-1])) >= 5


def test_one_agent_without_barrier_needs_no_third_step():
    problem = load_spec(SPECS / "patrol-1-agent.toml")
    proposed, monolithic = synthesize(problem), synthesize(problem, Method.MONOLITHIC)
    assert proposed.realizable and monolithic.realizable
    assert proposed.times["global"] == 0.0
    # the proposed run plays on the automaton's edges and reports on its split states,
    # the monolithic one on the state-based translation: the same cells, other q's
    won = [domain_cells(RefinedController.of(r)) for r in (proposed, monolithic)]
    assert won[0] == won[1] > 0
