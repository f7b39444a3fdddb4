"""Both methods of :func:`mas_bdd.mas.synthesize` end to end against an explicit solver.

Tiny 2-agent problems (a few cells per agent, η = 1 or, in two variants, each agent its
own widths such as (1, 0.5) against (0.5, 0.5); the paper's single integrator
``x+ = x + u`` with whole-cell inputs, so the abstraction is deterministic: the
successor of a cell under ``u`` is the cell of its centre + u, and ``u`` is admissible
iff that centre is on the grid), tasks ``F t_i & G !obs``, one pairwise barrier whose
margin takes η_max from both agents' grids.

The oracle below rebuilds everything from the variant's own numbers, with numpy arrays
over the *joint* state space (fine at this size, the whole point of the library is not to
do this): cell labels (targets inner, obstacles outer approximations, as the task's
polarities ask), a hand-written monitor of ``F t & G !obs`` (q after reading the label of
the current cell, initially δ(q_init, L(x0))), the product, the local games and their
permissive controllers (step 1), the safe set Ŝ and the CBF keep condition from cell
centres (step 2), and the global game ``◇□(done_1 ∧ done_2) ∧ □Ŝ`` solved by the textbook
nested fixpoint ``μY.νZ. Ŝ ∧ ((good ∧ CPre Z) ∨ CPre Y)`` (step 3; the monolithic
baseline: the same game on the raw abstractions).  Only to name automaton states is the
translated automaton looked at: its states are matched to the monitor's by running both
on every letter (a state reached as two different monitor states fails the test).

Nothing of mas_bdd's BDD code is called by the oracle; the symbolic results are read out
with the Context (``values``, ``restrict``, ``count``) and compared state by state: the
per-agent relations F̂, realisability and the failed step, the winning region over all
joint states (for an unrealisable run, that of its composed game, solved again by mas_bdd
only to read it out), the composed (pruned) system's allowed inputs, and every move of
the final controller (allowed, into the winning region, attractor rank decreasing).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pytest

from mas_bdd.io.spec import load_spec
from mas_bdd.mas import Result, pair_terms, synthesize
from mas_bdd.mas.barrier import BarrierError
from mas_bdd.mas.setup import ProblemError, solve_tasks
from mas_bdd.sim import simulate
from mas_bdd.sim.plots import _copies, _unwound

TOL = 1e-9
WAIT, DONE, DEAD = 0, 1, 2  # monitor of "F t & G !obs": target pending, reached, failed
MONITOR = 3

Box = tuple[tuple[float, float], tuple[float, float]]


# ---------------------------------------------------------------------------- variants


@dataclass(frozen=True)
class Variant:
    name: str
    size: int  # cells per axis (centres 0 .. size-1)
    inputs: tuple[tuple[int, int], ...]
    obstacles: dict[str, Box]
    targets: tuple[Box, Box]
    starts: tuple[tuple[int, int], tuple[int, int]]
    distance: float
    lipschitz: float
    gamma: float
    wrap: bool = False  # x0 periodic, of period ``size``: the arena is a ring
    # each agent's cell widths (starts and boxes stay in the arena's units)
    etas: tuple[tuple[float, float], tuple[float, float]] = ((1.0, 1.0), (1.0, 1.0))
    # what each method must find (realisable, failed step): pins the variants' purpose
    expect: dict[str, tuple[bool, str | None]] = field(default_factory=dict)

    def toml(self) -> str:
        def vec(v) -> str:
            return "[" + ", ".join(repr(float(a)) for a in v) + "]"

        def box(b: Box) -> str:
            return "[" + ", ".join(vec(p) for p in b) + "]"

        avoid = " | ".join(self.obstacles)
        lines = [
            f'name = "{self.name}"',
            "[arena]",
            "lower = [0, 0]",
            f"upper = [{self.size - 1}, {self.size - 1}]",
            "eta = [1, 1]",
            "inputs = [" + ", ".join(f"[{a}, {b}]" for a, b in self.inputs) + "]",
            'dynamics = "single_integrator"',
            *(["periodic = [true, false]"] if self.wrap else []),
            "[regions]",
            *(f"{k} = {box(b)}" for k, b in self.obstacles.items()),
            *(f"t{i + 1} = {box(b)}" for i, b in enumerate(self.targets)),
        ]
        for i, s in enumerate(self.starts):
            lines += ["[[agents]]", f'name = "a{i + 1}"', f"initial = {vec(s)}",
                      f"eta = {vec(self.etas[i])}",
                      f'task = "F t{i + 1} & G !({avoid})"']
        lines += ["[barrier]", f"distance = {self.distance!r}",
                  f"lipschitz = {self.lipschitz!r}", f"gamma = {self.gamma!r}",
                  'pairs = "all"']
        return "\n".join(lines) + "\n"


AXIS4 = ((1, 0), (-1, 0), (0, 1), (0, -1))
PAPERISH = ((2, 0), (1, 0), (-1, 0), (-2, 0), (0, 2), (0, 1), (0, -1), (0, -2))


def cell_box(i: int, j: int, w: int = 1, h: int = 1) -> Box:
    """The closed box exactly covering cells i..i+w-1 × j..j+h-1 (η = 1, centres at
    integers): inside it for an inner approximation, and met by the cells around it
    only along its upper edges (cells are half-open)."""
    return ((i - 0.5, i + w - 0.5), (j - 0.5, j + h - 0.5))


def small_box(i: int, j: int) -> Box:
    """A box strictly inside cell (i, j): met by that cell only."""
    return ((i - 0.4, i + 0.4), (j - 0.4, j + 0.4))


BASE = Variant(
    name="corridor",
    size=5,
    inputs=AXIS4 + ((0, 0),),
    # a wall across the middle row with a one-cell gap at (2, 2)
    obstacles={"o1": ((-0.4, 1.4), (1.6, 2.4)), "o2": ((2.6, 4.4), (1.6, 2.4))},
    targets=(cell_box(2, 4), cell_box(2, 0)),
    starts=((2, 0), (2, 4)),  # each starts on the other's target
    distance=0.5,
    lipschitz=1.0,
    gamma=0.5,
)
BOTH = {"proposed": (True, None), "monolithic": (True, None)}

VARIANTS = [
    replace(BASE, name="corridor-g0.5", expect=BOTH),
    # at γ = 0.1 the agents may not close in fast enough to pass each other in the gap
    replace(BASE, name="corridor-g0.1", gamma=0.1,
            expect={"proposed": (False, "global"), "monolithic": (True, None)}),
    # agent 1 must visit the centre cell, so the agents must come within ∞-distance 2,
    # from 4 at the start: each step may shrink B by γ·(B − L·η/2) at most; agent 2
    # starts on its target (its first automaton state has read it already)
    replace(BASE, name="centre-g0.9", gamma=0.9, distance=1.0,
            obstacles={"obs": small_box(1, 3)},
            targets=(cell_box(2, 2), cell_box(4, 0)), starts=((0, 0), (4, 0)), expect=BOTH),
    replace(BASE, name="centre-g0.5", gamma=0.5, distance=1.0,
            obstacles={"obs": small_box(1, 3)},
            targets=(cell_box(2, 2), cell_box(4, 0)), starts=((0, 0), (4, 0)),
            expect={"proposed": (False, "global"), "monolithic": (True, None)}),
    # 6 x 6, the paper's eight inputs (no standing still), an aligned 2-cell obstacle
    # whose outer approximation also takes the cells above and right of it
    replace(BASE, name="cross-paper-inputs", size=6, inputs=PAPERISH,
            obstacles={"obs": cell_box(2, 2, 2, 1)},
            targets=(cell_box(5, 5), cell_box(0, 5)), starts=((0, 0), (5, 0)),
            distance=1.0, lipschitz=2.0, gamma=0.3, expect=BOTH),
    # the same wall from aligned boxes: their outer approximations close the gap
    replace(BASE, name="walled", obstacles={"o1": cell_box(0, 2, 2, 1),
                                            "o2": cell_box(3, 2, 2, 1)},
            expect={"proposed": (False, "local"), "monolithic": (False, "global")}),
    # a ring (x0 periodic): the wall's box crosses the seam, so it closes cells 4 and 0
    # of the middle row; agents on either side of the seam are close
    replace(BASE, name="ring-seam", wrap=True, distance=1.0, gamma=0.9,
            obstacles={"o": ((3.6, 5.4), (1.6, 2.4))},
            targets=(cell_box(0, 4), cell_box(4, 0)), starts=((1, 0), (3, 4)),
            expect=BOTH),
    # agents of different cell widths, one with anisotropic cells: the margin L·η_max/2
    # takes the widest cell of the pair (1), so the distance 1.0 of centres is unsafe
    replace(BASE, name="aniso-vs-fine", size=4, etas=((1.0, 0.5), (0.5, 0.5)),
            obstacles={"obs": small_box(1, 2)}, targets=(cell_box(3, 3), cell_box(0, 3)),
            starts=((0, 0), (3, 0)), distance=0.6, gamma=0.5, expect=BOTH),
    replace(BASE, name="coarse-vs-fine", size=4, etas=((1.0, 1.0), (0.5, 0.5)),
            obstacles={"obs": small_box(1, 2)}, targets=(cell_box(3, 3), cell_box(0, 3)),
            starts=((0, 0), (3, 0)), distance=0.6, gamma=0.5, expect=BOTH),
    # the agents start in neighbouring cells, outside Ŝ
    replace(BASE, name="too-close", distance=1.0, starts=((1, 0), (2, 1)),
            expect={"proposed": (False, "compose"), "monolithic": (False, "compose")}),
]


# ---------------------------------------------------------------------------- oracle


def copies(box: Box, v: Variant) -> list[Box]:
    """The box and, on a ring, its copies whole turns away along x0."""
    shifts = range(-2, 3) if v.wrap else [0]
    (a, b), y = box
    return [((a + k * v.size, b + k * v.size), y) for k in shifts]


def box_inside(lo_c: np.ndarray, hi_c: np.ndarray, box: Box, v: Variant) -> np.ndarray:
    """Half-open cells [lo_c, hi_c) lying inside the closed box (or one of its copies)."""
    out = np.zeros(len(lo_c), dtype=bool)
    for c in copies(box, v):
        ok = np.ones(len(lo_c), dtype=bool)
        for d, (a, b) in enumerate(c):
            ok &= (lo_c[:, d] >= a - TOL) & (hi_c[:, d] <= b + TOL)
        out |= ok
    return out


def box_meets(lo_c: np.ndarray, hi_c: np.ndarray, box: Box, v: Variant) -> np.ndarray:
    """Half-open cells [lo_c, hi_c) meeting the closed box (or one of its copies)."""
    out = np.zeros(len(lo_c), dtype=bool)
    for c in copies(box, v):
        ok = np.ones(len(lo_c), dtype=bool)
        for d, (a, b) in enumerate(c):
            ok &= (lo_c[:, d] <= b + TOL) & (hi_c[:, d] > a + TOL)
        out |= ok
    return out


@dataclass
class ExplicitAgent:
    """One agent: cells ``k = i * shape[1] + j`` (i along x0), successors, labels,
    product."""

    shape: tuple[int, int]  # cells per axis
    eta: tuple[float, float]
    centres: np.ndarray  # (n, 2)
    succ: np.ndarray  # (n, m) successor cell, -1 where the input is inadmissible
    target: np.ndarray  # (n,) bool
    obstacle: np.ndarray  # (n,) bool
    start: int  # initial cell
    psucc: np.ndarray = field(init=False)  # (3n, m): product successor, -1 inadmissible

    def __post_init__(self) -> None:
        n, m = self.succ.shape
        self.psucc = np.full((n * MONITOR, m), -1, dtype=np.int64)
        for k in range(n):
            for q in range(MONITOR):
                for u in range(m):
                    c = self.succ[k, u]
                    if c >= 0:
                        self.psucc[k * MONITOR + q, u] = c * MONITOR + self.step(q, c)

    @property
    def cells(self) -> int:
        return len(self.centres)

    def step(self, q: int, cell: int) -> int:
        """The monitor after reading the label of ``cell``."""
        return monitor(q, bool(self.target[cell]), bool(self.obstacle[cell]))

    @property
    def initial(self) -> int:
        return self.start * MONITOR + self.step(WAIT, self.start)

    def cell_index(self, i: int, j: int) -> int:
        return i * self.shape[1] + j


def monitor(q: int, target: bool, obstacle: bool) -> int:
    if q == DEAD or obstacle:
        return DEAD
    if q == DONE or target:
        return DONE
    return WAIT


def explicit_agent(v: Variant, k: int) -> ExplicitAgent:
    """Agent ``k`` of ``v`` on its own grid: centres ``0, η, …, size − 1`` per axis."""
    eta = np.array(v.etas[k])
    assert not v.wrap or eta[0] == 1, "the ring's period is size: unit cells along x0"
    shape = (round((v.size - 1) / eta[0]) + 1, round((v.size - 1) / eta[1]) + 1)
    idx = np.array(list(itertools.product(range(shape[0]), range(shape[1]))), dtype=float)
    centres = idx * eta  # lower = 0
    lo_c, hi_c = centres - eta / 2, centres + eta / 2
    inputs = np.array(v.inputs, dtype=float)
    nxt = centres[:, None, :] + inputs[None, :, :]
    if v.wrap:
        nxt[..., 0] = np.mod(nxt[..., 0], v.size)
    on = np.all((nxt >= -TOL) & (nxt <= v.size - 1 + TOL), axis=-1)
    cell = np.rint(nxt / eta).astype(np.int64)
    assert np.allclose(cell * eta, nxt), "inputs must move by whole cells"
    succ = np.where(on, cell[..., 0] * shape[1] + cell[..., 1], -1)
    target = box_inside(lo_c, hi_c, v.targets[k], v)
    obstacle = np.zeros(len(centres), dtype=bool)
    for b in v.obstacles.values():
        obstacle |= box_meets(lo_c, hi_c, b, v)
    si, sj = np.rint(np.array(v.starts[k]) / eta).astype(int)
    return ExplicitAgent(shape, tuple(v.etas[k]), centres, succ, target, obstacle,
                         int(si) * shape[1] + int(sj))


class ExplicitGame:
    """Joint states ``s = s1 * N2 + s2`` (product states of the agents), inputs
    ``(u1, u2)``; ``allowed[s1, s2, u1, u2]``, deterministic successors ``nxt``."""

    def __init__(self, a1: ExplicitAgent, a2: ExplicitAgent, allowed: np.ndarray,
                 safe: np.ndarray, good: np.ndarray) -> None:
        n1, n2 = len(a1.psucc), len(a2.psucc)
        p1, p2 = a1.psucc[:, None, :, None], a2.psucc[None, :, None, :]
        admissible = (p1 >= 0) & (p2 >= 0)
        self.allowed = allowed & admissible
        self.nxt = np.where(admissible, p1 * n2 + p2, 0)
        self.safe = safe.reshape(n1 * n2)
        self.good = good.reshape(n1 * n2)
        self.shape = (n1, n2)

    def cpre(self, z: np.ndarray) -> np.ndarray:
        """States with an allowed input whose (only) successor lies in ``z``."""
        return (self.allowed & z[self.nxt]).any(axis=(2, 3)).reshape(-1)

    def winning(self) -> np.ndarray:
        """``◇□ good ∧ □ safe``."""
        return persistence_winning(self.cpre, self.safe, self.good)

    def ranks(self) -> tuple[np.ndarray, np.ndarray]:
        """The trap (largest set in safe ∧ good that can be kept) and the attractor rank
        to it through safe states (-1: not attracted)."""
        trap = self.safe & self.good
        while True:
            t2 = trap & self.cpre(trap)
            if (t2 == trap).all():
                break
            trap = t2
        rank = np.where(trap, 0, -1)
        k = 0
        while True:
            k += 1
            new = self.safe & (rank < 0) & self.cpre(rank >= 0)
            if not new.any():
                return trap, rank
            rank[new] = k


def single_winning(a: ExplicitAgent) -> np.ndarray:
    """Local game of one agent: ◇□ done, by the same nested fixpoint, on (x, q)."""
    n = len(a.psucc)
    adm = a.psucc >= 0
    nxt = np.where(adm, a.psucc, 0)
    good = np.tile(np.arange(MONITOR) == DONE, a.cells)

    def cpre(z):
        return (adm & z[nxt]).any(axis=1)

    return persistence_winning(cpre, np.ones(n, dtype=bool), good)


def persistence_winning(cpre, safe: np.ndarray, good: np.ndarray) -> np.ndarray:
    """``◇□ good ∧ □ safe`` by the textbook μY. νZ. safe ∧ ((good ∧ CPre Z) ∨ CPre Y)."""
    y = np.zeros_like(safe)
    while True:
        cy = cpre(y)
        z = safe.copy()
        while True:
            z2 = safe & ((good & cpre(z)) | cy)
            if (z2 == z).all():
                break
            z = z2
        if (z == y).all():
            return y
        y = z


@dataclass
class Oracle:
    realizable: bool
    failed: str | None
    game: ExplicitGame | None = None
    winning: np.ndarray | None = None


def barrier_terms(v: Variant, a1: ExplicitAgent, a2: ExplicitAgent,
                  gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Ŝ over (cell1, cell2) and keep over (cell1, cell2, u1, u2), from cell centres;
    η_max is the widest cell of either agent (both axes are positions)."""
    eta_max = max(*a1.eta, *a2.eta)
    margin = v.lipschitz * eta_max / 2

    def B(p, q):
        gap = np.abs(p - q)
        if v.wrap:  # the shorter way round the ring
            gap[..., 0] = np.minimum(gap[..., 0], v.size - gap[..., 0])
        return np.max(gap, axis=-1) - v.distance

    b = B(a1.centres[:, None, :], a2.centres[None, :, :])  # (n1, n2)
    safe = b - margin >= -TOL
    c1 = a1.centres[np.maximum(a1.succ, 0)]  # (n1, m1, 2)
    c2 = a2.centres[np.maximum(a2.succ, 0)]
    b2 = B(c1[:, None, :, None, :], c2[None, :, None, :, :])  # (n1, n2, m1, m2)
    rhs = -gamma * np.maximum(b - margin, 0.0)
    cond = b2 - b[:, :, None, None] >= rhs[:, :, None, None] - TOL
    adm = (a1.succ >= 0)[:, None, :, None] & (a2.succ >= 0)[None, :, None, :]
    keep = safe[:, :, None, None] & (cond | ~adm)  # no successor: vacuously kept
    return safe, keep


