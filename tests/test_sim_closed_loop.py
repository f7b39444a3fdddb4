"""Closed-loop simulation of the refined controller C = Ĉ∘Q as the oracle for the
synthesised controllers of the paper's 2-agent experiment: from random concrete starts
in the controller's domain the agents keep the barrier distance, avoid the obstacles,
reach their targets, stay on the grid, and only use inputs the controller allows.

Everything the checks measure (distances, region boxes, grid bounds, the dynamics) is
recomputed here from the spec file, not taken from the simulator's metrics."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from mas_bdd.io.spec import load_spec
from mas_bdd.ltl import ap_polarities, parse
from mas_bdd.mas import Result, synthesize
from mas_bdd.sim.closed_loop import simulate

ROOT = Path(__file__).parents[1]
SPEC = ROOT / "specs" / "paper-2-agents.toml"
RAW = tomllib.loads(SPEC.read_text())
ARENA = RAW["arena"]
LOWER = np.array(ARENA["lower"], float)
UPPER = np.array(ARENA["upper"], float)
ETA = np.array(ARENA["eta"], float)
INPUTS = np.array(ARENA["inputs"], float)
DISTANCE = float(RAW["barrier"]["distance"])
BOXES = {name: np.array(box, float) for name, box in RAW["regions"].items()}
STARTS = 20


def in_box(point: np.ndarray, box: np.ndarray) -> bool:
    """Closed box ``[[lo, hi], ...]`` over the position coordinates."""
    return bool(np.all((point >= box[:, 0]) & (point <= box[:, 1])))


def atoms(task: str, polarity: str) -> list[str]:
    return sorted(a for a, p in ap_polarities(parse(task)).items()
                  if p.name.lower() == polarity)


TARGETS = [atoms(a["task"], "positive") for a in RAW["agents"]]
AVOIDED = [atoms(a["task"], "negative") for a in RAW["agents"]]


@pytest.fixture(scope="module", params=["proposed", "monolithic"])
def result(request) -> Result:
    r = synthesize(load_spec(SPEC), request.param)
    assert r.realizable, r.message
    return r


def random_starts(result: Result, rng: np.random.Generator, n: int) -> list[list[np.ndarray]]:
    """Concrete joint starts in the controller's domain: random cells whose symbolic state
    (cell, automaton state as the product would give it) is in the domain, then a random
    point of each cell (not only centres)."""
    ctx = result.ctx
    dom = result.controller.domain()
    shape = np.array(result.problem.agents[0].grid.shape)
    starts: list[list[np.ndarray]] = []
    tries = 0
    while len(starts) < n:
        tries += 1
        assert tries < 100 * n, "the domain is (nearly) empty"
        cells = rng.integers(0, shape, size=(len(result.agents), 2))
        state = {}
        for a, p, c in zip(result.problem.agents, result.agents, cells, strict=True):
            values = p.model.cell_values(c)
            state.update(values)
            state[p.q] = p.initial_q(values, a.regions_at(LOWER + c * ETA))
        if ctx.restrict(dom, state) != ctx.true:
            continue
        points = []
        for a, c in zip(result.problem.agents, cells, strict=True):
            offset = rng.uniform(-0.5, 0.5 - 1e-6, size=2) * ETA
            point = LOWER + c * ETA + offset
            assert tuple(a.grid.cell_of(point)) == tuple(c)
            points.append(point)
        starts.append(points)
    return starts


def check_run(result: Result, sim, start: list[np.ndarray]) -> None:
    agents, products = result.problem.agents, result.agents
    states = sim.states  # (steps + 1, agents, 2)
    n = len(agents)
    assert states.shape == (sim.steps + 1, n, 2)
    assert np.allclose(states[0], np.array(start))
    # dynamics x+ = x + u with the input the simulator reports
    assert np.allclose(states[1:], states[:-1] + INPUTS[sim.inputs])
    # pairwise ∞-distance at every sampling instant
    for i in range(n):
        for j in range(i + 1, n):
            gap = np.max(np.abs(states[:, i] - states[:, j]), axis=-1)
            assert gap.min() >= DISTANCE - 1e-9, (i, j, int(gap.argmin()), gap.min())
    for i in range(n):
        # on the grid: inside the union of the half-open cells
        assert np.all(states[:, i] >= LOWER - ETA / 2 - 1e-9)
        assert np.all(states[:, i] < UPPER + ETA / 2)
        for name in AVOIDED[i]:
            hits = [k for k in range(len(states)) if in_box(states[k, i], BOXES[name])]
            assert not hits, (agents[i].name, name, hits[:3])
        for name in TARGETS[i]:
            assert any(in_box(s, BOXES[name]) for s in states[:, i]), (agents[i].name, name)
    assert all(sim.reached.values())
    assert sim.obstacle_hits == 0
    # memory: automaton states as the product defines them, then allowed inputs only
    cells = [[p.model.cell_values(a.grid.cell_of(states[k, i]))
              for i, (a, p) in enumerate(zip(agents, products, strict=True))]
             for k in range(len(states))]
    for i, p in enumerate(products):
        assert sim.memory[0, i] == p.initial_q(cells[0][i], agents[i].regions_at(states[0, i]))
        for k in range(sim.steps):
            letter = p.letter(cells[k + 1][i], agents[i].regions_at(states[k + 1, i]))
            assert sim.memory[k + 1, i] == p.automaton.step(int(sim.memory[k, i]), letter)
    for k in range(sim.steps):
        state = {}
        for i, p in enumerate(products):
            state.update(cells[k][i])
            state[p.q] = int(sim.memory[k, i])
        assert tuple(int(u) for u in sim.inputs[k]) in result.controller.allowed_inputs(state), k


def test_random_starts_in_domain_are_safe_and_reach_targets(result):
    rng = np.random.default_rng(2024)
    starts = random_starts(result, rng, STARTS)
    for k, start in enumerate(starts):
        sim = simulate(result, seed=k, initial=start)
        check_run(result, sim, start)


def test_same_seed_same_trajectory(result):
    start = random_starts(result, np.random.default_rng(3), 1)[0]
    a = simulate(result, seed=11, initial=start)
    b = simulate(result, seed=11, initial=start)
    assert np.array_equal(a.states, b.states)
    assert np.array_equal(a.inputs, b.inputs)
    assert np.array_equal(a.memory, b.memory)
    # the controller is permissive enough that the seed matters at all
    others = [simulate(result, seed=s, initial=start) for s in range(12, 17)]
    assert any(o.states.shape != a.states.shape or not np.array_equal(o.states, a.states)
               for o in others)


def test_shipped_spec_simulation(result):
    start = [np.array(a["initial"], float) for a in RAW["agents"]]
    for seed in range(5):
        sim = simulate(result, seed=seed)
        assert all(sim.reached.values()), seed
        assert sim.min_distance >= DISTANCE
        assert sim.obstacle_hits == 0
        check_run(result, sim, start)


def test_unrealisable_result_cannot_be_simulated(tmp_path):
    text = SPEC.read_text().replace("initial = [10, 0]", "initial = [2, 0]", 1)
    path = tmp_path / "close.toml"
    path.write_text(text)
    r = synthesize(load_spec(path), "proposed")
    assert not r.realizable
    with pytest.raises(ValueError, match="unrealisable"):
        simulate(r)


def test_trajectory_plot_of_three_position_dimensions(tmp_path):
    """The plot draws the first two of an agent's position dimensions, whatever their
    number (regions there have one interval per position dimension)."""
    pytest.importorskip("matplotlib")
    from types import SimpleNamespace

    from mas_bdd.abstraction import Grid, Region, single_integrator
    from mas_bdd.mas import Agent, Problem
    from mas_bdd.sim.plots import plot_trajectories

    grid = Grid((0.0, 0.0, 0.0), (3.0, 3.0, 3.0), (1.0, 1.0, 1.0))
    goal = Region("goal", (1.0, 1.0, 1.0), (2.0, 2.0, 2.0), (0, 1, 2))
    agent = Agent("a", grid, np.eye(3), single_integrator(3), "F goal", (goal,),
                  (0.0, 0.0, 0.0), (0, 1, 2))
    sim = SimpleNamespace(states=np.zeros((3, 1, 3)))
    path = tmp_path / "t.png"
    plot_trajectories(Problem("p", (agent,)), sim, path, set())
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
