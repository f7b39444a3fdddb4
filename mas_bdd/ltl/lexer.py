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

The tokens are lark's, typed by the terminals that `ltl.lark` declares, for lark's LALR
parser (`lalr`). lark's own lexers cannot apply these rules: its contextual lexer picks
terminals by what the parser expects next, but after a constant Spot's lexer is back in
the first state whatever the parser expects.
"""

from __future__ import annotations

import re

from lark import Token as _LarkToken

from .errors import LTLSyntaxError

__all__ = ["MAX_BOUND", "Token", "fail", "tokens"]

MAX_BOUND = 1000
"""Largest bound of X[n], F[n..m], G[n..m]: they expand into nests of X linear in it."""


class Token(_LarkToken):
    """A lark token (`type` a terminal of `ltl.lark`, the source text, `start_pos`), with an
    atom's `name` (quotes and escapes removed) and a bounded operator's `bounds` (low, and
    high or None for unbounded: its letter X, F or G is the first character of the text)."""

    __slots__ = ("name", "bounds")


def _token(kind: str, text: str, pos: int, name: str = "",
           bounds: tuple[int, int | None] = (0, 0)) -> Token:
    # lark's fields set here, as `Token(kind, text, pos)` would: lark's constructor is
    # two Python calls (it checks for a deprecated keyword), a noticeable part of a parse
    tok = str.__new__(Token, text)
    tok.type, tok.value, tok.start_pos = kind, text, pos
    tok.line = tok.column = tok.end_line = tok.end_column = tok.end_pos = None
    tok.name = name
    tok.bounds = bounds
    return tok


# Symbols and their terminals, longest first where one is a prefix of another. Spot's
# Unicode spellings too.
_SYMBOLS: list[tuple[str, str]] = [
    ("<-->", "_EQUIV"), ("<->", "_EQUIV"), ("<=>", "_EQUIV"), ("-->", "_IMPLIES"),
    ("->", "_IMPLIES"), ("=>", "_IMPLIES"), ("&&", "_AND"), ("/\\", "_AND"),
    ("||", "_OR"), ("\\/", "_OR"), ("[]", "_G"), ("<>", "_F"), ("()", "_X"),
    ("&", "_AND"), ("*", "_STAR"),  # Wring's `*`: an `&` of its own level
    ("|", "_OR"), ("+", "_OR"), ("^", "_XOR"), ("!", "_NOT"), ("~", "_NOT"),
    ("(", "_LPAR"), (")", "_RPAR"),
    ("¬", "_NOT"), ("∧", "_AND"), ("∩", "_AND"), ("∨", "_OR"), ("∪", "_OR"), ("⊕", "_XOR"),
    ("→", "_IMPLIES"), ("⟶", "_IMPLIES"), ("⇒", "_IMPLIES"), ("⟹", "_IMPLIES"),
    ("↔", "_EQUIV"), ("⇔", "_EQUIV"), ("□", "_G"), ("⬜", "_G"), ("◻", "_G"),
    ("◇", "_F"), ("⋄", "_F"), ("♢", "_F"), ("○", "_X"), ("◯", "_X"),
]
# SERE and PSL symbols (checked before the symbols above: `[]->` is not `[]` then `->`).
_SERE = ("[]->", "[]=>", "<>->", "<>=>", "<>+>", "<>=+>", "|->", "|=>", "[*", "[+]", "[=",
         "[->", "[:*", "[:+]", "##", "{", "}", ";", ":", "↦", "⤇")
# Both lists by first character, in the order they are tried (terminal None: a SERE's).
_STARTING_WITH: dict[str, list[tuple[str, str | None]]] = {}
for _sym, _kind in [*((sym, None) for sym in _SERE), *_SYMBOLS]:
    _STARTING_WITH.setdefault(_sym[0], []).append((_sym, _kind))
_WORD_OPS = {"xor": "_XOR", "U": "_U", "R": "_R", "V": "_R", "W": "_W", "M": "_M"}
_NOT_AFTER_OPERAND = frozenset("FGXURVWM")  # letters an atom cannot start with there
_PREFIX_LETTERS = {"F": "_F", "G": "_G", "X": "_X"}
_OPERANDS = frozenset({"ATOM", "_RPAR"})  # after these, Spot's `not_prop` state
_WORD = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.")
_WORD_RUN = re.compile("[a-zA-Z0-9_.]+")
SERE_MESSAGE = "SEREs are not supported (LTL only)"


def tokens(text: str) -> list[Token]:
    """The tokens of `text` (all of them: a lexical error anywhere is reported before a
    syntax error); LTLSyntaxError on bad input."""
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
            if tok is None:
                return out
            out.append(tok)
            self.after_operand = tok.type in _OPERANDS

    def skip_blanks(self) -> None:
        text, i = self.text, self.i
        while i < len(text) and text[i].isspace():
            i += 1
        self.i = i

    def next(self) -> Token | None:
        """The next token, None at the end of the text."""
        self.skip_blanks()
        text, i = self.text, self.i
        if i == len(text):
            return None
        c = text[i]
        for sym, kind in _STARTING_WITH.get(c, ()):
            if text.startswith(sym, i):
                if kind is None:
                    raise fail(text, i, f"{SERE_MESSAGE}: `{sym}`")
                self.i = i + len(sym)
                return _token(kind, sym, i)
        if c == '"':
            return self.quoted()
        if c in "01":
            self.i = i + 1
            return _token("TRUE" if c == "1" else "FALSE", c, i)
        if c in _WORD and not c.isdigit():
            return self.word()
        raise fail(text, i, f"unexpected character {c!r}")

    def word(self) -> Token:
        text, start = self.text, self.i
        end = _WORD_RUN.match(text, start).end()  # a regex: `XXX…X a` rescans the run per X
        run = text[start:end]
        if self.after_operand:
            if run[0] in _NOT_AFTER_OPERAND and run[0] not in _PREFIX_LETTERS:
                self.i = start + 1
                return _token(_WORD_OPS[run[0]], run[0], start)
            if run == "xor":
                self.i = end
                return _token("_XOR", run, start)
            # any other word here is an operand after an operand: a syntax error the
            # parser reports at this token; read it the way the first state would.
        for name in ("true", "false"):
            if run[:len(name)].lower() == name and (
                    len(run) == len(name) or run[0] in _PREFIX_LETTERS):
                self.i = start + len(name)
                return _token(name.upper(), text[start:self.i], start)
        if run[0] in _PREFIX_LETTERS and not (len(run) > 1 and run[1].isdigit()):
            self.i = start + 1
            return self.prefix_letter(run[0], start)
        self.i = end
        if run in _WORD_OPS:
            return _token(_WORD_OPS[run], run, start)
        if run == "first_match":
            raise fail(text, start, f"{SERE_MESSAGE}: `first_match`")
        return _token("ATOM", run, start, name=run)

    def prefix_letter(self, letter: str, start: int) -> Token:
        """F, G or X, and its bound if a `[` (not `[]`) follows."""
        kind = _PREFIX_LETTERS[letter]
        self.skip_blanks()
        text, i = self.text, self.i
        if not text.startswith("[", i) or text.startswith("[]", i):
            return _token(kind, letter, start)
        if letter == "X" and text.startswith("[!]", i):  # strong next: X on infinite words
            self.i = i + 3
            return _token(kind, text[start:self.i], start)
        if text.startswith("[*", i) or text.startswith("[=", i) or text.startswith("[+", i) \
                or text.startswith("[->", i) or text.startswith("[:", i):
            raise fail(text, i, f"{SERE_MESSAGE}: `{text[i:i + 2]}`")
        self.i = i + 1
        bounds = self.bounds(letter, start)
        return _token("BOUNDED", text[start:self.i], start, bounds=bounds)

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
        return _token("ATOM", text[start:self.i], start, name="".join(out))
