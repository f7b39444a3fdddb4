"""The sequential method: one agent at a time, in priority order, each against the
space-time tubes of the agents committed before it.

Agent k's game is its own product Σ̂_k × A_ψk with a clock τ that runs through the
common schedule of the committed agents it has a barrier with (a prefix, then round a
period), so the game is finite and its guarantee holds for all time.  Its task is
ψ_k ∧ □(x_k is in Ŝ_jk against every cell of j's tube at τ, for every such j) and, with
the KEEP condition, an input is allowed at (x_k, τ) only if every successor of x_k
satisfies the CBF condition against every move of j's committed closed loop at τ.  The
agent then commits one strategy — the progress strategy's least input at each state,
one run where the dynamics are deterministic — and its tube R_k(t) is the set of cells
of its closed loop from its initial state, by BDD images until the sets repeat.

Each game has the size of one agent times the clock, so the cost grows with the number
of agents (times the pairs' barrier terms), not with the joint state space.  The method
is incomplete: an agent may have no strategy against the tubes before it although a
joint controller exists.  Then the agent moves ahead of the committed agent whose tube
blocks it most (revised prioritized planning), up to ``tries`` times.

The result is one controller per agent over (x_k, q_k, τ) and its input, valid from the
spec's initial states (not on a whole domain), all read on one global clock: their
conjunction is the joint controller, with the clock as its memory.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from mas_bdd.abstraction import Grid
from mas_bdd.mas.barrier import BarrierError, PairGeometry, displacement, pair_geometry
from mas_bdd.mas.problem import Alpha, Problem
from mas_bdd.mas.result import AgentPlan, Condition, Ordering
from mas_bdd.mas.setup import Clock, ProblemError, holds, solve_tasks
from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis import (
    Controller,
    Game,
    Memory,
    Player,
    ProductAgent,
    safety,
)

MAX_CLOCK = 1 << 14
"""Longest schedule (prefix + period) of a tube or a clock: a closed loop that does not
repeat within it is refused rather than unrolled further."""


class SequentialError(ProblemError):
    """A task or schedule the sequential method cannot handle (not unrealisability)."""


@dataclass(frozen=True)
class Schedule:
    """Time steps 0, 1, …: the first ``prefix`` once, then round a ``period``."""

    prefix: int
    period: int

    @property
    def length(self) -> int:
        return self.prefix + self.period

    def index(self, t: int) -> int:
        """The step of the schedule that global time ``t`` is at."""
        return t if t < self.length else self.prefix + (t - self.prefix) % self.period


def common(schedules: Sequence[Schedule]) -> Schedule:
    """The shortest schedule that covers all of ``schedules``."""
    out = Schedule(max((s.prefix for s in schedules), default=0),
                   math.lcm(*(s.period for s in schedules)) if schedules else 1)
    if out.length > MAX_CLOCK:
        raise SequentialError(f"the committed agents' tubes repeat only after "
                              f"{out.length} steps (prefix {out.prefix}, period "
                              f"{out.period}), more than this method's {MAX_CLOCK}",
                              field="priority")
    return out


@dataclass(frozen=True)
class TimeVar:
    """A clock variable over a schedule, with its update ``τ' = next(τ)``."""

    var: IntVar
    schedule: Schedule
    transitions: BDDNode

    @classmethod
    def declare(cls, ctx: Context, name: str, schedule: Schedule) -> TimeVar:
        """A clock named ``name.LENGTH`` above every other variable (sets over it branch
        on the time first)."""
        (var,) = ctx.declare_block([(f"{name}.{schedule.length}", schedule.length)],
                                   reuse=True, on_top=True)
        step = [[schedule.index(s + 1) == n for n in range(schedule.length)]
                for s in range(schedule.length)]
        return cls(var, schedule, ctx.table([var, ctx.post(var)], step))

    def player(self) -> Player:
        return Player((self.var,), (), self.transitions, deterministic=True)

    def spread(self, ctx: Context, at: Callable[[int], BDDNode]) -> BDDNode:
        """``∨_s [τ = s] ∧ at(s)`` over the steps ``s`` of the schedule."""
        out = ctx.false
        for s in range(self.schedule.length):
            out |= ctx.eq(self.var, s) & at(s)
        return out


def _least(game: Game, moves: BDDNode) -> BDDNode:
    """``moves`` (state-input pairs) with the least input at each state."""
    ctx = game.ctx
    return Controller(ctx, tuple(game.state_vars), tuple(game.input_vars),
                      (moves,)).first_inputs().relation


