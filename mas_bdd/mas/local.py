"""Step 1 of the proposed method: one local controller per agent, in parallel processes.

The agents' local games are independent of each other, so with ``workers`` > 1 they are
solved in a process pool ("spawn" processes, so no CUDD manager is shared by a fork).
Each worker receives one agent (its automaton as HOA text, since an automaton holds a
BDD manager of its own, and its formula), declares that agent's variables on a fresh
:class:`~mas_bdd.symbolic.Context` with the names the parent uses, builds its
abstraction and product with the functions of :mod:`mas_bdd.mas.setup`, solves its local game
(:func:`solve_local`, which the sequential path runs too) and sends back whether the
initial state lies in the local domain and the local controller, memory projected out,
as DDDMP text.  The parent loads that into its own manager (``dd.cudd`` matches the
variables by name) and goes on with steps 2 and 3 as after the sequential step.

The parent builds every agent's abstraction itself too (steps 2 and 3 need them), so a
worker repeats its agent's abstraction: worthwhile when the local games cost more than
the abstractions plus starting the processes (about a second for the imports).

Falls back to the sequential step for ``dd.autoref`` (no DDDMP), for one agent, and when
an agent cannot be sent (an unpicklable dynamics); an agent a worker cannot rebuild
(a dynamics module it cannot import) or whose game the pipeline rejects is solved again
in the parent, which raises the same error.  A program that runs this must guard its
top-level code with ``if __name__ == "__main__":``, as "spawn" re-imports it.
"""

from __future__ import annotations

import dataclasses
import gc
import logging
import os
import pickle
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

from mas_bdd.automata import Automaton, from_hoa, to_hoa
from mas_bdd.ltl import Formula
from mas_bdd.mas.problem import Agent, Problem
from mas_bdd.mas.setup import Clock, Layout, ProblemError, build_agents, holds, solve_tasks
from mas_bdd.progress import ProgressEvent, Reporter
from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis import ControllerKind, Game, ProductAgent, Solved, permissive
from mas_bdd.synthesis.edge_games import solve_edges

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Local:
    """One agent's solved local game: whether its initial state is in the winning
    domain, and its local controller as one relation over its state and input (any
    memory projected out; None outside the domain or when not asked for)."""

    solved: Solved
    in_domain: bool
    relation: BDDNode | None


def solve_local(ctx: Context, product: ProductAgent, name: str, initial: dict[IntVar, int],
                kind: ControllerKind | None, clock: Clock, hook=None) -> Local:
    """The local game of one agent (step 1 of the proposed method); ``kind`` None skips
    the controller relation (the caller takes a strategy from ``solved``).  A product
    with a transition-based automaton is solved on its edges (see
    :mod:`mas_bdd.synthesis.edge_games`), the result carried over to its state-based
    variables."""
    game = Game(ctx, [product.player()], [product.model.admissible], hook)
    if product.edges is not None:
        sol = clock.run("local", solve_edges, game, product)
    else:
        sol = clock.run("local", solve_tasks, game, [product], [name])
    here = {v: initial[v] for v in product.state}
    if sol.memory is not None:
        here[sol.memory.var] = sol.memory.initial
    if not holds(ctx, sol.winning, here):
        return Local(sol, False, None)
    if kind is None:
        return Local(sol, True, None)
    if kind is ControllerKind.PERMISSIVE:
        ck = clock.run("local", permissive, sol.game, sol.winning)
    else:
        ck = clock.run("local", sol.strategy)
    # a local memory only prunes inputs here: step 3 solves with its own
    relation = ck.relation
    if sol.memory is not None:
        relation = ctx.exist(relation, [sol.memory.var])
    return Local(sol, True, relation)


def local_controllers(problem: Problem, tasks: list[tuple[Formula | None, Automaton]],
                      products: list[ProductAgent], initial: dict[IntVar, int],
                      ctx: Context, kind: ControllerKind, layout: Layout, clock: Clock,
                      hook=None, workers: int = 1) -> list[BDDNode | None]:
    """Every agent's local controller relation, in agent order, up to the first agent
    whose initial state is outside its local domain (None there, and nothing after it),
    as the sequential step stops there.  In ``min(workers, agents)`` processes when
    ``workers`` > 1 (see the module docstring); the relations are the same."""
    if workers > 1 and len(products) > 1 and ctx.backend_name == "dd.cudd":
        jobs = _jobs(problem, tasks, kind, layout, ctx)
        if jobs is not None:
            return _in_pool(problem, jobs, products, initial, ctx, kind, clock, hook,
                            min(workers, len(jobs)))
    out: list[BDDNode | None] = []
    for a, p in zip(problem.agents, products, strict=True):
        out.append(_here(a.name, p, initial, ctx, kind, clock, hook))
        if out[-1] is None:
            break
    return out


def _here(name: str, product: ProductAgent, initial: dict[IntVar, int], ctx: Context,
          kind: ControllerKind, clock: Clock, hook) -> BDDNode | None:
    """One agent's relation solved in this process (None outside its domain)."""
    clock.agent = name
    one = solve_local(ctx, product, name, initial, kind, clock, hook)
    return one.relation if one.in_domain else None


# ---------------------------------------------------------------------------- the pool
@dataclass(frozen=True)
class _Job:
    """What a worker needs to rebuild one agent's part of the problem."""

    problem: str  # the problem's name
    agent: Agent  # without its automaton, which travels as ``hoa``
    formula: Formula | None  # None for an automaton task
    hoa: str  # the game-ready automaton the parent built the agent's product with
    layout: Layout
    kind: ControllerKind
    reordering: bool


