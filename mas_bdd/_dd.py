"""The dd package's two BDD modules, imported without networkx.

dd imports networkx when it loads, for one function of its pure-Python BDD that this
package never calls (``dd.bdd.to_nx``); that import is 0.4 s of every start-up.  It is
hidden while dd loads, then released, so ``import networkx`` elsewhere works as usual.
"""

from __future__ import annotations

import sys
from types import ModuleType


def _load() -> tuple[ModuleType | None, ModuleType]:
    hide = "networkx" not in sys.modules
    if hide:
        sys.modules["networkx"] = None  # type: ignore[assignment]  # import raises
    try:
        import dd.autoref as autoref

        try:
            import dd.cudd as cudd
        except ImportError:  # pragma: no cover - CUDD's extension missing on a platform
            cudd = None
    finally:
        if hide and sys.modules.get("networkx", 0) is None:
            del sys.modules["networkx"]
    return cudd, autoref


cudd, autoref = _load()
"""``dd.cudd`` (None where its compiled extension does not load) and ``dd.autoref``."""