def _union(ctx: Context, sets: Sequence[BDDNode]) -> BDDNode:
    out = ctx.false
    for s in sets:
        out |= s
    return out


def _around(grid: Grid, dims: Sequence[int], cells: Sequence[tuple[int, ...]],
            r: int) -> np.ndarray:
    """The cells within ``r`` cells of one of ``cells`` on each of the position
    dimensions ``dims`` (round the period where one wraps), any value on the others."""
    mask = np.zeros(grid.shape, dtype=bool)
    for cell in cells:
        index = []
        for d, n in enumerate(grid.shape):
            if d not in dims:
                index.append(np.arange(n))
            elif grid.periodic[d] is not None:
                index.append(np.unique(np.arange(cell[d] - r, cell[d] + r + 1) % n))
            else:
                index.append(np.arange(max(cell[d] - r, 0), min(cell[d] + r, n - 1) + 1))
        mask[np.ix_(*index)] = True
    return mask


@dataclass
class Plan:
    """One agent's committed closed loop: its controller over the state of its game
    (x, q and the clock, if it had one), the sets S_t of that state it is in at the
    steps of ``schedule``, and their cells (``tube``) and moves (over x, x')."""

    index: int
    clock: TimeVar | None
    controller: Controller
    schedule: Schedule
    sets: list[BDDNode]
    tube: list[BDDNode]
    moves: list[BDDNode]

    def at(self, t: int, what: Sequence[BDDNode]) -> BDDNode:
        """``what`` (``tube``, ``moves`` or ``sets``) at global time ``t``."""
        return what[self.schedule.index(t)]


