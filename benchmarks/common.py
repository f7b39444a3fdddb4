"""What the benchmark scripts share: one run per fresh interpreter, and the machine.

A child prints one line ``MARK + json`` with its record; the parent turns timeouts and
crashes into records instead of hanging or failing.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from mas_bdd.bench.machine import machine_info

ROOT = Path(__file__).resolve().parents[1]
MARK = "BENCHMARK-RESULT "
__all__ = ["MARK", "ROOT", "finish", "heading", "machine_info", "run_fresh", "write_results"]


def run_fresh(script: Path, args: list[str], timeout: float) -> dict[str, Any]:
    """Run ``script args`` in a fresh interpreter and return the record it printed."""
    cmd = [sys.executable, str(script.resolve()), *args]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)}
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT,
                              env=env, check=False)
    except subprocess.TimeoutExpired:
        return {"status": "timeout", "timeout": timeout, "elapsed": time.perf_counter() - t0}
    elapsed = time.perf_counter() - t0
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(MARK)]
    if proc.returncode != 0 or not lines:
        return {"status": "error", "returncode": proc.returncode, "elapsed": elapsed,
                "stderr": proc.stderr[-2000:]}
    record = json.loads(lines[-1][len(MARK):])
    record["elapsed"] = elapsed  # including interpreter start-up and imports
    return record


def write_results(out: Path, name: str, data: dict[str, Any], markdown: str) -> list[Path]:
    """Write ``out/name.json`` (the data) and ``out/name.md``; return both paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"{name}.json", out / f"{name}.md"]
    paths[0].write_text(json.dumps(data, indent=2) + "\n")
    paths[1].write_text(markdown)
    return paths


def finish(out: Path, name: str, argv: list[str] | None, markdown: Any, **data: Any) -> int:
    """Write ``out/name.json`` and ``.md`` of ``data`` with the command and the machine
    (``markdown`` renders the data), print their paths; the exit status 0."""
    data = {"command": f"python benchmarks/{name}.py " + " ".join(argv or sys.argv[1:]),
            "machine": machine_info(ROOT), **data}
    for path in write_results(out, name, data, markdown(data)):
        print(path)
    return 0


def heading(data: dict[str, Any], title: str) -> list[str]:
    """The first lines of a results page: its title, the command, machine and commit."""
    return [f"# {title}", "", f"`{data['command']}` on {data['machine']['platform']}, "
            f"commit {data['machine'].get('commit', '?')}, {data['machine']['date']}.", ""]
