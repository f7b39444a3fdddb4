"""Reading (here) and writing (`hoa_write`) automata in the Hanoi Omega-Automata format, version 1.

Format: https://adl.github.io/hoaf/ (the `ltl2tgba`/Owl output style). What we read:

- explicit edge labels (`[0 & !1]`, `t`, `f`, `!`, `&`, `|`, parentheses, `@alias`),
  implicit labels (the k-th edge of a state is the letter whose binary encoding is k, AP 0
  the least significant bit) and state labels (`State: [0&1] 3`, the label of every edge
  leaving the state);
- acceptance conditions `t`, `f`, Büchi, co-Büchi and parity (min/max, even/odd). Any
  positive Boolean combination of `Inf(i)`/`Fin(i)` is parsed into an `AccCondition` and
  then recognised by its meaning (its truth table over the sets visited infinitely often),
  with or without `acc-name:`; a condition outside those kinds raises `HOAError` whose
  `condition` attribute holds the parsed formula;
- state-based marks (`State: 0 {0}`) and transition-based ones (`[0] 1 {0}`), kept where
  the file puts them: an automaton with marks on edges has `Automaton.edge_marks` (a
  state's own marks count for each of its edges then), and `Automaton.state_based()`
  splits its states by the marks of the edge entering them, which games do;
- several `Start:` states: a fresh initial state (numbered last) takes the edges of all of
  them, so the language is kept; `is_deterministic()` then tells whether the result is
  still deterministic. Universal branching (`Start: 0&1`, `1&2` as a destination) is
  rejected, and so is an automaton without states or without an initial state;
- `--ABORT--` discards the automaton being read; comments `/* ... */` (nested) and
  `tool:`, `name:` and other lower-case header items are ignored. An unknown upper-case
  header item changes the meaning of the automaton (HOA's rule) and is an error;
- `properties:` that the body can contradict are checked, and a lie is an error at the
  offending state or edge: `colored` (every state, or with edge marks every edge, in
  exactly one set), `state-acc` (no marks on edges), `complete`, `deterministic` (one
  initial state, no two edges of a state on one letter). Other properties are ignored.

What we write: one `State:` per state with its name and marks (on the edges instead for
transition-based automata), explicit labels over AP indices (an irredundant sum of
products), `acc-name:` with the matching `Acceptance:` formula, and `properties:` with
`trans-labels explicit-labels`, `state-acc` or `trans-acc`, plus `colored`, `complete` and
`deterministic` where they hold. `from_hoa(to_hoa(a))` has the states, edges, labels,
marks, names and acceptance of `a`, transition-based or not.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, NoReturn

from .automaton import Automaton
from .bdd import new_manager
from .condition import AccCondition, UnsupportedCondition, classify
from .hoa_lex import HOAError, Kind, Token, fail, tokenize
from .hoa_properties import check_marks, label_lie

__all__ = [
    "HOAError",
    "from_hoa",
    "parse_acceptance",
    "read_hoa_stream",
]



# ---------------------------------------------------------------------------------------
# Reading


class _Aborted(Exception):
    pass


# A label expression before the APs and aliases are known: ("ap", index, token),
# ("alias", name, token), ("const", bool), ("not", e), ("and" | "or", e1, e2).
_LabelExpr = tuple


@dataclass
class _Edge:
    label: _LabelExpr | None
    dst: int
    marks: frozenset[Token] | None  # the set numbers, checked once the header is known
    token: Token  # the first token of the edge


@dataclass
class _State:
    token: Token
    label: _LabelExpr | None = None
    name: str | None = None
    marks: frozenset[Token] = frozenset()
    edges: list[_Edge] = field(default_factory=list)


_ONCE = ("States", "AP", "Acceptance", "acc-name", "tool", "name")
MAX_STATES = 2**20  # every state gets its lists, whether the body defines it or not


class _Reader:
    """Recursive-descent reader over the tokens of an HOA stream."""

    def __init__(self, text: str, one_start: bool = False) -> None:
        self.text = text
        self.tokens = tokenize(text)
        self.i = 0
        self.one_start = one_start  # a second initial state is an error

    # -- token helpers ------------------------------------------------------------------

    def peek(self) -> Token:
        tok = self.tokens[self.i]
        if tok.kind is Kind.ABORT:
            self.i += 1
            raise _Aborted
        return tok

    def next(self) -> Token:
        tok = self.peek()
        if tok.kind is not Kind.EOF:
            self.i += 1
        return tok

    def at(self, kind: Kind, text: str | None = None) -> bool:
        tok = self.peek()
        return tok.kind is kind and (text is None or tok.text == text)

    def expect(self, kind: Kind, what: str, text: str | None = None) -> Token:
        tok = self.next()
        if tok.kind is not kind or (text is not None and tok.text != text):
            self.fail(tok, f"expected {what}, found {tok.describe()}")
        return tok

    def fail(self, tok: Token, message: str, condition: AccCondition | None = None) -> NoReturn:
        fail(self.text, tok.pos, message, condition)

    # -- stream and automaton -----------------------------------------------------------

    def automata(self) -> Iterator[Automaton]:
        while self.tokens[self.i].kind is not Kind.EOF:
            try:
                aut = self.automaton()
            except _Aborted:
                continue
            yield aut

    def automaton(self) -> Automaton:
        header = self.header()
        states = self.body(header)
        return _build(self, header, states)

    def header(self) -> _Header:
        first = self.expect(Kind.HEADER, "`HOA:` at the start of an automaton", "HOA:")
        version = self.expect(Kind.IDENT, "a format version such as `v1`")
        if version.text != "v1":
            self.fail(version, f"HOA version {version.text} is not supported (only v1)")
        h = _Header(first)
        seen: set[str] = set()
        while not self.at(Kind.BODY):
            tok = self.peek()
            if tok.kind is Kind.EOF:
                self.fail(tok, "missing `--BODY--` after the header")
            tok = self.expect(Kind.HEADER, "a header item such as `States:` or `--BODY--`")
            if tok.text == "State:":
                self.fail(tok, "missing `--BODY--` before the first `State:`")
            name = tok.text[:-1]
            if name in _ONCE:
                if name in seen:
                    self.fail(tok, f"header item `{tok.text}` given twice")
                seen.add(name)
            self.header_item(h, tok, name)
        self.next()
        if h.acceptance is None:
            self.fail(first, "the header has no `Acceptance:` item")
        return h

    def header_item(self, h: _Header, tok: Token, name: str) -> None:
        if name == "States":
            h.num_states = self.expect(Kind.INT, "the number of states").value
        elif name == "Start":
            start = self.expect(Kind.INT, "an initial state")
            if self.at(Kind.PUNCT, "&"):
                self.fail(self.peek(), "universal branching (alternating automata) is not "
                          "supported")
            if self.one_start and h.starts and start.value != h.starts[0].value:
                self.fail(start, f"a second initial state ({h.starts[0].value} and "
                          f"{start.value}); a deterministic automaton has one")
            h.starts.append(start)
        elif name == "AP":
            count = self.expect(Kind.INT, "the number of atomic propositions")
            names: list[str] = []
            while self.at(Kind.STRING):
                s = self.next()
                if s.value in names:
                    self.fail(s, f"atomic proposition {s.text} is declared twice")
                names.append(s.value)
            if len(names) != count.value:
                self.fail(count, f"`AP:` announces {count.value} atomic propositions but "
                          f"names {len(names)}")
            h.aps = names
        elif name == "Alias":
            alias = self.expect(Kind.ANAME, "an alias name such as `@a`")
            if alias.text in h.aliases:
                self.fail(alias, f"alias {alias.text} is defined twice")
            h.aliases[alias.text] = (self.label_or(), alias)
        elif name == "Acceptance":
            h.num_sets = self.expect(Kind.INT, "the number of acceptance sets").value
            h.acceptance_token = self.peek()
            h.acceptance = self.acc_or(h.num_sets)
        elif name == "acc-name":
            words = [self.expect(Kind.IDENT, "an acceptance name such as `Buchi`").text]
            while self.at(Kind.IDENT) or self.at(Kind.INT):
                words.append(self.next().text)
            h.acc_name = words
        elif name in ("tool", "name"):
            self.expect(Kind.STRING, f"a quoted string after `{tok.text}`")
            if name == "tool" and self.at(Kind.STRING):
                self.next()
        elif name == "properties":
            while self.at(Kind.IDENT):
                prop = self.next()
                h.properties.setdefault(prop.text, prop)
        elif name[0].isupper():
            self.fail(tok, f"header item `{tok.text}` is not supported (upper-case items "
                      "change the meaning of the automaton)")
        else:
            while any(self.at(k) for k in (Kind.IDENT, Kind.INT, Kind.STRING)):
                self.next()

    # -- acceptance conditions ----------------------------------------------------------

    def acc_or(self, num_sets: int) -> AccCondition:
        parts = [self.acc_and(num_sets)]
        while self.at(Kind.PUNCT, "|"):
            self.next()
            parts.append(self.acc_and(num_sets))
        return AccCondition.disj(*parts)

    def acc_and(self, num_sets: int) -> AccCondition:
        parts = [self.acc_atom(num_sets)]
        while self.at(Kind.PUNCT, "&"):
            self.next()
            parts.append(self.acc_atom(num_sets))
        return AccCondition.conj(*parts)

    def acc_atom(self, num_sets: int) -> AccCondition:
        tok = self.next()
        if tok.kind is Kind.PUNCT and tok.text == "(":
            cond = self.acc_or(num_sets)
            self.expect(Kind.PUNCT, "`)`", ")")
            return cond
        if tok.kind is Kind.IDENT and tok.text in ("t", "f"):
            return AccCondition.true() if tok.text == "t" else AccCondition.false()
        if tok.kind is Kind.IDENT and tok.text in ("Inf", "Fin"):
            self.expect(Kind.PUNCT, f"`(` after `{tok.text}`", "(")
            complement = self.at(Kind.PUNCT, "!")
            if complement:
                self.next()
            index = self.expect(Kind.INT, "an acceptance set number")
            if index.value >= num_sets:
                self.fail(index, f"acceptance set {index.value} is not declared "
                          f"(`Acceptance: {num_sets}` declares sets 0..{num_sets - 1})")
            self.expect(Kind.PUNCT, "`)`", ")")
            make = AccCondition.inf if tok.text == "Inf" else AccCondition.fin
            return make(index.value, complement)
        self.fail(tok, f"expected `Inf(..)`, `Fin(..)`, `t`, `f` or `(`, found {tok.describe()}")

    # -- labels -------------------------------------------------------------------------

    def label_or(self) -> _LabelExpr:
        expr = self.label_and()
        while self.at(Kind.PUNCT, "|"):
            self.next()
            expr = ("or", expr, self.label_and())
        return expr

    def label_and(self) -> _LabelExpr:
        expr = self.label_not()
        while self.at(Kind.PUNCT, "&"):
            self.next()
            expr = ("and", expr, self.label_not())
        return expr

    def label_not(self) -> _LabelExpr:
        if self.at(Kind.PUNCT, "!"):
            self.next()
            return ("not", self.label_not())
        tok = self.next()
        if tok.kind is Kind.INT:
            return ("ap", tok.value, tok)
        if tok.kind is Kind.ANAME:
            return ("alias", tok.text, tok)
        if tok.kind is Kind.IDENT and tok.text in ("t", "f"):
            return ("const", tok.text == "t")
        if tok.kind is Kind.PUNCT and tok.text == "(":
            expr = self.label_or()
            self.expect(Kind.PUNCT, "`)`", ")")
            return expr
        self.fail(tok, "expected an AP number, an alias, `t`, `f`, `!` or `(` in a label, "
                  f"found {tok.describe()}")

    def bracket_label(self) -> _LabelExpr:
        self.expect(Kind.PUNCT, "`[`", "[")
        expr = self.label_or()
        self.expect(Kind.PUNCT, "`]` closing the label", "]")
        return expr

    def acc_sig(self) -> frozenset[Token]:
        self.expect(Kind.PUNCT, "`{`", "{")
        sets = set()
        while self.at(Kind.INT):
            sets.add(self.next())
        self.expect(Kind.PUNCT, "an acceptance set number or `}`", "}")
        return frozenset(sets)

    # -- body ---------------------------------------------------------------------------

    def body(self, h: _Header) -> dict[int, _State]:
        states: dict[int, _State] = {}
        while not self.at(Kind.END):
            tok = self.next()
            if tok.kind is Kind.EOF:
                self.fail(tok, "missing `--END--` at the end of the automaton")
            if tok.kind is not Kind.HEADER or tok.text != "State:":
                self.fail(tok, f"expected `State:` or `--END--`, found {tok.describe()}")
            label = self.bracket_label() if self.at(Kind.PUNCT, "[") else None
            number = self.expect(Kind.INT, "a state number")
            self.check_state(h, number)
            if number.value in states:
                self.fail(number, f"state {number.value} is defined twice")
            state = _State(number, label)
            states[number.value] = state
            if self.at(Kind.STRING):
                state.name = self.next().value
            if self.at(Kind.PUNCT, "{"):
                state.marks = self.acc_sig()
            while self.at(Kind.PUNCT, "[") or self.at(Kind.INT):
                first = self.peek()
                edge_label = self.bracket_label() if self.at(Kind.PUNCT, "[") else None
                dst = self.expect(Kind.INT, "a destination state")
                self.check_state(h, dst)
                if self.at(Kind.PUNCT, "&"):
                    self.fail(self.peek(), "universal branching (alternating automata) is "
                              "not supported")
                marks = self.acc_sig() if self.at(Kind.PUNCT, "{") else None
                state.edges.append(_Edge(edge_label, dst.value, marks, first))
        self.next()
        return states

    def check_state(self, h: _Header, tok: Token) -> None:
        n = h.num_states
        if n is not None and tok.value >= n:
            declared = f"states 0..{n - 1}" if n else "no states"
            self.fail(tok, f"state {tok.value} is not declared (`States: {n}` declares "
                      f"{declared})")


@dataclass
class _Header:
    first: Token
    num_states: int | None = None
    starts: list[Token] = field(default_factory=list)
    aps: list[str] = field(default_factory=list)
    aliases: dict[str, tuple[_LabelExpr, Token]] = field(default_factory=dict)
    num_sets: int = 0
    acceptance: AccCondition | None = None
    acceptance_token: Token | None = None
    acc_name: list[str] = field(default_factory=list)
    properties: dict[str, Token] = field(default_factory=dict)  # name -> its first token


class _Labels:
    """Checks label expressions, then turns them into BDDs of the automaton's manager.

    Every check runs before the manager exists, so that an HOAError never holds BDD nodes
    (a traceback keeping nodes alive past their manager upsets CUDD).
    """

    def __init__(self, reader: _Reader, h: _Header) -> None:
        self.reader = reader
        self.aps = h.aps
        self.defined: set[str] = set()
        for name, (expr, _tok) in h.aliases.items():  # in definition order
            self.check(expr)
            self.defined.add(name)
        self.bdd: Any = None
        self.aliases: dict[str, Any] = {}

    def check(self, expr: _LabelExpr) -> None:
        tag = expr[0]
        if tag == "ap" and expr[1] >= len(self.aps):
            declared = f"0..{len(self.aps) - 1}" if self.aps else "none"
            self.reader.fail(expr[2], f"atomic proposition {expr[1]} is not declared "
                             f"(`AP:` declares {declared})")
        if tag == "alias" and expr[1] not in self.defined:
            self.reader.fail(expr[2], f"alias {expr[1]} is not defined (before its use)")
        if tag in ("not", "and", "or"):
            for sub in expr[1:]:
                self.check(sub)

    def start(self, h: _Header) -> None:
        self.bdd = new_manager(h.aps)
        for name, (expr, _tok) in h.aliases.items():
            self.aliases[name] = self.bdd_of(expr)

    def bdd_of(self, expr: _LabelExpr) -> Any:
        tag = expr[0]
        if tag == "const":
            return self.bdd.true if expr[1] else self.bdd.false
        if tag == "ap":
            return self.bdd.var(self.aps[expr[1]])
        if tag == "alias":
            return self.aliases[expr[1]]
        if tag == "not":
            return ~self.bdd_of(expr[1])
        a, b = self.bdd_of(expr[1]), self.bdd_of(expr[2])
        return a & b if tag == "and" else a | b

    def implicit(self, k: int) -> Any:
        return self.bdd.cube({p: bool(k >> j & 1) for j, p in enumerate(self.aps)})


def _build(reader: _Reader, h: _Header, states: dict[int, _State]) -> Automaton:
    assert h.acceptance is not None and h.acceptance_token is not None
    try:
        acceptance, remap = classify(h.acceptance, h.acc_name)
    except UnsupportedCondition as e:
        reader.fail(h.acceptance_token, f"acceptance condition `{h.acceptance}` ({e}) cannot "
                    "be used yet: automata here support t, f, Büchi, generalized Büchi, "
                    "co-Büchi and parity",
                    h.acceptance)
    n = h.num_states
    if n is None:
        numbers = [*states, *(e.dst for s in states.values() for e in s.edges),
                   *(t.value for t in h.starts)]
        n = max(numbers) + 1 if numbers else 0
    if n == 0:
        reader.fail(h.first, "the automaton has no states")
    if n > MAX_STATES:
        reader.fail(h.first, f"the automaton has {n:,} states (declared by `States:` or "
                    f"numbered in the body), more than this reader takes ({MAX_STATES:,})")
    if not h.starts:
        reader.fail(h.first, "the automaton has no initial state (`Start:`)")
    for t in h.starts:
        if t.value >= n:
            reader.fail(t, f"initial state {t.value} is not a state (states are 0..{n - 1})")
    labels = _Labels(reader, h)

    def marks_of(tokens: frozenset[Token]) -> frozenset[int]:
        for t in tokens:
            if t.value >= h.num_sets:
                reader.fail(t, f"acceptance set {t.value} is not declared "
                            f"(`Acceptance: {h.num_sets}` declares {h.num_sets} sets)")
        return frozenset(remap[t.value] for t in tokens if t.value in remap)

    # Check every state; per edge, its label (expression, or k for implicit) and marks.
    names: list[str | None] = [None] * n
    own: list[frozenset[int]] = [frozenset()] * n
    plan: list[list[tuple[_LabelExpr | int, int, frozenset[int]]]] = [[] for _ in range(n)]
    trans_marks = False
    for q, s in states.items():
        names[q], own[q] = s.name, marks_of(s.marks)
        labelled = [e for e in s.edges if e.label is not None]
        if s.label is not None and labelled:
            reader.fail(labelled[0].token, f"state {q} has a state label, so its edges "
                        "cannot have labels")
        if labelled and len(labelled) != len(s.edges):
            bad = next(e for e in s.edges if e.label is None)
            reader.fail(bad.token, f"edge of state {q} without a label, but other edges of "
                        "the state have labels")
        implicit = s.label is None and not labelled and bool(s.edges)
        if implicit and len(s.edges) != 1 << len(h.aps):
            reader.fail(s.token, f"state {q} lists {len(s.edges)} edges without labels; "
                        f"implicit labels need exactly 2^{len(h.aps)} = {1 << len(h.aps)}")
        if s.label is not None:
            labels.check(s.label)
        for k, e in enumerate(s.edges):
            expr = k if implicit else s.label if s.label is not None else e.label
            if e.label is not None:
                labels.check(e.label)
            edge_marks = own[q]
            if e.marks is not None:
                edge_marks = edge_marks | marks_of(e.marks)
                trans_marks = True
            assert expr is not None
            plan[q].append((expr, e.dst, edge_marks))

    check_marks(reader, h, states, n)
    labels.start(h)
    edges = [[(labels.implicit(x) if isinstance(x, int) else labels.bdd_of(x), dst, m)
              for x, dst, m in out] for out in plan]
    lie = label_lie(reader, h, states, edges, labels.bdd)
    if lie is not None:
        edges = labels = None  # the error must hold no BDD nodes (see _Labels)
        reader.fail(*lie)
    marks = [next(iter({m for _, _, m in out}), own[q]) for q, out in enumerate(edges)]
    named = any(name is not None for name in names)
    initial = h.starts[0].value
    if len({t.value for t in h.starts}) > 1:  # a fresh initial state with their edges
        starts = dict.fromkeys(t.value for t in h.starts)
        edges.append([e for q in starts for e in edges[q]])
        marks.append(frozenset())
        names.append("initial")
        initial = n
    return Automaton(
        aps=tuple(h.aps), bdd=labels.bdd, num_states=len(edges), initial=initial,
        edges=[[(label, dst) for label, dst, _ in out] for out in edges],
        acceptance=acceptance, marks=None if trans_marks else marks,  # marks stay where they are
        state_names=[name or "" for name in names] if named else None,
        edge_marks=[[m for _, _, m in out] for out in edges] if trans_marks else None,
    )


def read_hoa_stream(text: str) -> list[Automaton]:
    """The automata of an HOA stream, one after another (those cut by `--ABORT--` dropped)."""
    return list(_Reader(text).automata())


def from_hoa(text: str, one_start: bool = False) -> Automaton:
    """The one automaton of an HOA text; HOAError if it has none or several.  With
    ``one_start`` a second initial state is an HOAError too (instead of a fresh initial
    state joining them, which a deterministic automaton cannot have)."""
    reader = _Reader(text, one_start)
    automata = reader.automata()
    first = next(automata, None)
    if first is None:
        fail(text, len(text), "no automaton in the text (expected `HOA: v1 ...`)")
    after = reader.tokens[reader.i].pos
    if next(automata, None) is not None:
        fail(text, after, "a second automaton starts here; use read_hoa_stream for several")
    return first


def parse_acceptance(text: str, num_sets: int | None = None) -> AccCondition:
    """Parse an HOA acceptance formula such as `Inf(0) | (Fin(1) & Inf(2))`.

    `num_sets` bounds the set numbers (default: no bound).
    """
    reader = _Reader(text)
    try:
        cond = reader.acc_or(num_sets if num_sets is not None else 2**31)
        tok = reader.peek()
    except _Aborted:
        fail(text, 0, "`--ABORT--` in an acceptance condition")
    if tok.kind is not Kind.EOF:
        reader.fail(tok, f"unexpected {tok.describe()} after the acceptance condition")
    return cond
