"""The errors of spec files and the reader that checks their values' types, naming the
file and the field of each error."""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from typing import Any


class SpecError(ValueError):
    """A spec file that cannot be used; ``str()`` names the file and the field."""

    def __init__(self, path: str, field: str, message: str) -> None:
        self.path, self.field, self.message = path, field, message
        where = f"{path}: field {field!r}" if field else path
        super().__init__(f"{where}: {message}")


class SpecWarning(UserWarning):
    """A spec that is valid but does less than it may seem to ask (e.g. several agents
    and no barrier); ``str()`` names the file and the field."""

    def __init__(self, path: str, field: str, message: str) -> None:
        self.path, self.field, self.message = path, field, message
        super().__init__(f"{path}: field {field!r}: {message}")


class Reader:
    """Reads the values of one spec file, failing with errors that name it and the field."""

    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, field: str, message: str) -> SpecError:
        return SpecError(self.path, field, message)

    def table(self, value: Any, field: str, allowed: set[str]) -> Mapping[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(field, f"expected a table, got {show(value)}")
        unknown = sorted(set(value) - allowed)
        if unknown:
            close = difflib.get_close_matches(unknown[0], sorted(allowed), n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise self.fail(f"{field}.{unknown[0]}" if field else unknown[0],
                            f"unknown field; {hint}allowed here: {', '.join(sorted(allowed))}")
        return value

    def number(self, value: Any, field: str, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(field, f"expected a number, got {show(value)}")
        if not math.isfinite(value):
            raise self.fail(field, f"expected a finite number, got {value!r}")
        if positive and value <= 0:
            raise self.fail(field, f"must be positive, got {value!r}")
        return float(value)

    def vector(self, value: Any, field: str, n: int | None = None, positive: bool = False,
               what: str = "") -> tuple[float, ...]:
        if not isinstance(value, list) or not value:
            raise self.fail(field, f"expected a non-empty list of numbers, got {show(value)}")
        if n is not None and len(value) != n:
            raise self.fail(field, f"expected {n} numbers{what}, got {len(value)}")
        return tuple(self.number(v, f"{field}[{k}]", positive) for k, v in enumerate(value))

    def text(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.fail(field, f"expected a non-empty string, got {show(value)}")
        return value


def show(value: Any) -> str:
    """A value as TOML would spell it, with its type for the odd cases."""
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {value!r}"
    return repr(value)