def lift(cells: np.ndarray) -> np.ndarray:
    """An array over (cell1, cell2, ...) onto (product state1, product state2, ...)."""
    return np.repeat(np.repeat(cells, MONITOR, axis=0), MONITOR, axis=1)


def solve(v: Variant, method: str, gamma: float | None = None) -> Oracle:
    gamma = v.gamma if gamma is None else gamma
    a1, a2 = explicit_agent(v, 0), explicit_agent(v, 1)
    n1, n2 = len(a1.psucc), len(a2.psucc)
    m1, m2 = a1.succ.shape[1], a2.succ.shape[1]
    allowed = np.ones((n1, n2, m1, m2), dtype=bool)
    safe_cells, keep_cells = barrier_terms(v, a1, a2, gamma)
    safe = lift(safe_cells)
    if method == "proposed":
        for a in (a1, a2):  # step 1: local games, permissive local controllers
            if not single_winning(a)[a.initial]:
                return Oracle(False, "local")
        w1, w2 = single_winning(a1), single_winning(a2)
        c1 = w1[:, None] & (a1.psucc >= 0) & w1[np.maximum(a1.psucc, 0)]
        c2 = w2[:, None] & (a2.psucc >= 0) & w2[np.maximum(a2.psucc, 0)]
        allowed &= c1[:, None, :, None] & c2[None, :, None, :]
        allowed &= lift(keep_cells)  # step 2: the CBF pruning
    if not safe[a1.initial, a2.initial]:
        return Oracle(False, "compose")
    q1, q2 = np.arange(n1) % MONITOR, np.arange(n2) % MONITOR
    good = (q1 == DONE)[:, None] & (q2 == DONE)[None, :]
    game = ExplicitGame(a1, a2, allowed, safe, good)
    win = game.winning()
    init = a1.initial * n2 + a2.initial
    if not win[init]:
        return Oracle(False, "global", game, win)
    return Oracle(True, None, game, win)


