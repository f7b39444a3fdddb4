"""The sequential method against an explicit oracle of its closed loop.

The oracle enumerates each agent's abstract closed loop on the global clock — cells,
automaton states from the letters the atoms allow, inputs from the agent's part of the
joint controller, successors from the abstraction — and checks with numpy on the cell
centres what the method promises: no deadlock, every pair at every instant at least
d + L·η_max/2 apart, the CBF condition on every pair of moves (KEEP), every task
accepted, and the tubes the method reports.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from mas_bdd.abstraction.grid import wrapped_gap
from mas_bdd.io import load_spec, summary
from mas_bdd.io.families import ring_swap
from mas_bdd.io.results import domain_cells
from mas_bdd.mas import Condition, Method, synthesize
from mas_bdd.sim import simulate
from mas_bdd.sim.refined import RefinedController
from mas_bdd.synthesis.product import first_states, good_states

SPECS = Path(__file__).resolve().parent.parent / "specs"


def _letters(ctx, atoms, cell):
    """Every letter the atoms allow in a cell (an atom between must and may: both)."""
    choices = []
    for a, (must, may) in atoms.items():
        sure = ctx.restrict(must, cell) == ctx.true
        possible = ctx.restrict(may, cell) == ctx.true
        choices.append([(a, True)] if sure else [(a, True), (a, False)] if possible
                       else [(a, False)])
    return [dict(c) for c in itertools.product(*choices)]


class Loop:
    """One agent's explicit closed loop: ``states[t]`` the (cell, q) it may be in at
    global time t, ``moves[t]`` its (cell, cell') pairs from t to t + 1."""

    def __init__(self, result, k: int, steps: int) -> None:
        ctx, prod = result.ctx, result.agents[k]
        model, clock = prod.model, result.memory
        others = [v for v in (*result.controller.state, *result.controller.inputs)
                  if v not in (*prod.state, model.u, clock.var)]
        mine = ctx.exist(result.controller.relation, others)
        x = list(model.x)
        self.cells_of = {}
        tau = result.initial[clock.var]
        start = (tuple(result.initial[v] for v in x), result.initial[prod.q])
        self.states, self.moves = [{start}], []
        for _ in range(steps):
            nxt, moves = set(), set()
            for cell, q in self.states[-1]:
                here = {**dict(zip(x, cell, strict=True)), prod.q: q, clock.var: tau}
                inputs = list(ctx.values(ctx.restrict(mine, here), [model.u]))
                assert inputs, f"deadlock of {prod.q.name} at {here}"
                for (u,) in inputs:
                    succ = ctx.restrict(model.transitions, {**dict(zip(x, cell, strict=True)),
                                                            model.u: u})
                    for c2 in ctx.values(succ, list(model.x_post)):
                        moves.add((cell, c2))
                        for letter in _letters(ctx, prod.atoms, dict(zip(x, c2, strict=True))):
                            nxt.add((c2, prod.automaton.step(q, letter)))
            tau = clock.update(tau, {})
            self.states.append(nxt)
            self.moves.append(moves)


def _centre(agent, cell):
    return np.asarray(agent.grid.centre(np.asarray(cell)), dtype=float)


def _gap(problem, b, ci, cj):
    """‖p_i − p_j‖∞ of two cells' centres (wrapped on periodic position dimensions)."""
    index = {a.name: n for n, a in enumerate(problem.agents)}
    ai, aj = problem.agents[index[b.first]], problem.agents[index[b.second]]
    pi, pj = _centre(ai, ci), _centre(aj, cj)
    return max(float(wrapped_gap(pi[di] - pj[dj], ai.grid.periodic[di]))
               for di, dj in zip(ai.position_dims, aj.position_dims, strict=True))


def check_closed_loop(result, keep: bool, reach: bool = True) -> list[Loop]:
    """The oracle's checks (``reach``: the tasks are reach-avoid tasks, accepted for good
    once the clock runs round its period); returns the agents' loops."""
    problem = result.problem
    clock = result.memory
    steps = clock.var.card + 3  # the clock's prefix and period, and then some
    loops = [Loop(result, k, steps) for k in range(len(problem.agents))]
    index = {a.name: n for n, a in enumerate(problem.agents)}
    for b in problem.barriers:
        i, j = index[b.first], index[b.second]
        etas = [problem.agents[i].grid.eta[d] for d in problem.agents[i].position_dims] + [
            problem.agents[j].grid.eta[d] for d in problem.agents[j].position_dims]
        margin = b.distance + b.lipschitz * max(etas) / 2
        for t in range(steps):
            for (ci, _), (cj, _) in itertools.product(loops[i].states[t], loops[j].states[t]):
                assert _gap(problem, b, ci, cj) >= margin - 1e-9, (b, t, ci, cj)
            if not keep:
                continue
            for (ci, ci2), (cj, cj2) in itertools.product(loops[i].moves[t], loops[j].moves[t]):
                h = _gap(problem, b, ci, cj) - b.distance
                h2 = _gap(problem, b, ci2, cj2) - b.distance
                slack = h - b.lipschitz * max(etas) / 2
                assert h2 - h >= -problem.gamma * slack - 1e-9, (b, t, ci, cj, ci2, cj2)
    for k, loop in enumerate(loops):
        good = good_states(result.agents[k].automaton)
        # from the clock's period on, every branch has accepted
        assert not reach or all(q in good for _, q in loop.states[-1]), problem.agents[k].name
    return loops


@pytest.fixture(scope="module")
def paper3():
    return synthesize(load_spec(SPECS / "paper-3-agents.toml"), "sequential")


def test_paper_three_agents_against_the_oracle(paper3):
    r = paper3
    assert r.realizable and r.method is Method.SEQUENTIAL
    assert r.ordering.order == ("a1", "a2", "a3") and len(r.ordering.tried) == 1
    assert r.ordering.condition is Condition.KEEP
    check_closed_loop(r, keep=True)
    # deterministic dynamics and strategies: one cell per agent at every instant
    assert all(p.widest == 1 for p in r.ordering.plans)
    for seed in range(3):
        sim = simulate(r, seed=seed)
        assert sim.min_distance >= 3 and all(sim.reached.values()) and sim.obstacle_hits == 0


def test_tubes_are_the_oracles(paper3):
    loop = Loop(paper3, 2, paper3.memory.var.card)
    plan = paper3.ordering.plans[2]
    assert plan.period >= 2  # no input stands still
    assert [len(s) for s in loop.states] == [1] * len(loop.states)


@pytest.mark.parametrize("spec", ["paper-2-agents", "patrol-reach-2-agents",
                                  "heterogeneous-2-agents"])
@pytest.mark.parametrize("condition", ["keep", "safe-set"])
def test_shipped_specs_against_the_oracle(spec, condition):
    r = synthesize(load_spec(SPECS / f"{spec}.toml"), "sequential", condition=condition)
    assert r.realizable, r.message
    patrol = spec.startswith("patrol")
    check_closed_loop(r, keep=condition == "keep", reach=not patrol)
    if patrol:  # the patroller keeps visiting both waypoints
        sim = simulate(r, seed=0, horizon=3 * r.memory.var.card)
        assert sim.visits["patroller"]["a"] >= 2 and sim.visits["patroller"]["b"] >= 2
        assert sim.min_distance >= 3 and sim.reached["reacher"]


def test_nondeterministic_tubes_hold_many_cells():
    r = synthesize(load_spec(SPECS / "heterogeneous-2-agents.toml"), "sequential")
    widest = {p.name: p.widest for p in r.ordering.plans}
    assert widest["mecanum"] == 1 and widest["omni"] > 1


def test_reordering_finds_a_plan_the_spec_order_misses(tmp_path):
    spec = tmp_path / "ring5.toml"
    spec.write_text(ring_swap(5))
    problem = load_spec(spec)
    first = synthesize(problem, "sequential", tries=0)
    assert not first.realizable and first.failed_step == "local"
    assert "orders tried: a1, a2, a3, a4, a5)" in first.message
    again = synthesize(problem, "sequential")
    assert again.realizable and len(again.ordering.tried) > 1
    assert again.ordering.order != ("a1", "a2", "a3", "a4", "a5")
    check_closed_loop(again, keep=True)


def _with_priority(tmp_path, order):
    spec = tmp_path / "p.toml"
    spec.write_text(f"priority = {list(order)!r}\n".replace("'", '"')
                    + (SPECS / "paper-3-agents.toml").read_text())
    return load_spec(spec)


def test_priority_sets_the_order(tmp_path):
    r = synthesize(_with_priority(tmp_path, ("a2", "a1", "a3")), "sequential")
    assert r.realizable and r.ordering.order == ("a2", "a1", "a3")
    assert [p.name for p in r.ordering.plans] == ["a2", "a1", "a3"]
    assert r.ordering.plans[0].clock == 0  # the first agent plans alone
    check_closed_loop(r, keep=True)


def test_a_blocked_priority_order_is_revised(tmp_path):
    problem = _with_priority(tmp_path, ("a3", "a1", "a2"))
    stuck = synthesize(problem, "sequential", tries=0)
    assert not stuck.realizable
    assert stuck.message.startswith("agent 'a2': it has no winning strategy against the "
                                    "tubes of 'a3', 'a1' (orders tried: a3, a1, a2)")
    r = synthesize(problem, "sequential")
    assert r.realizable and r.ordering.tried[0] == ("a3", "a1", "a2")
    assert r.ordering.order == r.ordering.tried[-1] != ("a3", "a1", "a2")
    check_closed_loop(r, keep=True)


def test_the_run_line_says_whether_an_order_planned(tmp_path, capsys):
    from mas_bdd.cli import main

    _with_priority(tmp_path, ("a3", "a1", "a2"))
    argv = ["run", str(tmp_path / "p.toml"), "--method", "sequential", "--quiet", "--out"]
    assert main([*argv, str(tmp_path / "stuck"), "--tries", "0"]) == 1
    assert "sequential (keep): no plan in 1 order(s), the last a3, a1, a2" in (
        capsys.readouterr().out)
    assert main([*argv, str(tmp_path / "ok")]) == 0
    assert "sequential (keep): planned in the order " in capsys.readouterr().out


def test_lost_task_is_named(tmp_path):
    spec = tmp_path / "lost.toml"
    text = (SPECS / "paper-2-agents.toml").read_text()
    spec.write_text(text.replace('"F t2 & G !(obs1 | obs2)"', '"F t2 & G !(obs1 | obs2 | t2)"'))
    r = synthesize(load_spec(spec), "sequential")
    assert not r.realizable and r.failed_step == "local"
    assert "'a2'" in r.message and "even with no other agent" in r.message


def test_summary_records_the_orders(paper3):
    s = summary(paper3, None, "paper-3-agents.toml")
    assert s["sequential"]["order"] == ["a1", "a2", "a3"]
    assert [p["agent"] for p in s["sequential"]["plans"]] == ["a1", "a2", "a3"]
    # one joint state a step of the clock: the controller is defined on its closed loop only
    assert s["controller"]["product_states"] == paper3.memory.var.card


def _domain_cells_at_once(refined) -> int:
    """The definition of ``domain_cells`` in one quantification: joint cells from which
    every automaton state all the tasks can start in is won, at some value of the rest."""
    c, ctx = refined.controller, refined.controller.ctx
    start = ctx.true
    for a in refined.agents:
        start &= first_states(ctx, a.automaton, a.q, a.atoms)
    qs = [a.q for a in refined.agents]
    cells = [v for a in refined.agents for v in a.x]
    won = ctx.forall(~start | c.domain(), qs)
    return ctx.count(ctx.exist(won, [v for v in c.state if v not in cells + qs]), cells)


@pytest.mark.parametrize("method", ["sequential", "proposed"])
def test_domain_cells_quantify_agent_by_agent_as_at_once(paper3, method):
    """The agent-by-agent quantification (linear in the agents, the bench's measure) and
    the one-shot definition (exponential on sequential controllers) count alike."""
    r = paper3 if method == "sequential" else synthesize(
        load_spec(SPECS / "paper-2-agents.toml"), method)
    refined = RefinedController.of(r)
    assert domain_cells(refined) == _domain_cells_at_once(refined) > 0
