"""The header's ``properties:`` checked against the body of an HOA automaton: what the
reader (:mod:`.hoa`) can refute it refuses, naming the offending state or edge and the
line that declared the property."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .hoa_lex import Token, position

if TYPE_CHECKING:
    from .hoa import _Header as Header
    from .hoa import _Reader as Reader
    from .hoa import _State as State


def _declared(reader: Reader, h: Header, prop: str) -> str:
    """How an error names a declared property: ``properties: prop`` and its line."""
    line, _ = position(reader.text, h.properties[prop].pos)
    return f"`properties:` declares `{prop}` (line {line})"


def check_marks(reader: Reader, h: Header, states: dict[int, State], n: int) -> None:
    """Refuse ``state-acc`` with marks on an edge, and ``colored`` where a state (state
    marks only) or an edge (with edge marks) is not in exactly one acceptance set; HOA's
    set numbers, before any renumbering."""
    edge_marked = [e for s in states.values() for e in s.edges if e.marks]
    if "state-acc" in h.properties and edge_marked:
        reader.fail(edge_marked[0].token, "this edge carries acceptance marks, but "
                    + _declared(reader, h, "state-acc"))
    if "colored" not in h.properties:
        return
    if not any(e.marks is not None for s in states.values() for e in s.edges):
        for q in range(n):
            s = states.get(q)
            count = 0 if s is None else len({t.value for t in s.marks})
            if count != 1:
                reader.fail(h.first if s is None else s.token, f"state {q} is in {count} "
                            "acceptance sets, but " + _declared(reader, h, "colored"))
        return
    for q, s in states.items():
        for e in s.edges:
            count = len({t.value for t in s.marks | (e.marks or frozenset())})
            if count != 1:
                reader.fail(e.token, f"this edge of state {q} is in {count} acceptance "
                            "sets, but " + _declared(reader, h, "colored"))


def label_lie(reader: Reader, h: Header, states: dict[int, State],
               edges: list[list[tuple[Any, int, frozenset[int]]]],
               bdd: Any) -> tuple[Token, str] | None:
    """Where the labels contradict a declared ``complete`` (a state missing a letter) or
    ``deterministic`` (two initial states, or two edges of a state sharing a letter): the
    token to point at and the message, holding no BDD node."""
    def at(q: int) -> Token:
        return states[q].token if q in states else h.first

    if "deterministic" in h.properties:
        second = next((t for t in h.starts if t.value != h.starts[0].value), None)
        if second is not None:
            return second, "a second initial state, but " + _declared(reader, h,
                                                                       "deterministic")
        for q, out in enumerate(edges):
            seen = bdd.false
            for label, _, _ in out:
                if seen & label != bdd.false:
                    return at(q), (f"two edges of state {q} share a letter, but "
                                   + _declared(reader, h, "deterministic"))
                seen |= label
    if "complete" in h.properties:
        for q, out in enumerate(edges):
            union = bdd.false
            for label, _, _ in out:
                union |= label
            if union != bdd.true:
                return at(q), (f"state {q} has no edge for some letter, but "
                               + _declared(reader, h, "complete"))
    return None
