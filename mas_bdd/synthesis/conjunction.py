"""The conjunction of several agents' acceptance conditions as one game, and its solution.

Each agent's automaton gives min-even colours per automaton state (a generalized Büchi
automaton one Büchi colouring per set); with gaps closed they fall into four classes:

* weak: each run ends in one strongly connected component of one colour, so the task
  holds iff the run is eventually always on good (even) states;
* Büchi: colours 0 and 1, the task is □◇good;
* co-Büchi: colours 1 and 2, the task is ◇□¬bad;
* parity: three colours or more.

The conjunction becomes one objective:

* every automaton settles (never returns to acceptance after leaving it): a
  persistence condition on the joint good set, one attractor;
* weak and Büchi tasks only: one Büchi condition, the weak tasks' good sets folded into
  it (□◇(F ∧ good) holds iff □◇F and ◇□good, for weak tasks), several Büchi tasks joined
  by a round-robin counter (:func:`~mas_bdd.synthesis.memory.round_robin`);
* co-Büchi tasks added: the parity condition with colour 1 on the union of their bad
  sets, 2 on the Büchi set, 3 elsewhere;
* one parity task beside weak and co-Büchi tasks: its colours shifted by two, with
  colour 1 on the others' bad states (each of those must stop being visited).

* a parity task beside a Büchi task or another parity task: a Streett condition, which
  no colouring of the product alone expresses; its pairs (one per odd colour of each
  such task) go through an index appearance record
  (:func:`~mas_bdd.synthesis.memory.appearance_record`), whose parity colours are
  shifted by two beside colour 1 for the states that must stop being visited.  Beyond
  ``RECORD_LIMIT`` pairs it is refused with :class:`UnsupportedConjunction`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum

from mas_bdd.automata import AcceptanceKind
from mas_bdd.automata.digraph import never_returns, sccs
from mas_bdd.symbolic import BDDNode, Context
from mas_bdd.synthesis.controller import Controller, progress
from mas_bdd.synthesis.fixpoints import buchi, persistence
from mas_bdd.synthesis.game import Game
from mas_bdd.synthesis.memory import RECORD_LIMIT, Memory, appearance_record, round_robin
from mas_bdd.synthesis.parity import solve_parity
from mas_bdd.synthesis.product import ProductAgent


class TaskClass(Enum):
    WEAK = "weak"
    BUCHI = "Büchi"
    COBUCHI = "co-Büchi"
    PARITY = "parity"


class UnsupportedConjunction(ValueError):
    """A conjunction of acceptance conditions that no parity game here expresses."""

    def __init__(self, message: str, name: str):
        super().__init__(message)
        self.name = name


def close_gaps(colours: Sequence[int]) -> list[int]:
    """The same min-even condition with the fewest colours: neighbouring used colours of
    one parity merge, and the least colour becomes 0 (even) or 1 (odd)."""
    used = sorted(set(colours))
    if not used:
        return []
    new, prev, out = used[0] % 2, used[0], {}
    for c in used:
        if c % 2 != prev % 2:
            new += 1
        out[c], prev = new, c
    return [out[c] for c in colours]


@dataclass(frozen=True)
class Conjunct:
    """One agent's acceptance on its product: colour predicates over its automaton state."""

    name: str
    task: TaskClass
    colours: tuple[BDDNode, ...]  # colours[c]: product states of (gap-free) colour c
    good: BDDNode  # the states of even colour
    settles: bool

    def streett_pairs(self) -> list[tuple[BDDNode, BDDNode]]:
        """The condition as Streett pairs ``(R, G)``, □◇R → □◇G: one per odd colour
        ``c``, with ``R`` the states of colour ``c`` and ``G`` those of even colours
        below it (the least colour seen infinitely often is even iff every pair holds)."""
        pairs = []
        below = self.colours[0]  # false when the least colour is odd
        for c in range(1, len(self.colours), 2):
            pairs.append((self.colours[c], below))
            if c + 1 < len(self.colours):
                below |= self.colours[c + 1]
        return pairs

    @property
    def bad(self) -> BDDNode:
        """The states of odd colour (over the automaton state, so ``¬good`` suffices
        for these tasks: every code of it is either invalid or odd)."""
        return ~self.good

    @classmethod
    def of(cls, name: str, product: ProductAgent, colours: Sequence[int]) -> Conjunct:
        """The conjunct of min-even ``colours`` (one per automaton state) on ``product``."""
        aut = product.automaton
        colours = close_gaps(colours)
        succ = aut.successor_lists()
        weak = all(len({colours[q] for q in scc}) == 1 for scc in sccs(succ))
        used = set(colours)
        if weak:
            task = TaskClass.WEAK
        elif used <= {0, 1}:
            task = TaskClass.BUCHI
        elif used <= {1, 2}:
            task = TaskClass.COBUCHI
        else:
            task = TaskClass.PARITY
        ctx = product.ctx
        preds = tuple(ctx.in_set(product.q, [q for q, c in enumerate(colours) if c == k])
                      for k in range(max(colours) + 1))
        even = {q for q, c in enumerate(colours) if c % 2 == 0}
        good = ctx.in_set(product.q, sorted(even))
        return cls(name, task, preds, good, never_returns(succ, even))


