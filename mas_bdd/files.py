"""Files written whole or not at all: a temporary file in the target's folder, renamed
over the target once complete.

A run killed while writing (a signal, a full disk, a file-size limit) leaves the previous
file, or none, never a truncated one; at worst a hidden ``.NAME.*.tmp*`` stays behind
next to it.  Results, controller files, bench files and plots all go through here.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


@contextlib.contextmanager
def atomic_path(path: str | Path, durable: bool = False) -> Iterator[Path]:
    """A temporary path next to ``path`` (same suffix, for writers that go by it) to
    write the file to; when the block ends without an exception it is renamed to
    ``path``, otherwise removed.  The rename alone is what keeps a killed writer from
    leaving half a file; ``durable`` also flushes the file to disk first (for files that
    took long to make: controller files, sweeps), so a power cut cannot leave an empty
    one.  The folder is made if missing."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".tmp{path.suffix}",
                                dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        if durable:
            with tmp.open("rb") as f:
                os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; as open() would
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w", durable: bool = False,
                **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary file next to ``path`` (``mode`` "w" or "wb", ``kwargs`` as for
    :func:`open`), renamed to ``path`` when the block ends without an exception (see
    :func:`atomic_path`)."""
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open writes whole files: mode 'w' or 'wb', not {mode!r}")
    with atomic_path(path, durable) as tmp, tmp.open(mode, **kwargs) as f:
        yield f


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | Path, text: str, durable: bool = False) -> None:
    """``path`` holds ``text`` (UTF-8), written atomically (see :func:`atomic_path`)."""
    with atomic_open(path, "w", durable, encoding="utf-8", newline="") as f:
        f.write(text)


def check_writable(folder: str | Path) -> None:
    """Raise :class:`OSError` unless files can be created in ``folder`` (made if missing):
    a probe file is created there and removed, so a long run finds out first."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fd, probe = tempfile.mkstemp(prefix=".mas-bdd-probe.", dir=folder)
    os.close(fd)
    os.unlink(probe)
