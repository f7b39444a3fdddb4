"""What both methods and the parallel step 1 share: the agents' variables, abstractions,
automata and products on one Context, and solving a game for the agents' tasks.

A problem's input errors surface here as :class:`ProblemError` naming the agent and the
field; a worker process of :mod:`mas_bdd.mas.local` builds its one agent with the same
functions, so its variables and BDDs are the parent's.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from enum import Enum

import numpy as np

from mas_bdd.abstraction import LabellingError, SymbolicModel, atom_labels
from mas_bdd.abstraction.budget import abstraction_budget
from mas_bdd.automata import Automaton, AutomatonError, for_games
from mas_bdd.ltl import Formula, LTLSyntaxError, ap_polarities, parse
from mas_bdd.mas.problem import Agent, Problem
from mas_bdd.progress import Reporter
from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis import (
    Game,
    ProductAgent,
    Solved,
    UnsupportedConjunction,
    conjuncts_of,
    solve_conjunction,
)
from mas_bdd.synthesis.product import Atom
from mas_bdd.translate import TranslationError, translate


class ProblemError(ValueError):
    """A problem that cannot be set up (unknown region, start outside the grid, ...).

    ``agent`` and ``field`` ("task", "initial", "barrier") say where the input was wrong.
    """

    def __init__(self, message: str, agent: str | None = None, field: str | None = None):
        super().__init__(message)
        self.agent, self.field = agent, field


def _task_error(agent: Agent, error: Exception) -> ProblemError:
    return ProblemError(f"agent {agent.name!r}: {error}", agent.name, "task")


STEPS = ("abstraction", "translation", "local", "compose", "global")


class Clock:
    """Time per step, and progress events as steps start (``agent``: the agent worked on)."""

    def __init__(self, reporter: Reporter) -> None:
        self.times = dict.fromkeys(STEPS, 0.0)
        self.reporter = reporter
        self.agent: str | None = None

    def run(self, step: str, fn: Callable, *args, **kwargs):
        if (step, self.agent) != (self.reporter.step, self.reporter.agent):
            self.reporter.enter(step, self.agent)
        t = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            self.times[step] += time.perf_counter() - t


class Layout(Enum):
    """BDD variable order of the joint problem.

    AGENTS: one block per agent (automaton state, state dimensions with their post copies
    interleaved, inputs); predecessors of joint sets then branch on one agent's inputs at
    a time.  INTERLEAVED: all automaton states, then the position coordinates of all
    agents interleaved bit by bit, one block per position dimension, which keeps distance
    comparators linear in the bit width but makes joint-input predecessors larger.  All
    inputs sit between the first half of the position blocks and the rest (on top for
    one position dimension): a predecessor's shifts are then open only for the
    coordinates above them — in the plane, the x shifts take 5 values per agent where
    the inputs take 8 — which halves its BDDs against inputs on top, while inputs below
    every position would multiply them.
    """

    AGENTS = "agents"
    INTERLEAVED = "interleaved"


def _automaton_vars(agent: Agent, aut: Automaton) -> list[tuple[str, int]]:
    """The agent's automaton-state variable ``<name>.q`` over the states of the
    state-based form, and for a transition-based automaton ``<name>.qe`` beside it (the
    product on the edges, see :meth:`ProductAgent.build`)."""
    out = [(f"{agent.name}.q", aut.state_based().num_states)]
    if aut.transition_based:
        out.append((f"{agent.name}.qe", aut.num_states))
    return out


def _declare(
    ctx: Context, problem: Problem, automata: list, layout: Layout
) -> list[tuple[list[IntVar], IntVar, IntVar]]:
    """Declare every agent's state, automaton-state and input variables in ``layout``."""
    agents = problem.agents
    out = []
    if layout is Layout.AGENTS:
        for a, aut in zip(agents, automata, strict=True):
            q, *_ = ctx.declare_block(_automaton_vars(a, aut), reuse=True)
            x = ctx.declare_block([(f"{a.name}.x{d}", n) for d, n in enumerate(a.grid.shape)],
                                  reuse=True)
            (u,) = ctx.declare_block([(f"{a.name}.u", len(a.inputs))], primed=False, reuse=True)
            out.append((x, u, q))
        return out

    def declare_inputs() -> list[IntVar]:
        return ctx.declare_block([(f"{a.name}.u", len(a.inputs)) for a in agents],
                                 primed=False, reuse=True)

    dims = max(len(a.position_dims) for a in agents)
    split = dims // 2  # inputs after this many position dimensions
    inputs = declare_inputs() if split == 0 else []
    qs = [v for v in ctx.declare_block([s for a, aut in zip(agents, automata, strict=True)
                                        for s in _automaton_vars(a, aut)], reuse=True)
          if v.name.endswith(".q")]
    xs: list[dict[int, IntVar]] = [{} for _ in agents]
    for k in range(dims):
        if k == split and split > 0:
            inputs = declare_inputs()
        specs = [(i, a.position_dims[k]) for i, a in enumerate(agents) if k < len(a.position_dims)]
        made = ctx.declare_block([(f"{agents[i].name}.x{d}", agents[i].grid.shape[d])
                                  for i, d in specs], reuse=True)
        for (i, d), v in zip(specs, made, strict=True):
            xs[i][d] = v
    for i, a in enumerate(agents):
        rest = [d for d in range(a.grid.dim) if d not in a.position_dims]
        if rest:
            made = ctx.declare_block([(f"{a.name}.x{d}", a.grid.shape[d]) for d in rest],
                                     reuse=True)
            xs[i].update(zip(rest, made, strict=True))
    return [([x[d] for d in range(len(x))], u, q) for x, u, q in zip(xs, inputs, qs, strict=True)]