@dataclass(frozen=True)
class _Reply:
    """A worker's answer; ``in_domain`` None: the parent solves the agent itself."""

    in_domain: bool | None
    dddmp: bytes = b""  # the relation, when in the domain
    support: tuple[str, ...] = ()
    count: int = 0  # satisfying assignments over the support, to check the loaded BDD
    seconds: float = 0.0  # the worker's local step (as the sequential "local" time)
    total: float = 0.0  # the worker's whole job, rebuilding the agent included


def _jobs(problem: Problem, tasks: list[tuple[Formula | None, Automaton]],
          kind: ControllerKind, layout: Layout, ctx: Context) -> list[bytes] | None:
    """One pickled job per agent, or None when some agent cannot be pickled."""
    jobs = []
    for a, (f, aut) in zip(problem.agents, tasks, strict=True):
        job = _Job(problem.name, dataclasses.replace(a, automaton=None), f, to_hoa(aut),
                   layout, kind, ctx.reordering)
        try:
            jobs.append(pickle.dumps(job))
        except Exception as e:  # pickle raises whatever an object's reduction raises
            log.info("solving the local games sequentially: agent %r cannot be sent to a "
                     "worker process (%s)", a.name, e)
            return None
    return jobs


def _in_pool(problem: Problem, jobs: list[bytes], products: list[ProductAgent],
             initial: dict[IntVar, int], ctx: Context, kind: ControllerKind,
             clock: Clock, hook, workers: int) -> list[BDDNode | None]:
    """The relations of :func:`local_controllers` from a pool; the step's time is the
    wall time of the whole phase (processes started, games solved, BDDs loaded)."""
    reporter = clock.reporter
    clock.agent = None
    reporter.enter("local")
    before, start = clock.times["local"], time.perf_counter()
    out: list[BDDNode | None] = []
    try:
        with (ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool,
              tempfile.TemporaryDirectory() as tmp):
            futures = [pool.submit(_work, job) for job in jobs]
            try:
                for k, future in enumerate(futures):
                    name = problem.agents[k].name
                    reply = future.result()
                    if reply.in_domain is None:
                        log.info("agent %r: a worker could not solve its local game; "
                                 "solved here", name)
                        relation = _here(name, products[k], initial, ctx, kind, clock, hook)
                        clock.agent = None
                    elif reply.in_domain:
                        relation = _load(ctx, reply, os.path.join(tmp, f"{k}.dddmp"), name)
                        log.debug("agent %r: local step %.3f s in a worker (%.3f s with "
                                  "its abstraction)", name, reply.seconds, reply.total)
                        if reporter.report:
                            reporter.report(ProgressEvent("local", name, "done", 0,
                                                          len(relation)))
                    else:
                        relation = None
                    out.append(relation)
                    if relation is None:
                        break
            finally:  # after a failure or an error, the other agents are not needed
                pool.shutdown(cancel_futures=True)
    finally:
        clock.times["local"] = before + time.perf_counter() - start
    return out


def _load(ctx: Context, reply: _Reply, where: str, name: str) -> BDDNode:
    """A worker's relation in ``ctx``, checked to read back as it was dumped."""
    stray = set(reply.support) - set(ctx.bdd.vars)
    if stray:
        raise RuntimeError(f"agent {name!r}: the local controller from a worker reads "
                           f"undeclared bits {sorted(stray)[:4]}")
    Path(where).write_bytes(reply.dddmp)
    (u,) = ctx.bdd.load(where)
    if (tuple(sorted(ctx.bdd.support(u))) != reply.support
            or ctx.bdd.count(u, nvars=len(reply.support)) != reply.count):
        raise RuntimeError(f"agent {name!r}: the local controller from a worker does not "
                           "read back as it was written")
    return u


def _work(payload: bytes) -> _Reply:
    """A worker's job (in a fresh process): one agent's local controller as DDDMP."""
    start = time.perf_counter()
    try:
        job: _Job = pickle.loads(payload)
    except Exception as e:  # e.g. a dynamics module this process cannot import
        log.info("a worker cannot rebuild an agent (%s); the parent solves it", e)
        return _Reply(None)
    ctx = Context(backend="cudd", reordering=job.reordering)
    reply = _solve_job(job, ctx, start)
    gc.collect()  # nodes in reference cycles go while their manager is still alive
    return reply


def _solve_job(job: _Job, ctx: Context, start: float) -> _Reply:
    clock = Clock(Reporter(None))
    clock.agent = name = job.agent.name
    try:
        (product,), initial, _ = build_agents(Problem(job.problem, (job.agent,)),
                                        [(job.formula, from_hoa(job.hoa))], clock, ctx,
                                        job.layout)
        one = solve_local(ctx, product, name, initial, job.kind, clock)
    except ProblemError:  # the parent solves the agent again, and raises it with context
        return _Reply(None)
    if not one.in_domain:
        return _Reply(False, seconds=clock.times["local"],
                      total=time.perf_counter() - start)
    u = one.relation
    support = tuple(sorted(ctx.bdd.support(u)))
    with tempfile.TemporaryDirectory() as tmp:
        where = os.path.join(tmp, "relation.dddmp")
        ctx.bdd.dump(where, [u])
        data = Path(where).read_bytes()
    return _Reply(True, data, support, ctx.bdd.count(u, nvars=len(support)),
                  clock.times["local"], time.perf_counter() - start)