# ---------------------------------------------------------------------------- symbolic side


def monitor_map(aut, target: str) -> dict[int, int]:
    """Automaton state -> monitor state, by running both on every letter from the start
    (the automaton's initial state is the monitor's WAIT: nothing read yet)."""
    aps = list(aut.aps)
    phi = {aut.initial: WAIT}
    todo = [aut.initial]
    while todo:
        q = todo.pop()
        for bits in itertools.product((False, True), repeat=len(aps)):
            letter = dict(zip(aps, bits, strict=True))
            hit_obs = any(val for ap, val in letter.items() if ap != target)
            d = aut.step(q, letter)
            m = monitor(phi[q], letter.get(target, False), hit_obs)
            if d in phi:
                assert phi[d] == m, (q, letter, d, phi[d], m)
            else:
                phi[d] = m
                todo.append(d)
    assert set(phi) == set(range(aut.num_states)), "unreachable automaton states"
    return phi


class Symbolic:
    """A Result's BDDs read out over explicit joint-state indices."""

    def __init__(self, r: Result, oracle_agents: list[ExplicitAgent]) -> None:
        self.r = r
        self.ctx = r.ctx
        self.agents = oracle_agents
        self.phi = [monitor_map(p.automaton, f"t{i + 1}") for i, p in enumerate(r.agents)]
        self.n2 = len(oracle_agents[1].psucc)

    def state_vars(self):
        return [v for p in self.r.agents for v in (*p.model.x, p.q)]

    def input_vars(self):
        return [p.model.u for p in self.r.agents]

    def index(self, code: tuple[int, ...]) -> int:
        """Joint explicit index of a symbolic state (x0, x1, q of agent 1, then 2)."""
        out = []
        for k, (i, j, q) in enumerate((code[:3], code[3:6])):
            out.append(self.agents[k].cell_index(i, j) * MONITOR + self.phi[k][q])
        return out[0] * self.n2 + out[1]

    def set_of(self, u) -> np.ndarray:
        """A BDD over the joint state as a boolean array over explicit indices; every
        symbolic code of one explicit state must agree."""
        n = len(self.agents[0].psucc) * self.n2
        hits = np.zeros(n, dtype=int)
        codes = np.zeros(n, dtype=int)
        for code in itertools.product(*(range(v.card) for v in self.state_vars())):
            s = self.index(code)
            codes[s] += 1
        for code in self.ctx.values(u, self.state_vars()):
            hits[self.index(code)] += 1
        assert ((hits == 0) | (hits == codes)).all(), "codes of one state disagree"
        return hits > 0

    def relation(self, u) -> set[tuple[int, int, int]]:
        """A BDD over (state, inputs) as (joint index, u1, u2) triples."""
        sv, iv = self.state_vars(), self.input_vars()
        return {(self.index(c[:6]), c[6], c[7]) for c in self.ctx.values(u, [*sv, *iv])}

    def code(self, s: int) -> dict:
        """The symbolic state of explicit index ``s`` (its first code)."""
        out = {}
        for k, (a, p, part) in enumerate(zip(self.agents, self.r.agents, divmod(s, self.n2),
                                              strict=True)):
            cell, m = divmod(part, MONITOR)
            x0, x1 = divmod(cell, a.shape[1])
            q = min(q for q, mm in self.phi[k].items() if mm == m)
            out.update({p.model.x[0]: x0, p.model.x[1]: x1, p.q: q})
        return out

    def inputs_at(self, u, s: int) -> set[tuple[int, int]]:
        """The input pairs of a relation at explicit state ``s``."""
        return set(self.ctx.values(self.ctx.restrict(u, self.code(s)), self.input_vars()))


