"""Parse LTL text in Spot's syntax into a `Formula` (lark's LALR parser, `lalr`).

Precedence, lowest first, as in Spot's parser: `->` `<->` (right-associative), `|`, `xor`,
`&`, Wring's `*` (an `&`), `U` `R` `W` `M` (right-associative), then the prefix operators
`!`, `X`, `F`, `G` and the bounded `X[n]`, `F[n..m]`, `G[n..m]`, `F[n..]`, `G[n..]`, which
bind tighter than every binary operator (`F a U b` is `(F a) U b`). Bounded operators are
expanded as Spot does: `X[n] f` is n nested X, `F[n..m] f` is
`X^n (f | X(f | … X f))` with m - n + 1 copies of f, `G[n..m] f` the same with `&`, and
`F[n..] f`, `G[n..] f` are `X^n F f`, `X^n G f`. `&` and `|` chains are left-nested.

lark is imported, and the grammar built, on the first parse, not when the package is
imported (start-up time of the command line).
"""

from __future__ import annotations

from .formula import Formula

__all__ = ["MAX_DEPTH", "parse"]

MAX_DEPTH = 100
"""Levels of nesting in the text: parentheses and the right operands of right-associative
operators. Chains of `&`, `|` (any length) and runs of prefix operators are read without
nesting, so they take none."""


def parse(text: str) -> Formula:
    """Parse `text` (Spot's LTL syntax); raise `LTLSyntaxError` with the position if invalid."""
    from . import lalr

    return lalr.parse(text, MAX_DEPTH)