def _atoms(agent: Agent, model: SymbolicModel, formula: Formula | None,
           aut: Automaton) -> tuple[dict[str, Atom], set[str]]:
    """(must, may) predicates of the task's atoms and the atoms the task avoids: by the
    polarity rule for a formula; for an automaton, both values wherever a cell meets a
    region without lying inside it."""
    if formula is None:
        polarity = dict.fromkeys(aut.aps, "both")
    else:
        polarity = {a: p.name.lower() for a, p in ap_polarities(formula).items()}
    known = {r.name for r in agent.regions}
    unknown = sorted(set(polarity) - known)
    if unknown:
        raise ProblemError(
            f"agent {agent.name!r}: task {agent.formula!r} names {unknown}, which are not "
            f"regions (known regions: {sorted(known)})", agent.name, "task"
        )
    labels = atom_labels(agent.grid, agent.regions, polarity)
    avoided = {a for a, p in polarity.items() if p == "negative"}
    return {a: (model.cell_predicate(lab.must), model.cell_predicate(lab.may))
            for a, lab in labels.items()}, avoided


def _initial_cell(agent: Agent, model: SymbolicModel, avoided: set[str]) -> dict[IntVar, int]:
    point = np.asarray(agent.initial, dtype=float)
    if point.shape != (agent.grid.dim,):
        raise ProblemError(f"agent {agent.name!r}: initial state {agent.initial} needs "
                           f"{agent.grid.dim} components", agent.name, "initial")
    cell = agent.grid.cell_of(point)
    if cell[0] < 0:
        raise ProblemError(f"agent {agent.name!r}: initial state {agent.initial} lies outside "
                           "the grid", agent.name, "initial")
    for r in agent.regions:
        if r.name in avoided and r.contains(point, agent.grid.periodic):
            raise ProblemError(f"agent {agent.name!r}: initial state {agent.initial} lies in "
                               f"region {r.name!r}, which its task avoids", agent.name,
                               "initial")
    return model.cell_values(cell)


