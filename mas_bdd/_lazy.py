"""Package attributes imported on first use (PEP 562), so that importing a package does
not import every layer below it (the command line's start-up stays fast)."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any


def lazy_exports(package: str, namespace: dict[str, Any],
                 sources: Mapping[str, Sequence[str]]
                 ) -> tuple[list[str], Callable[[str], Any], Callable[[], list[str]]]:
    """``__all__``, ``__getattr__`` and ``__dir__`` for ``package`` (whose globals are
    ``namespace``): each name of ``sources[module]`` is imported from ``module`` when
    first asked for, then kept in ``namespace``."""
    where = {name: module for module, names in sources.items() for name in names}

    def getattr_(name: str) -> Any:
        if name not in where:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(where[name]), name)
        namespace[name] = value
        return value

    def dir_() -> list[str]:
        return sorted({*namespace, *where})

    return sorted(where), getattr_, dir_
