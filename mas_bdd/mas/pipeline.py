"""The three-step method of the paper, and the monolithic baseline, on one Context.

1. local: for each agent a controller Ĉ_i for its LTL task on Σ̂_i × A_ψi (permissive
   by default, since step 3 restores the local tasks);
2. compose: the controlled agents side by side, pruned by the pairwise barrier
   condition (Ĉ_S, kept as a list of conjuncts: local controllers, Ŝ_ij, kept pairs);
3. global: Ĉ_B for Ψ = ∧ψ_i on the pruned system (a progress controller).

The monolithic baseline solves Ψ ∧ □Ŝ on the product of the raw abstractions.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from mas_bdd.abstraction import LabellingError, SymbolicModel, atom_labels
from mas_bdd.automata import Automaton, AutomatonError, for_games
from mas_bdd.ltl import Formula, LTLSyntaxError, ap_polarities, parse
from mas_bdd.mas.barrier import BarrierError, PairTerms, pair_terms
from mas_bdd.mas.problem import Agent, Problem
from mas_bdd.progress import Report, Reporter
from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis import (
    Controller,
    ControllerKind,
    Game,
    Memory,
    ProductAgent,
    Solved,
    UnsupportedConjunction,
    conjuncts_of,
    solve_conjunction,
)
from mas_bdd.synthesis.product import Atom
from mas_bdd.translate import TranslationError, translate


class Method(Enum):
    PROPOSED = "proposed"
    MONOLITHIC = "monolithic"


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


@dataclass
class Result:
    """What a synthesis run produced; ``controller`` is None when unrealisable."""

    problem: Problem
    method: Method
    realizable: bool
    controller: Controller | None
    agents: list[ProductAgent]
    initial: dict[IntVar, int]
    times: dict[str, float]
    failed_step: str | None = None
    message: str = ""
    avoided: dict[str, set[str]] = field(default_factory=dict)  # atoms a task avoids
    game: Game | None = None  # the composed (and, for the proposed method, pruned) system
    memory: Memory | None = None  # the controller's memory besides the automata states
    out_of_memory: bool = False  # the run stopped at ``failed_step`` at the memory cap
    context: Context | None = None

    @property
    def ctx(self) -> Context:
        return self.context or self.agents[0].ctx

    def safety_controller(self) -> Controller:
        """The allowed inputs of the composed system as one BDD over the joint state and
        input (built on demand): Ĉ_S after pruning for the proposed method, the
        admissible inputs for the monolithic baseline."""
        if self.game is None:
            raise ValueError("this run stopped before the composition step")
        g = self.game
        return Controller(g.ctx, tuple(g.state_vars), tuple(g.input_vars), (g.allowed(),))


class _Clock:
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
    a time.  INTERLEAVED: all inputs, all automaton states, then the position
    coordinates of all agents interleaved bit by bit, which keeps distance comparators
    linear in the bit width but makes joint-input predecessors larger.
    """

    AGENTS = "agents"
    INTERLEAVED = "interleaved"


def _declare(
    ctx: Context, problem: Problem, automata: list, layout: Layout
) -> list[tuple[list[IntVar], IntVar, IntVar]]:
    """Declare every agent's state, automaton-state and input variables in ``layout``."""
    agents = problem.agents
    out = []
    if layout is Layout.AGENTS:
        for a, aut in zip(agents, automata, strict=True):
            (q,) = ctx.declare_block([(f"{a.name}.q", aut.num_states)], reuse=True)
            x = ctx.declare_block([(f"{a.name}.x{d}", n) for d, n in enumerate(a.grid.shape)],
                                  reuse=True)
            (u,) = ctx.declare_block([(f"{a.name}.u", len(a.inputs))], primed=False, reuse=True)
            out.append((x, u, q))
        return out
    inputs = ctx.declare_block([(f"{a.name}.u", len(a.inputs)) for a in agents], primed=False,
                               reuse=True)
    qs = ctx.declare_block([(f"{a.name}.q", aut.num_states)
                            for a, aut in zip(agents, automata, strict=True)], reuse=True)
    xs: list[dict[int, IntVar]] = [{} for _ in agents]
    for k in range(max(len(a.position_dims) for a in agents)):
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
        if r.name in avoided and r.contains(point):
            raise ProblemError(f"agent {agent.name!r}: initial state {agent.initial} lies in "
                               f"region {r.name!r}, which its task avoids", agent.name,
                               "initial")
    return model.cell_values(cell)