@dataclass
class Planner:
    """Plans agents one by one on the problem's products (one Context)."""

    problem: Problem
    products: list[ProductAgent]
    initial: dict[IntVar, int]
    condition: Condition
    clock: Clock
    hook: Callable[[str, int, BDDNode], None] | None = None
    alpha: Alpha = field(init=False)
    _pairs: dict[tuple[int, int], PairGeometry] = field(init=False, default_factory=dict)
    _free: dict[int, Plan | None] = field(init=False, default_factory=dict)
    _keep_terms: dict[tuple[int, int], list[tuple[BDDNode, BDDNode]]] = field(
        init=False, default_factory=dict)

    def __post_init__(self) -> None:
        index = {a.name: i for i, a in enumerate(self.problem.agents)}
        self.alpha = self.problem.alpha_fn()
        agents, models = self.problem.agents, [p.model for p in self.products]
        moves = [displacement(m, a.position_dims) for m, a in zip(models, agents, strict=True)]
        try:
            for b in self.problem.barriers:
                i, j = index[b.first], index[b.second]
                g = pair_geometry(b, models[i], agents[i].position_dims, models[j],
                                  agents[j].position_dims, (moves[i], moves[j]))
                g.levels(self.alpha)  # checks α on this barrier's radii
                self._pairs[(i, j)] = self._pairs[(j, i)] = g
        except BarrierError as e:
            raise ProblemError(str(e), field="barrier") from e

    @property
    def ctx(self) -> Context:
        return self.products[0].ctx

    def name(self, k: int) -> str:
        return self.problem.agents[k].name

    def start(self, k: int) -> dict[IntVar, int]:
        """Agent k's initial cell and automaton state."""
        return {v: self.initial[v] for v in self.products[k].state}

    def related(self, k: int, committed: Sequence[Plan]) -> list[Plan]:
        """The committed plans of agents that have a barrier with agent k."""
        return [p for p in committed if (p.index, k) in self._pairs]

    def start_clash(self) -> str | None:
        """A message naming two agents whose initial cells lie outside Ŝ, if any."""
        for (i, j), g in self._pairs.items():
            if i < j:
                here = {**self.start(i), **self.start(j)}
                if not holds(self.ctx, g.safe(), here):
                    return (f"agents {self.name(i)!r} and {self.name(j)!r} start in cells "
                            "outside the barrier's safe set Ŝ (their cell centres are closer "
                            "than d + L·η_max/2)")
        return None

    # ------------------------------------------------------------------ one agent
    def plan(self, k: int, committed: Sequence[Plan],
             waiting: Sequence[int] = ()) -> Plan | None:
        """Agent k's committed closed loop against ``committed``, or None when it has no
        winning strategy from its initial state.

        Agent k first tries to stay for all time in Ŝ against the initial cells of the
        ``waiting`` agents (planned after it), so that they can stay round their starts
        until their way is clear (as revised prioritized planning asks), and only when
        that loses does it plan without them.
        """
        self.clock.agent = self.name(k)
        prod = self.products[k]
        related = self.related(k, committed)
        clock = None
        constraints = [prod.model.admissible]
        safe = self.ctx.true
        if related:
            clock = TimeVar.declare(self.ctx, "_tau", common([p.schedule for p in related]))
            safe = self.clock.run("compose", self._safe, k, related, clock)
            if self.condition is Condition.KEEP:
                constraints.append(self.clock.run("compose", self._keep, k, related, clock))
        players = [prod.player()] + ([clock.player()] if clock else [])
        game = Game(self.ctx, players, constraints, self.hook)
        here = self.start(k)
        if clock is not None:
            here[clock.var] = 0
        reserve = self._reserve(k, waiting)
        if reserve != self.ctx.true and not self._alone(k, reserve):
            reserve = self.ctx.true  # lost even with no committed agent: not worth a try
        for goal in ([safe & reserve] if reserve != self.ctx.true else []) + [safe]:
            sol = self.clock.run("local", solve_tasks, game, [prod], [self.name(k)], goal)
            if sol.memory is not None:
                raise SequentialError(
                    f"agent {self.name(k)!r}: its task needs a memory beside its automaton "
                    "(a generalized Büchi automaton with several sets), and the sequential "
                    "method commits a strategy on the agent's cell, automaton state and "
                    "clock; give a Büchi or parity automaton (e.g. Spot's `autfilt -D -B` "
                    "degeneralizes)", self.name(k), "automaton")
            if holds(self.ctx, sol.winning, here):
                break
        else:
            return None
        rel = self.clock.run("local", lambda: sol.strategy().relation)
        if sol.trap is not None:
            rel = self.clock.run("local", self._park, k, game, clock, sol.trap, rel, here)
        return self.clock.run("global", self._commit, k, game, clock, rel, here)

    def _park(self, k: int, game: Game, clock: TimeVar | None, trap: BDDNode,
              rel: BDDNode, here: dict[IntVar, int]) -> BDDNode:
        """The controller ``rel`` with its task done (in the ``trap`` of states where a
        settling task holds from then on): in the smallest box round the cells where its
        closed loop enters the trap that it can be kept in forever, so that a parked
        agent blocks little."""
        ctx, model = self.ctx, self.products[k].model
        entry, s = ctx.false, self._point(here)
        for _ in range(MAX_CLOCK):
            if s == ctx.false:
                break
            entry |= s & trap
            s = self._image(k, clock, _least(game, s & ~trap & rel))
        cells = list(ctx.values(ctx.exist(entry, [v for v in game.state_vars
                                                  if v not in model.x]), list(model.x)))
        grid, dims = model.grid, self.problem.agents[k].position_dims
        for r in range(1, max(grid.shape) + 1):
            home = safety(game, trap & model.cell_predicate(_around(grid, dims, cells, r)))
            if entry & ~home == ctx.false:
                break
        return (home & game.enforcing(home)) | (rel & ~home)

    def _point(self, values: dict[IntVar, int]) -> BDDNode:
        out = self.ctx.true
        for v, value in values.items():
            out &= self.ctx.eq(v, value)
        return out

    def _image(self, k: int, clock: TimeVar | None, moves: BDDNode) -> BDDNode:
        """The states agent k goes to by ``moves`` (state-input pairs)."""
        ctx, prod = self.ctx, self.products[k]
        tau = [] if clock is None else [clock.var]
        w = ctx.and_exists(moves, prod.transitions, [*prod.state, prod.model.u])
        if clock is not None:
            w = ctx.and_exists(w, clock.transitions, tau)
        return ctx.unprime(w, [*prod.state, *tau])

    def _reserve(self, k: int, waiting: Sequence[int]) -> BDDNode:
        """The cells of agent k in Ŝ against the initial cell of every waiting agent it
        has a barrier with."""
        out = self.ctx.true
        for m in waiting:
            if (m, k) in self._pairs:
                out &= self.ctx.restrict(self._pairs[(m, k)].safe(), self.start(m))
        return out

    def _safe(self, k: int, related: Sequence[Plan], clock: TimeVar) -> BDDNode:
        """(τ, x_k) in Ŝ_jk against every cell of every related tube at τ."""
        ctx, xk = self.ctx, self.products[k].model
        unsafe = ctx.false
        for p in related:
            xj = self.products[p.index].model.x
            tube = clock.spread(ctx, lambda s, p=p: p.at(s, p.tube))
            unsafe |= ctx.and_exists(tube, ~self._pairs[(p.index, k)].safe(), xj)
        return ~unsafe & ctx.valid([*xk.x, clock.var])

    def _keep(self, k: int, related: Sequence[Plan], clock: TimeVar) -> BDDNode:
        """(τ, x_k, u_k) whose successors all meet the CBF condition against every move
        of every related agent at τ: per distance level, the moves at every τ at once."""
        ctx = self.ctx
        bad = ctx.false
        for p in related:
            mj = self.products[p.index].model
            moves = clock.spread(ctx, lambda s, p=p: p.at(s, p.moves))
            for equal, close in self.keep_terms(p.index, k):
                bad |= ctx.and_exists(moves & equal, close, [*mj.x, *mj.x_post])
        return ~bad

    def keep_terms(self, j: int, k: int) -> list[tuple[BDDNode, BDDNode]]:
        """Per centre distance v inside Ŝ_jk: ``[N(x_j, x_k) = v]`` and the (x_k, u_k,
        x_j') with some successor of x_k under u_k closer to x_j' than thr(v); built
        once per pair, as they do not depend on the tubes."""
        if (j, k) not in self._keep_terms:
            ctx, g, mk = self.ctx, self._pairs[(j, k)], self.products[k].model
            terms = []
            for v, thr in g.levels(self.alpha):
                close = ctx.and_exists(mk.transitions, ~g.distance.at_least(thr, post=True),
                                       mk.x_post)
                terms.append((g.distance.equals(v), close))
            self._keep_terms[(j, k)] = terms
        return self._keep_terms[(j, k)]

    def _commit(self, k: int, game: Game, clock: TimeVar | None, rel: BDDNode,
                here: dict[IntVar, int]) -> Plan:
        """The closed loop of ``rel``'s least input at every state it visits from
        ``here``, until its set of states repeats."""
        ctx, prod = self.ctx, self.products[k]
        tau = [] if clock is None else [clock.var]
        s = self._point(here)
        sets: list[BDDNode] = []
        picked: list[BDDNode] = []
        seen: dict[BDDNode, int] = {}
        while s not in seen:
            if len(sets) >= MAX_CLOCK:
                raise SequentialError(f"agent {self.name(k)!r}: its closed loop does not "
                                      f"repeat within {MAX_CLOCK} steps", self.name(k),
                                      "task")
            seen[s] = len(sets)
            sets.append(s)
            picked.append(_least(game, s & rel))
            s = self._image(k, clock, picked[-1])
        schedule = Schedule(seen[s], len(sets) - seen[s])
        tube = [ctx.exist(x, [prod.q, *tau]) for x in sets]
        moves = [ctx.and_exists(m, prod.model.transitions, [prod.q, *tau, prod.model.u])
                 for m in picked]
        controller = Controller(ctx, tuple(game.state_vars), tuple(game.input_vars),
                                (_union(ctx, picked),))
        return Plan(k, clock, controller, schedule, sets, tube, moves)

    # ------------------------------------------------------------------ reordering
    def free(self, k: int) -> Plan | None:
        """Agent k's plan with no other agent (None: its task is lost from its start)."""
        if k not in self._free:
            self._free[k] = self.plan(k, [])
        return self._free[k]

    def _alone(self, k: int, within: BDDNode) -> bool:
        """Whether agent k wins its own game, with no other agent, inside ``within``."""
        prod = self.products[k]
        game = Game(self.ctx, [prod.player()], [prod.model.admissible], self.hook)
        sol = self.clock.run("local", solve_tasks, game, [prod], [self.name(k)], within)
        return holds(self.ctx, sol.winning, self.start(k))

    def blockers(self, k: int, committed: Sequence[Plan]) -> list[int]:
        """The positions in ``committed`` of the plans of agents that have a barrier with
        agent k, the one that blocks it most first: whose tube is outside Ŝ against k's
        own unhindered tube at the most instants (ties: the latest first)."""
        alone = self.free(k)
        scored = []
        for pos, p in enumerate(committed):
            if (p.index, k) not in self._pairs:
                continue
            unsafe = ~self._pairs[(p.index, k)].safe()
            span = common([p.schedule, alone.schedule]).length
            hits = sum(self.ctx.and_exists(p.at(t, p.tube) & alone.at(t, alone.tube), unsafe,
                                           self.products[k].model.x) != self.ctx.false
                       for t in range(span))
            scored.append((hits, pos))
        return [pos for _, pos in sorted(scored, reverse=True)]


