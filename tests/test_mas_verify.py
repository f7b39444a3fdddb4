"""The exact verifier of closed loops (:mod:`mas_bdd.mas.verify`).

Synthesised controllers verify (both joint methods on the paper's two agents, one-agent
persistence and patrol tasks, a task given as an automaton, a nondeterministic
growth-bound abstraction).  Mutants — one extra input at one reachable state, found by
construction to lead into an obstacle, into a collision, or back along the path so that
a cycle never reaches the target — are caught: the verdict names that property, and its
counterexample is replayed by this file's own explicit closed loop (successor tables,
cell masks, the automaton's ``successors``, the mutant's allowed inputs).  Controllers
that are products of per-agent relations over a clock memory use per-agent mode and
agree with joint mode, verified or not.  The explicit loop (plain Python and networkx)
gives every verdict again on small loops with random mutants.  ``mas-bdd verify``
checks a saved controller file.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import random
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from oracles import odd_cycle

from mas_bdd.abstraction import Approximation, cell_mask, successor_table
from mas_bdd.cli import main
from mas_bdd.io import load_spec, save_controller
from mas_bdd.ltl import ap_polarities, parse
from mas_bdd.mas import Problem, Result, synthesize
from mas_bdd.mas.verify import Mode, Verification, VerificationError, verify, verify_controller
from mas_bdd.symbolic import Context, IntVar
from mas_bdd.synthesis import Controller, Memory

SPECS = Path(__file__).resolve().parent.parent / "specs"
PAPER = SPECS / "paper-2-agents.toml"

# two agents on a 5 × 5 arena round a one-cell obstacle, to the opposite top corners
TINY = """
name = "tiny-swap"
[arena]
lower = [0, 0]
upper = [4, 4]
eta = [1, 1]
inputs = [[-1, 0], [1, 0], [0, -1], [0, 1]]
dynamics = "single_integrator"
[regions]
obs = [[1.6, 2.4], [1.6, 2.4]]
t1 = [[3.5, 4.5], [3.5, 4.5]]
t2 = [[-0.5, 0.5], [3.5, 4.5]]
[[agents]]
name = "a1"
initial = [0, 0]
task = "F t1 & G !obs"
[[agents]]
name = "a2"
initial = [4, 0]
task = "F t2 & G !obs"
[barrier]
distance = 1
lipschitz = 2
gamma = 0.5
pairs = "all"
"""

# an omnidirectional robot with 3 headings beside a single integrator: its growth-bound
# abstraction has many successors per cell and input
GROWTH = """
name = "growth-small"
[arena]
lower = [0, 0]
upper = [6, 6]
eta = [1, 1]
inputs = [[-1, 0], [1, 0], [0, -1], [0, 1]]
dynamics = "single_integrator"
[regions]
obs = [[2.6, 3.4], [1.6, 4.4]]
t1 = [[4.5, 6.5], [4.5, 6.5]]
t2 = [[-0.5, 1.5], [4.5, 6.5]]
[[agents]]
name = "mecanum"
initial = [0, 0]
task = "F t1 & G !obs"
[[agents]]
name = "omni"
initial = [6, 0, 0]
lower = [0, 0, -0.4]
upper = [6, 6, 0.4]
eta = [1, 1, 0.4]
position_dims = [0, 1]
inputs = { lower = [-1, -1, -0.4], upper = [1, 1, 0.4], eta = [1, 1, 0.4] }
dynamics = { type = "omnidirectional", tau = 1.0 }
task = "F t2 & G !obs"
[barrier]
distance = 1
lipschitz = 2
gamma = 0.5
pairs = "all"
"""


def spec(tmp_path_factory, text: str) -> Path:
    path = tmp_path_factory.mktemp("specs") / "spec.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def paper() -> Result:
    result = synthesize(load_spec(PAPER))
    assert result.realizable
    return result


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Problem:
    return load_spec(spec(tmp_path_factory, TINY))



# ---------------------------------------------------------------------------- the oracle
@dataclasses.dataclass
class Explicit:
    """A closed loop state by state.  A state is (cells, automaton states, memory
    value); successors come from the successor table, labels from cell masks by each
    atom's polarity (both values between the inner and outer masks), automaton moves from
    the automaton's ``successors``, inputs from the controller's ``allowed_inputs``."""

    problem: Problem
    controller: Controller
    memory: Memory | None
    automata: list  # (q variable, automaton) per agent
    models: list  # the abstractions, for the verifier (here: only their variables)

    def __post_init__(self) -> None:
        self.x = [m.x for m in self.models]
        self.tables = [successor_table(a.grid, a.inputs, a.dynamics) for a in self.problem.agents]
        self.masks = []
        for a, (_, aut) in zip(self.problem.agents, self.automata, strict=True):
            polarity = ({} if a.automaton is not None else
                        {p: k.name.lower() for p, k in ap_polarities(parse(a.formula)).items()})
            regions = {r.name: r for r in a.regions}
            masks = {}
            for ap in aut.aps:
                inner = cell_mask(a.grid, regions[ap], Approximation.INNER)
                outer = cell_mask(a.grid, regions[ap], Approximation.OUTER)
                how = polarity.get(ap, "both")
                masks[ap] = (outer if how == "negative" else inner,  # must
                             inner if how == "positive" else outer)  # may
            self.masks.append(masks)

    def verify(self, mode: str | None = None) -> Verification:
        return verify_controller(self.problem, self.controller, self.memory, self.automata,
                                 self.models, mode)

    def agents(self, names) -> Explicit:
        """The loop of some agents alone, under the projection of the controller."""
        keep = [[a.name for a in self.problem.agents].index(n) for n in names]
        ctx = self.controller.ctx
        mine = {v for i in keep for v in (*self.x[i], self.automata[i][0],
                                           self.controller.inputs[i])}
        if self.memory is not None:
            mine.add(self.memory.var)
        drop = [v for v in (*self.controller.state, *self.controller.inputs) if v not in mine]
        rel = ctx.exist(self.controller.relation, drop)
        problem = dataclasses.replace(
            self.problem, agents=tuple(self.problem.agents[i] for i in keep),
            barriers=tuple(b for b in self.problem.barriers
                           if b.first in names and b.second in names))
        return Explicit(problem, Controller(ctx, tuple(v for v in self.controller.state
                                                       if v in mine),
                                            tuple(self.controller.inputs[i] for i in keep),
                                            (rel,)),
                        self.memory, [self.automata[i] for i in keep],
                        [self.models[i] for i in keep])

    def letters(self, i: int, cell, point=None) -> list[dict[str, bool]]:
        """The letters possible in a cell (at ``point``: the one read there)."""
        out = [{}]
        inside = None if point is None else self.problem.agents[i].regions_at(point)
        for ap, (must, may) in self.masks[i].items():
            if inside is not None:
                values = [bool(must[cell] or (may[cell] and inside[ap]))]
            else:
                values = [v for v in (True, False) if (may[cell] if v else not must[cell])]
            out = [{**w, ap: v} for w in out for v in values]
        return out

    def symbolic(self, s) -> dict[IntVar, int]:
        cells, qs, m = s
        values = {}
        for x, cell, (q, _), qi in zip(self.x, cells, self.automata, qs, strict=True):
            values.update(zip(x, cell, strict=True))
            values[q] = qi
        if self.memory is not None:
            values[self.memory.var] = m
        return values

    def own(self, i: int, s, ui: int):
        """The BDD of agent i's part of state ``s`` (and the memory) with input ``ui``."""
        ctx = self.controller.ctx
        values = {**dict(zip(self.x[i], s[0][i], strict=True)), self.automata[i][0]: s[1][i],
                  self.controller.inputs[i]: ui}
        if self.memory is not None:
            values[self.memory.var] = s[2]
        w = ctx.true
        for v, value in values.items():
            w &= ctx.eq(v, value)
        return w

    def point(self, s, u):
        """The BDD of one state with one joint input."""
        return functools.reduce(lambda w, i: w & self.own(i, s, u[i]), range(len(u)),
                                self.controller.ctx.true)

    def initial(self):
        cells, qs = [], []
        for i, a in enumerate(self.problem.agents):
            point = np.asarray(a.initial, dtype=float)
            cell = tuple(int(c) for c in a.grid.cell_of(point))
            aut = self.automata[i][1]
            (letter,) = self.letters(i, cell, point)
            cells.append(cell)
            qs.append(aut.step(aut.initial, letter))
        return tuple(cells), tuple(qs), None if self.memory is None else self.memory.initial

    def successors(self, i: int, cell, u: int) -> list[tuple[int, ...]] | None:
        """Agent i's successor cells under input u (None: inadmissible)."""
        t, grid = self.tables[i], self.problem.agents[i].grid
        flat = int(np.ravel_multi_index(cell, grid.shape))
        if not t.admissible[u, flat]:
            return None
        ranges = []
        for d, n in enumerate(grid.shape):
            lo, hi = int(t.lo[u, flat, d]), int(t.hi[u, flat, d])
            ranges.append(range(lo, hi + 1) if lo <= hi else [*range(lo, n), *range(hi + 1)])
        return list(itertools.product(*ranges))

    def step(self, s, u) -> list | None:
        """The successors of state s under joint input u (None: inadmissible)."""
        cells, qs, m = s
        succ = [self.successors(i, c, ui) for i, (c, ui) in enumerate(zip(cells, u, strict=True))]
        if any(x is None for x in succ):
            return None
        m_next = None if self.memory is None else self.memory.update(m, self.symbolic(s))
        out = []
        for nxt in itertools.product(*succ):
            moves = [sorted({d for w in self.letters(i, c) for d in aut.successors(q, w)})
                     for i, (c, q, (_, aut)) in enumerate(zip(nxt, qs, self.automata, strict=True))]
            out += [(tuple(nxt), q_next, m_next) for q_next in itertools.product(*moves)]
        return out

    def allowed(self, s) -> list[tuple[int, ...]]:
        return self.controller.allowed_inputs(self.symbolic(s))

    def explore(self) -> tuple[nx.DiGraph, set, set]:
        """The reachable graph, its deadlocked states, and its states with an allowed
        input inadmissible for an agent."""
        g = nx.DiGraph()
        start = self.initial()
        g.add_node(start)
        todo, stuck, off = [start], set(), set()
        while todo:
            s = todo.pop()
            moved = False
            for u in self.allowed(s):
                nxt = self.step(s, u)
                if nxt is None:
                    off.add(s)
                    continue
                moved = True
                for t in nxt:
                    if t not in g:
                        todo.append(t)
                    g.add_edge(s, t)
            if not moved:
                stuck.add(s)
        return g, stuck, off

    def safe(self, s) -> dict[str, bool]:
        """Per barrier: whether its agents' cell centres are d + L·η_max/2 apart."""
        out = {}
        index = {a.name: i for i, a in enumerate(self.problem.agents)}
        for b in self.problem.barriers:
            ai, aj = self.problem.agent(b.first), self.problem.agent(b.second)
            eta = max(max(ai.grid.eta[d] for d in ai.position_dims),
                      max(aj.grid.eta[d] for d in aj.position_dims))
            ci = ai.grid.centre(s[0][index[b.first]])
            cj = aj.grid.centre(s[0][index[b.second]])
            gap = max(abs(ci[di] - cj[dj])
                      for di, dj in zip(ai.position_dims, aj.position_dims, strict=True))
            out[f"{b.first}-{b.second}"] = gap >= b.distance + b.lipschitz * eta / 2 - 1e-9
        return out

    def obstacles(self, i: int) -> list[str]:
        return [r.name for r in self.problem.agents[i].regions if r.name.startswith("obs")]

    def hits(self, i: int, cell, name: str | None = None) -> bool:
        """Whether agent i's cell meets an obstacle (``name``, or any)."""
        a = self.problem.agents[i]
        return any(cell_mask(a.grid, r, Approximation.OUTER)[cell] for r in a.regions
                   if r.name == name or (name is None and r.name in self.obstacles(i)))

    def verdicts(self) -> dict[tuple[str, str], bool]:
        """Every verdict of the verifier on the explicit graph; the forbidden atoms are
        the obstacles (regions named obs...) of tasks ``... & G !obs...``."""
        g, stuck, off = self.explore()
        out = {("deadlock", ""): not stuck, ("admissible", ""): not off}
        for name in self.safe(self.initial()):
            out["safety", name] = all(self.safe(s)[name] for s in g)
        for i, a in enumerate(self.problem.agents):
            for r in self.obstacles(i):
                out["avoid", f"{a.name}: {r}"] = not any(self.hits(i, s[0][i], r) for s in g)
            colours = self.automata[i][1].min_even_colours()
            out["acceptance", a.name] = odd_cycle(g, {s: colours[s[1][i]] for s in g}) is None
        return out


