"""lark's LALR parser for LTL in Spot's syntax: the grammar `ltl.lark` over the tokens of
`lexer`, reduced straight to hash-consed `Formula` nodes (no parse tree is built, and
nothing recurses: lark's LALR parser keeps its stack in a list, and chains of binary
operators are nested by precedence in a loop), and its error messages.

Importing this module imports lark; the grammar's tables are built (or loaded from the
user's cache, ``$XDG_CACHE_HOME/mas_bdd``) on the first parse and kept.
"""

from __future__ import annotations

import hashlib
import os
import sys
import threading
from collections.abc import Callable, Iterator
from functools import cache
from importlib import resources
from pathlib import Path

from lark import Lark, Transformer
from lark.exceptions import UnexpectedToken
from lark.lexer import Lexer

from mas_bdd.files import atomic_open

from . import formula as fm
from .formula import Formula, Op
from .lexer import Token, fail, tokens

__all__ = ["parse"]

_Reduce = Callable[["_ToFormula", list], Formula]


class _TooDeep(Exception):
    """Raised while parsing at the token that opens one level too many."""

    def __init__(self, pos: int) -> None:
        super().__init__(pos)
        self.pos = pos


class _Nesting(threading.local):
    """The most levels this thread's parse allows."""

    limit = 0


_nesting = _Nesting()

# Binary operators: precedence (lowest first, as in Spot's parser) and operator; the
# levels of -> <-> and of U R W M are right-associative, the others fold left.
_BINARY = {"_IMPLIES": (0, Op.IMPLIES), "_EQUIV": (0, Op.EQUIV), "_OR": (1, Op.OR),
           "_XOR": (2, Op.XOR), "_AND": (3, Op.AND), "_STAR": (4, Op.AND),
           "_U": (5, Op.U), "_R": (5, Op.R), "_W": (5, Op.W), "_M": (5, Op.M)}
_RIGHT = frozenset({0, 5})


class _Tokens(Lexer):
    """lark's custom-lexer interface over `lexer.tokens`, counting levels: a `(` or a
    right-associative operator opens one once lark has shifted it (lark asks for the next
    token only then). A `)` closes its own and those of the operators inside it; an
    operator closes those of the right-associative operators of higher precedence before
    it (their right operand ends there: `a U b & c` is `(a U b) & c`). So the levels open
    are the parentheses and the right operands being read, as the nesting limit counts
    them."""

    def __init__(self, lexer_conf: object) -> None:
        pass

    def lex(self, data: str) -> Iterator[Token]:
        pending: list[list[int]] = [[]]  # per parenthesis: precedences of open operands
        depth, limit = 0, _nesting.limit
        for tok in tokens(data):  # the whole text first: lexical errors come first
            yield tok
            kind = tok.type
            if kind == "_LPAR":
                pending.append([])
            elif kind == "_RPAR":
                if len(pending) > 1:
                    depth -= 1 + len(pending.pop())
                continue
            elif kind in _BINARY:
                level, inside = _BINARY[kind][0], pending[-1]
                while inside and inside[-1] > level:
                    inside.pop()
                    depth -= 1
                if level not in _RIGHT:
                    continue
                inside.append(level)
            else:
                continue
            depth += 1
            if depth > limit:
                raise _TooDeep(tok.start_pos)


def _unary(op: Op) -> _Reduce:
    def reduce(self: _ToFormula, children: list) -> Formula:
        return Formula(op, (children[0],))

    return reduce


class _ToFormula(Transformer):
    """The rules' callbacks, run as lark reduces; a chain of binary operators is nested by
    precedence here (`chain`)."""

    def start(self, children: list) -> Formula:
        return children[0]

    def group(self, children: list) -> Formula:
        return children[0]

    def links(self, children: list) -> list:
        """Operands and operator tokens alternating, one list for the whole chain."""
        first, op, operand = children
        if type(first) is list:
            first.append(op)
            first.append(operand)
            return first
        return [first, op, operand]

    def chain(self, children: list) -> Formula:
        """The chain's operands and operators (`links`) nested by precedence
        (shunting-yard): an operator first applies the ones before it that bind tighter,
        or as tight when its level folds left."""
        links = children[0]
        operands: list[Formula] = [links[0]]
        operators: list[tuple[int, Op]] = []

        def apply() -> None:
            right = operands.pop()
            operands.append(Formula(operators.pop()[1], (operands.pop(), right)))

        for i in range(1, len(links), 2):
            level, op = _BINARY[links[i].type]
            while operators and (operators[-1][0] > level or
                                 operators[-1][0] == level and level not in _RIGHT):
                apply()
            operators.append((level, op))
            operands.append(links[i + 1])
        while operators:
            apply()
        return operands[0]

    not_, next_ = _unary(Op.NOT), _unary(Op.X)
    eventually, always = _unary(Op.F), _unary(Op.G)

    def bounded(self, children: list) -> Formula:
        tok, f = children
        return _bounded(tok[0], *tok.bounds, f)

    def atom(self, children: list) -> Formula:
        return fm.ap(children[0].name)

    def true(self, children: list) -> Formula:
        return fm.TRUE

    def false(self, children: list) -> Formula:
        return fm.FALSE