# ---------------------------------------------------------------------------- fixtures

METHODS = ("proposed", "monolithic")
BY_NAME = {v.name: v for v in VARIANTS}
CASES = [(v.name, m) for v in VARIANTS for m in METHODS]
SAMPLE = 400  # joint states whose inputs are compared one by one in large relations


@dataclass
class Run:
    variant: Variant
    result: Result
    oracle: Oracle
    sym: Symbolic

    def symbolic_winning(self) -> np.ndarray:
        """The winning region of the run's composed game (□Ŝ ∧ both tasks), solved again
        by mas_bdd where the run reports no controller (only to read it out)."""
        r = self.result
        if r.controller is not None:
            return self.sym.set_of(r.controller.domain())
        (b,) = r.problem.barriers
        m1, m2 = (p.model for p in r.agents)
        pos = r.problem.agents[0].position_dims
        safe = pair_terms(b, m1, pos, m2, pos, r.problem.alpha_fn()).safe
        sol = solve_tasks(r.game, r.agents, [a.name for a in r.problem.agents], safe)
        return self.sym.set_of(sol.winning)


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[tuple[str, str], Run]:
    out = {}
    tmp = tmp_path_factory.mktemp("oracle")
    for v in VARIANTS:
        path = Path(tmp) / f"{v.name}.toml"
        path.write_text(v.toml())
        problem = load_spec(path)
        agents = [explicit_agent(v, 0), explicit_agent(v, 1)]
        for method in METHODS:
            r = synthesize(problem, method)
            out[(v.name, method)] = Run(v, r, solve(v, method), Symbolic(r, agents))
    return out