def explicit(result: Result) -> Explicit:
    return Explicit(result.problem, result.controller, result.memory,
                    [(p.q, p.automaton) for p in result.agents], [p.model for p in result.agents])


def outcome(v: Verification) -> dict[tuple[str, str], bool]:
    return {(d.property, d.subject): d.holds for d in v.verdicts}


def check_counterexample(ex: Explicit, v: Verification, prop: str, subject: str) -> None:
    """The verdict (prop, subject) is violated, and its counterexample is a path of the
    explicit closed loop from the initial state that violates it."""
    (verdict,) = [d for d in v.verdicts if (d.property, d.subject) == (prop, subject)]
    assert not verdict.holds, verdict
    cex = verdict.counterexample
    loop = ex.agents(cex.agents)
    states = [(tuple(s.cells[n] for n in cex.agents), tuple(s.automaton[n] for n in cex.agents),
               s.memory) for s in cex.steps]
    assert states[0] == loop.initial()
    ends = [*states[1:], states[cex.loop]] if cex.loop is not None else states[1:]
    for k, (s, t) in enumerate(zip(states[:len(ends)], ends, strict=True)):
        u = tuple(cex.steps[k].inputs[n] for n in cex.agents)
        assert u in loop.allowed(s), (k, u)
        assert t in loop.step(s, u), (k, s, u, t)
    last = states[-1]
    if prop == "safety":
        assert not loop.safe(last)[subject]
    elif prop == "avoid":
        agent, atom = subject.split(": ")
        assert loop.hits(cex.agents.index(agent), last[0][cex.agents.index(agent)], atom)
    elif prop == "acceptance":
        i = cex.agents.index(subject)
        colours = loop.automata[i][1].min_even_colours()
        assert min(colours[s[1][i]] for s in states[cex.loop:]) % 2 == 1
    elif prop == "deadlock":
        assert all(loop.step(last, u) is None for u in loop.allowed(last))
    else:
        assert prop == "admissible"
        assert loop.step(last, tuple(cex.steps[-1].inputs[n] for n in cex.agents)) is None


