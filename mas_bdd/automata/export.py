"""Automata as Graphviz DOT (and SVG through `dot`), networkx graphs and JSON.

Edge labels are written as small sums of products over the AP names (`a & !b | c`), from
the irredundant cover of `bdd.label_cubes`; `label_from_str` reads them back, which is how
`from_json` rebuilds the label BDDs. AP names that are not plain identifiers are quoted.
"""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
from typing import TYPE_CHECKING, Any

from .acceptance import Acceptance, AcceptanceKind
from .automaton import Automaton
from .bdd import label_cubes, new_manager
from .condition import acceptance_condition

if TYPE_CHECKING:
    import networkx as nx

__all__ = [
    "JSON_FORMAT",
    "GraphvizNotFound",
    "from_json",
    "label_from_str",
    "label_to_str",
    "repr_svg",
    "to_dot",
    "to_json",
    "to_networkx",
    "to_svg",
]

JSON_FORMAT = "mas_bdd.automaton"
"""The `format` field of `to_json` documents (with `version` 1)."""

_PLAIN_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*\Z")
_KEYWORDS = ("true", "false")


def _name(p: str) -> str:
    if _PLAIN_NAME.match(p) and p not in _KEYWORDS:
        return p
    return '"' + p.replace("\\", "\\\\").replace('"', '\\"') + '"'


def label_to_str(bdd: Any, u: Any) -> str:
    """A readable sum of products for the label u, e.g. `a & !b | c`, `true`, `false`."""
    cubes = label_cubes(bdd, u)
    if not cubes:
        return "false"
    if cubes == [{}]:
        return "true"
    return " | ".join(
        " & ".join(("" if value else "!") + _name(p) for p, value in cube.items())
        for cube in cubes
    )


_LABEL_TOKEN = re.compile(r'(?P<op>[!&|()])|(?P<name>[A-Za-z_][A-Za-z0-9_.]*)'
                          r'|(?P<quoted>"(?:\\.|[^\\"])*")')


def label_from_str(bdd: Any, text: str) -> Any:
    """The BDD of a label written by `label_to_str` (`!`, `&`, `|`, parentheses, names).

    ValueError, naming the position, for text that is not such a label or that uses a name
    the manager does not declare.
    """
    return _LabelParser(bdd, text).parse()


class _LabelParser:
    """Recursive descent over the tokens of one label.

    A class rather than nested closures: closures that call each other form a reference
    cycle that holds the manager, and a collected cycle may free the manager before
    nodes still alive (CUDD then reports them as referenced and leaks the manager).
    """

    def __init__(self, bdd: Any, text: str) -> None:
        self.bdd, self.text, self.i = bdd, text, 0
        self.tokens: list[tuple[str, str, int]] = []
        pos = 0
        while True:
            while pos < len(text) and text[pos].isspace():
                pos += 1
            if pos == len(text):
                break
            m = _LABEL_TOKEN.match(text, pos)
            if m is None:
                raise ValueError(f"label {text!r}: unexpected character at position {pos}")
            kind = m.lastgroup or ""
            value = m.group(kind)
            if kind == "quoted":
                value = re.sub(r"\\(.)", r"\1", value[1:-1])
            self.tokens.append((kind, value, m.start(kind)))
            pos = m.end()
        self.tokens.append(("end", "", len(text)))

    def parse(self) -> Any:
        u = self.expr()
        if self.tokens[self.i][0] != "end":
            self.fail("unexpected text")
        return u

    def fail(self, message: str) -> Any:
        raise ValueError(f"label {self.text!r}: {message} at position "
                         f"{self.tokens[self.i][2]}")

    def expr(self) -> Any:
        u = self.term()
        while self.tokens[self.i][:2] == ("op", "|"):
            self.i += 1
            u = u | self.term()
        return u

    def term(self) -> Any:
        u = self.factor()
        while self.tokens[self.i][:2] == ("op", "&"):
            self.i += 1
            u = u & self.factor()
        return u

    def factor(self) -> Any:
        kind, value, _ = self.tokens[self.i]
        self.i += 1
        if (kind, value) == ("op", "!"):
            return ~self.factor()
        if (kind, value) == ("op", "("):
            u = self.expr()
            if self.tokens[self.i][:2] != ("op", ")"):
                self.fail("expected `)`")
            self.i += 1
            return u
        bdd = self.bdd
        if kind == "name" and value in _KEYWORDS:
            return bdd.true if value == "true" else bdd.false
        if kind in ("name", "quoted"):
            if value not in bdd.vars:
                self.i -= 1
                self.fail(f"unknown atomic proposition {value!r}")
            return bdd.var(value)
        self.i -= 1
        return self.fail("expected a name, `true`, `false`, `!` or `(`")


# ---------------------------------------------------------------------------------------
# DOT and SVG

_COLOURS = ("#4E79A7", "#F28E2B", "#E15759", "#59A14F", "#B07AA1", "#76B7B2", "#EDC948",
            "#9C755F")


