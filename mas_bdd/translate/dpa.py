"""Native translation of full LTL to deterministic parity automata (state-based colours).

Method (LTL -> LDBA -> DPA, as in Owl's ltl2dpa; our own code and wording):

1. Rewrite: `simplify(nnf(f, keep_xor=True))`, negation normal form keeping `xor` and `<->`
   (expanding them doubles the formula at each nesting, and af and the BDDs of `dpa_af`
   handle them directly). A top-level conjunction or disjunction is first tried
   operand by operand, combined by `dpa_product` (see `translate_dpa`); steps 2-6 run on
   the formula and on its negation side by side.
2. Master automaton: the "after" function af (formula progression) over obligations up to
   propositional equivalence, `dpa_af.AfEngine`; m_i = af(φ, w_0 .. w_{i-1}).
3. Limit-deterministic Büchi automaton (LDBA) from the Master Theorem of Esparza,
   Křetínský, Sickert, "One theorem to rule them all: a unified translation of LTL into
   ω-automata", LICS 2018 (see `dpa_master`): the initial part follows m_i; at a master state
   lying on a cycle it may jump, for guessed sets X of μ- and Y of ν-subformulas, to a
   deterministic component that checks the safety obligation
   S = m_i[X]ν & AND_{ψ in Y} G(ψ[X]ν) (the run dies when af makes S false) and, round robin,
   the co-safety obligations F(ψ[Y]μ), ψ in X (a monitor is met when af makes it true, and
   the next one starts on the same letter; completing a round is an accepting step; no
   monitors: every step accepts). Jumps with the same
   monitors are merged into one component with the disjunction of the safeties.
4. LDBA -> DPA (Esparza, Křetínský, Raskin, Sickert, "From LTL and limit-deterministic
   Büchi automata to deterministic parity automata", TACAS 2017): a DPA state is a master
   state and the list of live components ordered by age, without duplicates; a component
   is dropped when it dies or when an older one subsumes it (same monitor state and a
   weaker-or-equal safety obligation, so it accepts at least as much). A step's colour is the
   least of 2k+1 for a component dropped at position k and 2k+2 for a component at position
   k that accepts; with no event, a large odd colour. Min-even parity: if the word is in the
   LDBA's language, the position of the oldest accepting component eventually stabilises at
   some k, after which nothing at positions <= k is dropped and 2k+2 recurs; conversely a
   least recurring even colour 2k+2 pins the components at positions <= k and makes the
   one at k accepting. When the master state moves into another strongly connected
   component of the master automaton, the list is emptied: a component accepts only words
   its master state does, so from master state m the LDBA accepts exactly the words of m,
   and does so by jumps made later, when the master has settled in its last component;
   components from a component the master has left are never needed. (Such a step is on no
   cycle, so its colour does not matter.)
5. State-based colours: a state is (DPA state, colour of the step that entered it).
6. `dpa_reduce`: fewest colours (Carton & Maceiras), bisimulation quotient, fewest colours
   again. Acceptance then is the simplest that the colours allow: one even colour -> ALL
   (one state); only odd colours -> empty language (one unmarked Büchi state); {0, 1} ->
   Büchi (mark 0 on colour 0); {1, 2} -> co-Büchi (mark 0 on colour 1); otherwise parity
   min even over colours 0..k, or parity min odd (colours shifted by one) when the least
   colour is odd.

Steps 2-4 are `dpa_ldba.Builder`; the race of step 1's sides, the products, the
reductions and the labels are here.

Letters are enumerated explicitly (2^|APs| of them), which suits the small alphabets of
specifications; edge labels are then the unions of the letters' minterms, one edge per
destination, so labels partition `true`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

from ..automata import Acceptance, AcceptanceKind, Automaton, StateNames, new_manager
from ..ltl import Formula, Op, conj, disj, neg, nnf, simplify
from ..ltl.reduce import reduce
from .dpa_af import AfEngine
from .dpa_bound import fewest_states
from .dpa_edges import cycle_edge_colours, letter_classes, reduce_edge_colours, split
from .dpa_ldba import Builder
from .dpa_master import Jumps
from .dpa_product import Explicit, complement, conjunction, disjunction
from .dpa_reduce import bisimulation_quotient, merge_transients, reduce_colours
from .errors import TranslationError

__all__ = ["MAX_STATES", "translate_dpa"]

MAX_STATES = 50_000
"""The construction gives up (TranslationError) beyond this many DPA states."""

FIRST_ROUND = 64
"""DPA states each of the two constructions explores in the first round (doubled after)."""

RIVAL_FACTOR = 2
"""Once one construction is complete with N DPA states, the other may take up to this many
times N states to finish; the smaller reduced automaton is kept."""

class _Shared:
    """The af engine, the jumps and the DPA builders (by NNF formula) of one `translate_dpa`
    call: all caches of functions of formulas and obligations only, so the sides of a race,
    the factors of a product and the state- and transition-based constructions share them
    (a master state reached by two constructions has its jumps computed once, a builder
    is explored once however often it races)."""

    def __init__(self, aps: tuple[str, ...]) -> None:
        self.engine = AfEngine(aps)
        self.jumps = Jumps(self.engine)
        self.builders: dict[Formula, Builder] = {}

    def builder(self, g: Formula) -> Builder:
        b = self.builders.get(g)
        if b is None:
            b = self.builders[g] = Builder(g, self.engine, self.jumps)
        return b


def translate_dpa(formula: Formula, max_states: int = MAX_STATES,
                  transition_based: bool = False) -> Automaton:
    """A deterministic, complete automaton with parity (or simpler) acceptance, on
    transitions if `transition_based` (the transition-based construction, or the
    state-based one with each state's marks on its edges when that has fewer states:
    marks on edges merge states mostly, not always), else on states.

    The construction colours transitions; the state-based automaton splits each state by
    the colour of the edge entering it. Each is then reduced (`_reduced`). A top-level
    conjunction or disjunction is translated operand by operand and combined by
    `dpa_product` when the acceptance allows; the monolithic construction may then still
    finish within `RIVAL_FACTOR` times the product's size, and the smaller automaton is
    kept. The monolithic construction runs on the formula and on its negation
    side by side (complementing a deterministic min-parity automaton shifts every colour by
    one), in rounds of doubling size, until one is complete; the other may then finish
    within `RIVAL_FACTOR` times its size, and the smaller of the two reduced automata is
    kept (the formula's on a tie). So the cost is that of the cheaper side, and dual
    formulas such as `FG a | FG b` and `GF !a & GF !b` get automata of the same size.
    Neither the negation's side nor, after a product, the monolithic construction is
    built when the automaton in hand already has the fewest states any deterministic
    automaton for its language can have (`dpa_bound`): the other could have no fewer
    states (nor, in every case measured, fewer colours).
    TranslationError if both sides exceed `max_states` DPA states.
    """
    aps = tuple(sorted(formula.atoms()))
    shared = _Shared(aps)  # one for all the constructions below: they share its caches
    g = reduce(simplify(nnf(formula, keep_xor=True)))
    state_based = _built(aps, _explicit(g, shared, max_states, False), max_states, False)
    if not transition_based:
        return state_based
    edged = _built(aps, _explicit(g, shared, max_states, True), max_states, True)
    return edged if edged.num_states <= state_based.num_states else state_based.edge_based()


def _built(aps: tuple[str, ...], got: Explicit | None, max_states: int, edges: bool
           ) -> Automaton:
    """The Automaton of an explicit one; TranslationError if the construction gave up."""
    if got is None:
        raise TranslationError(f"the DPA construction exceeded {max_states} states")
    succ, colour, names = got
    return _automaton(aps, succ, colour, StateNames([n.formula() for n in names]), edges)


def _explicit(g: Formula, shared: _Shared, max_states: int, edges: bool
              ) -> Explicit | None:
    """The reduced explicit automaton of the NNF formula g over the letters of `aps`,
    transition-based if `edges` else state-based (every edge of a state has its colour),
    or None beyond `max_states` DPA states."""
    product = None
    g = _distributed(g)
    if g.op is Op.AND or g.op is Op.OR:
        factors = [_explicit(h, shared, max_states, edges) for h in _operands(g, g.op)]
        if all(f is not None for f in factors):
            combine = conjunction if g.op is Op.AND else disjunction
            join = _joined(conj if g.op is Op.AND else disj)
            # a state-based factor's colours are read on the edges entering its states
            parts = factors if edges else [_entering(f) for f in factors]  # type: ignore[arg-type]
            raw = combine(parts, max_states, join)  # type: ignore[arg-type]
            product = None if raw is None else _form(*raw, edges)
    if product is None:
        return _race(g, shared, max_states, edges)
    if _fewest(product, edges):  # the monolithic construction has no fewer states
        return product
    whole = _race(g, shared, min(max_states, RIVAL_FACTOR * len(product[0])), edges)
    return product if whole is None else min((whole, product), key=_size)


def _fewest(a: Explicit, edges: bool) -> bool:
    """Whether no deterministic automaton for a's language has fewer states (`dpa_bound`,
    from the residual obligations its names carry: False without them)."""
    keys = [n.key for n in a[2]]
    return None not in keys and fewest_states(a[0], a[1], keys, not edges)


def _distributed(g: Formula) -> Formula:
    """G(x & y & …) as G x & G y & …, so that the conjuncts are translated one by one
    (`G((p0 -> F p1) & (p2 -> F p3))`: 6 states, not 13)."""
    if g.op is not Op.G or g.args[0].op is not Op.AND:
        return g
    return conj(*(simplify(Formula(Op.G, (h,))) for h in _operands(g.args[0], Op.AND)))


def _form(succ: list[list[int]], colour: list[list[int]], names: list, edges: bool
          ) -> Explicit:
    """The reduced automaton of the transition-coloured one: transition-based, or
    state-based after splitting each state by the colour of the edge entering it. The
    work is on classes of letters (`letter_classes`), the result on letters."""
    succ, colour, of_letter = letter_classes(succ, colour)
    if edges:
        succ, reduced, origin = _reduced(succ, colour, _recolour_edges)
        names = [names[o] for o in origin]
    else:
        succ, state_colour, parts = split(succ, colour, 0)
        succ, state_colour, origin = _reduced(succ, state_colour, reduce_colours)
        reduced = [[c] * len(succ[0]) for c in state_colour]
        names = [names[parts[o]] for o in origin]
    return ([[row[k] for k in of_letter] for row in succ],
            [[row[k] for k in of_letter] for row in reduced], names)


def _entering(a: Explicit) -> Explicit:
    """A state-based explicit automaton read as transition-based: each edge has the colour
    of the state it enters (a state recurs iff the edges entering it do)."""
    succ, colour, names = a
    return succ, [[colour[d][0] for d in row] for row in succ], names


class _Name:
    """A state's residual formula, made only when printed: most states of the automata
    built here are merged or dropped before that. `key`, when given, is the residual's
    obligation: states with equal keys have equal languages."""

    __slots__ = ("_make", "_formula", "key")

    def __init__(self, make: Callable[[], Formula], key: Any = None) -> None:
        self._make = make
        self._formula: Formula | None = None
        self.key = key

    def formula(self) -> Formula:
        if self._formula is None:
            self._formula = self._make()
        return self._formula

    def __str__(self) -> str:
        return str(self.formula())


def _joined(join: Callable[..., Formula]) -> Callable[..., _Name]:
    """`join` (conj or disj) of the factors' names, as a name made when printed; its key
    is the tuple of theirs (the language of a product state is the join of theirs)."""

    def joined(*parts: _Name) -> _Name:
        keys = tuple(p.key for p in parts)
        return _Name(lambda: simplify(join(*(p.formula() for p in parts))),
                     None if None in keys else keys)

    return joined


def _operands(g: Formula, op: Op) -> list[Formula]:
    """The operands of a nest of `op` (AND or OR)."""
    if g.op is not op:
        return [g]
    return [h for a in g.args for h in _operands(a, op)]


def _size(a: Explicit) -> tuple[int, int]:
    return len(a[0]), len({c for row in a[1] for c in row})


def _race(g: Formula, shared: _Shared, max_states: int, edges: bool
          ) -> Explicit | None:
    """The construction on g and on its negation side by side (see `translate_dpa`); None
    if both exceed `max_states` DPA states. The negation's side is not built when the
    formula's, complete in the first round, has the fewest states any deterministic
    automaton for its language can have (`dpa_bound`): the negation's has no fewer,
    and the formula's is kept on a tie."""
    formulas = [simplify(nnf(f, keep_xor=True)) for f in (g, neg(g))]
    sides = [shared.builder(formulas[0])]
    limit = min(FIRST_ROUND, max_states)
    while not sides[0].expand(limit):
        if len(sides) == 1:
            sides.append(shared.builder(formulas[1]))
        if sides[1].expand(limit):
            break
        if limit == max_states:
            return None
        limit = min(2 * limit, max_states)
    first = next(k for k, b in enumerate(sides) if b.done)
    got = _side(sides[first], first, edges)
    if len(sides) == 1:
        if _fewest(got, edges):
            return got
        sides.append(shared.builder(formulas[1]))
    sides[1 - first].expand(min(max_states, RIVAL_FACTOR * len(sides[first].macros)))
    candidates = [got if k == first else _side(b, k, edges)
                  for k, b in enumerate(sides) if b.done]
    return min(candidates, key=_size)