def _task(agent: Agent, clock: Clock, edges: bool) -> tuple[Formula | None, Automaton]:
    """The agent's formula (None for an automaton task) and its game-ready automaton,
    transition-based where ``edges`` and games on edges take it (see ``for_games``)."""
    try:
        if agent.automaton is not None:
            return None, for_games(agent.automaton, edges)
        f = clock.run("translation", parse, agent.formula)
        if not edges:
            return f, clock.run("translation", translate, f)
        return f, for_games(clock.run("translation", translate, f, transition_based=True),
                            edges)
    except (LTLSyntaxError, TranslationError) as e:
        raise _task_error(agent, e) from e
    except AutomatonError as e:
        raise ProblemError(f"agent {agent.name!r}: {e}", agent.name, "automaton") from e


def translate_tasks(problem: Problem, clock: Clock, edges: bool = False
                    ) -> list[tuple[Formula | None, Automaton]]:
    """Every agent's (formula, game-ready automaton), see :func:`_task`; ``edges`` for a
    run whose only game is one agent's local one (:func:`mas_bdd.mas.local.solve_local`
    solves it on the edges), as every other game reads colours on states."""
    tasks = []
    for a in problem.agents:
        clock.agent = a.name
        tasks.append(_task(a, clock, edges))
    return tasks


def build_agents(problem: Problem, tasks: list[tuple[Formula | None, Automaton]], clock: Clock,
           ctx: Context, layout: Layout):
    """Variables, abstractions and products of the agents with their translated
    ``tasks`` (a worker of :mod:`mas_bdd.mas.local` builds one agent's part with it)."""
    formulas, automata = zip(*tasks, strict=True)
    variables = _declare(ctx, problem, automata, layout)
    products: list[ProductAgent] = []
    initial: dict[IntVar, int] = {}
    avoided_by: dict[str, set[str]] = {}
    for a, f, aut, (x, u, q) in zip(problem.agents, formulas, automata, variables,
                                    strict=True):
        clock.agent = a.name
        budget = clock.run("abstraction", abstraction_budget, ctx, a.grid, len(a.inputs),
                           len(a.regions), f"the abstraction of agent {a.name!r}")
        with budget as chunk:  # checked on entering, within the step
            try:
                model = clock.run("abstraction", SymbolicModel.build, ctx, a.grid, a.inputs,
                                  a.dynamics, x, u, chunk)
            except (ValueError, TypeError, ArithmeticError, LookupError, AttributeError) as e:
                # a user model's failure too; the memory cap is the caller's to report
                if ctx.out_of_memory():
                    raise MemoryError(str(e)) from e
                raise ProblemError(f"agent {a.name!r}: the dynamics cannot be abstracted: "
                                   f"{type(e).__name__}: {e}", a.name, "dynamics") from e
            try:
                atoms, avoided = clock.run("abstraction", _atoms, a, model, f, aut)
            except LabellingError as e:
                raise _task_error(a, e) from e
        if a.between_samples:
            try:
                model = clock.run("abstraction", model.keeping_clear,
                                  [r for r in a.regions if r.name in avoided])
            except ValueError as e:
                raise ProblemError(f"agent {a.name!r}: {e}", a.name, "between_samples") from e
        prod = clock.run("translation", ProductAgent.build, model, aut, q, atoms)
        cell = _initial_cell(a, model, avoided)
        avoided_by[a.name] = avoided
        initial.update(cell)
        initial[q] = prod.initial_q(cell, a.regions_at(np.asarray(a.initial, dtype=float)))
        products.append(prod)
    return products, initial, avoided_by


def holds(ctx: Context, u: BDDNode, values: dict[IntVar, int]) -> bool:
    return ctx.restrict(u, values) == ctx.true


def solve_tasks(game: Game, products: list[ProductAgent], names: list[str],
           safe: BDDNode | None = None) -> Solved:
    """□ safe ∧ every agent's acceptance (see :mod:`mas_bdd.synthesis.conjunction`)."""
    conjuncts = [c for n, p in zip(names, products, strict=True) for c in conjuncts_of(n, p)]
    try:
        return solve_conjunction(game, conjuncts, safe)
    except UnsupportedConjunction as e:
        raise ProblemError(str(e), e.name, "task") from e
