"""Rewrites by syntactic classes and syntactic implication (Etessami & Holzmann 2000;
Somenzi & Bloem 2000), applied before translation.

A formula is *eventual* when its language is closed under adding a prefix (``F e = e``),
*universal* when it is closed under removing one (``G u = u``) and *suspendable* when both
(``X s = s``, as ``GF a``, ``FG a`` and their Boolean combinations). The classes are
decided syntactically, bottom-up. A suspendable operand does not depend on where a
temporal operator looks, so it is moved out of it: ``F(a & GF b) = F a & GF b``,
``G(a | FG b) = G a | FG b``; universal operands leave ``G`` over ``&``; operators whose
right operand is already of the class go (``a U F b = F b``, ``F GF a = GF a``,
``a R G b = G b``); ``X`` moves above ``F`` and ``G`` (``F X a = X F a``); under ``G`` an
until needs only its recurrence, ``G(a U b) = G(a | b) & GF b`` (dually under ``F``); a
Boolean combination of universal and eventual formulas is constant from some point on,
so ``GF`` and ``FG`` of it are that constant, ``GF(G a xor G b) = FG a xor FG b``;
beside a suspendable conjunct (which holds everywhere or nowhere) what it decides is
replaced by its value, ``G(a | G c) & GF !c = G a & GF !c`` (dually for disjuncts). In
a conjunction or disjunction an operand implied by (or implying) another one goes
(``F a | G a = F a``), ``a U b = b`` when ``a`` implies ``b``, and ``a xor b = a & !b``
when ``b`` implies ``a`` (``a <-> b`` likewise). Each rule is an
equivalence; the input is in negation normal form (``xor`` and ``<->`` may stay, as
opaque Boolean nodes) and so is the output. Fewer nested temporal operators make the
Master Theorem's guesses fewer and the automata smaller.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

from .formula import FALSE, TRUE, Formula, Op, neg
from .rewrite import _balanced, _chain, nnf, simplify

__all__ = ["classes", "reduce"]

_BOOLEAN = frozenset({Op.AND, Op.OR})
MAX_OPERANDS = 16
"""Longest chain of ``&`` or ``|`` whose operands are compared by implication (pairwise:
the cost is quadratic in the chain, and a maze's 99 walls gain nothing)."""
_UNTIL_UNDER = frozenset({(Op.G, Op.U), (Op.G, Op.W), (Op.F, Op.R), (Op.F, Op.M)})


def reduce(f: Formula) -> Formula:
    """``f`` rewritten by the rules above (equivalent, in NNF if ``f`` is)."""
    if not f.args:
        return f
    return _reduced(f)


@lru_cache(maxsize=1 << 16)
def classes(f: Formula) -> tuple[bool, bool]:
    """(eventual, universal), decided syntactically (a sound under-approximation)."""
    op, args = f.op, f.args
    if op is Op.TRUE or op is Op.FALSE:
        return True, True
    if op is Op.AP:
        return False, False
    cs = [classes(a) for a in args]
    if op is Op.NOT:  # a complement is eventual where the operand is universal
        return cs[0][1], cs[0][0]
    if op is Op.X:
        return cs[0]
    if op is Op.F:
        return True, cs[0][1]
    if op is Op.G:
        return cs[0][0], True
    if op is Op.EQUIV or op is Op.XOR:  # a complement swaps the classes: only both stay
        both = all(e and u for e, u in cs)
        return both, both
    (ea, ua), (eb, ub) = cs
    if op is Op.AND or op is Op.OR:
        return ea and eb, ua and ub
    if op is Op.IMPLIES:  # !a | b
        return ua and eb, ea and ub
    if op is Op.U:
        return eb, ua and ub
    if op is Op.R:
        return ea and eb, ub
    return ea and eb, ua and ub  # W and M


def _suspendable(f: Formula) -> bool:
    e, u = classes(f)
    return e and u


@lru_cache(maxsize=1 << 16)
def _reduced(f: Formula) -> Formula:
    args = tuple(reduce(a) for a in f.args)
    op = f.op
    if op in _BOOLEAN:
        return _boolean(op, _chain(Formula(op, args)))
    if len(args) == 1:
        return _unary(op, args[0])
    if op in (Op.U, Op.R, Op.W, Op.M):
        return _binary(op, *args)
    if op is Op.XOR or op is Op.EQUIV:
        return _exclusive(op, *args)
    return simplify(Formula(op, args))


def _exclusive(op: Op, p: Formula, q: Formula) -> Formula:
    """``p xor q`` or ``p <-> q``, as ``&``/``|`` when one operand implies the other."""
    for x, y in ((p, q), (q, p)):
        if implies(y, x):  # x xor y = x & !y, x <-> y = y | !x
            return (_boolean(Op.AND, [x, _dual(y)]) if op is Op.XOR
                    else _boolean(Op.OR, [y, _dual(x)]))
    return _make(op, p, q)


def _dual(f: Formula) -> Formula:
    """The negation normal form of ``!f`` (``xor`` and ``<->`` kept)."""
    return nnf(neg(f), keep_xor=True)


def _make(op: Op, *args: Formula) -> Formula:
    """``op(args)`` with the light simplifications (constants, idempotence)."""
    return simplify(Formula(op, args))


def _join(op: Op, parts: list[Formula]) -> Formula:
    """The conjunction or disjunction of ``parts`` (``true``/``false`` if none)."""
    if not parts:
        return TRUE if op is Op.AND else FALSE
    return simplify(_balanced(op, parts))


def _pull(g: Formula, moves: Callable[[Formula], bool],
          inside: Callable[[Formula], Formula]) -> Formula | None:
    """``g``, a chain of ``&`` or ``|``, with the operands ``moves`` picks kept and
    ``inside`` applied to the chain of the others (in the place of the first of them);
    None if none or all of them move."""
    parts = _chain(g)
    stay = [p for p in parts if not moves(p)]
    if len(stay) == len(parts) or not stay:
        return None
    first = next(i for i, p in enumerate(parts) if not moves(p))
    kept = [p for i, p in enumerate(parts) if i == first or moves(p)]
    kept[kept.index(parts[first])] = inside(_join(g.op, stay))
    return _boolean(g.op, kept)


def _unary(op: Op, a: Formula) -> Formula:
    if op is Op.NOT:
        return _make(op, a)
    e, u = classes(a)
    if (op is Op.F and e) or (op is Op.G and u) or (op is Op.X and e and u):
        return a
    if op is not Op.X and a.op is Op.X:  # F X b = X F b, G X b = X G b
        return _unary(Op.X, _unary(op, a.args[0]))
    if (op, a.op) in ((Op.G, Op.F), (Op.F, Op.G)):  # GF b = FG b = b's limit, if it has one
        got = _limit(a.args[0])
        if got is not None:
            return got
    if (op, a.op) in _UNTIL_UNDER:  # G(x W y) = G(x | y), G(x U y) = G(x | y) & GF y, duals
        x, y = a.args
        inner = _unary(op, _boolean(Op.OR if op is Op.G else Op.AND, [x, y]))
        if a.op in (Op.W, Op.M):
            return inner
        recur = _unary(op, _unary(Op.F if op is Op.G else Op.G, y))
        return _boolean(Op.AND if op is Op.G else Op.OR, [inner, recur])
    if a.op in _BOOLEAN:  # a suspendable operand leaves; universal ones leave G over &
        moves = (lambda p: classes(p)[1]) if (op, a.op) == (Op.G, Op.AND) else _suspendable
        got = _pull(a, moves, lambda rest: _unary(op, rest))
        if got is not None:
            return got
    return _make(op, a)


_COMBINE = frozenset({Op.AND, Op.OR, Op.XOR, Op.EQUIV})


def _limit(b: Formula) -> Formula | None:
    """For a Boolean combination ``b`` of universal and eventual formulas: what ``b`` is
    at every position from some point on (so ``GF b = FG b`` is it), with each universal
    operand ``u`` replaced by ``F u`` (true from its first position on) and each eventual
    ``e`` by ``G e`` (true up to its last); None for other formulas (an atom, a temporal
    operator over them) and for a single operand (``GF u = F u`` needs no rule)."""
    if b.op not in _COMBINE:
        return None
    args = []
    for a in b.args:
        e, u = classes(a)
        if a.op in _COMBINE:
            a = _limit(a)
            if a is None:
                return None
        elif u and not e:
            a = _unary(Op.F, a)
        elif e and not u:
            a = _unary(Op.G, a)
        elif not (e and u):
            return None
        args.append(a)
    if b.op in _BOOLEAN:
        return _boolean(b.op, args)
    return _exclusive(b.op, *args)


def _binary(op: Op, a: Formula, b: Formula) -> Formula:
    e, u = classes(b)
    if op is Op.U and (e or implies(a, b)):
        return b  # a U e = e; a U b = b when a implies b
    if op is Op.R and (u or implies(b, a)):
        return b
    if (op is Op.W and implies(a, b)) or (op is Op.M and implies(b, a)):
        return b
    # a suspendable operand of b leaves: a U (x op s) = (a U x) op s for & and |;
    # a R likewise; a W (x | s) = (a W x) | s; a M (x & s) = (a M x) & s
    kinds = {Op.U: _BOOLEAN, Op.R: _BOOLEAN, Op.W: {Op.OR}, Op.M: {Op.AND}}[op]
    if b.op in kinds:
        got = _pull(b, _suspendable, lambda rest: _binary(op, a, rest))
        if got is not None:
            return got
    return _make(op, a, b)


def _boolean(op: Op, parts: list[Formula]) -> Formula:
    """A chain of ``op`` over ``parts`` without the operands another one makes redundant:
    in a disjunction one that implies another, in a conjunction one implied by another
    (in chains of at most :data:`MAX_OPERANDS`)."""
    flat = [q for p in parts for q in (_chain(p) if p.op is op else [p])]
    if len(flat) > MAX_OPERANDS:
        return _join(op, flat)
    flat = _in_context(op, flat)
    kept: list[Formula] = []
    for q in flat:
        if op is Op.OR:
            if any(implies(q, k) for k in kept):
                continue
            kept = [k for k in kept if not implies(k, q)]
        else:
            if any(implies(k, q) for k in kept):
                continue
            kept = [k for k in kept if not implies(q, k)]
        kept.append(q)
    return _join(op, kept)


def _in_context(op: Op, flat: list[Formula]) -> list[Formula]:
    """The operands of a conjunction (``op`` AND) or disjunction, each non-suspendable one
    simplified where the suspendable ones decide its subformulas: a suspendable formula
    holds at every position or at none, so beside a conjunct ``s`` a subformula that
    ``s`` implies is true and one whose negation it implies is false (``G(a | G c) &
    GF !c = G a & GF !c``); beside a disjunct ``s`` the same holds of ``!s``."""
    facts = [p if op is Op.AND else _dual(p) for p in flat if _suspendable(p)]
    if not facts or len(facts) == len(flat):
        return flat
    out = []
    for p in flat:
        if not _suspendable(p):
            q = _assume(p, tuple(facts))
            p = p if q is p else reduce(q)
        out.append(p)
    return out


@lru_cache(maxsize=1 << 16)
def _assume(f: Formula, facts: tuple[Formula, ...]) -> Formula:
    """``f`` with the subformulas that `facts` (true at every position) decide replaced by
    their value."""
    if f.op is Op.TRUE or f.op is Op.FALSE:
        return f
    if any(implies(s, f) for s in facts):
        return TRUE
    if any(implies(s, _dual(f)) for s in facts):
        return FALSE
    if not f.args:
        return f
    return _make(f.op, *(_assume(a, facts) for a in f.args))


@lru_cache(maxsize=1 << 16)
def implies(p: Formula, q: Formula) -> bool:
    """Whether ``p`` implies ``q`` by a syntactic argument (sound, not complete)."""
    if p in (q, FALSE) or q == TRUE:
        return True
    if p.op is Op.OR:
        return implies(p.args[0], q) and implies(p.args[1], q)
    if q.op is Op.AND:
        return implies(p, q.args[0]) and implies(p, q.args[1])
    if p.op is Op.AND and (implies(p.args[0], q) or implies(p.args[1], q)):
        return True
    if q.op is Op.OR and (implies(p, q.args[0]) or implies(p, q.args[1])):
        return True
    if p.op is Op.G and implies(p.args[0], q):  # G a implies a
        return True
    if q.op is Op.F and implies(p, q.args[0]):  # a implies F a
        return True
    if q.op in (Op.U, Op.W) and implies(p, q.args[1]):  # b implies a U b, a W b
        return True
    if p.op in (Op.R, Op.M) and implies(p.args[1], q):  # a R b, a M b imply b
        return True
    if p.op is q.op and p.op in (Op.X, Op.F, Op.G):  # monotone
        return implies(p.args[0], q.args[0])
    return False
