"""The closed loop of some agents under a controller relation and a memory, as BDDs, with
the verifier's own fixpoints: forward reachability (its layers kept for paths back to the
initial state), predecessors, fair cycles (Emerson–Lei) and counterexample paths.

A state is ``s = (x_i, q_i for each agent, m)``, an input ``u = (u_i)``, and one step is

    s --u--> s'  iff  C(s, u) ∧ ∧_i T_i(x_i, u_i, x_i') ∧ Δ_i(q_i, x_i', q_i') ∧ M(s, m, m'),

images and predecessors quantifying agent by agent (the joint relation is never built).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mas_bdd.mas.verify_task import Task
from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis import Memory

State = dict[IntVar, int]


@dataclass(frozen=True)
class Step:
    """One instant of a counterexample: each agent's cell (indices per grid dimension)
    and automaton state, the memory's value, and the input index each agent takes next
    (empty at the end of a finite path)."""

    cells: dict[str, tuple[int, ...]]
    automaton: dict[str, int]
    memory: int | None
    inputs: dict[str, int]


@dataclass(frozen=True)
class Counterexample:
    """A path of the closed loop from the initial state: for a safety property it ends
    in the violation; a lasso (``loop`` set) goes on from its last step back to
    ``steps[loop]`` for ever.  It names the agents it follows (in per-agent mode the
    ones the property is about; the others move independently of them)."""

    agents: tuple[str, ...]
    steps: tuple[Step, ...]
    loop: int | None = None


class Loop:
    """The closed loop of ``tasks``' agents under the controller whose relation (over
    their states, the memory and their inputs) is the union of ``parts``, and ``memory``.
    The union is never built: it is taken of the parts restricted to the states at hand,
    which stays small where a controller's parts are large (the layers of a progress
    controller)."""

    def __init__(self, ctx: Context, tasks: Sequence[Task], parts: Sequence[BDDNode],
                 memory: Memory | None) -> None:
        self.ctx, self.tasks, self.memory = ctx, tuple(tasks), memory
        self.inputs = [t.model.u for t in tasks]
        self.state = [v for t in tasks for v in t.state]
        if memory is not None:
            self.state.append(memory.var)
        self.parts = tuple(parts)
        values = {v: x for t in tasks for v, x in t.initial.items()}
        if memory is not None:
            values[memory.var] = memory.initial
        self.initial = self.point(values)

    # ------------------------------------------------------------------ sets
    def point(self, values: Mapping[IntVar, int]) -> BDDNode:
        """The one state with these values."""
        u = self.ctx.true
        for v in self.state:
            u &= self.ctx.eq(v, values[v])
        return u

    def pick(self, u: BDDNode) -> State:
        """Some state of a non-empty set."""
        return dict(zip(self.state, next(self.ctx.values(u, self.state)), strict=True))

    def allowed_at(self, s: BDDNode) -> BDDNode:
        """``(s, u)``: the states ``s`` with their allowed inputs."""
        w = self.ctx.false
        for part in self.parts:
            w |= s & part
        return self.ctx.valid_in(w, self.inputs)

    def image(self, s: BDDNode) -> BDDNode:
        """The successors of the states ``s``."""
        ctx = self.ctx
        w = self.allowed_at(s)
        if self.memory is not None:
            w = ctx.and_exists(w, self.memory.transitions, [self.memory.var])
        for t in self.tasks:
            w = ctx.and_exists(w, t.model.transitions, [*t.model.x, t.model.u])
            w = ctx.and_exists(w, t.delta, [t.q])
        return ctx.valid_in(ctx.unprime(w, self.state), self.state)

    def layers(self, steps: int | None = None, nodes: int | None = None) -> list[BDDNode]:
        """The states reachable in at most ``steps`` steps (all by default), by distance
        from the initial state (disjoint sets); with ``nodes``, only until their union
        has more BDD nodes."""
        layers, seen, frontier = [self.initial], self.initial, self.initial
        while (steps is None or len(layers) <= steps) and (nodes is None
                                                           or len(seen) <= nodes):
            frontier = self.image(frontier) & ~seen
            if frontier == self.ctx.false:
                break
            layers.append(frontier)
            seen |= frontier
        return layers

    def reach(self) -> Reached:
        """The reachable states, by distance from the initial state."""
        layers = self.layers()
        states = self.ctx.false
        for layer in layers:
            states |= layer
        return Reached(self, layers, states)

    def moves(self, s: State, s_next: State) -> State:
        """An allowed input that takes ``s`` to ``s_next``."""
        ctx = self.ctx
        w = ctx.restrict(self.allowed_at(self.point(s)), s)
        for t in self.tasks:
            ends = {**{v: s[v] for v in t.model.x},
                    **{ctx.post(v): s_next[v] for v in t.model.x}}
            w &= ctx.restrict(t.model.transitions, ends)
        return dict(zip(self.inputs, next(ctx.values(w, self.inputs)), strict=True))

    def counterexample(self, states: Sequence[State], loop: int | None = None,
                       last: State | None = None) -> Counterexample:
        """The path ``states`` with the inputs between them (``last``: the inputs taken at
        the final state, for a lasso the ones back to ``states[loop]``)."""
        nxt = [*states[1:], states[loop]] if loop is not None else states[1:]
        inputs = [self.moves(s, t) for s, t in zip(states, nxt, strict=False)]
        if loop is None:
            inputs.append(last or {})
        steps = tuple(
            Step({t.name: tuple(s[v] for v in t.model.x) for t in self.tasks},
                 {t.name: s[t.q] for t in self.tasks},
                 None if self.memory is None else s[self.memory.var],
                 {t.name: u[t.model.u] for t in self.tasks if t.model.u in u})
            for s, u in zip(states, inputs, strict=True))
        return Counterexample(tuple(t.name for t in self.tasks), steps, loop)


class Reached:
    """The reachable part of a :class:`Loop`: its states in ``layers`` by distance from
    the initial state, their union ``states``, the allowed inputs there ``allowed(s, u)``
    and the edges between them ``E(s, s')`` (the inputs quantified), on which
    predecessors and images are one quantification."""

    def __init__(self, loop: Loop, layers: list[BDDNode], states: BDDNode) -> None:
        self.loop, self.layers, self.states = loop, layers, states
        ctx = loop.ctx
        self.allowed = w = loop.allowed_at(states)
        if loop.memory is not None:
            w &= loop.memory.transitions
        for t in loop.tasks:
            w = ctx.and_exists(w, t.model.transitions, [t.model.u]) & t.delta
        self.edges = w
        self._post = [ctx.post(v) for v in loop.state]

    def count(self) -> int:
        return self.loop.ctx.count(self.states, self.loop.state)

    def pre(self, w: BDDNode) -> BDDNode:
        """The reachable states with a successor in ``w``."""
        ctx = self.loop.ctx
        return ctx.and_exists(self.edges, ctx.prime(w, self.loop.state), self._post)

    def image(self, s: BDDNode) -> BDDNode:
        """The successors of the reachable states ``s``."""
        ctx = self.loop.ctx
        return ctx.unprime(ctx.and_exists(self.edges, s, self.loop.state), self.loop.state)

    def fair(self, stay: BDDNode, often: BDDNode) -> BDDNode:
        """The states of ``stay`` with an infinite path inside ``stay`` through ``often``
        infinitely often: ``νZ. stay ∧ EX E[stay U (Z ∧ often)]`` (Emerson–Lei)."""
        z = stay
        while True:
            w = frontier = z & often
            while frontier != self.loop.ctx.false:
                frontier = stay & self.pre(frontier) & ~w
                w |= frontier
            z_next = z & self.pre(w)
            if z_next == z:
                return z
            z = z_next

    def path(self, target: BDDNode) -> list[State]:
        """A shortest path from the initial state into ``target`` (which must meet a
        reachable state), walking back through the layers."""
        false = self.loop.ctx.false
        k = next(k for k, layer in enumerate(self.layers) if layer & target != false)
        return self._back(self.layers[:k + 1], self.loop.pick(self.layers[k] & target))

    def _back(self, layers: Sequence[BDDNode], end: State) -> list[State]:
        """A path through ``layers`` (one state each, consecutive ones a step apart)
        ending at ``end``, in the last layer."""
        out = [end]
        for layer in reversed(layers[:-1]):
            out.append(self.loop.pick(layer & self.pre(self.loop.point(out[-1]))))
        return out[::-1]

    def lasso(self, fair: BDDNode, often: BDDNode) -> tuple[list[State], int]:
        """A path from the initial state to a state ``b`` of ``fair ∧ often``, then round a
        cycle through ``fair`` back to ``b``; and the index of ``b``.  From the ``fair``
        states reachable from ``b`` some ``b'`` in ``often`` is picked until ``b`` is
        among its own successors; those sets shrink each time, so this ends."""
        false = self.loop.ctx.false
        b = self.loop.pick(fair & often)
        while True:
            here = self.loop.point(b)
            frontier = seen = fair & self.image(here)
            layers = [frontier]
            while seen & here == false and frontier != false:
                frontier = fair & self.image(frontier) & ~seen
                layers.append(frontier)
                seen |= frontier
            if seen & here != false:
                prefix = self.path(here)
                return [*prefix, *self._back(layers, b)[:-1]], len(prefix) - 1
            b = self.loop.pick(seen & often)