def _bounded(letter: str, low: int, high: int | None, f: Formula) -> Formula:
    """X[low] f, F[low..high] f or G[low..high] f (high None: unbounded) expanded over X."""
    if letter == "X":
        g = f
    elif high is None:
        g = Formula(Op.F if letter == "F" else Op.G, (f,))
    else:
        join = Op.OR if letter == "F" else Op.AND
        g = f
        for _ in range(high - low):
            g = Formula(join, (f, fm.next_(g)))
    for _ in range(low):
        g = fm.next_(g)
    return g


@cache
def _parser() -> Lark:
    """The parser, its tables loaded from the user's cache when a previous run saved them
    there: building lark's LALR tables takes 0.1 s, a noticeable part of a small run's
    start-up.  The file's name holds the hash of the grammar and the lark and Python
    versions; one that does not load (damaged, or another lark's) is built afresh."""
    grammar = resources.files(__package__).joinpath("ltl.lark").read_text(encoding="utf-8")
    saved = _cache_file(grammar)
    if saved is not None and _own(saved) and _own(saved.parent):
        try:
            with saved.open("rb") as f:
                return Lark.__new__(Lark)._load(f, transformer=_ToFormula())
        except Exception:  # whatever a bad file raises: build the tables afresh
            pass
    parser = Lark(grammar, parser="lalr", lexer=_Tokens, transformer=_ToFormula(),
                  maybe_placeholders=False)
    if saved is not None:
        _save(parser, saved)
    return parser


def _save(parser: Lark, path: Path) -> None:
    """Write the tables atomically (a concurrent run reads the whole file or none),
    readable by this user only; a cache folder that cannot be made or written, or that
    others could write to, is left out."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        if not _own(path.parent):
            return
        with atomic_open(path, "wb") as f:
            parser.save(f)
        os.chmod(path, 0o600)
    except OSError:
        pass


def _cache_file(grammar: str) -> Path | None:
    """Where the tables of `grammar` are kept for this lark and Python (None: no absolute
    cache folder, as XDG's rules ask for, and no home)."""
    import lark

    base = os.environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):
        try:
            base = str(Path.home() / ".cache")
        except RuntimeError:  # no home directory to be found
            return None
    key = hashlib.sha256(f"{grammar}\0{lark.__version__}\0{sys.version_info[:2]}".encode())
    return Path(base) / "mas_bdd" / f"ltl-parser-{key.hexdigest()[:20]}.pickle"


def _own(path: Path) -> bool:
    """Whether only this user can have written `path` (the cache is a pickle: loading a
    file another user wrote would run their code)."""
    try:
        st = path.stat()
    except OSError:
        return False
    return st.st_uid == os.getuid() and not st.st_mode & 0o022


def parse(text: str, max_depth: int) -> Formula:
    """Parse `text`; LTLSyntaxError with the position if invalid or nested deeper than
    `max_depth` levels (parentheses, and right operands of -> <-> U R W M).

    The error is raised outside the handler, so it holds no lark exception as context
    (which would drag the parser into pickles of it, e.g. when tblib is installed).
    """
    _nesting.limit = max_depth
    try:
        return _parser().parse(text)
    except _TooDeep as e:
        found = e.pos, (f"the formula is nested more than {max_depth} levels deep "
                        "(parentheses, and right operands of ->, <->, U, R, W, M; chains of "
                        "& or | take no level)")
    except UnexpectedToken as e:
        found = _describe(text, e)
    raise fail(text, *found)


def _describe(text: str, e: UnexpectedToken) -> tuple[int, str]:
    """Offset and message of a token the grammar does not allow where it stands."""
    tok, end = e.token, e.token.type == "$END"
    if "ATOM" in e.expected:
        expected = "expected a formula"
    elif _open_parentheses(text, None if end else tok.start_pos):
        expected = "expected ')'"
    elif tok.type == "_RPAR":
        expected = "expected the end of the formula"
    else:
        expected = "expected a binary operator"
    if end:
        return len(text.rstrip()), f"unexpected end of formula, {expected}"
    return tok.start_pos, f"unexpected {tok.value!r}, {expected}"


def _open_parentheses(text: str, before: int | None) -> int:
    """Parentheses open before offset `before` (None: the end of the text)."""
    depth = 0
    for tok in tokens(text):
        if before is not None and tok.start_pos >= before:
            break
        depth += {"_LPAR": 1, "_RPAR": -1}.get(tok.type, 0)
    return depth