def _ball(i: int) -> str:
    """A coloured mark for acceptance set i: a filled circled number."""
    glyph = "\u24ff" if i == 0 else chr(0x2775 + i) if i <= 10 else f"({i})"
    return f'<font color="{_COLOURS[i % len(_COLOURS)]}">{glyph}</font>'


def _dot_string(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def to_dot(aut: Automaton, name: str | None = None) -> str:
    """Graphviz DOT text: circles, an arrow into the initial state, readable edge labels.

    For Büchi acceptance the states of set 0 are double circles; for the other kinds each
    state shows its marks as coloured numbered balls. The acceptance formula is the title.
    """
    acc = aut.acceptance
    marks = aut.marks or ()
    buchi = acc.kind is AcceptanceKind.BUCHI
    title = f"{acceptance_condition(acc)}\n[{acc}]"
    if name is not None:
        title = f"{name}\n{title}"
    lines = [
        f"digraph {_dot_string(name or 'automaton')} {{",
        "  rankdir=LR",
        f"  label={_dot_string(title)}",
        '  labelloc="t"',
        '  node [shape="circle"]',
        '  I [label="", style=invis, width=0]',
        f"  I -> {aut.initial}",
    ]
    for q in range(aut.num_states):
        parts = [str(q)]
        if aut.state_names is not None and aut.state_names[q]:
            parts.append(html.escape(aut.state_names[q]))
        if marks[q] and not buchi:
            parts.append(" ".join(_ball(i) for i in sorted(marks[q])))
        attrs = f"label=<{'<br/>'.join(parts)}>"
        if buchi and 0 in marks[q]:
            attrs += ', shape="doublecircle"'
        lines.append(f"  {q} [{attrs}]")
    for q, out in enumerate(aut.edges):
        for i, (label, dst) in enumerate(out):
            text = label_to_str(aut.bdd, label)
            if aut.edge_marks is not None and aut.edge_marks[q][i]:
                balls = " ".join(_ball(k) for k in sorted(aut.edge_marks[q][i]))
                lines.append(f"  {q} -> {dst} [label=<{html.escape(text)} {balls}>]")
            else:
                lines.append(f"  {q} -> {dst} [label={_dot_string(text)}]")
    lines.append("}")
    return "\n".join(lines) + "\n"


class GraphvizNotFound(RuntimeError):
    """Graphviz's `dot` program, needed for SVG output, is not on PATH."""


def to_svg(aut: Automaton, name: str | None = None) -> str:
    """SVG text of `to_dot(aut)` rendered by Graphviz's `dot`; GraphvizNotFound without it."""
    dot = shutil.which("dot")
    if dot is None:
        raise GraphvizNotFound(
            "to_svg needs Graphviz's `dot` program, which is not on PATH; install Graphviz "
            "(e.g. `apt-get install graphviz`) or use to_dot and render the text elsewhere"
        )
    done = subprocess.run([dot, "-Tsvg"], input=to_dot(aut, name), capture_output=True,
                          encoding="utf-8", check=False, timeout=60)
    if done.returncode != 0:
        raise RuntimeError(f"`dot -Tsvg` failed with exit code {done.returncode}: "
                           f"{done.stderr.strip()}")
    return done.stdout


def repr_svg(aut: Automaton) -> str | None:
    """`_repr_svg_` for notebooks: the SVG of `aut`, or None when `dot` is not installed."""
    if shutil.which("dot") is None:
        return None
    return to_svg(aut)


# ---------------------------------------------------------------------------------------
# networkx


def to_networkx(aut: Automaton) -> nx.MultiDiGraph:
    """A MultiDiGraph with one node per state and one edge per automaton edge.

    Node attributes: `initial` (bool), `marks` (frozenset), `name` (str or None). Edge
    attributes: `label` (readable string) and, for transition-based acceptance, `marks`;
    the key of an edge is its position among the edges of its source, so its BDD is
    `aut.edges[q][key][0]`. Graph attributes: `aps`,
    `acceptance`.  The graph holds no BDD nodes: networkx graphs keep reference cycles,
    and a collected cycle may free a CUDD manager before its nodes.
    """
    import networkx as nx  # here: 0.4 s to import, and only this export needs it

    marks = aut.marks or ()
    g = nx.MultiDiGraph(aps=aut.aps, acceptance=aut.acceptance)
    for q in range(aut.num_states):
        name = aut.state_names[q] if aut.state_names is not None else None
        g.add_node(q, initial=q == aut.initial, marks=marks[q], name=name)
    for q, out in enumerate(aut.edges):
        for i, (label, dst) in enumerate(out):
            extra = {"marks": aut.edge_marks[q][i]} if aut.edge_marks is not None else {}
            g.add_edge(q, dst, key=i, label=label_to_str(aut.bdd, label), **extra)
    return g


# ---------------------------------------------------------------------------------------
# JSON


def to_json(aut: Automaton) -> str:
    """A JSON document with the APs, states (name, marks), initial state, acceptance and
    edges (source, destination, label string); `from_json` reads it back."""
    marks = aut.marks or ()
    doc = {
        "format": JSON_FORMAT,
        "version": 1,
        "aps": list(aut.aps),
        "acceptance": {"kind": aut.acceptance.kind.value,
                       "num_sets": aut.acceptance.num_sets},
        "initial": aut.initial,
        "states": [
            {"id": q,
             "name": aut.state_names[q] if aut.state_names is not None else None,
             "marks": sorted(marks[q])}
            for q in range(aut.num_states)
        ],
        "edges": [
            {"from": q, "to": dst, "label": label_to_str(aut.bdd, label),
             **({"marks": sorted(aut.edge_marks[q][i])} if aut.edge_marks else {})}
            for q, out in enumerate(aut.edges) for i, (label, dst) in enumerate(out)
        ],
    }
    # One line per state and per edge: readable, and diffs stay small.
    fields = []
    for key, value in doc.items():
        if isinstance(value, list) and value and isinstance(value[0], dict):
            items = ",\n".join("    " + json.dumps(v, ensure_ascii=False) for v in value)
            fields.append(f"  {json.dumps(key)}: [\n{items}\n  ]")
        else:
            fields.append(f"  {json.dumps(key)}: {json.dumps(value, ensure_ascii=False)}")
    return "{\n" + ",\n".join(fields) + "\n}\n"


def _get(obj: Any, key: str, kind: type | tuple[type, ...], where: str) -> Any:
    if not isinstance(obj, dict) or key not in obj:
        raise ValueError(f"automaton JSON: {where} has no field {key!r}")
    value = obj[key]
    if not isinstance(value, kind) or (isinstance(value, bool) and kind is int):
        names = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
        raise ValueError(f"automaton JSON: {where}.{key} must be {names}, not {value!r}")
    return value


def from_json(text: str) -> Automaton:
    """The automaton of a `to_json` document; ValueError naming the bad field otherwise."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"automaton JSON: not JSON ({e})") from e
    fmt = _get(doc, "format", str, "the document")
    if fmt != JSON_FORMAT or _get(doc, "version", int, "the document") != 1:
        raise ValueError(f"automaton JSON: expected format {JSON_FORMAT!r} version 1, "
                         f"found {fmt!r} version {doc.get('version')!r}")
    aps = _get(doc, "aps", list, "the document")
    if not all(isinstance(p, str) for p in aps):
        raise ValueError(f"automaton JSON: aps must be a list of strings, not {aps!r}")
    acc = _get(doc, "acceptance", dict, "the document")
    kind_name = _get(acc, "kind", str, "acceptance")
    kinds = {k.value: k for k in AcceptanceKind}
    if kind_name not in kinds:
        raise ValueError(f"automaton JSON: unknown acceptance kind {kind_name!r}; "
                         f"expected one of {', '.join(kinds)}")
    try:
        acceptance = Acceptance(kinds[kind_name], _get(acc, "num_sets", int, "acceptance"))
    except ValueError as e:
        raise ValueError(f"automaton JSON: acceptance: {e}") from e
    states = _get(doc, "states", list, "the document")
    names: list[str | None] = []
    marks: list[frozenset[int]] = []
    for q, state in enumerate(states):
        where = f"states[{q}]"
        if _get(state, "id", int, where) != q:
            raise ValueError(f"automaton JSON: {where}.id must be {q}")
        name = _get(state, "name", (str, type(None)), where)
        state_marks = _get(state, "marks", list, where)
        if not all(isinstance(m, int) and not isinstance(m, bool) for m in state_marks):
            raise ValueError(f"automaton JSON: {where}.marks must be a list of set numbers")
        names.append(name)
        marks.append(frozenset(state_marks))
    bdd = new_manager(aps)
    edges: list[list[tuple[Any, int]]] = [[] for _ in states]
    edge_marks: list[list[frozenset[int]]] = [[] for _ in states]
    on_edges = False
    for i, edge in enumerate(_get(doc, "edges", list, "the document")):
        where = f"edges[{i}]"
        src = _get(edge, "from", int, where)
        if not 0 <= src < len(states):
            raise ValueError(f"automaton JSON: {where}.from is {src}, but states are "
                             f"0..{len(states) - 1}")
        label = label_from_str(bdd, _get(edge, "label", str, where))
        edges[src].append((label, _get(edge, "to", int, where)))
        if isinstance(edge, dict) and "marks" in edge:
            on_edges = True
            numbers = _get(edge, "marks", list, where)
            if not all(isinstance(m, int) and not isinstance(m, bool) for m in numbers):
                raise ValueError(f"automaton JSON: {where}.marks must be a list of set numbers")
            edge_marks[src].append(frozenset(numbers))
        else:
            edge_marks[src].append(frozenset())
    named = any(name is not None for name in names)
    try:
        return Automaton(
            aps=tuple(aps), bdd=bdd, num_states=len(states),
            initial=_get(doc, "initial", int, "the document"), edges=edges,
            acceptance=acceptance, marks=marks,
            state_names=[name or "" for name in names] if named else None,
            edge_marks=edge_marks if on_edges else None,
        )
    except ValueError as e:
        raise ValueError(f"automaton JSON: {e}") from e
