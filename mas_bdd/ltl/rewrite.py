"""Equivalence-preserving rewrites: negation normal form, light simplification, polarities."""

from __future__ import annotations

from enum import Enum
from functools import lru_cache

from .formula import FALSE, TRUE, Formula, Op

__all__ = ["Polarity", "ap_polarities", "balance", "height", "nnf", "simplify"]

_DUAL = {Op.AND: Op.OR, Op.OR: Op.AND, Op.X: Op.X, Op.F: Op.G, Op.G: Op.F,
         Op.U: Op.R, Op.R: Op.U, Op.W: Op.M, Op.M: Op.W}


def nnf(f: Formula, keep_xor: bool = False,
        memo: dict[tuple[Formula, bool], Formula] | None = None) -> Formula:
    """Negation normal form: `!` only on atoms; `->` expanded.

    Uses the dualities !X a = X !a, !F a = G !a, !(a U b) = !a R !b, !(a W b) = !a M !b
    and their converses. `<->` and `xor` are expanded into two cases, so nested
    equivalences grow exponentially; with `keep_xor` they stay (a negation turns one into
    the other, !(a xor b) = a <-> b, and their operands are normalised unnegated), so the
    size stays linear and the normal form of `!g` is the exact dual of that of `g`.
    `memo`, a dict kept by the caller, shares the work on common subformulas between calls
    (use one per value of `keep_xor`).
    """
    if memo is None:
        return _nnf_of(f, keep_xor)
    return _nnf(f, False, keep_xor, memo)


@lru_cache(maxsize=1 << 14)
def _nnf_of(f: Formula, keep_xor: bool) -> Formula:
    return _nnf(f, False, keep_xor, {})


def _nnf(f: Formula, negate: bool, keep: bool, memo: dict[tuple[Formula, bool], Formula]
         ) -> Formula:
    key = (f, negate)
    got = memo.get(key)
    if got is not None:
        return got
    op = f.op
    if op is Op.TRUE or op is Op.FALSE:
        got = f if not negate else (FALSE if op is Op.TRUE else TRUE)
    elif op is Op.AP:
        got = Formula(Op.NOT, (f,)) if negate else f
    elif op is Op.NOT:
        got = _nnf(f.args[0], not negate, keep, memo)
    elif op is Op.IMPLIES:
        a, b = f.args
        got = _nnf(Formula(Op.OR, (Formula(Op.NOT, (a,)), b)), negate, keep, memo)
    elif op is Op.EQUIV or op is Op.XOR:
        a, b = (_nnf(g, False, keep, memo) for g in f.args)
        if keep:
            flipped = Op.XOR if op is Op.EQUIV else Op.EQUIV
            got = Formula(flipped if negate else op, (a, b))
        else:
            na, nb = (_nnf(g, True, False, memo) for g in f.args)
            if (op is Op.EQUIV) == negate:  # a and b differ: (a & !b) | (!a & b)
                b, nb = nb, b
            got = Formula(Op.OR, (Formula(Op.AND, (a, b)), Formula(Op.AND, (na, nb))))
    else:
        got = Formula(_DUAL[op] if negate else op,
                      tuple(_nnf(a, negate, keep, memo) for a in f.args))
    memo[key] = got
    return got


@lru_cache(maxsize=1 << 14)
def balance(f: Formula) -> Formula:
    """The same formula with every chain of `&` and of `|` regrouped as a balanced tree
    (associativity), so that a chain of n operands is log2 n levels deep, not n: the
    recursive rewrites below then need a stack as deep as the formula's nesting only.
    Iterative, as the chains may be long; cached, as the translator starts with it."""
    out: dict[Formula, Formula] = {}
    parts: dict[Formula, list[Formula]] = {}
    stack = [(f, False)]
    while stack:
        g, ready = stack.pop()
        if g in out:
            continue
        if g not in parts:
            parts[g] = _chain(g) if g.op is Op.AND or g.op is Op.OR else list(g.args)
        if not ready:
            stack.append((g, True))
            stack.extend((h, False) for h in parts[g] if h not in out)
            continue
        new = [out[h] for h in parts[g]]
        if g.op is Op.AND or g.op is Op.OR:
            out[g] = _balanced(g.op, new)
        else:
            out[g] = Formula(g.op, tuple(new)) if new else g
    return out[f]


def _chain(g: Formula) -> list[Formula]:
    """The operands of the chain of g's operator that g heads, left to right."""
    operands, stack = [], [g]
    while stack:
        h = stack.pop()
        if h.op is g.op:
            stack.extend(reversed(h.args))
        else:
            operands.append(h)
    return operands


def _balanced(op: Op, operands: list[Formula]) -> Formula:
    level = operands
    while len(level) > 1:
        pairs = [Formula(op, (level[k], level[k + 1])) for k in range(0, len(level) - 1, 2)]
        level = pairs + level[len(level) - len(level) % 2:]
    return level[0]


@lru_cache(maxsize=1 << 14)
def height(f: Formula) -> int:
    """Levels of the syntax tree (iterative; cached, as the translator starts with it)."""
    levels: dict[Formula, int] = {}
    for g in f.subformulas():
        levels[g] = 1 + max((levels[a] for a in g.args), default=0)
    return levels[f]


