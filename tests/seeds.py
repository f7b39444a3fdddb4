"""Seeds of the random tests: fixed for CI, fresh with ``pytest --random-seed N``.

Every random test draws its generator from ``fresh(x)``: ``x`` itself by default, so a
failure repeats exactly; with ``--random-seed N`` (see ``conftest.py``) a seed derived
from ``(N, x)``, so each ``N`` is a new, repeatable set of cases.
"""

from __future__ import annotations

import hashlib

RUN: int | None = None  # the --random-seed of this session, set by conftest


def fresh(x: int | str) -> int | str:
    """The seed of the random case named ``x`` in this session."""
    if RUN is None:
        return x
    digest = hashlib.blake2b(f"{RUN}:{x!r}".encode(), digest_size=8).digest()
    return int.from_bytes(digest, "big")