# ---------------------------------------------------------------------------- tests


@pytest.mark.parametrize("name", [v.name for v in VARIANTS])
def test_abstraction_matches_explicit_successors(runs, name):
    """The per-agent relations F̂ and the initial states are those of the oracle."""
    run = runs[(name, "proposed")]
    r, v, sym = run.result, run.variant, run.sym
    for a, p in zip(sym.agents, r.agents, strict=True):
        m = p.model
        got = set(r.ctx.values(m.transitions, [*m.x, m.u, *m.x_post]))
        w = a.shape[1]
        want = {(*divmod(k, w), u, *divmod(int(a.succ[k, u]), w))
                for k in range(a.cells) for u in range(len(v.inputs)) if a.succ[k, u] >= 0}
        assert got == want, (p.model.x, sorted(got ^ want)[:5])
    code = tuple(r.initial[var] for var in sym.state_vars())
    a1, a2 = sym.agents
    assert sym.index(code) == a1.initial * sym.n2 + a2.initial


@pytest.mark.parametrize(("name", "method"), CASES)
def test_realizability_matches(runs, name, method):
    run = runs[(name, method)]
    r, o = run.result, run.oracle
    assert (r.realizable, r.failed_step) == (o.realizable, o.failed), r.message
    assert (r.controller is not None) == r.realizable
    want = run.variant.expect.get(method)
    if want is not None:  # the variant still does what it is there for
        assert (o.realizable, o.failed) == want


