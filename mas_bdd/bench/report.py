"""A sweep's files: ``NAME.json`` (machine, configuration, every run, medians),
``NAME.csv`` (one row per run, the fields of :data:`~mas_bdd.bench.records.FIELDS`) and
``NAME.md`` (the table of medians); plots are :mod:`mas_bdd.bench.plots`.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

from mas_bdd.bench.records import FIELDS, FINISHED, label
from mas_bdd.files import write_text
from mas_bdd.mas import STEPS


def paths(prefix: Path) -> dict[str, Path]:
    """``--out DIR/NAME``: DIR/NAME.json, .csv and .md."""
    return {ext: prefix.with_name(f"{prefix.name}.{ext}") for ext in ("json", "csv", "md")}


def csv_cell(value: Any) -> str:
    """A value as the CSV holds it: empty for None, true/false, floats in full."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_csv(path: Path, records: list[dict[str, Any]]) -> None:
    """One row per record (atomically)."""
    out = io.StringIO()
    rows = csv.writer(out, lineterminator="\n")
    rows.writerow(FIELDS)
    for r in records:
        rows.writerow([csv_cell(r[k]) for k in FIELDS])
    write_text(path, out.getvalue(), durable=True)


def _num(value: Any, fmt: str) -> str:
    return "–" if value is None else format(value, fmt)


def _status(row: dict[str, Any]) -> str:
    if row["status"] == "unrealisable" and row["step"]:
        return f"unrealisable ({row['step']})"
    if row["status"] in ("timeout", "out-of-memory") and row["step"]:
        return f"{row['status']} (in {row['step']})"
    return row["status"]


HEAD = ("spec", "agents", "method", "γ", "η", "runs", "status", "total (s)", *STEPS, "size",
        "domain", "BDD nodes", "Ĉ_S size", "orders", "largest iterate", "peak live nodes",
        "peak RSS (MiB)", "min dist", "all reached", "verified", "verify (s)")


def _cells(row: dict[str, Any]) -> list[str]:
    yes = {None: "–", True: "yes", False: "no"}
    counts = [_num(row[k], ",") for k in ("size", "domain", "bdd_nodes", "safety_size")]
    if row["counts_vary"]:
        counts[0] += " (varies)"
    eta = "spec" if row["eta"] is None else f"{row['eta']:g}"
    return [row["spec"], str(row["agents"]), label(row), f"{row['gamma']:g}", eta,
            str(row["runs"]), _status(row), _num(row["time_total"], ".3f"),
            *(_num(row[f"time_{s}"], ".3f") for s in STEPS), *counts, _num(row["orders"], "d"),
            _num(row["peak_iterate_nodes"], ","), _num(row["peak_live_nodes"], ",.0f"),
            _num(row["peak_rss_mb"], ".0f"), _num(row["min_distance"], "g"),
            yes[row["all_reached"]], yes[row["verified"]], _num(row["time_verify"], ".3f")]


def handled(rows: list[dict[str, Any]], statuses: tuple[str, ...] = FINISHED
            ) -> dict[tuple[str, str], int | None]:
    """Per family and method, the most agents whose runs all ended with one of
    ``statuses`` (by default: finished within the caps, ok or unrealisable), for families
    swept over several agent counts."""
    seen: dict[tuple[str, str], set[int]] = {}
    done: dict[tuple[str, str], int] = {}
    for r in rows:
        key = (r["source"], label(r))
        seen.setdefault(key, set()).add(r["agents"])
        if r["status"] in statuses:
            done[key] = max(done.get(key, 0), r["agents"])
    return {key: done.get(key) for key, counts in seen.items() if len(counts) > 1}


