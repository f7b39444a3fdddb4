"""The fields of a run's record, and medians over the runs of each point.

A record is flat (one CSV row): the point (spec, source, method, the sequential method's
condition, gamma, eta — None for the spec's own cells —, agents, run),
how the run ended (status: ok, unrealisable, timeout, out-of-memory, error; the step it
ended in and a message), the seconds of every step and in total, the controller's size
(allowed state-input pairs), domain (states) and BDD nodes, the size of Ĉ_S (the
composed system's allowed inputs: pruned by the barriers for the proposed method,
admissible for the monolithic one), the priority orders a sequential run planned in,
the largest fixpoint iterate
(BDD nodes, also for a run stopped at a cap: as last reported) and the peak of the BDD
manager's live nodes (finished runs; as CUDD counts it, at garbage collections), peak
resident memory, the
child's wall time, with simulation the closest pairwise distance and whether every
agent reached its target, and with verification whether the closed loop verified and
the seconds it took.
"""

from __future__ import annotations

import statistics
from collections.abc import Iterable
from typing import Any

from mas_bdd.mas import STEPS

STATUSES = ("ok", "unrealisable", "timeout", "out-of-memory", "error", "skipped")
POINT = ("spec", "source", "method", "condition", "gamma", "eta", "agents")
TIME_FIELDS = tuple(f"time_{s}" for s in (*STEPS, "total"))
FIELDS = (*POINT, "run", "status", "step", "message", *TIME_FIELDS, "time_simulate", "size",
          "domain", "product_states", "bdd_nodes", "safety_size", "orders", "peak_iterate_nodes",
          "peak_live_nodes",
          "min_distance", "all_reached", "verified", "time_verify", "peak_rss_mb", "elapsed")
MEASURED = frozenset({*TIME_FIELDS, "time_simulate", "time_verify", "peak_iterate_nodes",
                      "peak_live_nodes", "peak_rss_mb", "elapsed"})
"""Fields that vary from one run of a point to the next (and between executors): the
largest iterate of a run stopped at a cap depends on when it was stopped, the manager's
live nodes on when Python frees BDDs."""
COUNTS = ("size", "domain", "product_states", "bdd_nodes", "safety_size")
FINISHED = ("ok", "unrealisable")  # runs whose times are the whole synthesis


def label(record: dict[str, Any]) -> str:
    """The method of a record or median row as tables and plots name it: with the
    sequential method's condition, as in "sequential (safe-set)"."""
    condition = record.get("condition")
    return record["method"] + ("" if condition is None else f" ({condition})")


def complete(record: dict[str, Any]) -> dict[str, Any]:
    """``record`` with every field of :data:`FIELDS` (None where absent), in that order."""
    extra = set(record) - set(FIELDS)
    if extra:
        raise ValueError(f"unknown record fields: {sorted(extra)}")
    return {k: record.get(k, "" if k == "message" else None) for k in FIELDS}


def comparable(record: dict[str, Any]) -> dict[str, Any]:
    """``record`` without the measured fields: what every executor must agree on."""
    return {k: v for k, v in record.items() if k not in MEASURED}


def _median(values: list[Any], low: bool = False) -> Any:
    values = [v for v in values if v is not None]
    if not values:
        return None
    return statistics.median_low(values) if low else statistics.median(values)


def _status(records: list[dict[str, Any]]) -> str:
    seen = [r["status"] for r in records]
    if len(set(seen)) == 1:
        return seen[0]
    return ", ".join(f"{seen.count(s)} {s}" for s in STATUSES if s in seen)


def medians(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per point (in the order the points first occur): the number of runs, the status
    (shared by all runs, else counts such as "2 ok, 1 timeout"), and medians of the
    times over the finished runs and of the counts and simulation over the ok runs."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault(tuple(r[k] for k in POINT), []).append(r)
    out = []
    for key, runs in groups.items():
        done = [r for r in runs if r["status"] in FINISHED]
        ok = [r for r in runs if r["status"] == "ok"]
        steps = {r["step"] for r in runs}
        row: dict[str, Any] = {**dict(zip(POINT, key, strict=True)), "runs": len(runs),
                               "status": _status(runs),
                               "step": steps.pop() if len(steps) == 1 else None}
        for k in (*TIME_FIELDS, "time_simulate", "time_verify", "peak_rss_mb",
                  "peak_live_nodes"):
            row[k] = _median([r[k] for r in done])
        row["peak_iterate_nodes"] = _median([r["peak_iterate_nodes"] for r in runs], low=True)
        row["orders"] = _median([r["orders"] for r in done], low=True)
        for k in COUNTS:
            row[k] = _median([r[k] for r in ok], low=True)
        row["counts_vary"] = any(len({r[k] for r in ok}) > 1 for k in COUNTS)
        row["min_distance"] = _median([r["min_distance"] for r in ok])
        for k in ("all_reached", "verified"):
            seen = [r[k] for r in ok if r[k] is not None]
            row[k] = all(seen) if seen else None
        out.append(row)
    return out