def check_all(ex: Explicit, v: Verification) -> None:
    """Every verdict as the explicit loop has it, every counterexample a real one, and
    in joint mode as many reachable states."""
    assert outcome(v) == ex.verdicts()
    if v.mode is Mode.JOINT:
        assert v.reachable == {"joint": len(ex.explore()[0])}
    for d in v.violated():
        check_counterexample(ex, v, d.property, d.subject)


# ---------------------------------------------------------------------------- mutants
def with_moves(ex: Explicit, *extra) -> Explicit:
    """The loop with some (state, input) pairs allowed besides the controller's."""
    c = ex.controller
    return dataclasses.replace(ex, controller=Controller(
        c.ctx, c.state, c.inputs, (functools.reduce(lambda a, b: a | b, extra, c.relation),)))


def run(ex: Explicit, steps: int, close: bool = False) -> list[tuple[object, tuple[int, ...]]]:
    """A path of the loop from the initial state, as (state, input) pairs: the first
    allowed input each time (with ``close``, the one that brings agents 0 and 1 closest),
    the first successor."""
    def gap(t) -> int:
        return int(np.abs(np.subtract(t[0][0][:2], t[0][1][:2])).max())

    s, out = ex.initial(), []
    for _ in range(steps):
        allowed = ex.allowed(s)
        u = min(allowed, key=lambda u: gap(ex.step(s, u)[0])) if close else allowed[0]
        out.append((s, u))
        s = ex.step(s, u)[0]
    return out