def markdown(data: dict[str, Any], title: str) -> str:
    cfg, mach = data["config"], data["machine"]
    memory = f", memory cap {cfg['memory_gb']:g} GiB" if cfg["memory_gb"] else ""
    if cfg["scheduler"]:
        where = f"the workers of the Dask scheduler {cfg['scheduler']}"
    elif cfg["workers"] is None:
        where = f"{cfg['executor']} executor"
    else:
        where = f"{cfg['executor']} executor, {cfg['workers']} worker(s)"
    sim = (f"min dist and all reached: closed-loop simulation (seed {cfg['seed']} + run − 1)"
           if cfg["simulate"] else "no simulation")
    order = f"BDD variable order {cfg['layout'] or 'each method’s default'}" + (
        ", dynamic reordering" if cfg["reordering"] else "")
    lines = [
        f"# {title}", "",
        f"`{cfg['command']}`", "",
        f"{cfg['runs']} run(s) per point, each in a fresh process; {where}; time cap "
        f"{cfg['timeout']:g} s per run{memory}; {order}; η \"spec\": the spec's own "
        "cells.  Medians over the runs: times in seconds "
        "(`result.times`) over the runs that finished (ok or unrealisable), counts and "
        "simulation over the ok runs.  Size: allowed (state, input) pairs of the "
        "controller; domain: its states; BDD nodes: the controller's; Ĉ_S size: allowed "
        "pairs of the composed system (pruned by the barriers for the proposed method, "
        "admissible for the monolithic one); orders: the priority orders the sequential "
        "method planned in (the last one planned every agent, unless unrealisable); "
        "largest iterate: "
        "the largest fixpoint iterate (for a run stopped at a cap, the last reported); "
        f"peak live nodes: the BDD manager's peak (as CUDD samples it); {sim}.", "",
        "| " + " | ".join(HEAD) + " |", "|" + "---|" * len(HEAD),
    ]
    lines += ["| " + " | ".join(_cells(row)) + " |" for row in data["medians"]]
    reach, solved = handled(data["medians"]), handled(data["medians"], ("ok",))
    if reach:
        def most(n: int | None) -> str:
            return "none" if n is None else str(n)

        lines += ["", "Most agents solved (every run ok), and in brackets finished within "
                  "the caps (ok or unrealisable): "
                  + "; ".join(f"{key[0]}, {key[1]}: {most(solved[key])} ({most(n)})"
                              for key, n in reach.items()) + "."]
    lines += ["", "Machine: " + ", ".join([
        f"nproc {mach['nproc']}", f"CPU {mach['cpu'] or 'unknown'}", f"Python {mach['python']}",
        f"BDD backend {mach['dd_backend']} (dd {mach['dd']})",
        f"commit {mach['commit'] or 'unknown'}", mach["date"]]) + ".", ""]
    return "\n".join(lines)


def write_records(prefix: Path, data: dict[str, Any]) -> list[Path]:
    """Write NAME.json and NAME.csv next to ``prefix`` (each atomically, so a sweep
    stopped at any moment leaves whole files of the runs so far); their paths."""
    out = paths(prefix)
    write_text(out["json"], json.dumps(data, indent=2) + "\n", durable=True)
    write_csv(out["csv"], data["runs"])
    return [out["json"], out["csv"]]


def write_all(prefix: Path, data: dict[str, Any]) -> list[Path]:
    """Write NAME.json, NAME.csv and NAME.md next to ``prefix``; their paths."""
    written = write_records(prefix, data)
    write_text(paths(prefix)["md"], markdown(data, f"Benchmark {prefix.name}"))
    return [*written, paths(prefix)["md"]]


def read_records(prefix: Path) -> dict[str, Any] | None:
    """The NAME.json next to ``prefix`` (None if there is none); ValueError if it is not
    a sweep's file."""
    path = paths(prefix)["json"]
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise ValueError(f"{path}: cannot read it ({e.__class__.__name__})") from None
    if not (isinstance(data, dict) and isinstance(data.get("runs"), list)
            and isinstance(data.get("config"), dict)):
        raise ValueError(f"{path}: not the file of a sweep (no config and runs)")
    return data
