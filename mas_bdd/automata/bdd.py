"""The BDD package behind automaton labels: CUDD when it loads, else dd's pure-Python BDD."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from mas_bdd._dd import autoref, cudd

_backend = cudd if cudd is not None else autoref  # dd's pure-Python BDD without CUDD
# Automata are small: a 1 MiB estimate makes a CUDD manager ~600x faster to create than
# CUDD's default, 0.016 against 10 ms (a sizing hint, not a limit: tables and cache grow;
# the translator makes two managers per formula, and its heaviest formulas are no slower).
_OPTIONS: dict[str, int] = (
    {"memory_estimate": 2**20, "initial_cache_size": 2**8} if cudd is not None else {})

__all__ = ["BACKEND", "SCRATCH_MEMORY", "label_cubes", "new_manager", "outgrew"]

BACKEND: str = _backend.__name__
"""Module name of the dd backend in use (`dd.cudd` or `dd.autoref`)."""


SCRATCH_MEMORY = 2**30
"""Bytes a scratch manager may take (CUDD only): an operation beyond it fails (`outgrew`)
instead of taking the machine's memory (the obligations of some formulas are exponential
BDDs)."""


def new_manager(variables: Iterable[str] = (), scratch: bool = False) -> Any:
    """A fresh BDD manager with `variables` declared in this order, without reordering.

    `scratch`: a short-lived working manager (the translator's obligations), capped at
    `SCRATCH_MEMORY`."""
    bdd = _backend.BDD(**_OPTIONS)
    bdd.configure(reordering=False)
    if scratch and cudd is not None:
        bdd.configure(max_memory=SCRATCH_MEMORY)
    names = list(variables)
    if names:
        bdd.declare(*names)
    return bdd


def outgrew(error: Exception) -> bool:
    """Whether `error` is a CUDD operation that gave no result: dd.cudd reports CUDD's NULL
    result as a ValueError naming the NULL node. On a capped manager (`SCRATCH_MEMORY`)
    that is most likely the cap reached; dd does not say CUDD's error code."""
    return cudd is not None and type(error) is ValueError and "NULL" in str(error)


def label_cubes(bdd: Any, u: Any) -> list[dict[str, bool]]:
    """An irredundant sum-of-products cover of the BDD u, as a list of cubes.

    A cube maps variables to their values; `[]` is false and `[{}]` is true. This is
    Minato's ISOP (irredundant sum of products, "Fast generation of prime-irredundant
    covers from binary decision diagrams", 1993) with equal lower and upper bounds.
    """
    cubes = [sorted(c.items(), key=lambda item: bdd.level_of_var(item[0]))
             for c in _isop(bdd, u, u, {})[0]]
    # Positive literals of earlier variables first: `a & !b | !a & b`.
    cubes.sort(key=lambda c: [(bdd.level_of_var(v), not value) for v, value in c])
    return [dict(c) for c in cubes]


def _isop(bdd: Any, lower: Any, upper: Any,
          memo: dict[tuple[Any, Any], tuple[list[dict[str, bool]], Any]]
          ) -> tuple[list[dict[str, bool]], Any]:
    if lower == bdd.false:
        return [], bdd.false
    if upper == bdd.true:
        return [{}], bdd.true
    key = (lower, upper)
    if key in memo:
        return memo[key]
    v = min((w.var for w in (lower, upper) if w != bdd.true and w != bdd.false),
            key=bdd.level_of_var)
    l0, l1 = bdd.let({v: False}, lower), bdd.let({v: True}, lower)
    u0, u1 = bdd.let({v: False}, upper), bdd.let({v: True}, upper)
    c0, f0 = _isop(bdd, l0 & ~u1, u0, memo)
    c1, f1 = _isop(bdd, l1 & ~u0, u1, memo)
    cd, fd = _isop(bdd, (l0 & ~f0) | (l1 & ~f1), u0 & u1, memo)
    x = bdd.var(v)
    cubes = [{v: False, **c} for c in c0] + [{v: True, **c} for c in c1] + cd
    result = cubes, (~x & f0) | (x & f1) | fd
    memo[key] = result
    return result