def extra_moves(ex: Explicit, path, free: int | None):
    """(state, input, successors) for inputs the controller does not allow at the states
    of ``path``: any joint input, or only agent ``free``'s differing from the path."""
    for s, u in path:
        allowed = ex.allowed(s)
        for w in itertools.product(*(range(len(a.inputs)) for a in ex.problem.agents)):
            if free is not None and any(a != b for k, (a, b) in enumerate(zip(w, u, strict=True))
                                        if k != free):
                continue
            nxt = None if w in allowed else ex.step(s, w)
            if nxt:
                yield s, w, nxt


def into_obstacle(ex: Explicit, path, free: int | None = None):
    """A state of ``path``, an extra input that takes agent 0 onto an obstacle, and the
    verdict that must fail."""
    return next((s, w, f"{ex.problem.agents[0].name}: {name}")
                for s, w, nxt in extra_moves(ex, path, free) for name in ex.obstacles(0)
                if all(ex.hits(0, t[0][0], name) for t in nxt))


def into_collision(ex: Explicit, path, free: int | None = None):
    """A state of ``path``, an extra input after which agents 0 and 1 are too close but
    clear of the obstacles, and the verdict that must fail."""
    return next((s, w, next(iter(ex.safe(s)))) for s, w, nxt in extra_moves(ex, path, free)
                if not any(all(ex.safe(t).values()) for t in nxt)
                and not any(ex.hits(i, t[0][i]) for t in nxt for i in (0, 1)))


