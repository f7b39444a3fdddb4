"""The three-step method of the paper, the monolithic baseline and the sequential
method (:mod:`mas_bdd.mas.sequential`), on one Context.

1. local: for each agent a controller Ĉ_i for its LTL task on Σ̂_i × A_ψi (permissive
   by default, since step 3 restores the local tasks);
2. compose: the controlled agents side by side, pruned by the pairwise barrier
   condition (Ĉ_S, kept as a list of conjuncts: local controllers, Ŝ_ij, kept pairs);
3. global: Ĉ_B for Ψ = ∧ψ_i on the pruned system (a progress controller).

The monolithic baseline solves Ψ ∧ □Ŝ on the product of the raw abstractions.
"""

from __future__ import annotations

import time

from mas_bdd.budget import CapReached, mib, reserve
from mas_bdd.mas import arguments
from mas_bdd.mas.barrier import BarrierError, PairTerms, pair_bytes, pair_terms
from mas_bdd.mas.local import local_controllers, solve_local
from mas_bdd.mas.problem import Problem
from mas_bdd.mas.result import Condition, Method, Ordering, Result
from mas_bdd.mas.sequential import solve_sequential
from mas_bdd.mas.setup import (
    Clock,
    Layout,
    ProblemError,
    build_agents,
    holds,
    solve_tasks,
    translate_tasks,
)
from mas_bdd.progress import Report, Reporter
from mas_bdd.symbolic import BDDNode, Context
from mas_bdd.synthesis import Controller, ControllerKind, Game, Memory, ProductAgent


def _pairs(problem: Problem, products: list[ProductAgent]) -> list[PairTerms]:
    index = {a.name: i for i, a in enumerate(problem.agents)}
    terms = []
    for b in problem.barriers:
        i, j = index[b.first], index[b.second]
        mi, pi = products[i].model, problem.agents[i].position_dims
        mj, pj = products[j].model, problem.agents[j].position_dims
        with reserve(mi.ctx, pair_bytes(mi, pi, mj, pj),
                     f"building the barrier terms of {b.first!r} and {b.second!r}"):
            terms.append(pair_terms(b, mi, pi, mj, pj, problem.alpha_fn()))
    return terms


def _outside(name: str) -> str:
    return (f"agent {name!r}: its initial state is outside the domain of its local "
            "controller")


