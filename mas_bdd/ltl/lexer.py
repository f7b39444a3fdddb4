"""Spot's lexical rules for LTL: tokens, and which words are atoms and which operators.

What Spot's lexer does, in our words (Spot's `scantl.ll`; the rules that matter here):

* Where a formula may start (at the beginning, after an operator or `(`), a word is read
  by longest match, and on a tie an operator or constant wins over an atom. An atom may
  not start with `F`, `G` or `X` unless a digit follows (`F1` is an atom, `Fab` is `F ab`,
  `GFa` is `G F a`), so such a letter is a prefix operator by itself; `true`, `false`
  (any case), `xor`, `U`, `R`, `V`, `W`, `M` and `first_match` alone are operators or
  constants (`xor2`, `Ub` are atoms).
* After an operand (an atom or `)`) only a binary operator can follow; there a word
  starting with `U`, `R`, `V`, `W` or `M` is that operator (`a Ub` is `a U b`).
* After a constant the lexer is back in the first state (`true Ub` is two operands).
* `F[n..m]`, `G[n..m]`, `F[n..]`, `G[n..]`, `X[n]`: the bracket right after the letter
  opens a bound (`X[]a` is `X G a`, as `[]` is `G`). The separator may be `..`, `,`, `:`
  or `to`, an open end `$` or `inf`; a closing `!]` asks for a strong next, which on
  infinite words is the same as `X`.
* Atoms can be double-quoted (`"F a"`, with `\\` escapes).

Tokens of SEREs and PSL (`{`, `;`, `[*`, `|->`, `##`, `first_match`, ...) are recognised
only to refuse them by name.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from .errors import LTLSyntaxError
from .formula import Op

__all__ = ["MAX_BOUND", "Kind", "Token", "tokens"]

MAX_BOUND = 1000
"""Largest bound of X[n], F[n..m], G[n..m]: they expand into nests of X linear in it."""


class Kind(Enum):
    CONST = "constant"
    ATOM = "atom"
    PREFIX = "prefix operator"
    BOUNDED = "bounded operator"
    BINARY = "binary operator"
    LPAR = "'('"
    RPAR = "')'"
    END = "end of formula"


@dataclass(frozen=True)
class Token:
    """`kind`, its text, its offset in the source; `op` for operators and constants
    (Op.TRUE/Op.FALSE), `name` for atoms, `bounds` (low, high or None) for bounded ones."""

    kind: Kind
    text: str
    pos: int
    op: Op | None = None
    name: str = ""
    bounds: tuple[int, int | None] = (0, 0)


# Symbols, longest first where one is a prefix of another. Spot's Unicode spellings too.
_SYMBOLS: list[tuple[str, Kind, Op | None]] = [
    ("<-->", Kind.BINARY, Op.EQUIV), ("<->", Kind.BINARY, Op.EQUIV),
    ("<=>", Kind.BINARY, Op.EQUIV), ("-->", Kind.BINARY, Op.IMPLIES),
    ("->", Kind.BINARY, Op.IMPLIES), ("=>", Kind.BINARY, Op.IMPLIES),
    ("&&", Kind.BINARY, Op.AND), ("/\\", Kind.BINARY, Op.AND),
    ("||", Kind.BINARY, Op.OR), ("\\/", Kind.BINARY, Op.OR),
    ("[]", Kind.PREFIX, Op.G), ("<>", Kind.PREFIX, Op.F), ("()", Kind.PREFIX, Op.X),
    ("&", Kind.BINARY, Op.AND), ("*", Kind.BINARY, None),  # Wring's `*`: an `&` of its own level
    ("|", Kind.BINARY, Op.OR), ("+", Kind.BINARY, Op.OR), ("^", Kind.BINARY, Op.XOR),
    ("!", Kind.PREFIX, Op.NOT), ("~", Kind.PREFIX, Op.NOT),
    ("(", Kind.LPAR, None), (")", Kind.RPAR, None),
    ("¬", Kind.PREFIX, Op.NOT), ("∧", Kind.BINARY, Op.AND), ("∩", Kind.BINARY, Op.AND),
    ("∨", Kind.BINARY, Op.OR), ("∪", Kind.BINARY, Op.OR), ("⊕", Kind.BINARY, Op.XOR),
    ("→", Kind.BINARY, Op.IMPLIES), ("⟶", Kind.BINARY, Op.IMPLIES),
    ("⇒", Kind.BINARY, Op.IMPLIES), ("⟹", Kind.BINARY, Op.IMPLIES),
    ("↔", Kind.BINARY, Op.EQUIV), ("⇔", Kind.BINARY, Op.EQUIV),
    ("□", Kind.PREFIX, Op.G), ("⬜", Kind.PREFIX, Op.G), ("◻", Kind.PREFIX, Op.G),
    ("◇", Kind.PREFIX, Op.F), ("⋄", Kind.PREFIX, Op.F), ("♢", Kind.PREFIX, Op.F),
    ("○", Kind.PREFIX, Op.X), ("◯", Kind.PREFIX, Op.X),
]
# SERE and PSL symbols (checked before the symbols above: `[]->` is not `[]` then `->`).
_SERE = ("[]->", "[]=>", "<>->", "<>=>", "<>+>", "<>=+>", "|->", "|=>", "[*", "[+]", "[=",
         "[->", "[:*", "[:+]", "##", "{", "}", ";", ":", "↦", "⤇")
_WORD_OPS = {"xor": Op.XOR, "U": Op.U, "R": Op.R, "V": Op.R, "W": Op.W, "M": Op.M}
_NOT_AFTER_OPERAND = frozenset("FGXURVWM")  # letters an atom cannot start with there
_PREFIX_LETTERS = {"F": Op.F, "G": Op.G, "X": Op.X}
_WORD = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.")
SERE_MESSAGE = "SEREs are not supported (LTL only)"


def tokens(text: str) -> list[Token]:
    """The tokens of `text`, ending with an END token; LTLSyntaxError on bad input."""
    return _Lexer(text).run()


def position(text: str, pos: int) -> tuple[int, int]:
    """1-based (line, column) of offset `pos`."""
    line = text.count("\n", 0, pos) + 1
    return line, pos - (text.rfind("\n", 0, pos) + 1) + 1


def fail(text: str, pos: int, message: str) -> LTLSyntaxError:
    return LTLSyntaxError(text, *position(text, pos), message)


class _Lexer:
    def __init__(self, text: str) -> None:
        self.text = text
        self.i = 0
        self.after_operand = False  # Spot's `not_prop` state

    def run(self) -> list[Token]:
        out = []
        while True:
            tok = self.next()
            out.append(tok)
            if tok.kind is Kind.END:
                return out
            self.after_operand = tok.kind in (Kind.ATOM, Kind.RPAR)

    def skip_blanks(self) -> None:
        text, i = self.text, self.i
        while i < len(text) and text[i].isspace():
            i += 1
        self.i = i

    def next(self) -> Token:
        self.skip_blanks()
        text, i = self.text, self.i
        if i == len(text):
            return Token(Kind.END, "", i)
        for sym in _SERE:
            if text.startswith(sym, i):
                raise fail(text, i, f"{SERE_MESSAGE}: `{sym}`")
        for sym, kind, op in _SYMBOLS:
            if text.startswith(sym, i):
                self.i = i + len(sym)
                return Token(kind, sym, i, op)
        c = text[i]
        if c == '"':
            return self.quoted()
        if c in "01":
            self.i = i + 1
            return Token(Kind.CONST, c, i, Op.TRUE if c == "1" else Op.FALSE)
        if c in _WORD and not c.isdigit():
            return self.word()
        raise fail(text, i, f"unexpected character {c!r}")

    def word(self) -> Token:
        text, start = self.text, self.i
        end = start
        while end < len(text) and text[end] in _WORD:
            end += 1
        run = text[start:end]
        if self.after_operand:
            if run[0] in _NOT_AFTER_OPERAND and run[0] not in _PREFIX_LETTERS:
                self.i = start + 1
                return Token(Kind.BINARY, run[0], start, _WORD_OPS[run[0]])
            if run == "xor":
                self.i = end
                return Token(Kind.BINARY, run, start, Op.XOR)
            # any other word here is an operand after an operand: a syntax error the
            # parser reports at this token; read it the way the first state would.
        for name, value in (("true", Op.TRUE), ("false", Op.FALSE)):
            if run[:len(name)].lower() == name and (
                    len(run) == len(name) or run[0] in _PREFIX_LETTERS):
                self.i = start + len(name)
                return Token(Kind.CONST, text[start:self.i], start, value)
        if run[0] in _PREFIX_LETTERS and not (len(run) > 1 and run[1].isdigit()):
            self.i = start + 1
            return self.prefix_letter(run[0], start)
        self.i = end
        if run in _WORD_OPS:
            return Token(Kind.BINARY, run, start, _WORD_OPS[run])
        if run == "first_match":
            raise fail(text, start, f"{SERE_MESSAGE}: `first_match`")
        return Token(Kind.ATOM, run, start, name=run)

    def prefix_letter(self, letter: str, start: int) -> Token:
        """F, G or X, and its bound if a `[` (not `[]`) follows."""
        op = _PREFIX_LETTERS[letter]
        self.skip_blanks()
        text, i = self.text, self.i
        if not text.startswith("[", i) or text.startswith("[]", i):
            return Token(Kind.PREFIX, letter, start, op)
        if letter == "X" and text.startswith("[!]", i):  # strong next: X on infinite words
            self.i = i + 3
            return Token(Kind.PREFIX, text[start:self.i], start, op)
        if text.startswith("[*", i) or text.startswith("[=", i) or text.startswith("[+", i) \
                or text.startswith("[->", i) or text.startswith("[:", i):
            raise fail(text, i, f"{SERE_MESSAGE}: `{text[i:i + 2]}`")
        self.i = i + 1
        bounds = self.bounds(letter, start)
        return Token(Kind.BOUNDED, text[start:self.i], start, op, bounds=bounds)

    def bounds(self, letter: str, start: int) -> tuple[int, int | None]:
        """The inside of `[...]` after F, G or X, up to and including `]` or `!]`."""
        low = self.number(letter, start)
        self.skip_blanks()
        text = self.text
        high: int | None = low
        sep = next((s for s in ("..", ",", ":", "to") if text.startswith(s, self.i)), None)
        if sep is not None:
            if letter == "X":
                raise fail(text, self.i, "X[n] takes one bound (`X[3] a` is `X X X a`)")
            self.i += len(sep)
            self.skip_blanks()
            for word in ("$", "inf"):
                if text.startswith(word, self.i):
                    self.i += len(word)
                    high = None
                    break
            else:
                high = None if text.startswith(("]", "!]"), self.i) else \
                    self.number(letter, start)
            if high is not None and high < low:
                raise fail(text, start, f"{letter}[{low}..{high}]: the lower bound {low} is "
                           f"above the upper bound {high}")
        elif letter != "X":
            raise fail(text, start, f"{letter}[n..m] takes two bounds: write {letter}[{low}..m] "
                       f"or {letter}[{low}..] (unbounded)")
        self.skip_blanks()
        for close in ("]", "!]"):
            if text.startswith(close, self.i):
                self.i += len(close)
                return low, high
        raise fail(text, self.i, f"expected ']' to close the bound of {letter}[")

    def number(self, letter: str, start: int) -> int:
        self.skip_blanks()
        text, i = self.text, self.i
        j = i
        while j < len(text) and text[j].isdigit():
            j += 1
        if j == i:
            found = repr(text[i]) if i < len(text) else "the end of the formula"
            raise fail(text, i, f"a bound of {letter}[...] must be a whole number from 0 to "
                       f"{MAX_BOUND}, found {found}")
        value = int(text[i:j])
        if value > MAX_BOUND:
            raise fail(text, i, f"the bound {value} is over {MAX_BOUND} (bounded operators "
                       "expand into nests of X as deep as the bound)")
        self.i = j
        return value

    def quoted(self) -> Token:
        text, start = self.text, self.i
        out = []
        i = start + 1
        while i < len(text) and text[i] != '"':
            if text[i] == "\\" and i + 1 < len(text):
                i += 1
            out.append(text[i])
            i += 1
        if i == len(text):
            raise fail(text, start, "unclosed double quote")
        self.i = i + 1
        if not out:
            raise fail(text, start, "empty atom name")
        return Token(Kind.ATOM, text[start:self.i], start, name="".join(out))