def back(ex: Explicit, path, free: int | None = None):
    """A state of ``path``, the input that takes the agents (or agent ``free``) back to
    their cells of the state before, where their automaton states did not change (a cycle
    that never reaches a target), and the verdict that must fail: agent 0's acceptance."""
    agents = range(len(ex.x)) if free is None else [free]
    for (s, u), (t, w) in itertools.pairwise(path):
        inverse = list(w)
        for i in agents:
            inputs = ex.problem.agents[i].inputs
            inverse[i] = next(k for k, v in enumerate(inputs) if np.array_equal(v, -inputs[u[i]]))
        inverse = tuple(inverse)
        if (all(s[1][i] == t[1][i] for i in agents) and inverse not in ex.allowed(t)
                and all(ex.successors(i, t[0][i], inverse[i]) == [s[0][i]] for i in agents)):
            return t, inverse, ex.problem.agents[0].name
    raise AssertionError("no step to take back")


MUTANTS = {"avoid": into_obstacle, "safety": into_collision, "acceptance": back}


# ---------------------------------------------------------------------------- products
def clock(ctx: Context, prefix: int, period: int) -> Memory:
    """τ = 0, 1, ..., prefix + period − 1, then round the period again (initially 0)."""
    (tau,) = ctx.declare_block([(f"clock{prefix}_{period}", prefix + period)], reuse=True)
    last = prefix + period - 1
    rel = ctx.false
    for t in range(last + 1):
        rel |= ctx.eq(tau, t) & ctx.eq(ctx.post(tau), t + 1 if t < last else prefix)
    return Memory(ctx, tau, rel, 0)


def product(ex: Explicit, parts) -> Explicit:
    """The loop under the conjunction of per-agent relations ``parts``."""
    c = ex.controller
    state = tuple(v for v in c.state if ex.memory is None or v != ex.memory.var)
    state += () if ex.memory is None else (ex.memory.var,)
    return dataclasses.replace(ex, controller=Controller(
        c.ctx, state, c.inputs, (functools.reduce(lambda a, b: a & b, parts),)))


def plan(result: Result, steps: int = 14) -> tuple[Explicit, list]:
    """A sequential-style controller and its per-agent relations over each agent's cells,
    automaton state and a clock τ: each agent replays its cells of one joint run of the
    result's controller, then goes back and forth between its last two cells for ever."""
    ex = explicit(result)
    path = run(ex, steps, close=True)
    end = ex.step(*path[-1])[0]
    assert end[1] == path[-1][0][1]  # both done: the automata stay where they are
    timed = dataclasses.replace(ex, memory=clock(result.ctx, steps - 1, 2))
    parts = []
    for i, a in enumerate(result.problem.agents):
        last = a.inputs[path[-1][1][i]]
        home = next(k for k, v in enumerate(a.inputs) if np.array_equal(v, -last))
        moves = [*path, (end, (home,) * len(path[0][1]))]
        parts.append(functools.reduce(
            lambda c, t: c | timed.own(i, (moves[t][0][0], moves[t][0][1], t), moves[t][1][i]),
            range(len(moves)), result.ctx.false))
    return product(timed, parts), parts


def independent(problem: Problem) -> tuple[Explicit, list]:
    """Each agent's own controller for its task alone (no barrier), side by side with a
    clock of period 2 that none of them reads."""
    ctx = Context()
    results = [synthesize(Problem(f"{problem.name}-{a.name}", (a,)), ctx=ctx)
               for a in problem.agents]
    parts = [r.controller.relation for r in results]
    agents = [p for r in results for p in r.agents]
    c = Controller(ctx, tuple(v for r in results for v in r.controller.state),
                   tuple(v for r in results for v in r.controller.inputs), (ctx.true,))
    ex = Explicit(problem, c, clock(ctx, 0, 2), [(p.q, p.automaton) for p in agents],
                  [p.model for p in agents])
    return product(ex, parts), parts


