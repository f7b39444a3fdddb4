"""An exact check of a synthesised closed loop that does not trust the synthesis.

The controller under test is a relation ``C(s, u)`` over the agents' cells, automaton
states and a memory ``m`` (with its update ``M(s, m, m')`` and initial value, taken as
given); everything else is rebuilt here from the problem: the agents' abstractions
``T_i`` (:class:`~mas_bdd.abstraction.SymbolicModel`), their automata's edge relations
``Δ_i`` on the atoms' labels and the initial automaton states
(:mod:`mas_bdd.mas.verify_task`), and the barriers' safe sets ``Ŝ_ij`` from their
definition.  No fixpoint, game, product or controller code of :mod:`mas_bdd.synthesis`
runs, nor the barrier code the methods prune with, so a bug there cannot hide itself.

From the initial state (every agent's initial cell and first automaton state, the
memory's initial value) the closed loop's reachable states are computed, and on them, in
this order (the first violated property gives the counterexample that is shown first):

* ``admissible``: every input allowed at a reachable state is admissible for every agent
  (its successors stay on the grid, where the abstraction is defined);
* ``safety`` (per barrier pair): no reachable pair of cells lies outside ``Ŝ_ij``;
* ``avoid`` (per agent and atom its task forbids for ever): no reachable cell meets the
  atom's region;
* ``deadlock``: every reachable state has an allowed input admissible for every agent
  (and the memory a next value) — after a violation above, often its consequence;
* ``acceptance`` (per agent): no reachable infinite path violates the agent's acceptance
  condition (a fair-cycle check per rejected (stay, often) pair).

Modes.  *Joint*: the closed loop of all agents at once.  *Per agent*: when the
controller is the conjunction of its per-agent projections ``C_k(x_k, q_k, m, u_k)``
(checked) and the memory's update is a function of ``m`` alone (a clock, as the
sequential method's), the joint loop is the product of the agents' own loops
synchronised on ``m``: each agent's reachable set, deadlocks, regions and acceptance are
computed on its own loop; a pair (i, j) can only meet outside ``Ŝ_ij`` if
``∃ m, x_i, x_j. Reach_i ∧ Reach_j ∧ ¬Ŝ_ij``, and only such a pair is checked again on the
loop of the two agents (exact, and the counterexample).  The joint state space is never
built in that mode.  Its verdicts are the joint loop's, with one exception: when every
run of some agent gets stuck by some step (a deadlock, which is reported), a verdict on
another agent may be about a later step, which the joint loop never reaches.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np

from mas_bdd.abstraction import SymbolicModel
from mas_bdd.abstraction.grid import wrapped_gap
from mas_bdd.automata import Automaton
from mas_bdd.mas.problem import Problem
from mas_bdd.mas.result import Result
from mas_bdd.mas.verify_loop import Counterexample, Loop, Reached, Step
from mas_bdd.mas.verify_task import Task, VerificationError, task_of
from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis import Controller, Memory

__all__ = ["Counterexample", "Mode", "Step", "Verdict", "Verification", "VerificationError",
           "abstractions", "verify", "verify_controller"]

PROBE, PROBE_NODES = 4, 20_000  # steps (and BDD nodes) from the start on which a
# controller is first checked for a product
TOL = 1e-9  # distances of cell centres closer than this to the margin count as at it


class Mode(Enum):
    JOINT = "joint"
    PER_AGENT = "per-agent"


@dataclass(frozen=True)
class Verdict:
    """Whether one property holds on the closed loop; ``subject`` names the agent, pair
    or region it is about ("" for all agents), ``detail`` says what was found."""

    property: str
    subject: str
    holds: bool
    detail: str
    counterexample: Counterexample | None = None


@dataclass(frozen=True)
class Verification:
    """The verdicts on a closed loop, the mode used (and why), the number of reachable
    states (of the joint loop, or of each agent's own loop) and the seconds taken."""

    mode: Mode
    why: str
    verdicts: tuple[Verdict, ...]
    reachable: dict[str, int]
    seconds: float

    @property
    def verified(self) -> bool:
        return all(v.holds for v in self.verdicts)

    @property
    def counterexample(self) -> Counterexample | None:
        """The counterexample of the first violated property."""
        return next((v.counterexample for v in self.verdicts if not v.holds), None)

    def violated(self) -> list[Verdict]:
        return [v for v in self.verdicts if not v.holds]


def verify(result: Result, mode: Mode | str | None = None) -> Verification:
    """Verify the controller of a realisable synthesis result on its own abstractions
    (``mode`` None: per agent where that is exact, else joint)."""
    if result.controller is None:
        raise VerificationError("an unrealisable result has no controller to verify")
    return verify_controller(result.problem, result.controller, result.memory,
                             [(p.q, p.automaton) for p in result.agents],
                             [p.model for p in result.agents], mode)


def abstractions(problem: Problem, ctx: Context, xs: Sequence[Sequence[IntVar]],
                 us: Sequence[IntVar]) -> list[SymbolicModel]:
    """Every agent's abstraction built again on ``ctx`` over its cell variables ``xs[i]``
    (with post copies) and input variable ``us[i]`` (a loaded controller's)."""
    try:
        return [SymbolicModel.build(ctx, a.grid, a.inputs, a.dynamics, x, u)
                for a, x, u in zip(problem.agents, xs, us, strict=True)]
    except (ValueError, TypeError, ArithmeticError) as e:
        raise VerificationError(f"the agents' abstractions cannot be rebuilt: {e}") from None


def verify_controller(problem: Problem, controller: Controller, memory: Memory | None,
                      automata: Sequence[tuple[IntVar, Automaton]],
                      models: Sequence[SymbolicModel],
                      mode: Mode | str | None = None) -> Verification:
    """Verify ``controller`` (with ``memory``) on ``problem``: ``automata[i]`` is agent
    i's automaton-state variable and the automaton whose states it holds, ``models[i]``
    its abstraction (on the controller's context)."""
    start = time.perf_counter()
    ctx = controller.ctx
    if not len(problem.agents) == len(automata) == len(models):
        raise VerificationError(f"{len(problem.agents)} agents, {len(automata)} automata and "
                                f"{len(models)} abstractions")
    tasks = [task_of(a, m, q, aut) for a, m, (q, aut) in zip(problem.agents, models, automata,
                                                             strict=True)]
    _check_shape(ctx, controller, memory, tasks)
    wanted = None if mode is None else Mode(mode)
    parts, why = ((None, "joint mode was asked for") if wanted is Mode.JOINT else
                  _projections(ctx, controller, memory, tasks))
    if wanted is Mode.PER_AGENT and parts is None:
        raise VerificationError(f"per-agent mode does not apply: {why}")
    safe = _safe_sets(problem, tasks)
    if parts is not None:
        verdicts, reachable = _per_agent(ctx, tasks, parts, memory, safe)
        used = Mode.PER_AGENT
    else:
        verdicts, reachable = _joint(ctx, tasks, controller.parts, memory, safe)
        used = Mode.JOINT
    return Verification(used, why, tuple(verdicts), reachable, time.perf_counter() - start)


# ---------------------------------------------------------------------------- modes
Safe = tuple[str, int, int, BDDNode]  # a barrier's name, its agents' indices and Ŝ_ij


def _joint(ctx: Context, tasks: Sequence[Task], parts: Sequence[BDDNode],
           memory: Memory | None, safe: Sequence[Safe]) -> tuple[list[Verdict], dict[str, int]]:
    """The properties on the closed loop of all agents (the controller's parts)."""
    whole = Loop(ctx, tasks, parts, memory).reach()
    verdicts = [_admissible([whole])]
    verdicts += [_finite("safety", name, [(whole, whole.states & ~s)], OUTSIDE)
                 for name, _, _, s in safe]
    verdicts += [_finite("avoid", f"{t.name}: {atom}", [(whole, whole.states & cells)], MEETS)
                 for t in tasks for atom, cells in t.forbidden.items()]
    verdicts += [_deadlock([whole]), *(_acceptance(whole, t) for t in tasks)]
    return verdicts, {"joint": whole.count()}


def _per_agent(ctx: Context, tasks: Sequence[Task], parts: Sequence[BDDNode],
               memory: Memory | None, safe: Sequence[Safe]
               ) -> tuple[list[Verdict], dict[str, int]]:
    """The properties on each agent's own loop, pairs on the two agents' loop only where
    their reachable cells meet outside ``Ŝ_ij`` at one memory value."""
    own = [Loop(ctx, [t], [p], memory).reach() for t, p in zip(tasks, parts, strict=True)]
    verdicts = [_admissible(own)]
    for name, i, j, s in safe:
        cells = [ctx.exist(own[k].states, [tasks[k].q]) for k in (i, j)]
        if cells[0] & cells[1] & ~s == ctx.false:
            verdicts.append(Verdict("safety", name, True, "no reachable cells of the two agents "
                                    "at one memory value lie outside Ŝ"))
            continue
        pair = Loop(ctx, [tasks[i], tasks[j]], [parts[i] & parts[j]], memory).reach()
        verdicts.append(_finite("safety", name, [(pair, pair.states & ~s)], OUTSIDE))
    verdicts += [_finite("avoid", f"{t.name}: {atom}", [(r, r.states & cells)], MEETS)
                 for t, r in zip(tasks, own, strict=True) for atom, cells in t.forbidden.items()]
    verdicts += [_deadlock(own), *(_acceptance(r, t) for r, t in zip(own, tasks, strict=True))]
    return verdicts, {t.name: r.count() for t, r in zip(tasks, own, strict=True)}


# ---------------------------------------------------------------------------- properties
OUTSIDE = ("no reachable pair of cells lies outside Ŝ",
           "a reachable pair of cells outside Ŝ (centres closer than d + L·η_max/2)")
MEETS = ("no reachable cell meets the region", "a reachable cell meets the region")


def _finite(prop: str, subject: str, cases: Sequence[tuple[Reached, BDDNode]],
            what: tuple[str, str], with_input: bool = False) -> Verdict:
    """A safety property: no case's set ``bad`` (of reachable states, or with
    ``with_input`` of reachable states and inputs) is non-empty; else a shortest path
    into it.  ``what`` says what holds, and what was found otherwise."""
    for reached, bad in cases:
        loop = reached.loop
        if bad == loop.ctx.false:
            continue
        states = reached.path(loop.ctx.exist(bad, loop.inputs))
        last = None
        if with_input:
            here = loop.ctx.restrict(bad, states[-1])
            last = dict(zip(loop.inputs, next(loop.ctx.values(here, loop.inputs)),
                            strict=True))
        return Verdict(prop, subject, False, f"{what[1]}, {len(states) - 1} steps from the "
                       "initial state", loop.counterexample(states, last=last))
    return Verdict(prop, subject, True, what[0])


def _deadlock(cases: Sequence[Reached]) -> Verdict:
    """No reachable state without an allowed input admissible for every agent, or
    without a next memory value.  Each agent's admissibility is conjoined and its input
    quantified in turn: their conjunction alone can be exponential in the number of
    agents (with every input above every position, as the interleaved layout has it)."""
    stuck = []
    for r in cases:
        loop, ctx = r.loop, r.loop.ctx
        live = r.allowed
        for t in loop.tasks:
            live = ctx.and_exists(live, t.model.admissible, [t.model.u])
        bad = r.states & ~live
        if loop.memory is not None:
            m_post = ctx.post(loop.memory.var)
            bad |= r.states & ~ctx.exist(loop.memory.transitions & ctx.valid([m_post]),
                                         [m_post])
        stuck.append((r, bad))
    return _finite("deadlock", "", stuck, (
        "every reachable state has an allowed input admissible for every agent",
        "a reachable state with no allowed input admissible for every agent (or no next "
        "memory value)"))


def _admissible(cases: Sequence[Reached]) -> Verdict:
    """No input allowed at a reachable state is inadmissible for an agent."""
    bad = []
    for r in cases:
        off = r.loop.ctx.false
        for t in r.loop.tasks:
            off |= r.allowed & ~t.model.admissible
        bad.append((r, off))
    return _finite("admissible", "", bad, (
        "every input allowed at a reachable state is admissible for every agent",
        "an allowed input at a reachable state takes an agent off its grid"),
        with_input=True)


def _acceptance(reached: Reached, task: Task) -> Verdict:
    """No reachable cycle of the loop is rejected by ``task``'s acceptance condition."""
    ctx = reached.loop.ctx
    for rej in task.rejecting:
        stay, often = reached.states & rej.stay, reached.states & rej.often
        if stay & often == ctx.false:
            continue
        fair = reached.fair(stay, often)
        if fair == ctx.false:
            continue
        states, loop = reached.lasso(fair, often)
        return Verdict("acceptance", task.name, False, f"a reachable cycle with {rej.name}",
                       reached.loop.counterexample(states, loop=loop))
    return Verdict("acceptance", task.name, True, "every reachable infinite path accepts")


# ---------------------------------------------------------------------------- set-up
def _check_shape(ctx: Context, controller: Controller, memory: Memory | None,
                 tasks: Sequence[Task]) -> None:
    """The controller reads exactly the agents' cells and automaton states, the memory
    and the agents' inputs."""
    state = [v for t in tasks for v in t.state] + ([] if memory is None else [memory.var])
    inputs = [t.model.u for t in tasks]
    if set(controller.state) != set(state):
        raise VerificationError(f"the controller's state {[v.name for v in controller.state]} "
                                f"is not the agents' cells, automaton states and memory "
                                f"{[v.name for v in state]}")
    if list(controller.inputs) != inputs:
        raise VerificationError(f"the controller's inputs {[v.name for v in controller.inputs]}"
                                f" are not the agents' {[v.name for v in inputs]}")
    bits = set(ctx.bit_names([*state, *inputs]))
    for part in controller.parts:
        stray = ctx.bdd.support(part) - bits
        if stray:
            raise VerificationError(f"the controller reads bits outside its variables: "
                                    f"{sorted(stray)[:4]}")
    if memory is not None:
        allowed = bits | set(ctx.bit_names([ctx.post(memory.var)]))
        stray = ctx.bdd.support(memory.transitions) - allowed
        if stray:
            raise VerificationError(f"the memory's update reads bits outside the state: "
                                    f"{sorted(stray)[:4]}")


def _projections(ctx: Context, controller: Controller, memory: Memory | None,
                 tasks: Sequence[Task]) -> tuple[list[BDDNode] | None, str]:
    """Each agent's projection ``C_k(x_k, q_k, m, u_k)`` when the controller is their
    conjunction and the memory a function of itself, else None; and why.  The union of
    a joint controller's parts can be far larger than the parts, and slow to build: most
    joint controllers are told apart on a few states first."""
    if memory is not None:
        m, m_post = memory.var, ctx.post(memory.var)
        reads = ctx.support_vars(memory.transitions) - {m.name, m_post.name}
        if reads:
            return None, f"the memory's update reads {sorted(reads)}, not only {m.name!r}"
        update = memory.transitions & ctx.valid([m, m_post])
        if ctx.count(update, [m, m_post]) != ctx.count(ctx.exist(update, [m_post]), [m]):
            return None, f"the memory's update is not a function of {m.name!r}"
    own = [[*t.state, t.model.u] for t in tasks]
    everything = [v for vs in own for v in vs]
    read = everything + ([] if memory is None else [memory.var])
    if len(tasks) > 1:
        # a product's restriction to a product set of states is a product: the hull of
        # the states a few steps from the start is a cheap one to try first (while
        # small: the joint states of many agents with wide tubes are not)
        loop = Loop(ctx, tasks, controller.parts, memory)
        near = _union(ctx, loop.layers(PROBE, PROBE_NODES))
        hull = ctx.true
        for t in tasks:
            hull &= ctx.exist(near, [v for u in tasks if u is not t for v in u.state])
        if not _is_product(ctx, ctx.valid_in(_union(ctx, [p & hull for p in controller.parts]),
                                             read), own, everything):
            return None, (f"the controller is not the conjunction of its per-agent "
                          f"projections (already on the states {PROBE} steps from the start)")
    c = ctx.valid_in(controller.relation, read)
    if not _is_product(ctx, c, own, everything):
        return None, "the controller is not the conjunction of its per-agent projections"
    return [ctx.exist(c, [v for v in everything if v not in vs]) for vs in own], (
        "the controller is the conjunction of its per-agent projections and the memory a "
        "function of itself")


def _is_product(ctx: Context, u: BDDNode, groups: Sequence[Sequence[IntVar]],
                everything: Sequence[IntVar]) -> bool:
    """Whether ``u`` is the conjunction of its projections onto each group of variables
    (with whatever variables ``u`` reads outside ``everything``, the memory)."""
    product = ctx.true
    for vs in groups:
        product &= ctx.exist(u, [v for v in everything if v not in vs])
    return product == u


def _safe_sets(problem: Problem, tasks: Sequence[Task]) -> list[Safe]:
    """(name, i, j, Ŝ_ij) for every barrier, from the definition (not the barrier code the
    methods prune with): the cells whose centres are at least ``d + L·η_max/2`` apart in
    the ∞-norm of the positions, the shorter way round a periodic dimension; η_max is the
    widest cell of either agent on a position dimension."""
    index = {t.name: k for k, t in enumerate(tasks)}
    out = []
    for b in problem.barriers:
        i, j = index[b.first], index[b.second]
        (ai, mi), (aj, mj) = ((problem.agents[k], tasks[k].model) for k in (i, j))
        if len(ai.position_dims) != len(aj.position_dims):
            raise VerificationError(f"barrier {b.first}-{b.second}: the agents have different "
                                    "numbers of position dimensions")
        eta = max([mi.grid.eta[d] for d in ai.position_dims] +
                  [mj.grid.eta[d] for d in aj.position_dims])
        margin = b.distance + b.lipschitz * eta / 2
        safe = mi.ctx.false
        for di, dj in zip(ai.position_dims, aj.position_dims, strict=True):
            period = mi.grid.periodic[di]
            if (period is None) != (mj.grid.periodic[dj] is None):
                raise VerificationError(f"barrier {b.first}-{b.second}: position dimensions "
                                        f"{di} and {dj} are not both periodic")
            ci = mi.grid.lower[di] + np.arange(mi.grid.shape[di]) * mi.grid.eta[di]
            cj = mj.grid.lower[dj] + np.arange(mj.grid.shape[dj]) * mj.grid.eta[dj]
            gap = wrapped_gap(ci[:, None] - cj[None, :], period)
            safe |= mi.ctx.table([mi.x[di], mj.x[dj]], gap >= margin - TOL)
        out.append((f"{b.first}-{b.second}", i, j, safe))
    return out


def _union(ctx: Context, sets: Sequence[BDDNode]) -> BDDNode:
    u = ctx.false
    for s in sets:
        u |= s
    return u