def conjuncts_of(name: str, product: ProductAgent) -> list[Conjunct]:
    """An agent's acceptance as conjuncts: one, or one Büchi condition per set of a
    generalized Büchi automaton."""
    aut = product.automaton
    if aut.acceptance.kind is AcceptanceKind.GENERALIZED_BUCHI:
        return [Conjunct.of(name, product, [0 if j in m else 1 for m in aut.marks])
                for j in range(aut.acceptance.num_sets)]
    return [Conjunct.of(name, product, aut.min_even_colours())]


@dataclass(frozen=True)
class Solved:
    """A winning region, the game it is won in (with any memory player added), the
    memory and how to get a controller that wins from the region."""

    winning: BDDNode
    game: Game
    memory: Memory | None
    strategy: Callable[[], Controller]
    trap: BDDNode | None = None  # settling tasks: where they hold from then on, if kept


def solve_conjunction(game: Game, conjuncts: Sequence[Conjunct],
                      safe: BDDNode | None = None) -> Solved:
    """Controller for ``□ safe ∧`` every conjunct's acceptance, by the cheapest game
    that expresses it (see the module docstring)."""
    ctx = game.ctx
    if all(c.settles for c in conjuncts):
        good = _all(ctx, [c.good for c in conjuncts], True)
        found = persistence(game, good, safe, record=True)
        return Solved(found.winning, game, None,
                      lambda: progress(game, found.attractor, stay=found.stay), found.stay)
    by = {t: [c for c in conjuncts if c.task is t] for t in TaskClass}
    if len(by[TaskClass.PARITY]) + bool(by[TaskClass.PARITY] and by[TaskClass.BUCHI]) > 1:
        return _streett(game, conjuncts, safe)
    if by[TaskClass.PARITY]:
        # colour 1 on the others' bad states, which must stop being visited
        bad = _all(ctx, [c.bad for c in by[TaskClass.COBUCHI] + by[TaskClass.WEAK]], False)
        return _parity(game, None, [ctx.false, bad,
                                    *(p & ~bad for p in by[TaskClass.PARITY][0].colours)],
                       safe)
    memory = None
    target = _all(ctx, [c.good for c in by[TaskClass.WEAK]], True)
    recurring = [c.good for c in by[TaskClass.BUCHI]]
    if len(recurring) >= 2:
        memory, wrap = round_robin(ctx, recurring)
        game = game.with_player(memory.player())
        target &= wrap
    elif recurring:
        target &= recurring[0]
    bad = _all(ctx, [c.bad for c in by[TaskClass.COBUCHI]], False)
    if bad == ctx.false:
        found = buchi(game, target, safe, record=True)
        return Solved(found.winning, game, memory,
                      lambda: progress(game, found.attractor, stay=found.stay))
    return _parity(game, memory, [ctx.false, bad, target & ~bad, ~target & ~bad], safe)


def _streett(game: Game, conjuncts: Sequence[Conjunct], safe: BDDNode | None) -> Solved:
    """Parity and Büchi tasks together: their Streett pairs through an appearance
    record; pairs that ask for nothing (``G = ∅``) and the weak and co-Büchi tasks'
    bad states get colour 1, as they only have to stop."""
    ctx = game.ctx
    stop = [c.bad for c in conjuncts if c.task in (TaskClass.WEAK, TaskClass.COBUCHI)]
    pairs = []
    for c in conjuncts:
        if c.task in (TaskClass.BUCHI, TaskClass.PARITY):
            for request, good in c.streett_pairs():
                if good == ctx.false:
                    stop.append(request)
                else:
                    pairs.append((request, good))
    if len(pairs) > RECORD_LIMIT:
        names = ", ".join(repr(c.name) for c in conjuncts if c.task is TaskClass.PARITY)
        raise UnsupportedConjunction(
            f"the tasks of agents {names} and the other recurrences make {len(pairs)} "
            f"Streett pairs; an appearance record for them needs {len(pairs)}! memory "
            f"states, and this version stops at {RECORD_LIMIT} pairs",
            next(c.name for c in conjuncts if c.task is TaskClass.PARITY))
    bad = _all(ctx, stop, False)
    memory = None
    if len(pairs) <= 1:  # one pair needs no record: colours 0 on G, 1 on R ∖ G, 2 else
        ((request, good),) = pairs or [(ctx.false, ctx.false)]
        colours = [good, request & ~good, ~(good | request)]
    else:
        memory, colours = appearance_record(ctx, pairs)
        game = game.with_player(memory.player())
    return _parity(game, memory, [ctx.false, bad, *(p & ~bad for p in colours)], safe)


def _parity(game: Game, memory: Memory | None, priority: list[BDDNode],
            safe: BDDNode | None) -> Solved:
    sol = solve_parity(game, priority, safe)
    return Solved(sol.winning, game, memory, lambda: sol.controller)


def _all(ctx: Context, sets: Sequence[BDDNode], conjoin: bool) -> BDDNode:
    out = ctx.true if conjoin else ctx.false
    for s in sets:
        out = out & s if conjoin else out | s
    return out