def both_modes(ex: Explicit) -> Verification:
    """Per-agent mode applies and gives joint mode's verdicts; the per-agent result."""
    per, joint = ex.verify(), ex.verify("joint")
    assert per.mode is Mode.PER_AGENT and joint.mode is Mode.JOINT
    assert outcome(per) == outcome(joint)
    return per


# ---------------------------------------------------------------------------- tests
@pytest.mark.parametrize("name, method, mode, start", [
    ("paper-2-agents", "proposed", Mode.JOINT, None),
    ("paper-2-agents", "monolithic", Mode.JOINT, None),
    ("stabilise-1-agent", "proposed", Mode.PER_AGENT, None),  # F G home: co-Büchi
    ("patrol-1-agent", "monolithic", Mode.PER_AGENT, None),  # G F a & G F b: Büchi
    ("patrol-1-agent", "proposed", Mode.PER_AGENT, "[9, 9]"),  # the first letter has a
    ("patrol-automaton-1-agent", "proposed", Mode.PER_AGENT, None),  # cells with both letters
])
def test_synthesised_controllers_verify(name, method, mode, start, paper, tmp_path):
    text = (SPECS / f"{name}.toml").read_text()
    if start is not None:  # start elsewhere: in region a, whose letter moves the automaton
        path = tmp_path / "spec.toml"
        path.write_text(text.replace("initial = [5, 0]", f"initial = {start}"))
        problem = load_spec(path)
        aut = synthesize(problem, method).agents[0].automaton
        assert aut.step(aut.initial, {"a": True, "b": False, "obs1": False,
                                      "obs2": False}) != aut.initial
    else:
        problem = load_spec(SPECS / f"{name}.toml")
    result = paper if (name, method) == ("paper-2-agents", "proposed") else synthesize(
        problem, method)
    v = verify(result)
    assert v.verified, v.violated()
    assert v.mode is mode
    if len(result.problem.agents) == 1:
        ex = explicit(result)
        assert outcome(v) == ex.verdicts()
        assert v.reachable == {result.problem.agents[0].name: len(ex.explore()[0])}


def test_growth_bound_abstraction_verifies(tmp_path_factory):
    result = synthesize(load_spec(spec(tmp_path_factory, GROWTH)))
    assert result.realizable
    assert max(len(explicit(result).successors(1, (3, 3, 1), u) or ()) for u in range(27)) > 1
    v = verify(result)
    assert v.verified, v.violated()
    assert outcome(v)["safety", "mecanum-omni"]


@pytest.mark.parametrize("kind", sorted(MUTANTS))
def test_joint_mutants_are_caught(paper, kind):
    ex = explicit(paper)
    s, u, subject = MUTANTS[kind](ex, run(ex, 12))
    mutant = with_moves(ex, ex.point(s, u))
    v = mutant.verify()
    assert v.mode is Mode.JOINT
    check_counterexample(mutant, v, kind, subject)
    if kind == "acceptance":  # the cycle breaks nothing else
        assert {k for k, holds in outcome(v).items() if not holds} == {("acceptance", "a1"),
                                                                       ("acceptance", "a2")}


@pytest.mark.parametrize("kind", [None, "avoid", "safety"])
def test_clocked_plans_per_agent_like_joint(paper, kind):
    ex, parts = plan(paper)
    if kind is not None:  # a1 gets one extra input at one state of its plan
        s, u, subject = MUTANTS[kind](ex, run(ex, 16), free=0)
        ex = product(ex, [parts[0] | ex.own(0, s, u[0]), parts[1]])
    v = both_modes(ex)
    check_all(ex, v)
    if kind is None:
        assert v.verified and v.reachable == {"a1": 15, "a2": 15}
    else:
        assert not outcome(v)[kind, subject]


@pytest.mark.parametrize("kind", [None, "acceptance"])
def test_independent_agents_per_agent_like_joint(tiny, kind):
    ex, parts = independent(tiny)
    if kind is not None:  # a1 may go back and forth without reaching its target
        s, u, _ = back(ex, run(ex, 6), free=0)
        ex = product(ex, [parts[0] | ex.own(0, s, u[0]), parts[1]])
    v = both_modes(ex)
    check_all(ex, v)
    assert outcome(v)["acceptance", "a1"] is (kind is None)