def _side(b: Builder, k: int, edges: bool) -> Explicit:
    """The reduced automaton of a complete side of the race (k = 1: the negation's, whose
    colours and residuals are complemented)."""
    succ, colour, masters = b.transitions()
    if k == 1:
        colour = complement(colour)
        masters = [~m for m in masters]
    names = [_Name(partial(b.engine.to_formula, m), m) for m in masters]
    return _form(succ, colour, names, edges)


def _reduced(succ: list[list[int]], colour: list, recolour: Callable[[Any, Any], list]
             ) -> tuple[list[list[int]], list, list[int]]:
    """Fewest colours (`recolour`), bisimulation quotient and merged transient states,
    until stable. `colour[q]` is q's colour, or the tuple of its edges' colours (then
    `recolour` is `_recolour_edges`).

    Returns (succ, colour, origin) of the result; origin[q] is an original state of q.
    """
    colour = recolour(succ, colour)
    initial = 0
    origin = list(range(len(succ)))  # an original state of each current state
    while True:
        size = len(succ)
        succ, colour, initial, reps = bisimulation_quotient(succ, colour, initial)
        origin = [origin[r] for r in reps]
        succ, colour, initial, reps = merge_transients(succ, colour, initial)
        origin = [origin[r] for r in reps]
        if len(succ) == size:  # nothing merged: the last recolouring stands
            return succ, colour, origin
        colour = recolour(succ, colour)


