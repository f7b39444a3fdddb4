"""Conjunctions and disjunctions of `G F b` or of `F G b` (b propositional), built directly.

These are the patrol (`GF p1 & … & GF pn`) and persistence (`FG p1 | …`) specifications.
The general constructions read letters one by one (2^n of them for n atoms), which is what
made them slow here; these automata need none of that, their edge labels are Boolean
combinations of the b_i, built as BDDs:

* `GF b1 & … & GF bk`: a round robin. State i waits for b_i; on a letter it moves past
  b_i, b_i+1, … as long as they hold, to the first one that does not; when it gets past
  b_k it enters the marked state, which waits for b_1 again. A run is marked infinitely
  often iff every b_i holds infinitely often: deterministic Büchi, k + 1 states.
* `GF b1 | … | GF bk` is `GF (b1 | … | bk)`: the round robin of one; and a `GF b_j`
  whose b_j some other b_i implies is dropped (GF b_i implies it).
* `FG c1 | … | FG ck` is the complement of `GF !c1 & … & GF !ck`, and `FG c1 & … & FG ck`
  of `GF(!c1 | … | !ck)`: the same automaton read as co-Büchi (a deterministic automaton
  is complemented by complementing its acceptance).

With transition-based acceptance the marked state is not needed: the edge that completes a
round is marked and goes back to state 1 (k states).
"""

from __future__ import annotations

from typing import Any

from .._compiled import checkpoint
from ..automata import Acceptance, AcceptanceKind, Automaton, new_manager
from ..ltl import Formula, Op

__all__ = ["recurrence_automaton"]

_PROPOSITIONAL = frozenset({Op.TRUE, Op.FALSE, Op.AP, Op.NOT, Op.AND, Op.OR, Op.IMPLIES,
                            Op.EQUIV, Op.XOR})


def recurrence_automaton(g: Formula, aps: tuple[str, ...], transition_based: bool = False
                         ) -> Automaton | None:
    """The automaton above for the NNF formula g over `aps` (marks on edges if
    `transition_based`), or None if g is not a conjunction or disjunction of `G F b` or of
    `F G b` (b propositional)."""
    junction = g.op if g.op in (Op.AND, Op.OR) else Op.AND
    terms = _operands(g, junction)
    outer = terms[0].op
    if outer not in (Op.G, Op.F) or any(not _shape(t, outer) for t in terms):
        return None
    labels = new_manager(aps)
    inner = [_bdd(labels, t.args[0].args[0]) for t in terms]
    if outer is Op.F:  # F G c: the complement of G F !c, with the dual junction
        inner = [~u for u in inner]
        junction = Op.OR if junction is Op.AND else Op.AND
    if junction is Op.OR:
        union = labels.false
        for u in inner:
            union |= u
        inner = [union]
    if any(u in (labels.true, labels.false) for u in inner):
        return None  # left to the general construction (simplify folds these anyway)
    inner = _strongest(inner, labels.false)
    kind = AcceptanceKind.BUCHI if outer is Op.G else AcceptanceKind.COBUCHI
    return _round_robin(aps, labels, inner, Acceptance(kind, 1), str(g), transition_based)


def _strongest(waits: list[Any], false: Any) -> list[Any]:
    """The b_i that no other one implies: GF b_i & GF b_j is GF b_i when b_i implies b_j
    (of equal ones the first stays)."""
    kept = []
    for i, u in enumerate(waits):
        checkpoint()  # k^2 implications in all
        if not any(j != i and v & ~u == false and (u & ~v != false or j < i)
                   for j, v in enumerate(waits)):
            kept.append(u)
    return kept


def _operands(g: Formula, op: Op) -> list[Formula]:
    out, stack = [], [g]
    while stack:
        h = stack.pop()
        if h.op is op:
            stack.extend(reversed(h.args))
        else:
            out.append(h)
    return out


def _shape(t: Formula, outer: Op) -> bool:
    """t is `outer inner b`, (G F b or F G b), with b propositional."""
    dual = Op.F if outer is Op.G else Op.G
    return (t.op is outer and t.args[0].op is dual
            and all(s.op in _PROPOSITIONAL for s in t.args[0].args[0].subformulas()))


def _bdd(labels: Any, b: Formula) -> Any:
    """The propositional formula b as a BDD of `labels`."""
    value: dict[Formula, Any] = {}
    for s in b.subformulas():
        op = s.op
        if op is Op.TRUE or op is Op.FALSE:
            u = labels.true if op is Op.TRUE else labels.false
        elif op is Op.AP:
            u = labels.var(s.name)
        elif op is Op.NOT:
            u = ~value[s.args[0]]
        else:
            x, y = value[s.args[0]], value[s.args[1]]
            u = _BOOLEAN[op](x, y)
        value[s] = u
    return value[b]


_BOOLEAN = {Op.AND: lambda x, y: x & y, Op.OR: lambda x, y: x | y,
            Op.IMPLIES: lambda x, y: ~x | y, Op.EQUIV: lambda x, y: ~(x ^ y),
            Op.XOR: lambda x, y: x ^ y}


def _round_robin(aps: tuple[str, ...], labels: Any, waits: list[Any], acceptance: Acceptance,
                 name: str, transition_based: bool) -> Automaton:
    """States 0..k-1 wait for waits[i]; state k (marked) has just completed a round and
    waits for waits[0]. Transition-based: the completing edges are marked and go to 0."""
    k = len(waits)
    done = 0 if transition_based else k  # where a completed round goes
    edges, edge_marks = [], []
    for q in range(k if transition_based else k + 1):
        checkpoint()
        start = 0 if q == k else q
        out, out_marks = [], []
        passed = labels.true  # the letters that get past waits[start..m-1]
        for m in range(start, k):
            stop = passed & ~waits[m]
            if stop != labels.false:
                out.append((stop, m))
                out_marks.append(frozenset())
            passed &= waits[m]
        if passed != labels.false:
            out.append((passed, done))
            out_marks.append(frozenset({0}))
        edges.append(out)
        edge_marks.append(out_marks)
    n = len(edges)
    if transition_based:
        return Automaton(aps, labels, n, 0, edges, acceptance, None, [name] * n, edge_marks)
    marks = [frozenset()] * k + [frozenset({0})]
    return Automaton(aps, labels, n, 0, edges, acceptance, marks, [name] * n)
