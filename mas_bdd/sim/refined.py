"""The refined controller C = Ĉ∘Q: from a concrete joint state to the allowed inputs.

Q quantises each agent's concrete state to its cell.  The controller's memory — each
agent's automaton state, advanced on the letter read in the cell it moves to (exactly as
in the product), and the memory that joins the agents' acceptance conditions, advanced
on the symbolic state — completes the symbolic state at which Ĉ is looked up.  The
closed-loop simulation and controller files share this one implementation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mas_bdd.abstraction import Grid, Region
from mas_bdd.mas import Result
from mas_bdd.symbolic import Context, IntVar
from mas_bdd.synthesis import Controller, Memory, ProductAgent
from mas_bdd.synthesis.product import Atom

Joint = tuple[tuple[int, ...], int | None]
"""The controller's memory: every agent's automaton state, and the joint memory's value
(None without one)."""


class OutsideGrid(ValueError):
    """A concrete state outside its agent's grid, where Q is undefined."""

    def __init__(self, agent: str, point: np.ndarray) -> None:
        super().__init__(f"agent {agent!r} is outside its grid: {point}")
        self.agent, self.point = agent, point


@dataclass(frozen=True)
class RefinedAgent:
    """What C needs of one agent: its grid (for Q), cell variables, automaton with its
    state variable, atoms (must, may) and the regions that decide an atom on cells where
    both values are possible, and its input vectors (``inputs[k]`` is input index k)."""

    name: str
    ctx: Context
    grid: Grid
    x: tuple[IntVar, ...]
    q: IntVar
    automaton: Any  # mas_bdd.automata.Automaton (deterministic, complete)
    atoms: dict[str, Atom]
    regions: tuple[Region, ...]
    inputs: np.ndarray

    def cell(self, point: np.ndarray) -> dict[IntVar, int]:
        """Q(x): the cell of a concrete state, as variable values."""
        index = self.grid.cell_of(np.asarray(point, dtype=float))
        if index[0] < 0:
            raise OutsideGrid(self.name, point)
        return dict(zip(self.x, (int(i) for i in index), strict=True))

    def regions_at(self, point: np.ndarray) -> dict[str, bool]:
        return {r.name: bool(r.contains(point, self.grid.periodic)) for r in self.regions}

    def letter(self, point: np.ndarray) -> dict[str, bool]:
        """The letter the product reads at a concrete state.  ProductAgent.letter reads
        only ``ctx`` and ``atoms``, which this class has too: one definition of letters."""
        return ProductAgent.letter(self, self.cell(point), self.regions_at(point))

    def first(self, point: np.ndarray) -> int:
        """The automaton state after reading the first concrete state."""
        return self.automaton.step(self.automaton.initial, self.letter(point))

    def step(self, q: int, point: np.ndarray) -> int:
        """The automaton state after moving from automaton state ``q`` to ``point``."""
        return self.automaton.step(q, self.letter(point))


@dataclass(frozen=True)
class RefinedController:
    """C = Ĉ∘Q over concrete joint states ``x`` (one array per agent, in agent order);
    inputs come as tuples of input indices, one per agent."""

    controller: Controller
    agents: tuple[RefinedAgent, ...]
    memory: Memory | None = None

    @classmethod
    def of(cls, result: Result) -> RefinedController:
        """The refined controller of a realisable synthesis result."""
        if result.controller is None:
            raise ValueError("an unrealisable result has no controller")
        agents = tuple(
            RefinedAgent(a.name, p.ctx, a.grid, p.model.x, p.q, p.automaton, p.atoms,
                         a.regions, p.model.inputs)
            for a, p in zip(result.problem.agents, result.agents, strict=True))
        return cls(result.controller, agents, result.memory)

    def start(self, x: Sequence[np.ndarray]) -> Joint:
        """The memory at a first joint state: the automata after reading it, and the joint
        memory's initial value."""
        self._check(x)
        q = tuple(a.first(xi) for a, xi in zip(self.agents, x, strict=True))
        return q, None if self.memory is None else self.memory.initial

    def symbolic(self, x: Sequence[np.ndarray], q: Sequence[int],
                 m: int | None) -> dict[IntVar, int]:
        """The symbolic state (Q(x), q, m) at which Ĉ is looked up."""
        self._check(x)
        if len(q) != len(self.agents):
            raise ValueError(f"{len(q)} automaton states for {len(self.agents)} agents")
        if self.memory is None and m is not None:
            raise ValueError("a memory value is given, but the controller has no memory")
        if self.memory is not None and m is None:
            raise ValueError(f"the controller's memory {self.memory.var.name!r} needs a value")
        sym: dict[IntVar, int] = {}
        for a, xi, qi in zip(self.agents, x, q, strict=True):
            sym.update(a.cell(xi))
            sym[a.q] = int(qi)
        if self.memory is not None:
            sym[self.memory.var] = int(m)
        return sym

    def act(self, x: Sequence[np.ndarray], q: Sequence[int] | None = None,
            m: int | None = None) -> list[tuple[int, ...]]:
        """The inputs C allows at ``x`` with automaton states ``q`` and memory ``m``
        (sorted); ``q`` omitted: as at a first state (:meth:`start`), ``m`` omitted: the
        memory's initial value."""
        if q is None:
            q, _ = self.start(x)
        if m is None and self.memory is not None:
            m = self.memory.initial
        return self.controller.allowed_inputs(self.symbolic(x, q, m))

    def inputs(self, choice: Sequence[int]) -> list[np.ndarray]:
        """The input vector of each agent for one joint input of :meth:`act` (a tuple of
        input indices, one per agent)."""
        if len(choice) != len(self.agents):
            raise ValueError(f"a joint input has one index per agent ({len(self.agents)}), "
                             f"got {len(choice)}")
        out = []
        for a, k in zip(self.agents, choice, strict=True):
            if isinstance(k, bool) or not isinstance(k, int | np.integer) or not (
                    0 <= k < len(a.inputs)):
                raise ValueError(f"agent {a.name!r} has inputs 0..{len(a.inputs) - 1}, got "
                                 f"{k!r}")
            out.append(np.array(a.inputs[k], dtype=float))
        return out

    def advance(self, x: Sequence[np.ndarray], q: Sequence[int], m: int | None,
                x_next: Sequence[np.ndarray]) -> Joint:
        """The memory after moving from ``x`` (with ``q``, ``m``) to ``x_next``."""
        sym = self.symbolic(x, q, m)
        m_next = None if self.memory is None else self.memory.update(m, sym)
        self._check(x_next)
        q_next = tuple(a.step(qi, xi) for a, qi, xi in zip(self.agents, q, x_next, strict=True))
        return q_next, m_next

    def _check(self, x: Sequence[np.ndarray]) -> None:
        if len(x) != len(self.agents):
            raise ValueError(f"a joint state has one state per agent ({len(self.agents)}), "
                             f"got {len(x)}")
        for a, xi in zip(self.agents, x, strict=True):
            if np.shape(xi) != (a.grid.dim,):
                raise ValueError(f"agent {a.name!r}: a state has {a.grid.dim} components, "
                                 f"got shape {np.shape(xi)}")