def _recolour_edges(succ: list[list[int]], colour: list) -> list[tuple[int, ...]]:
    """`reduce_edge_colours`, each state's row as a tuple (a value the quotients compare)."""
    return [tuple(row) for row in reduce_edge_colours(succ, colour)]


def _labels(labels: Any, variables: list[Any], row: tuple[Any, ...], k: int,
            memo: dict[tuple[int, tuple[Any, ...]], dict[Any, Any]]) -> dict[Any, Any]:
    """Per value in `row` (indexed by the letters' bits k and above; bit k of a letter is
    variables[k]), the BDD of the letters mapped to it: the union of their minterms, built
    for all values at once by splitting the row on bit k (an ite per node and value instead
    of one minterm and one union per letter). `memo` keeps the results per (k, row): rows
    of different states share their halves."""
    key = (k, row)
    got = memo.get(key)
    if got is not None:
        return got
    low, high = row[0::2], row[1::2]
    if len(row) == 1:
        got = {row[0]: labels.true}
    elif low == high:  # bit k is not read
        got = _labels(labels, variables, low, k + 1, memo)
    else:
        lo = _labels(labels, variables, low, k + 1, memo)
        hi = _labels(labels, variables, high, k + 1, memo)
        var, false = variables[k], labels.false
        got = {x: labels.ite(var, hi.get(x, false), lo.get(x, false)) for x in {**lo, **hi}}
    memo[key] = got
    return got


