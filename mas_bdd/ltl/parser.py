"""Parse LTL text in Spot's syntax into a `Formula` (lark, LALR)."""

from __future__ import annotations

from functools import cache
from importlib import resources

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from . import formula as fm
from .errors import LTLSyntaxError
from .formula import Formula

__all__ = ["MAX_DEPTH", "parse"]

MAX_DEPTH = 100  # syntax-tree levels; the translator recurses along them (5 frames each)


class _Spot(Exception):
    """Raised inside the transformer; carries the offending token."""

    def __init__(self, token: Token, message: str) -> None:
        super().__init__(message)
        self.token = token
        self.message = message


@v_args(inline=True)
class _ToFormula(Transformer):
    def ident(self, tok: Token) -> Formula:
        lowered = tok.value.lower()
        if lowered in ("true", "false"):
            return fm.TRUE if lowered == "true" else fm.FALSE
        if fm.needs_quotes(tok.value):
            # Only Spot's prefix rule can fire here: the lexer already split off keywords.
            spot = _spot_reading(tok.value)
            raise _Spot(
                tok,
                f"`{tok.value}` is ambiguous: Spot reads it as `{spot}`; write `{spot}` "
                f'for the operators or `"{tok.value}"` for an atom',
            )
        return fm.ap(tok.value)

    def op_run(self, tok: Token, f: Formula) -> Formula:
        unary = {"F": fm.eventually, "G": fm.always, "X": fm.next_}
        for op in reversed(tok.value):
            f = unary[op](f)
        return f

    def quoted(self, tok: Token) -> Formula:
        name = _unescape(tok.value[1:-1])
        if not name:
            raise _Spot(tok, "empty atom name")
        return fm.ap(name)

    def const(self, tok: Token) -> Formula:
        return fm.TRUE if tok.value == "1" else fm.FALSE

    not_ = staticmethod(fm.neg)
    next_ = staticmethod(fm.next_)
    eventually = staticmethod(fm.eventually)
    always = staticmethod(fm.always)
    and_ = staticmethod(fm.conj)
    or_ = staticmethod(fm.disj)
    xor = staticmethod(fm.xor)
    implies = staticmethod(fm.implies)
    equiv = staticmethod(fm.equiv)
    until = staticmethod(fm.until)
    release = staticmethod(fm.release)
    weak_until = staticmethod(fm.weak_until)
    strong_release = staticmethod(fm.strong_release)

    def start(self, f: Formula) -> Formula:
        return f


def _spot_reading(name: str) -> str:
    """How Spot splits an identifier with leading F/G/X (not followed by a digit)."""
    ops = []
    while len(name) > 1 and name[0] in "FGX" and not name[1].isdigit():
        ops.append(name[0])
        name = name[1:]
    return " ".join([*ops, name])


def _unescape(body: str) -> str:
    out, chars = [], iter(body)
    for c in chars:
        out.append(next(chars) if c == "\\" else c)
    return "".join(out)


@cache
def _parser() -> Lark:
    grammar = resources.files(__package__).joinpath("ltl.lark").read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", transformer=_ToFormula(), maybe_placeholders=False)


def parse(text: str) -> Formula:
    """Parse `text` (Spot's LTL syntax); raise `LTLSyntaxError` with the position if invalid.

    The error is raised outside the handler, so it holds no lark exception as context
    (which would drag the parser into pickles of it, e.g. when tblib is installed).
    """
    try:
        f = _parser().parse(text)
        depth = _depth(f)
        if depth <= MAX_DEPTH:
            return f
        found = (1, 1, f"the formula is nested {depth} levels deep, and at most {MAX_DEPTH} "
                 "are supported (a chain of & or | takes one level per operand: group "
                 "long chains in parentheses)")
    except _Spot as e:
        found = (e.token.line, e.token.column, e.message)
    except UnexpectedInput as e:
        found = _describe(text, e)
    raise LTLSyntaxError(text, *found)


def _depth(f: Formula) -> int:
    """Levels of the syntax tree, counted without recursion (shared subformulas once)."""
    depth, level = 0, {f}
    while level:
        depth += 1
        level = {a for g in level for a in g.args}
    return depth


def _describe(text: str, e: UnexpectedInput) -> tuple[int, int, str]:
    if isinstance(e, UnexpectedCharacters):
        return e.line, e.column, f"unexpected character {text[e.pos_in_stream]!r}"
    if isinstance(e, UnexpectedToken) and e.token.type != "$END":
        return e.line, e.column, f"unexpected {e.token.value!r}, {_expected(e.expected)}"
    # End of input: point just past the last non-blank character.
    expected = getattr(e, "expected", set())
    body = text.rstrip()
    line = body.count("\n") + 1
    column = len(body) - (body.rfind("\n") + 1) + 1
    return line, column, f"unexpected end of formula, {_expected(expected)}"


def _expected(names: set[str]) -> str:
    # LALR merges look-ahead sets, so only these cases can be told apart reliably.
    if "IDENT" in names:
        return "expected a formula"
    if names == {"RPAR"}:
        return "expected ')'"
    if names == {"$END"}:
        return "expected the end of the formula"
    return "expected a binary operator"