def _task(agent: Agent, clock: _Clock) -> tuple[Formula | None, Automaton]:
    """The agent's formula (None for an automaton task) and its game-ready automaton."""
    try:
        if agent.automaton is not None:
            return None, for_games(agent.automaton)
        f = clock.run("translation", parse, agent.formula)
        return f, clock.run("translation", translate, f)
    except (LTLSyntaxError, TranslationError) as e:
        raise _task_error(agent, e) from e
    except AutomatonError as e:
        raise ProblemError(f"agent {agent.name!r}: {e}", agent.name, "automaton") from e


def _tasks(problem: Problem, clock: _Clock) -> list[tuple[Formula | None, Automaton]]:
    """Every agent's (formula, game-ready automaton), see :func:`_task`."""
    tasks = []
    for a in problem.agents:
        clock.agent = a.name
        tasks.append(_task(a, clock))
    return tasks


def _setup(problem: Problem, tasks: list[tuple[Formula | None, Automaton]], clock: _Clock,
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
        try:
            model = clock.run("abstraction", SymbolicModel.build, ctx, a.grid, a.inputs,
                              a.dynamics, x, u)
        except (ValueError, TypeError, ArithmeticError) as e:  # a user model's failure too
            raise ProblemError(f"agent {a.name!r}: the dynamics cannot be abstracted: {e}",
                               a.name, "dynamics") from e
        try:
            atoms, avoided = clock.run("abstraction", _atoms, a, model, f, aut)
        except LabellingError as e:
            raise _task_error(a, e) from e
        prod = clock.run("translation", ProductAgent.build, model, aut, q, atoms)
        cell = _initial_cell(a, model, avoided)
        avoided_by[a.name] = avoided
        initial.update(cell)
        initial[q] = prod.initial_q(cell, a.regions_at(np.asarray(a.initial, dtype=float)))
        products.append(prod)
    return products, initial, avoided_by


def _pairs(problem: Problem, products: list[ProductAgent]) -> list[PairTerms]:
    index = {a.name: i for i, a in enumerate(problem.agents)}
    terms = []
    for b in problem.barriers:
        i, j = index[b.first], index[b.second]
        terms.append(pair_terms(b, products[i].model, problem.agents[i].position_dims,
                                products[j].model, problem.agents[j].position_dims,
                                problem.alpha_fn()))
    return terms


def _outside(name: str) -> str:
    return (f"agent {name!r}: its initial state is outside the domain of its local "
            "controller")


def _in(ctx: Context, u: BDDNode, values: dict[IntVar, int]) -> bool:
    return ctx.restrict(u, values) == ctx.true


def _solve(game: Game, products: list[ProductAgent], names: list[str],
           safe: BDDNode | None = None) -> Solved:
    """□ safe ∧ every agent's acceptance (see :mod:`mas_bdd.synthesis.conjunction`)."""
    conjuncts = [c for n, p in zip(names, products, strict=True) for c in conjuncts_of(n, p)]
    try:
        return solve_conjunction(game, conjuncts, safe)
    except UnsupportedConjunction as e:
        raise ProblemError(str(e), e.name, "task") from e


def synthesize(problem: Problem, method: Method | str = Method.PROPOSED,
               local: ControllerKind | str = ControllerKind.PERMISSIVE,
               ctx: Context | None = None, layout: Layout | str = Layout.AGENTS,
               progress: Report | None = None, max_memory: int | None = None,
               workers: int = 1) -> Result:
    """Run one method on ``problem``; an unrealisable task is a result, not an error.

    ``progress`` receives a :class:`~mas_bdd.progress.ProgressEvent` as each step starts
    and at every fixpoint iteration (with the iterate's BDD size).  ``max_memory``
    (bytes; for a new context) caps the BDD manager: a run that reaches it is a result
    with ``out_of_memory`` set and the step it was in, not a crash of the machine.
    ``workers`` > 1 solves the proposed method's local games (step 1) in that many
    processes at most (see :mod:`mas_bdd.mas.local`), with the same result; progress
    and the memory cap then cover the parent process only.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    method = Method(method)
    local = ControllerKind(local)
    layout = Layout(layout)
    if ctx is not None and max_memory is not None:
        raise ValueError("max_memory caps a new context; give it to Context() instead")
    ctx = ctx or Context(max_memory=max_memory)
    reporter = Reporter(progress)
    clock = _Clock(reporter)
    start = time.perf_counter()
    try:
        return _synthesize(problem, method, local, ctx, layout, progress, reporter, clock,
                           start, workers)
    except ProblemError:
        raise
    except (RuntimeError, ValueError, MemoryError) as e:
        if not (isinstance(e, MemoryError) or ctx.out_of_memory()):
            raise
        step = reporter.step
    # outside the handler, so the traceback's frames (and their BDDs) are gone
    used = ctx.memory_in_use()
    held = "" if used is None else f"; the BDD manager holds {used / 2**20:.0f} MiB"
    cap = "" if ctx.max_memory is None else f" of its {ctx.max_memory / 2**20:.0f} MiB cap"
    times = dict(clock.times)
    times["total"] = time.perf_counter() - start
    return Result(problem, method, False, None, [], {}, times, step,
                  f"out of memory at step '{step}'{held}{cap}", out_of_memory=True,
                  context=ctx)


def _synthesize(problem: Problem, method: Method, local: ControllerKind, ctx: Context,
                layout: Layout, progress: Report | None, reporter: Reporter, clock: _Clock,
                start: float, workers: int) -> Result:
    tasks = _tasks(problem, clock)
    products, initial, avoided = _setup(problem, tasks, clock, ctx, layout)
    clock.agent = None
    hook = None
    if progress is not None:
        def hook(phase: str, k: int, bdd: BDDNode) -> None:
            reporter.iteration(phase, k, len(bdd))

    def finish(controller: Controller | None, failed: str | None, message: str,
               game: Game | None = None, memory: Memory | None = None) -> Result:
        reporter.enter("done")
        times = dict(clock.times)
        times["total"] = time.perf_counter() - start
        return Result(problem, method, controller is not None, controller, products, initial,
                      times, failed, message, avoided, game, memory)

    constraints = [p.model.admissible for p in products]
    if method is Method.PROPOSED:
        from mas_bdd.mas.local import local_controllers, solve_local  # builds on this module

        if len(products) == 1 and not problem.barriers:
            # one agent and no barrier: step 3 would solve the same game again
            name = clock.agent = problem.agents[0].name
            one = solve_local(ctx, products[0], name, initial, None, clock, hook)
            if not one.in_domain:
                return finish(None, "local", _outside(name))
            sol = one.solved
            if sol.memory is not None:
                initial[sol.memory.var] = sol.memory.initial
            return finish(clock.run("local", sol.strategy), None, "", sol.game, sol.memory)
        relations = local_controllers(problem, tasks, products, initial, ctx, local, layout,
                                      clock, hook, workers)
        for k, relation in enumerate(relations):
            if relation is None:
                return finish(None, "local", _outside(problem.agents[k].name))
            constraints[k] = relation
    clock.agent = None
    try:
        terms = clock.run("compose", _pairs, problem, products)
    except BarrierError as e:
        raise ProblemError(str(e), field="barrier") from e
    here = {v: initial[v] for p in products for v in p.model.x}
    for t in terms:
        if not _in(ctx, t.safe, here):
            b = t.barrier
            return finish(None, "compose", f"agents {b.first!r} and {b.second!r} start in cells "
                          "outside the barrier's safe set Ŝ (their cell centres are closer than "
                          "d + L·η_max/2)")
    safe = ctx.true
    for t in terms:
        safe &= t.safe
    if method is Method.PROPOSED:
        constraints = constraints + [t.keep for t in terms]
    game = Game(ctx, [p.player() for p in products], constraints, hook)
    names = [a.name for a in problem.agents]
    sol = clock.run("global", _solve, game, products, names, safe)
    if sol.memory is not None:
        initial[sol.memory.var] = sol.memory.initial
    if not _in(ctx, sol.winning, initial):
        return finish(None, "global", "the initial state is outside the winning region of the "
                      "composed system", game, sol.memory)
    return finish(clock.run("global", sol.strategy), None, "", game, sol.memory)
