"""Checks of the library's arguments at the call, naming the parameter: a wrong name lists
the valid choices, a wrong type says what to pass instead (``synthesize("spec.toml")``
points to ``load_spec``), instead of an error from deep inside."""

from __future__ import annotations

from enum import Enum
from typing import Any, TypeVar

E = TypeVar("E", bound=Enum)


def choice(kind: type[E], value: Any, name: str) -> E:
    """``value`` as a member of the enum ``kind`` (a member or its value)."""
    if isinstance(value, kind):
        return value
    try:
        return kind(value)
    except ValueError:
        valid = ", ".join(repr(k.value) for k in kind)
        raise ValueError(f"{name} must be one of {valid}, got {value!r}") from None


def problem(value: Any) -> None:
    """A :class:`~mas_bdd.mas.Problem` (a spec file's path is not one)."""
    from mas_bdd.mas.problem import Problem

    if isinstance(value, Problem):
        return
    hint = (" (a spec file: load it first with mas_bdd.io.load_spec)"
            if isinstance(value, str) or hasattr(value, "__fspath__") else "")
    raise TypeError(f"synthesize() takes a Problem{hint}, got {type(value).__name__} "
                    f"{value!r}"[:200])


def memory(value: Any, name: str = "max_memory") -> None:
    """None or a positive whole number of bytes."""
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
        raise ValueError(f"{name} must be a positive whole number of bytes (e.g. 2**30 for "
                         f"1 GiB) or None, got {value!r}")


def callback(value: Any, name: str = "progress") -> None:
    """None or a callable."""
    if value is not None and not callable(value):
        raise TypeError(f"{name} must be a callable that takes a ProgressEvent, or None, "
                        f"got {value!r}")


def flag(value: Any, name: str) -> None:
    if not isinstance(value, bool):
        raise TypeError(f"{name} must be True or False, got {value!r}")
