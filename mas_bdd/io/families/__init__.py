"""Spec families: TOML specs generated for any number of agents, to measure scaling.

``ring-swap``: N agents evenly spaced on a circle around a central obstacle, each to
reach the 3×3 cells around its antipodal start (:mod:`.ring`); ``random-swap``: random
box obstacles, starts and targets, seeded (:mod:`.random_swap`); ``unicycle-swap``: the
ring with nondeterministic unicycles, 3-D cells (:mod:`.unicycle`).  All put pairwise
barriers between all agents on an S × S arena of unit cells (centres 0..S−1).
``mas-bdd gen FAMILY --agents N [--size S] [--obstacles K] [--seed R] [-o FILE]`` writes
one (:func:`cmd_gen`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from mas_bdd.io.families.common import FamilyError
from mas_bdd.io.families.ring import SIZE, ring_capacity, ring_swap
from mas_bdd.io.families.unicycle import unicycle_swap

__all__ = ["FAMILIES", "FamilyError", "add_gen_parser", "cmd_gen", "family_text",
           "ring_capacity", "ring_swap", "write_family"]


@dataclass(frozen=True)
class Family:
    """A family: its generator ``build(agents, **options)`` and the options it takes."""

    build: Callable[..., str]
    options: tuple[str, ...]  # of "size", "obstacles", "seed"
    about: str  # one line for ``mas-bdd gen --help``


def random_swap(agents: int, **options: int) -> str:
    """:func:`.random_swap.random_swap`, imported when called: it needs numpy, which
    ``mas-bdd --help`` does not load."""
    from mas_bdd.io.families.random_swap import random_swap as build

    return build(agents, **options)


FAMILIES: dict[str, Family] = {
    "ring-swap": Family(ring_swap, ("size",),
                        f"agents on a ring swap past a central obstacle (--size, default "
                        f"{SIZE})"),
    "random-swap": Family(random_swap, ("size", "obstacles", "seed"),
                          "random box obstacles, starts and targets (--size, --obstacles, "
                          "--seed)"),
    "unicycle-swap": Family(unicycle_swap, ("size",),
                            "ring-swap with nondeterministic unicycles, 3-D cells (--size)"),
}
OPTIONS = ("size", "obstacles", "seed")


def family_text(family: str, agents: int, **options: int) -> str:
    """TOML text of ``family`` with ``agents`` agents and the family's ``options``
    (``size``, ``obstacles``, ``seed``; left out: the family's default); raises
    :class:`FamilyError` naming the argument."""
    if family not in FAMILIES:
        raise FamilyError(f"unknown family {family!r}; known families: "
                          f"{', '.join(sorted(FAMILIES))}")
    fam = FAMILIES[family]
    extra = [o for o in options if o not in fam.options]
    if extra:
        takes = ", ".join(f"--{o}" for o in fam.options)
        raise FamilyError(f"{family} takes no --{extra[0]} (its options: {takes})")
    try:
        return fam.build(agents, **options)
    except FamilyError as e:
        raise FamilyError(f"{family}: {e}") from None


def write_family(family: str, agents: int, path: str | Path, **options: int) -> Path:
    """Write the spec of ``family`` with ``agents`` agents to ``path``; returns the path."""
    path = Path(path)
    path.write_text(family_text(family, agents, **options), encoding="utf-8")
    return path


def add_gen_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``gen FAMILY --agents N [--size S] [--obstacles K] [--seed R] [-o FILE]`` to the
    ``mas-bdd`` subcommands."""
    gen = subparsers.add_parser(
        "gen", help="generate the spec file of a family for N agents",
        description="Write the TOML spec of a spec family for N agents (stdout by default). "
        "Families: " + "; ".join(f"{k}: {f.about}" for k, f in FAMILIES.items()) + ".")
    gen.add_argument("family", help=f"family name: {', '.join(sorted(FAMILIES))}")
    gen.add_argument("--agents", type=int, required=True, metavar="N",
                     help="number of agents (at least 2)")
    gen.add_argument("--size", type=int, default=None, metavar="S",
                     help="arena side: S × S unit cells with centres 0..S-1 (default: the "
                     f"family's, {SIZE})")
    gen.add_argument("--obstacles", type=int, default=None, metavar="K",
                     help="random-swap: number of random box obstacles (default 4)")
    gen.add_argument("--seed", type=int, default=None, metavar="R",
                     help="random-swap: seed of the random arena, a non-negative integer "
                     "(default 0)")
    gen.add_argument("-o", "--output", default=None, metavar="FILE",
                     help="write to this file instead of stdout")
    gen.set_defaults(func=cmd_gen)
    return gen


def cmd_gen(args: argparse.Namespace) -> int:
    """``mas-bdd gen``: 0 written, 2 bad input (message on stderr)."""
    options = {o: getattr(args, o) for o in OPTIONS if getattr(args, o, None) is not None}
    try:
        text = family_text(args.family, args.agents, **options)
        if args.output is None:
            sys.stdout.write(text)
        else:
            Path(args.output).write_text(text, encoding="utf-8")
    except FamilyError as e:
        print(f"mas-bdd: gen: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"mas-bdd: gen: cannot write {args.output}: {e.strerror or e}", file=sys.stderr)
        return 2
    return 0
