"""Which of the package's modules run compiled.

The build may compile some modules into C extensions from their own source (`setup.py`);
Python would then import the extension even after the source is edited. The finder
installed here uses a module's extension only if the build recorded the hash of the
source it was made from (`_compiled_sources.json`) and the source still has that hash;
else it imports the source, with a warning that a build would bring the extension back.
MAS_BDD_PURE_PYTHON=1 in the environment makes every module pure Python.

Compiled code never runs Python's signal handlers (Ctrl-C, a timeout's alarm) by itself:
the interpreter runs them when it enters Python code. So the compiled modules' long loops
call `checkpoint` once per step. This module is never compiled.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import json
import os
import sys
import warnings
from functools import cache
from pathlib import Path

__all__ = ["checkpoint", "compiled_modules", "install"]

RECORD = Path(__file__).with_name("_compiled_sources.json")


class _Finder(importlib.abc.MetaPathFinder):
    """For modules of `package`: the source instead of an extension that was not built
    from it."""

    def __init__(self, package: str, record: Path) -> None:
        self.prefix = package + "."
        self.record = record

    def find_spec(self, name: str, path: object, target: object = None
                  ) -> importlib.machinery.ModuleSpec | None:
        if not name.startswith(self.prefix):
            return None
        spec = importlib.machinery.PathFinder.find_spec(name, path)  # type: ignore[arg-type]
        origin = getattr(spec, "origin", None) or ""
        if not origin.endswith(tuple(importlib.machinery.EXTENSION_SUFFIXES)):
            return spec
        source = Path(origin).with_name(name.rpartition(".")[2] + ".py")
        if not source.is_file() or self._fresh(name, source):
            return spec
        return importlib.util.spec_from_file_location(name, source)

    def _fresh(self, name: str, source: Path) -> bool:
        """Whether the extension of module `name` was built from `source` as it is now."""
        if os.environ.get("MAS_BDD_PURE_PYTHON") == "1":
            return False
        built = _hashes(self.record).get(name)
        if built == hashlib.sha256(source.read_bytes()).hexdigest():
            return True
        warnings.warn(f"{name}: its compiled extension was not built from {source.name} as "
                      "it is now, so the source is used (slower until the next build, e.g. "
                      "`pip install -e .`)", RuntimeWarning, stacklevel=2)
        return False


@cache
def _hashes(record: Path) -> dict[str, str]:
    """The build's record: module name -> sha256 of the source its extension came from."""
    try:
        return json.loads(record.read_text())
    except (OSError, ValueError):
        return {}


def checkpoint() -> None:
    """Nothing; called from a compiled loop, it lets the interpreter run pending signal
    handlers (and switch threads), as it does on entering any Python function."""


def install(package: str) -> None:
    """Put the finder for `package`'s modules first on `sys.meta_path` (once)."""
    if not any(isinstance(f, _Finder) and f.prefix == package + "." for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder(package, RECORD))


def compiled_modules() -> list[str]:
    """The names of the loaded modules of mas_bdd that run as compiled extensions."""
    suffixes = tuple(importlib.machinery.EXTENSION_SUFFIXES)
    return sorted(name for name, module in list(sys.modules.items())
                  if name.startswith("mas_bdd.")
                  and (getattr(module, "__file__", None) or "").endswith(suffixes))