def _automaton(aps: tuple[str, ...], succ: list[list[int]], colour: list[list[int]],
               names: StateNames, transition_based: bool) -> Automaton:
    """The Automaton of an explicit one, with marks on edges or, when every state's edges
    have its colour, on states."""
    labels = new_manager(aps)
    cyclic_colours = cycle_edge_colours(succ, colour)
    if all(c % 2 == 0 for c in cyclic_colours) or all(c % 2 == 1 for c in cyclic_colours):
        universal = all(c % 2 == 0 for c in cyclic_colours)
        loop = [[(labels.true, 0)]]
        name = ["true" if universal else "false"]
        edge_marks = [[frozenset()]] if transition_based else None
        acceptance = Acceptance.all() if universal else Acceptance.buchi()
        return Automaton(aps, labels, 1, 0, loop, acceptance, None, name, edge_marks)
    variables = [labels.var(p) for p in aps]
    used = {c for row in colour for c in row}
    low = min(used)
    if used <= {0, 1}:
        acceptance = Acceptance.buchi()
        mark = {0: frozenset({0}), 1: frozenset()}
    elif used <= {1, 2}:
        acceptance = Acceptance(AcceptanceKind.COBUCHI, 1)
        mark = {1: frozenset({0}), 2: frozenset()}
    else:
        kind = AcceptanceKind.PARITY_MIN_EVEN if low == 0 else AcceptanceKind.PARITY_MIN_ODD
        acceptance = Acceptance(kind, max(used) - low + 1)
        mark = {c: frozenset({c - low}) for c in used}
    edges, edge_marks = [], []
    memo: dict[tuple[int, tuple[Any, ...]], dict[Any, Any]] = {}
    for row, row_colours in zip(succ, colour, strict=True):
        keys = tuple(zip(row, row_colours if transition_based else [0] * len(row), strict=True))
        out = _labels(labels, variables, keys, 0, memo)
        edges.append([(label, d) for (d, _), label in sorted(out.items())])
        if transition_based:
            edge_marks.append([mark[c] for (_, c) in sorted(out)])
    if transition_based:
        return Automaton(aps, labels, len(succ), 0, edges, acceptance, None, names, edge_marks)
    marks = [mark[row[0]] for row in colour]
    return Automaton(aps, labels, len(succ), 0, edges, acceptance, marks, names)