@dataclass
class Outcome:
    """The plans in priority order (all agents when ``failed`` is None), the orders
    tried, and the agent that failed with why."""

    plans: list[Plan]
    order: list[int]
    tried: list[list[int]]
    failed: int | None = None
    reason: str = ""


def plan_all(planner: Planner, order: Sequence[int], tries: int) -> Outcome:
    """Plans in ``order``; an agent with no strategy moves ahead of the committed agent
    that blocks it most into an order not tried yet, at most ``tries`` times."""
    order = list(order)
    tried = [list(order)]
    plans: list[Plan] = []
    while len(plans) < len(order):
        k = order[len(plans)]
        plan = planner.plan(k, plans, order[len(plans) + 1:])
        if plan is not None:
            plans.append(plan)
            continue
        if planner.free(k) is None:
            return Outcome(plans, order, tried, k, "its task is lost from its initial state "
                           "even with no other agent")
        fresh = [(pos, order[:pos] + [k] + [i for i in order[pos:] if i != k])
                 for pos in planner.blockers(k, plans)]
        fresh = [(pos, moved) for pos, moved in fresh if moved not in tried]
        if len(tried) > tries or not fresh:
            names = ", ".join(repr(planner.name(p.index)) for p in planner.related(k, plans))
            return Outcome(plans, order, tried, k,
                           f"it has no winning strategy against the tubes of {names}")
        pos, order = fresh[0]
        tried.append(list(order))
        plans = plans[:pos]
    return Outcome(plans, order, tried)