def simplify(f: Formula) -> Formula:
    """Bottom-up sound rewriting: constant folding, idempotence, absorption of nested F/G.

    Examples: `X true = true`, `F F a = F a`, `G G a = G a`, `a & !a = false`,
    `true U b = F b`, `a W false = G a`, `F(a U b) = F b`. Preserves NNF.
    """
    if not f.args:
        return f
    return _simplified(f)


@lru_cache(maxsize=1 << 16)
def _simplified(f: Formula) -> Formula:
    """`simplify` of a non-leaf, remembered: formulas are hash-consed, so a repeated
    subformula (in obligations, names, the Master Theorem's substitutions) is one key."""
    return _make(f.op, tuple(simplify(a) for a in f.args))


def _is_negation(a: Formula, b: Formula) -> bool:
    return (a.op is Op.NOT and a.args[0] == b) or (b.op is Op.NOT and b.args[0] == a)


def _make(op: Op, args: tuple[Formula, ...]) -> Formula:
    """Build `op(args)` from simplified arguments, simplifying the new node."""
    if len(args) == 1:
        return _make_unary(op, args[0])
    a, b = args
    if op is Op.AND or op is Op.OR:
        unit, zero = (TRUE, FALSE) if op is Op.AND else (FALSE, TRUE)
        if zero in args or _is_negation(a, b):
            return zero
        if a in (unit, b):
            return b
        if b == unit:
            return a
    elif op is Op.IMPLIES:
        if a == TRUE:
            return b
        if a in (FALSE, b) or b == TRUE:
            return TRUE
        if b == FALSE:
            return _make_unary(Op.NOT, a)
    elif op is Op.EQUIV or op is Op.XOR:
        positive = TRUE if op is Op.EQUIV else FALSE
        if a == b:
            return positive
        for c, d in ((a, b), (b, a)):
            if c in (TRUE, FALSE):
                return d if c == positive else _make_unary(Op.NOT, d)
    elif a == b and op in (Op.U, Op.R, Op.W, Op.M):
        return a
    else:
        return _make_temporal(op, a, b)
    return Formula(op, args)


# Binary temporal operator with a constant argument: (op, constant on the right?, constant)
# -> result in terms of the other argument x.
_CONSTANT_RULES = {
    (Op.U, True, TRUE): "true", (Op.U, True, FALSE): "false",
    (Op.U, False, TRUE): "F x", (Op.U, False, FALSE): "x",
    (Op.R, True, TRUE): "true", (Op.R, True, FALSE): "false",
    (Op.R, False, TRUE): "x", (Op.R, False, FALSE): "G x",
    (Op.W, True, TRUE): "true", (Op.W, True, FALSE): "G x",
    (Op.W, False, TRUE): "true", (Op.W, False, FALSE): "x",
    (Op.M, True, TRUE): "F x", (Op.M, True, FALSE): "false",
    (Op.M, False, TRUE): "x", (Op.M, False, FALSE): "false",
}


def _make_temporal(op: Op, a: Formula, b: Formula) -> Formula:
    if b in (TRUE, FALSE):
        rule, x = _CONSTANT_RULES[(op, True, b)], a
    elif a in (TRUE, FALSE):
        rule, x = _CONSTANT_RULES[(op, False, a)], b
    else:
        return Formula(op, (a, b))
    if rule in ("true", "false"):
        return TRUE if rule == "true" else FALSE
    if rule == "x":
        return x
    return _make_unary(Op.F if rule == "F x" else Op.G, x)


def _make_unary(op: Op, a: Formula) -> Formula:
    if op is Op.NOT:
        if a.op is Op.NOT:
            return a.args[0]
        if a in (TRUE, FALSE):
            return FALSE if a == TRUE else TRUE
        return Formula(op, (a,))
    if a in (TRUE, FALSE):
        return a
    if op is Op.F and a.op in (Op.F, Op.U):
        return _make_unary(Op.F, a.args[-1])  # F F b = F b, F(a U b) = F b
    if op is Op.G and a.op in (Op.G, Op.R):
        return _make_unary(Op.G, a.args[-1])  # G G b = G b, G(a R b) = G b
    if {op, a.op} == {Op.F, Op.G} and a.args[0].op is op:
        return a  # F G F b = G F b, G F G b = F G b
    return Formula(op, (a,))


class Polarity(Enum):
    """How an atom occurs in the negation normal form of a formula."""

    POSITIVE = "positive"
    NEGATIVE = "negative"
    BOTH = "both"


def ap_polarities(f: Formula) -> dict[str, Polarity]:
    """For each atom of `f`: whether it occurs negated, unnegated, or both ways in `nnf(f)`."""
    seen: dict[str, set[bool]] = {}

    def walk(g: Formula, negated: bool) -> None:
        if g.op is Op.AP:
            seen.setdefault(g.name, set()).add(negated)
        for a in g.args:
            walk(a, g.op is Op.NOT)

    walk(nnf(f), False)
    kinds = {
        frozenset({False}): Polarity.POSITIVE,
        frozenset({True}): Polarity.NEGATIVE,
        frozenset({False, True}): Polarity.BOTH,
    }
    return {name: kinds[frozenset(s)] for name, s in seen.items()}