@pytest.mark.parametrize(("name", "method"), CASES)
def test_winning_region_matches(runs, name, method):
    """dom Ĉ (or, unrealisable, the composed game's winning region) is the explicit
    winning region, state by state over all joint states."""
    run = runs[(name, method)]
    o = run.oracle
    if o.winning is None:
        assert run.result.failed_step in ("local", "compose")
        pytest.skip("stopped before the global game")
    got = run.symbolic_winning()
    diff = np.nonzero(got != o.winning)[0]
    assert diff.size == 0, (diff.size, int(got.sum()), int(o.winning.sum()), diff[:5].tolist())


@pytest.mark.parametrize(("name", "method"), CASES)
def test_composed_system_matches(runs, name, method):
    """The allowed inputs of the composed system: local controllers ∧ keep ∧ admissible
    (proposed), or the admissible inputs (monolithic): the same count, and the same
    inputs at every state (at sampled states where the relation is large)."""
    run = runs[(name, method)]
    r, o, sym = run.result, run.oracle, run.sym
    if o.game is None:
        pytest.skip("stopped before composing")
    g = o.game
    relation = r.safety_controller().relation
    assert r.ctx.count(relation, [*sym.state_vars(), *sym.input_vars()]) == g.allowed.sum()
    n1, n2 = g.shape
    if g.allowed.sum() < 50_000:
        got = sym.relation(relation)
        want = {(s1 * n2 + s2, u1, u2)
                for s1, s2, u1, u2 in zip(*np.nonzero(g.allowed), strict=True)}
        assert got == want, (len(got), len(want), sorted(got ^ want)[:5])
        return
    rng = np.random.default_rng(len(name))
    for s in rng.choice(n1 * n2, SAMPLE, replace=False):
        s1, s2 = divmod(int(s), n2)
        got = sym.inputs_at(relation, int(s))
        want = set(zip(*(a.tolist() for a in np.nonzero(g.allowed[s1, s2])), strict=True))
        assert got == want, (int(s), sorted(got ^ want)[:5])


