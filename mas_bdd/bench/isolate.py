"""One task in a fresh child process, with a time cap and a memory cap.

The child (:mod:`mas_bdd.bench.worker`) reports the step it is in; this side kills it
when the time is up ("timeout") or its resident memory exceeds the cap ("out-of-memory";
the child's own ``RLIMIT_AS`` usually stops it first, with a ``MemoryError``), and turns
every ending, crashes included, into one record.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import mas_bdd
from mas_bdd.bench.grid import Task
from mas_bdd.bench.worker import MARK, OOM_WORDS
from mas_bdd.budget import resident_bytes

POLL = 0.05  # seconds between checks of the child's time and memory
PACKAGE_ROOT = Path(mas_bdd.__file__).absolute().parents[1]  # where children import it from
GIB = 2**30


@dataclass(frozen=True)
class Limits:
    """Caps per run: wall-clock seconds (the child's whole life) and GiB of memory; with
    ``stop_at_cap``, a point that reaches a cap at N agents is not run again with more
    agents in that round (its record says "skipped")."""

    timeout: float = 900.0
    memory_gb: float | None = None
    stop_at_cap: bool = False

    @property
    def memory_bytes(self) -> int | None:
        return None if self.memory_gb is None else int(self.memory_gb * GIB)


class _Reader(threading.Thread):
    """Collects the child's messages (the last step event, the result) from a pipe."""

    def __init__(self, stream: Any) -> None:
        super().__init__(daemon=True)
        self.stream = stream
        self.event: dict[str, Any] | None = None
        self.result: dict[str, Any] | None = None

    def run(self) -> None:
        for line in self.stream:
            if not line.startswith(MARK):
                continue
            try:
                message = json.loads(line[len(MARK):])
            except ValueError:
                continue
            if "event" in message:
                self.event = message["event"]
            elif "result" in message:
                self.result = message["result"]


class _Tail(threading.Thread):
    """The last few kB of the child's standard error."""

    def __init__(self, stream: Any, keep: int = 4000) -> None:
        super().__init__(daemon=True)
        self.stream, self.keep, self.text = stream, keep, ""

    def run(self) -> None:
        for chunk in self.stream:
            self.text = (self.text + chunk)[-self.keep:]


def _where(event: dict[str, Any] | None) -> str:
    """The last step event as words: "local (agent a1, reach iteration 12, 3,456 nodes)"."""
    if not event:
        return "start-up"
    bits = []
    if event.get("agent"):
        bits.append(f"agent {event['agent']}")
    if event.get("iteration"):
        nodes = event.get("nodes")
        bits.append(f"{event.get('phase')} iteration {event['iteration']}"
                    + (f", {nodes:,} nodes" if nodes else ""))
    return event["step"] + (f" ({', '.join(bits)})" if bits else "")


def _env() -> dict[str, str]:
    """The parent's environment with this package first on the path."""
    path = os.pathsep.join(p for p in (str(PACKAGE_ROOT), os.environ.get("PYTHONPATH", ""))
                           if p)
    return {**os.environ, "PYTHONPATH": path}


def base_record(task: Task) -> dict[str, Any]:
    return {"spec": task.spec, "source": task.source, "method": task.method,
            "condition": task.condition, "gamma": task.gamma, "eta": task.eta,
            "agents": task.agents, "run": task.run}


def run_isolated(task: Task, limits: Limits) -> dict[str, Any]:
    """Run ``task`` in a fresh interpreter under ``limits``; always returns a record."""
    record = base_record(task)
    try:
        record.update(_supervise(task, limits))
    except Exception as e:  # e.g. the interpreter cannot be started
        record.update(status="error", step=None, message=f"{type(e).__name__}: {e}")
    return record


def _supervise(task: Task, limits: Limits) -> dict[str, Any]:
    payload = json.dumps({"task": asdict(task), "memory_bytes": limits.memory_bytes})
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "mas_bdd.bench.worker"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env())
    reader, tail = _Reader(proc.stdout), _Tail(proc.stderr)
    reader.start()
    tail.start()
    killed, peak = None, 0
    try:
        proc.stdin.write(payload)
        proc.stdin.close()
    except OSError:  # the child died before reading: its exit says why
        pass
    deadline = start + limits.timeout
    limit = limits.memory_bytes
    try:
        while True:
            try:
                proc.wait(timeout=max(0.0, min(POLL, deadline - time.perf_counter())))
                break
            except subprocess.TimeoutExpired:
                pass
            rss = resident_bytes(proc.pid) or 0
            peak = max(peak, rss)
            if limit is not None and rss > limit:
                killed = "out-of-memory"
            elif time.perf_counter() >= deadline:
                killed = "timeout"
            if killed:
                break
    finally:  # a cap, or this process interrupted: the child goes too
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    elapsed = time.perf_counter() - start
    reader.join(timeout=5)
    tail.join(timeout=5)
    out: dict[str, Any] = {"elapsed": elapsed}
    event = reader.event
    step = event.get("step") if event else None
    if event and event.get("peak"):  # the largest iterate before the run was stopped
        out["peak_iterate_nodes"] = event["peak"]
    if killed == "timeout":
        return {**out, "status": "timeout", "step": step, "peak_rss_mb": peak / 2**20,
                "message": f"no result within {limits.timeout:g} s; last step: "
                f"{_where(event)}"}
    if killed == "out-of-memory":
        return {**out, "status": "out-of-memory", "step": step, "peak_rss_mb": peak / 2**20,
                "message": f"resident memory above {limits.memory_gb:g} GiB; last step: "
                f"{_where(event)}"}
    if reader.result is not None:
        return {**out, **reader.result}
    oom = limit is not None and any(w in tail.text.lower() for w in (*OOM_WORDS, "memoryerror"))
    last = tail.text.strip().splitlines()[-1:] or ["no message"]
    why = (f"out of memory under the cap of {limits.memory_gb:g} GiB" if oom
           else "the run ended without a result")
    return {**out, "status": "out-of-memory" if oom else "error", "step": step,
            "peak_rss_mb": peak / 2**20 or None,
            "message": f"{why} (exit status {proc.returncode}, last step: {_where(event)}): "
            f"{last[0][:300]}"}