def joint_controller(planner: Planner, plans: Sequence[Plan]) -> tuple[Controller, Memory]:
    """Every agent's controller read on one global clock that covers all schedules,
    restricted to the states its closed loop visits at each step; the joint controller
    is their conjunction, with the clock as its memory."""
    ctx = planner.ctx
    glob = TimeVar.declare(ctx, "_clock", common([p.schedule for p in plans]))
    relation = ctx.true
    for p in sorted(plans, key=lambda p: p.index):
        tau = [] if p.clock is None else [p.clock.var]
        relation &= glob.spread(
            ctx, lambda t, p=p, tau=tau: ctx.exist(p.at(t, p.sets) & p.controller.relation, tau))
    prods = planner.products
    state = (*(v for p in prods for v in p.state), glob.var)
    inputs = tuple(p.model.u for p in prods)
    return (Controller(ctx, state, inputs, (relation,)),
            Memory(ctx, glob.var, glob.transitions, 0))


def summary(planner: Planner, outcome: Outcome) -> Ordering:
    """What the run reports of its orders and plans."""
    def names(order: Sequence[int]) -> tuple[str, ...]:
        return tuple(planner.name(k) for k in order)

    plans = tuple(
        AgentPlan(planner.name(p.index), p.schedule.prefix, p.schedule.period,
                  0 if p.clock is None else p.clock.schedule.length,
                  max(planner.ctx.count(t, list(planner.products[p.index].model.x))
                      for t in p.tube))
        for p in outcome.plans)
    return Ordering(planner.condition, names(outcome.order),
                    tuple(names(o) for o in outcome.tried), plans)


@dataclass(frozen=True)
class Sequenced:
    """What the sequential method gives the pipeline: the joint controller and its clock
    (None when an agent failed, with the step and why) and the orders it went through."""

    controller: Controller | None
    memory: Memory | None
    failed_step: str | None
    message: str
    ordering: Ordering


def solve_sequential(problem: Problem, products: list[ProductAgent],
                     initial: dict[IntVar, int], condition: Condition, tries: int,
                     clock: Clock, hook=None) -> Sequenced:
    """Plan every agent in the problem's priority order (see the module docstring)."""
    planner = Planner(problem, products, initial, condition, clock, hook)
    index = {a.name: k for k, a in enumerate(problem.agents)}
    order = [index[n] for n in problem.priority] if problem.priority else list(range(len(index)))
    clash = planner.start_clash()
    if clash is not None:
        return Sequenced(None, None, "compose", clash,
                         summary(planner, Outcome([], order, [order])))
    outcome = plan_all(planner, order, tries)
    ordering = summary(planner, outcome)
    if outcome.failed is not None:
        tried = "; ".join(", ".join(o) for o in ordering.tried)
        return Sequenced(None, None, "local",
                         f"agent {planner.name(outcome.failed)!r}: {outcome.reason} "
                         f"(orders tried: {tried})", ordering)
    clock.agent = None
    controller, memory = clock.run("global", joint_controller, planner, outcome.plans)
    initial[memory.var] = memory.initial
    return Sequenced(controller, memory, None, "", ordering)
