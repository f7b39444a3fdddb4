"""What a synthesis run gives back, whichever method made it."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

from mas_bdd.mas.problem import Problem
from mas_bdd.mas.setup import Layout
from mas_bdd.symbolic import Context, IntVar
from mas_bdd.synthesis import Controller, Game, Memory, ProductAgent


class Method(Enum):
    """PROPOSED: the paper's three steps; MONOLITHIC: one game on the product of all
    agents; SEQUENTIAL: one agent at a time against the tubes of those before it
    (:mod:`mas_bdd.mas.sequential`)."""

    PROPOSED = "proposed"
    MONOLITHIC = "monolithic"
    SEQUENTIAL = "sequential"


class Condition(Enum):
    """What the sequential method asks of a pair of agents: KEEP, the barrier's safe set
    Ŝ_jk and the CBF condition with γ on every pair of moves (as the paper prunes);
    SAFE_SET, Ŝ_jk alone (less conservative, still safe at every instant)."""

    KEEP = "keep"
    SAFE_SET = "safe-set"


@dataclass(frozen=True)
class AgentPlan:
    """One agent's committed closed loop in the sequential method: its tube repeats
    with ``period`` after ``prefix`` steps; ``clock`` is the length of the clock its
    game ran on (0 without one) and ``widest`` the most cells its tube holds at one
    instant."""

    name: str
    prefix: int
    period: int
    clock: int
    widest: int


@dataclass(frozen=True)
class Ordering:
    """How the sequential method went: the priority order it ended with, every order it
    tried (the first is the spec's), and the plans in the final order (up to the agent
    that failed, when it failed)."""

    condition: Condition
    order: tuple[str, ...]
    tried: tuple[tuple[str, ...], ...]
    plans: tuple[AgentPlan, ...]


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
    layout: Layout = Layout.AGENTS  # the BDD variable order of the run
    ordering: Ordering | None = None  # the sequential method's orders and plans

    @property
    def ctx(self) -> Context:
        return self.context or self.agents[0].ctx

    def safety_controller(self) -> Controller:
        """The allowed inputs of the composed system as one BDD over the joint state and
        input (built on demand): Ĉ_S after pruning for the proposed method, the
        admissible inputs for the monolithic baseline.  The sequential method composes
        no joint system, so it has none."""
        if self.method is Method.SEQUENTIAL:
            raise ValueError("the sequential method builds no composed system")
        if self.game is None:
            raise ValueError("this run stopped before the composition step")
        g = self.game
        return Controller(g.ctx, tuple(g.state_vars), tuple(g.input_vars), (g.allowed(),))
