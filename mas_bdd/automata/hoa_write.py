"""Writing automata in the Hanoi Omega-Automata format, version 1 (see `hoa`)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from .automaton import Automaton
from .bdd import label_cubes
from .condition import acceptance_condition

__all__ = ["to_hoa", "write_hoa_stream"]


def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _hoa_label(aut: Automaton, u: Any) -> str:
    index = {p: i for i, p in enumerate(aut.aps)}
    cubes = label_cubes(aut.bdd, u)
    if not cubes:
        return "f"
    if cubes == [{}]:
        return "t"
    return " | ".join(
        "&".join(("" if value else "!") + str(index[p]) for p, value in cube.items())
        for cube in cubes
    )


def _marks(m: frozenset[int]) -> str:
    return " {" + " ".join(map(str, sorted(m))) + "}" if m else ""


def to_hoa(aut: Automaton, name: str | None = None) -> str:
    """The HOA v1 text of `aut` (state- or transition-based acceptance as `aut` has it,
    explicit labels over AP indices)."""
    acc = aut.acceptance
    marks = aut.marks or ()
    on_edges = aut.edge_marks is not None
    props = ["trans-labels", "explicit-labels", "trans-acc" if on_edges else "state-acc"]
    every = [m for out in aut.edge_marks for m in out] if on_edges else marks
    if acc.num_sets and all(len(m) == 1 for m in every):
        props.append("colored")
    if aut.is_complete():
        props.append("complete")
    if aut.is_deterministic():
        props.append("deterministic")
    lines = ["HOA: v1"]
    if name is not None:
        lines.append(f"name: {_quote(name)}")
    lines += [
        f"States: {aut.num_states}",
        f"Start: {aut.initial}",
        " ".join(["AP:", str(len(aut.aps)), *map(_quote, aut.aps)]),
        f"acc-name: {acc}",
        f"Acceptance: {acc.num_sets} {acceptance_condition(acc)}",
        "properties: " + " ".join(props),
        "--BODY--",
    ]
    for q, out in enumerate(aut.edges):
        head = f"State: {q}"
        if aut.state_names is not None:
            head += " " + _quote(aut.state_names[q])
        head += _marks(marks[q])
        lines.append(head)
        edge_marks = aut.edge_marks[q] if on_edges else [frozenset()] * len(out)
        lines += [f"[{_hoa_label(aut, label)}] {dst}" + _marks(m)
                  for (label, dst), m in zip(out, edge_marks, strict=True)]
    lines.append("--END--")
    return "\n".join(lines) + "\n"


def write_hoa_stream(automata: Iterable[Automaton],
                     names: Iterable[str | None] | None = None) -> str:
    """Several automata as one HOA stream (each ends with `--END--`)."""
    auts = list(automata)
    labels = list(names) if names is not None else [None] * len(auts)
    if len(labels) != len(auts):
        raise ValueError(f"{len(labels)} names for {len(auts)} automata")
    return "".join(to_hoa(a, n) for a, n in zip(auts, labels, strict=True))