@pytest.mark.parametrize(("name", "method"), CASES)
def test_controller_moves_are_winning(runs, name, method):
    """Every (state, input) of Ĉ is allowed in the explicit composed system and leads
    into the explicit winning region: one attractor rank closer to the trap, or from the
    trap back into it; every winning state has an input; and these are all such inputs
    (Ĉ is the progress controller of the attractor)."""
    run = runs[(name, method)]
    r, o, sym = run.result, run.oracle, run.sym
    if r.controller is None:
        pytest.skip("unrealisable")
    g = o.game
    trap, rank = g.ranks()
    assert ((rank >= 0) == o.winning).all()  # one attractor is the nested fixpoint here
    moves = sym.relation(r.controller.relation)
    n1, n2 = g.shape
    for s, u1, u2 in moves:
        s1, s2 = divmod(s, n2)
        assert g.allowed[s1, s2, u1, u2], (s, u1, u2)
        t = g.nxt[s1, s2, u1, u2]
        assert o.winning[t], (s, u1, u2, t)
        if trap[s]:
            assert trap[t], (s, u1, u2)
        else:
            assert 0 <= rank[t] < rank[s], (s, u1, u2, rank[s], rank[t])
    assert {s for s, _, _ in moves} == set(np.nonzero(o.winning)[0].tolist())
    want = set()
    for s in np.nonzero(o.winning)[0].tolist():
        s1, s2 = divmod(s, n2)
        for u1, u2 in zip(*(a.tolist() for a in np.nonzero(g.allowed[s1, s2])), strict=True):
            t = g.nxt[s1, s2, u1, u2]
            if trap[t] if trap[s] else 0 <= rank[t] < rank[s]:
                want.add((s, u1, u2))
    assert moves == want, (len(moves), len(want), sorted(moves ^ want)[:5])


def test_variants_are_not_vacuous(runs):
    """The variants tell the methods and the γs apart, and the keep condition prunes."""
    def win(name, method):
        w = runs[(name, method)].oracle.winning
        return -1 if w is None else int(w.sum())

    differ = [v.name for v in VARIANTS if win(v.name, "proposed") != win(v.name, "monolithic")]
    assert {"corridor-g0.1", "centre-g0.5"} <= set(differ)
    assert win("corridor-g0.1", "proposed") < win("corridor-g0.5", "proposed")
    assert win("centre-g0.5", "proposed") < win("centre-g0.9", "proposed")
    for v in VARIANTS:  # the pruned system has fewer inputs than the raw one
        prop, mono = runs[(v.name, "proposed")].oracle, runs[(v.name, "monolithic")].oracle
        if prop.game is not None:
            assert prop.game.allowed.sum() < mono.game.allowed.sum()