@pytest.mark.parametrize("name", ["stabilise-1-agent", "patrol-automaton-1-agent", "tiny"])
def test_random_mutants_against_the_explicit_loop(name, tiny):
    problem = tiny if name == "tiny" else load_spec(SPECS / f"{name}.toml")
    ex = explicit(synthesize(problem))
    g, _, _ = ex.explore()
    states = sorted(g)
    rng = random.Random(name)
    seen = set()
    for _ in range(6):
        extra = [ex.point(rng.choice(states), tuple(rng.randrange(len(a.inputs))
                                                    for a in problem.agents))
                 for _ in range(rng.randint(1, 3))]
        mutant = with_moves(ex, *extra)
        v = mutant.verify()
        check_all(mutant, v)
        seen |= {k[0] for k, holds in outcome(v).items() if not holds}
    assert seen  # some mutant broke something


def test_bad_controllers_are_refused(paper):
    ex = explicit(paper)
    with pytest.raises(VerificationError, match="per-agent mode does not apply"):
        ex.verify("per-agent")
    other = clock(paper.ctx, 1, 1)
    stray = dataclasses.replace(ex, controller=Controller(
        paper.ctx, ex.controller.state, ex.controller.inputs,
        (ex.controller.relation & paper.ctx.eq(other.var, 0),)))
    with pytest.raises(VerificationError, match="outside its variables"):
        stray.verify()


def test_controller_files_verify_on_the_command_line(paper, tmp_path, capsys):
    good, bad = tmp_path / "good.mbc", tmp_path / "bad.mbc"
    save_controller(paper, good, PAPER)
    ex = explicit(paper)
    s, u, _ = into_obstacle(ex, run(ex, 12))
    mutant = with_moves(ex, ex.point(s, u)).controller
    save_controller(dataclasses.replace(paper, controller=mutant), bad, PAPER)
    assert main(["verify", str(PAPER), "--controller", str(good)]) == 0
    out = capsys.readouterr().out
    assert "mode: joint" in out and "acceptance a2" in out and "verified in" in out
    assert main(["verify", str(PAPER), "--controller", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "avoid a1: obs1  VIOLATED" in out and "counterexample to avoid a1: obs1:" in out
    assert main(["verify", str(SPECS / "paper-3-agents.toml"), "--controller", str(good)]) == 2
    assert "different spec" in capsys.readouterr().err
    assert main(["verify", str(PAPER), "--controller", str(good), "--method",
                 "monolithic"]) == 2
    assert "made by the proposed method" in capsys.readouterr().err
    damaged = tmp_path / "damaged.mbc"
    damaged.write_bytes(good.read_bytes()[:1000])
    assert main(["verify", str(PAPER), "--controller", str(damaged)]) == 2
    assert "damaged" in capsys.readouterr().err


# ---------------------------------------------------------------------------- sequential
@pytest.mark.parametrize("name", ["paper-3-agents", "patrol-reach-2-agents",
                                  "heterogeneous-2-agents"])
def test_sequential_controllers_verify_per_agent(name):
    result = synthesize(load_spec(SPECS / f"{name}.toml"), "sequential")
    assert result.realizable, result.message
    v = verify(result)
    assert v.verified, v.violated()
    assert v.mode is Mode.PER_AGENT
    joint = verify(result, "joint")
    assert joint.verified and outcome(joint) == outcome(v)


@pytest.fixture(scope="module")
def sequential() -> Result:
    return synthesize(load_spec(SPECS / "paper-2-agents.toml"), "sequential")


@pytest.mark.parametrize("kind", ["avoid", "safety"])
def test_sequential_mutants_are_caught(sequential, kind):
    # one extra input for a1 at one state of the plan, in a1's own clock-indexed part (a
    # step back is no cycle here: the clock has moved on)
    ex = explicit(sequential)
    ctx, c = sequential.ctx, sequential.controller
    groups = [[*p.state, p.model.u] for p in sequential.agents]
    parts = [ctx.exist(c.relation, [v for g in groups for v in g if v not in mine])
             for mine in groups]
    s, u, subject = MUTANTS[kind](ex, run(ex, 16), free=0)
    mutant = product(ex, [parts[0] | ex.own(0, s, u[0]), parts[1]])
    v = both_modes(mutant)
    check_all(mutant, v)
    assert not outcome(v)[kind, subject]
