"""The process's memory cap: what the process holds, and room for arrays below the cap.

``Context(max_memory=M)`` (:mod:`mas_bdd.symbolic`) caps the whole process at ``M``
bytes of resident memory.  The BDD manager is capped at what the rest of the process does
not already hold (less a margin, as CUDD checks its cap only when it takes a new block of
nodes); work that builds large numpy arrays first asks :func:`reserve` for room: the
estimate must fit below the cap beside what the process holds, and the manager's cap is
lowered while the arrays live, so that the two together stay below ``M``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

MARGIN = 0.85  # share of the room below the cap that the BDD manager may fill
MIB = 2**20


def resident_bytes(pid: int | str = "self") -> int | None:
    """Resident memory of the process ``pid`` (this one by default; Linux /proc), None
    where it cannot be read."""
    try:
        fields = Path(f"/proc/{pid}/statm").read_text().split()
        return int(fields[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


def physical_bytes() -> int | None:
    """The machine's physical memory, None where it cannot be read."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return None


def manager_cap(max_memory: int, manager_bytes: int = 0) -> int:
    """The BDD manager's cap under a process cap of ``max_memory`` bytes, for a manager
    that holds ``manager_bytes`` now: the room the rest of the process leaves, with a
    margin (at least one MiB, so the manager can start and then report the cap)."""
    rest = max(0, (resident_bytes() or 0) - manager_bytes)
    return max(MIB, int((max_memory - rest) * MARGIN))


class CapReached(MemoryError):
    """The memory cap reached (or arrays estimated not to fit below it); ``str()`` says
    what needed how much."""


def mib(nbytes: float) -> str:
    return f"{nbytes / MIB:,.0f} MiB"


@contextmanager
def reserve(ctx: Any, nbytes: int, what: str) -> Iterator[None]:
    """Room for ``nbytes`` of arrays while the block runs, on a capped ``ctx``
    (:class:`~mas_bdd.symbolic.Context`; without a cap nothing is checked).  Raises
    :class:`CapReached` naming ``what`` before anything is allocated when the
    arrays do not fit beside what the process holds; otherwise the manager's cap is
    lowered by what they take until the block ends."""
    if ctx.max_memory is None or ctx.manager_cap is None:
        yield
        return
    held = resident_bytes() or 0
    room = ctx.max_memory - held - nbytes
    if room < 0:
        raise CapReached(f"{what} needs about {mib(nbytes)} of arrays, and the process "
                             f"already holds {mib(held)} of its {mib(ctx.max_memory)} cap")
    cap = ctx.manager_cap
    used = ctx.memory_in_use() or 0
    lowered = min(cap, used + int(room * MARGIN))
    ctx.cap_manager(lowered)
    try:
        yield
    except (RuntimeError, ValueError) as e:
        # dd.cudd reports a failed operation as a plain RuntimeError or ValueError (input
        # errors are subclasses); at the lowered cap, which is restored below, it is the cap
        if type(e) in (RuntimeError, ValueError) and ctx.out_of_memory():
            raise CapReached(f"{what}: its BDDs reached the {mib(lowered)} its arrays "
                              f"leave below the {mib(ctx.max_memory)} cap") from e
        raise
    finally:
        ctx.cap_manager(cap)