def synthesize(problem: Problem, method: Method | str = Method.PROPOSED,
               local: ControllerKind | str = ControllerKind.PERMISSIVE,
               ctx: Context | None = None, layout: Layout | str | None = None,
               progress: Report | None = None, max_memory: int | None = None,
               workers: int = 1, reordering: bool = False,
               condition: Condition | str = Condition.KEEP, tries: int | None = None
               ) -> Result:
    """Run one method on ``problem``; an unrealisable task is a result, not an error.

    ``progress`` receives a :class:`~mas_bdd.progress.ProgressEvent` as each step starts
    and at every fixpoint iteration (with the iterate's BDD size).  ``max_memory``
    (bytes; for a new context) caps the BDD manager: a run that reaches it is a result
    with ``out_of_memory`` set and the step it was in, not a crash of the machine.
    ``workers`` > 1 solves the proposed method's local games (step 1) in that many
    processes at most (see :mod:`mas_bdd.mas.local`), with the same result; progress
    and the memory cap then cover the parent process only.  ``reordering`` (for a new
    context) lets CUDD sift the variable order while the BDDs grow, instead of keeping
    ``layout``'s order (default: one block per agent for the joint methods, interleaved
    positions for the sequential method, whose pairwise terms are then small).
    ``condition`` and ``tries`` are the sequential method's: what a
    pair of agents must meet (:class:`Condition`) and how many times an agent that
    finds no strategy may move ahead of the one blocking it (default: the number of
    agents).
    """
    arguments.problem(problem)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    method = arguments.choice(Method, method, "method")
    condition = arguments.choice(Condition, condition, "condition")
    tries = len(problem.agents) if tries is None else tries
    if isinstance(tries, bool) or not isinstance(tries, int) or tries < 0:
        raise ValueError(f"tries must be a non-negative integer, got {tries!r}")
    local = arguments.choice(ControllerKind, local, "local")
    if layout is None:
        layout = Layout.INTERLEAVED if method is Method.SEQUENTIAL else Layout.AGENTS
    layout = arguments.choice(Layout, layout, "layout")
    arguments.memory(max_memory)
    arguments.callback(progress)
    arguments.flag(reordering, "reordering")
    if ctx is not None and (max_memory is not None or reordering):
        raise ValueError("max_memory and reordering configure a new context; give them to "
                         "Context() instead")
    ctx = ctx or Context(reordering=reordering, max_memory=max_memory)
    reporter = Reporter(progress)
    clock = Clock(reporter)
    start = time.perf_counter()
    try:
        return _synthesize(problem, method, local, ctx, layout, progress, reporter, clock,
                           start, workers, condition, tries)
    except ProblemError:
        raise
    except (RuntimeError, ValueError, MemoryError) as e:
        if not (isinstance(e, MemoryError) or ctx.out_of_memory()):
            raise
        step = reporter.step
        why = str(e) if isinstance(e, CapReached) else None
    # outside the handler, so the traceback's frames (and their BDDs) are gone
    if why is None:
        used = ctx.memory_in_use()
        why = "" if used is None else f"the BDD manager holds {mib(used)}"
        if ctx.manager_cap is not None:
            why += f" of the {mib(ctx.manager_cap)} it may take under the process's " \
                   f"{mib(ctx.max_memory)} cap"
    times = dict(clock.times)
    times["total"] = time.perf_counter() - start
    return Result(problem, method, False, None, [], {}, times, step,
                  f"out of memory at step '{step}'" + (f": {why}" if why else ""),
                  out_of_memory=True, context=ctx, layout=layout)


def _synthesize(problem: Problem, method: Method, local: ControllerKind, ctx: Context,
                layout: Layout, progress: Report | None, reporter: Reporter, clock: Clock,
                start: float, workers: int, condition: Condition, tries: int) -> Result:
    # one agent's local game is the whole proposed method then: it may be solved on the
    # automaton's edges; the other games read colours on states
    alone = method is Method.PROPOSED and len(problem.agents) == 1 and not problem.barriers
    tasks = translate_tasks(problem, clock, edges=alone)
    products, initial, avoided = build_agents(problem, tasks, clock, ctx, layout)
    clock.agent = None
    hook = None
    if progress is not None:
        def hook(phase: str, k: int, bdd: BDDNode) -> None:
            reporter.iteration(phase, k, len(bdd))

    def finish(controller: Controller | None, failed: str | None, message: str,
               game: Game | None = None, memory: Memory | None = None,
               ordering: Ordering | None = None) -> Result:
        reporter.enter("done")
        times = dict(clock.times)
        times["total"] = time.perf_counter() - start
        return Result(problem, method, controller is not None, controller, products, initial,
                      times, failed, message, avoided, game, memory, context=ctx,
                      layout=layout, ordering=ordering)

    if method is Method.SEQUENTIAL:
        run = solve_sequential(problem, products, initial, condition, tries, clock, hook)
        return finish(run.controller, run.failed_step, run.message, None, run.memory,
                      run.ordering)
    constraints = [p.model.admissible for p in products]
    if method is Method.PROPOSED:
        if alone:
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
        if not holds(ctx, t.safe, here):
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
    sol = clock.run("global", solve_tasks, game, products, names, safe)
    if sol.memory is not None:
        initial[sol.memory.var] = sol.memory.initial
    if not holds(ctx, sol.winning, initial):
        return finish(None, "global", "the initial state is outside the winning region of the "
                      "composed system", game, sol.memory)
    return finish(clock.run("global", sol.strategy), None, "", game, sol.memory)