@pytest.mark.parametrize("method", METHODS)
def test_ring_closed_loop_measures_round_the_seam(runs, method):
    """On the ring the closed loop's distance and obstacle hits wrap too: states pass the
    seam unwrapped (x0 beyond the grid), and the measured minimum is the oracle's."""
    run = runs[("ring-seam", method)]
    v = run.variant
    (s1, s2) = (np.array(s, dtype=float) for s in v.starts)
    behind = [s1 - (2 * v.size, 0), s2]  # agent 1 two turns back: the same cell
    for seed in range(5):
        sim = simulate(run.result, seed=seed, initial=behind if seed % 2 else None)
        assert all(sim.reached.values()) and sim.obstacle_hits == 0
        assert sim.visits["a1"]["t1"] > 0 and sim.visits["a2"]["t2"] > 0
        gap = np.abs(sim.states[:, 0, :] - sim.states[:, 1, :])
        gap[:, 0] = np.mod(gap[:, 0], v.size)
        gap[:, 0] = np.minimum(gap[:, 0], v.size - gap[:, 0])
        assert sim.min_distance == pytest.approx(gap.max(axis=1).min())
        assert sim.min_distance >= v.distance
    # the plots draw the ring wrapped into its period, broken where a path crosses the seam
    grid = run.result.problem.agents[0].grid
    for i in range(2):
        drawn = _unwound(grid, (0, 1), sim.states[:, i, :2])
        kept = drawn[~np.isnan(drawn[:, 0])]
        assert len(kept) == len(sim.states)
        assert ((kept[:, 0] >= -0.5) & (kept[:, 0] < v.size - 0.5)).all()
        assert np.nanmax(np.abs(np.diff(drawn[:, 0]))) <= 1 + TOL  # one cell per step
    assert _copies(grid, 0, 3.6 + 10) == pytest.approx([3.6, 3.6 - v.size])
    # from the target's copy one turn on, agent 1 has reached: the regions wrap as well
    a1 = run.result.problem.agents[0]
    t1 = next(r for r in a1.regions if r.name == "t1")
    assert a1.regions_at(np.array([0.2 + v.size, 4.0]))["t1"]
    assert not t1.contains(np.array([0.2 + v.size, 4.0]))  # a plain box does not


RING_OF_TWO_GRIDS = """
name = "ring-two-grids"
[arena]
lower = [0.0, 0.0]
upper = [0.9, 0.4]
eta = [0.1, 0.1]
inputs = [[0.1, 0], [-0.1, 0], [0, 0]]
dynamics = "single_integrator"
periodic = [true, false]
[regions]
t1 = [[0.45, 0.55], [-0.05, 0.45]]
t2 = [[0.0, 0.1], [-0.05, 0.45]]
[[agents]]
name = "a"
initial = [0.0, 0.0]
task = "F t1"
[[agents]]
name = "b"
lower = [0.05, 0.0]
upper = [0.95, 0.4]
initial = [0.55, 0.4]
task = "F t2"
[barrier]
distance = 0.05
lipschitz = 1
gamma = 0.5
pairs = "all"
"""


def test_ring_of_two_grids_has_one_period(tmp_path):
    """Two agents' grids, shifted half a cell, on one ring: their periods (each its
    cells' span) differ by float noise, and the barrier takes them as one."""
    path = tmp_path / "ring.toml"
    path.write_text(RING_OF_TWO_GRIDS)
    problem = load_spec(path)
    a, b = (ag.grid.periodic[0] for ag in problem.agents)
    assert a != b and abs(a - b) < 1e-12  # the noise this is about
    r = synthesize(problem, "proposed")
    assert r.realizable, r.message
    sim = simulate(r)
    assert all(sim.reached.values()) and sim.min_distance >= 0.05


def test_start_in_the_wrapped_part_of_an_obstacle(tmp_path):
    """(0, 2) lies in the copy one turn back of the wall's box, which crosses the seam."""
    v = replace(BY_NAME["ring-seam"], starts=((0, 2), (3, 4)))
    path = tmp_path / "ring.toml"
    path.write_text(v.toml())
    with pytest.raises(ProblemError, match="lies in region 'o'") as e:
        synthesize(load_spec(path), "proposed")
    assert e.value.field == "initial"


def test_barrier_needs_equal_periods(runs):
    """A barrier between a ring coordinate and a line coordinate has no distance."""
    line, ring = runs[("corridor-g0.5", "proposed")], runs[("ring-seam", "proposed")]
    (b,) = line.result.problem.barriers
    pos = line.result.problem.agents[0].position_dims
    with pytest.raises(BarrierError, match="different periods"):
        pair_terms(b, line.result.agents[0].model, pos, ring.result.agents[1].model, pos,
                   lambda r: 0.5 * r)
