"""Closed-loop simulation of the concrete dynamics under the refined controller C = Ĉ∘Q.

At each sampling instant the concrete joint state is quantised to its cells, the
controller's memory (the automata states, updated from the abstract labels of those
cells, exactly as in the product, and the memory that joins the agents' acceptance
conditions, updated from the symbolic state; see :mod:`mas_bdd.sim.refined`) completes
the symbolic state, and one allowed input is drawn with a seeded generator.  Metrics are
measured on the concrete states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mas_bdd.abstraction.grid import wrapped_gap
from mas_bdd.mas import Problem, Result
from mas_bdd.mas.problem import PairBarrier
from mas_bdd.progress import ProgressEvent, Report
from mas_bdd.sim.refined import OutsideGrid, RefinedController
from mas_bdd.synthesis.product import good_states


class SimulationError(RuntimeError):
    """The refined controller offers no input (cannot happen for a sound controller)."""


@dataclass(frozen=True)
class Simulation:
    """A closed-loop run: ``states[k, i]`` is agent i's concrete state at instant k (agents
    with fewer state dimensions than others are padded with NaN)."""

    agents: tuple[str, ...]
    states: np.ndarray
    inputs: np.ndarray  # index into each agent's input set, shape (steps, agents)
    memory: np.ndarray  # automaton states, shape (steps + 1, agents)
    reached: dict[str, bool]
    obstacle_hits: int
    min_distance: float
    visits: dict[str, dict[str, int]]  # per agent: instants spent in each of its regions

    @property
    def steps(self) -> int:
        return len(self.inputs)


def _at(step: int, fn, *args):
    """``fn(*args)``, a concrete state outside its grid reported as at instant ``step``."""
    try:
        return fn(*args)
    except OutsideGrid as e:
        raise SimulationError(f"agent {e.agent!r} is outside its grid at step {step}: "
                              f"{e.point}") from None


def _stack(states: list[list[np.ndarray]]) -> np.ndarray:
    """``(instants, agents, max dim)``, NaN beyond each agent's own dimensions."""
    width = max(len(x) for x in states[0])
    out = np.full((len(states), len(states[0]), width), np.nan)
    for k, row in enumerate(states):
        for i, x in enumerate(row):
            out[k, i, :len(x)] = x
    return out


def pair_distance(problem: Problem, barrier: PairBarrier, states: np.ndarray) -> np.ndarray:
    """The ∞-distance of a barrier's two agents at every instant of ``states``
    (``Simulation.states``), the shorter way round on periodic position dimensions."""
    index = {a.name: i for i, a in enumerate(problem.agents)}
    i, j = index[barrier.first], index[barrier.second]
    ai, aj = problem.agents[i], problem.agents[j]
    gaps = [wrapped_gap(states[:, i, di] - states[:, j, dj], ai.grid.periodic[di])
            for di, dj in zip(ai.position_dims, aj.position_dims, strict=True)]
    return np.max(gaps, axis=0)


MAX_STEPS = 1000  # SCOTS's maze takes about 250 steps; a run stops soon after all reach


def simulate(result: Result, seed: int = 0, max_steps: int = MAX_STEPS, extra_steps: int = 5,
             initial: list[np.ndarray] | None = None, horizon: int | None = None,
             progress: Report | None = None) -> Simulation:
    """Run the closed loop from the spec's initial states (or ``initial``) until every
    agent's automaton has visited an accepting state, then ``extra_steps`` more; with
    ``horizon``, for exactly that many steps (e.g. to count the visits of a patrol).
    ``progress`` receives a :class:`~mas_bdd.progress.ProgressEvent` per step."""
    if not isinstance(result, Result):
        raise TypeError(f"simulate() takes the Result of synthesize(problem, ...), got "
                        f"{_kind(result)}; run synthesize first")
    if result.controller is None:
        raise ValueError("cannot simulate an unrealisable result")
    return simulate_refined(result.problem, RefinedController.of(result), result.avoided,
                            seed, max_steps, extra_steps, initial, horizon, progress)


def _kind(value: object) -> str:
    if isinstance(value, Problem):
        return "a Problem"
    return f"{type(value).__name__} {value!r}"[:80]


def _whole(value: object, name: str) -> int:
    """A non-negative whole number, or a ValueError naming the parameter."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise ValueError(f"{name} must be a non-negative whole number, got {value!r}")
    return int(value)


def simulate_refined(problem: Problem, controller: RefinedController,
                     avoided: dict[str, set[str]], seed: int = 0, max_steps: int = MAX_STEPS,
                     extra_steps: int = 5, initial: list[np.ndarray] | None = None,
                     horizon: int | None = None, progress: Report | None = None
                     ) -> Simulation:
    """:func:`simulate` with a refined controller of ``problem`` given apart (e.g. one
    loaded from a controller file); ``avoided`` names the regions each agent's task
    avoids (counted as obstacle hits)."""
    seed = _whole(seed, "seed")
    max_steps, extra_steps = _whole(max_steps, "max_steps"), _whole(extra_steps, "extra_steps")
    if horizon is not None:
        max_steps = extra_steps = _whole(horizon, "horizon")
    rng = np.random.default_rng(seed)
    agents = problem.agents
    x = [np.asarray(a.initial if initial is None else initial[i], dtype=float)
         for i, a in enumerate(agents)]
    q, m = _at(0, controller.start, x)
    accepting = [good_states(a.automaton) for a in controller.agents]
    reached = [qi in acc for qi, acc in zip(q, accepting, strict=True)]
    states, inputs, memory = [list(x)], [], [list(q)]
    countdown = extra_steps
    hits = 0
    for k in range(max_steps + 1):
        hits += sum(
            any(r.contains(xi, a.grid.periodic) for r in a.regions if r.name in avoided[a.name])
            for a, xi in zip(agents, x, strict=True)
        )
        if all(reached):
            if countdown == 0:
                break
            countdown -= 1
        if k == max_steps:
            break
        if progress is not None:
            progress(ProgressEvent("simulate", phase="step", iteration=k + 1))
        allowed = _at(k, controller.act, x, q, m)
        if not allowed:
            raise SimulationError(f"the controller offers no input at step {k}")
        choice = allowed[int(rng.integers(len(allowed)))]
        x_next = [a.dynamics.step(xi, a.inputs[ui]) for a, xi, ui in zip(agents, x, choice,
                                                                          strict=True)]
        q, m = _at(k + 1, controller.advance, x, q, m, x_next)
        x = x_next
        reached = [r or qi in acc for r, qi, acc in zip(reached, q, accepting, strict=True)]
        states.append(list(x))
        inputs.append(choice)
        memory.append(list(q))
    stacked = _stack(states)
    return Simulation(
        agents=tuple(a.name for a in agents),
        states=stacked,
        inputs=np.array(inputs, dtype=np.int64).reshape(-1, len(agents)),
        memory=np.array(memory, dtype=np.int64),
        reached={a.name: r for a, r in zip(agents, reached, strict=True)},
        obstacle_hits=int(hits),
        min_distance=min((float(pair_distance(problem, b, stacked).min())
                          for b in problem.barriers), default=np.inf),
        visits={a.name: {r.name: int(sum(r.contains(s[i], a.grid.periodic) for s in states))
                   for r in a.regions}
                for i, a in enumerate(agents)},
    )
