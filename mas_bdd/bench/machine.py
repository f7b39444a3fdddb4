"""The machine a benchmark ran on: CPUs, platform, versions, the git commit.

One place for every benchmark (``mas-bdd bench`` and the scripts in ``benchmarks/``).
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import subprocess
from pathlib import Path
from typing import Any

import mas_bdd

ROOT = Path(mas_bdd.__file__).absolute().parents[1]
"""The folder holding the imported ``mas_bdd`` package (the repository in a development
install)."""


def _version(name: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(name)
    except PackageNotFoundError:
        return None


def _cpu() -> str | None:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def _commit(root: Path) -> str | None:
    """HEAD of the repository at ``root``, marked "(modified)" with uncommitted changes."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                                text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return commit + (" (modified)" if dirty.strip() else "")


def machine_info(root: Path | None = None) -> dict[str, Any]:
    """CPUs, platform, Python, BDD backend and package versions, the commit of ``root``
    (default: the repository holding this package) and the date (UTC)."""
    from mas_bdd.symbolic import Context

    try:
        nproc = len(os.sched_getaffinity(0))  # what `nproc` prints
    except AttributeError:  # pragma: no cover - not Linux
        nproc = os.cpu_count()
    return {
        "nproc": nproc,
        "cpu_count": os.cpu_count(),
        "cpu": _cpu(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "dd_backend": Context().backend_name,
        "dd": _version("dd"),
        "numpy": _version("numpy"),
        "commit": _commit(ROOT if root is None else root),
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
