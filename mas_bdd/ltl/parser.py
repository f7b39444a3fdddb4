"""Parse LTL text in Spot's syntax into a `Formula` (precedence climbing over `lexer`).

Precedence, lowest first, as in Spot's parser: `->` `<->` (right-associative), `|`, `xor`,
`&`, Wring's `*` (an `&`), `U` `R` `W` `M` (right-associative), then the prefix operators
`!`, `X`, `F`, `G` and the bounded `X[n]`, `F[n..m]`, `G[n..m]`, `F[n..]`, `G[n..]`, which
bind tighter than every binary operator (`F a U b` is `(F a) U b`). Bounded operators are
expanded as Spot does: `X[n] f` is n nested X, `F[n..m] f` is
`X^n (f | X(f | … X f))` with m - n + 1 copies of f, `G[n..m] f` the same with `&`, and
`F[n..] f`, `G[n..] f` are `X^n F f`, `X^n G f`. `&` and `|` chains are left-nested.
"""

from __future__ import annotations

from . import formula as fm
from .errors import LTLSyntaxError
from .formula import Formula, Op
from .lexer import Kind, Token, fail, tokens

__all__ = ["MAX_DEPTH", "parse"]

MAX_DEPTH = 100
"""Levels of nesting in the text: parentheses and the right operands of right-associative
operators. Chains of `&`, `|` (any length) and runs of prefix operators are read without
nesting, so they take none."""

_STAR = "*"  # Wring's conjunction, one level above `&`
_LEVEL = {Op.IMPLIES: 0, Op.EQUIV: 0, Op.OR: 1, Op.XOR: 2, Op.AND: 3, _STAR: 4,
          Op.U: 5, Op.R: 5, Op.W: 5, Op.M: 5}
_RIGHT = frozenset({0, 5})
_UNARY = {Op.NOT: fm.neg, Op.X: fm.next_, Op.F: fm.eventually, Op.G: fm.always}


def parse(text: str) -> Formula:
    """Parse `text` (Spot's LTL syntax); raise `LTLSyntaxError` with the position if invalid."""
    return _Parser(text).formula()


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.toks = tokens(text)
        self.i = 0
        self.nesting = 0  # parentheses and right-associative operands open

    def peek(self) -> Token:
        return self.toks[self.i]

    def take(self) -> Token:
        tok = self.toks[self.i]
        self.i += 1
        return tok

    def formula(self) -> Formula:
        f = self.binary(0)
        tok = self.peek()
        if tok.kind is not Kind.END:
            raise self.unexpected(tok, "expected the end of the formula" if tok.kind in
                                  (Kind.RPAR,) else "expected a binary operator")
        return f

    def binary(self, least: int) -> Formula:
        left = self.unary()
        while True:
            tok = self.peek()
            if tok.kind is not Kind.BINARY:
                return left
            level = _LEVEL[tok.op if tok.op is not None else _STAR]
            if level < least:
                return left
            self.take()
            if level in _RIGHT:
                self.enter(tok)
                right = self.binary(level)
                self.nesting -= 1
            else:
                right = self.binary(level + 1)
            op = Op.AND if tok.op is None else tok.op
            left = Formula(op, (left, right))

    def enter(self, tok: Token) -> None:
        self.nesting += 1
        if self.nesting > MAX_DEPTH:
            raise fail(self.text, tok.pos, f"the formula is nested more than {MAX_DEPTH} "
                       "levels deep (parentheses, and right operands of ->, <->, U, R, W, "
                       "M; chains of & or | take no level)")

    def unary(self) -> Formula:
        """A run of prefix operators and the operand they apply to (no recursion along the
        run)."""
        prefix: list[Token] = []
        while self.peek().kind in (Kind.PREFIX, Kind.BOUNDED):
            prefix.append(self.take())
        tok = self.take()
        if tok.kind is Kind.ATOM:
            f = fm.ap(tok.name)
        elif tok.kind is Kind.CONST:
            f = fm.TRUE if tok.op is Op.TRUE else fm.FALSE
        elif tok.kind is Kind.LPAR:
            self.enter(tok)
            f = self.binary(0)
            self.nesting -= 1
            close = self.take()
            if close.kind is not Kind.RPAR:
                raise self.unexpected(close, "expected ')'")
        else:
            raise self.unexpected(tok, "expected a formula")
        for p in reversed(prefix):
            f = _UNARY[p.op](f) if p.kind is Kind.PREFIX else _bounded(p.op, *p.bounds, f)
        return f

    def unexpected(self, tok: Token, expected: str) -> LTLSyntaxError:
        if tok.kind is Kind.END:
            body = self.text.rstrip()
            return fail(self.text, len(body), f"unexpected end of formula, {expected}")
        return fail(self.text, tok.pos, f"unexpected {tok.text!r}, {expected}")


def _bounded(op: Op, low: int, high: int | None, f: Formula) -> Formula:
    """X[low] f, F[low..high] f or G[low..high] f (high None: unbounded) expanded over X."""
    if op is Op.X:
        g = f
    elif high is None:
        g = _UNARY[op](f)
    else:
        join = Op.OR if op is Op.F else Op.AND
        g = f
        for _ in range(high - low):
            g = Formula(join, (f, fm.next_(g)))
    for _ in range(low):
        g = fm.next_(g)
    return g
