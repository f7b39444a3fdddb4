"""The SCOTS benchmarks: the kinematic vehicle in a maze (reach-avoid) and the DC-DC
boost converter (invariance), from ``specs/vehicle-maze.toml`` and ``specs/dcdc.toml``.

Every run is a fresh Python process.  Records cells, inputs, transitions of the
abstraction, the controller's domain (in cells), the abstraction time and the synthesis time
(translation, product and fixpoints), and writes ``benchmarks/results/scots.json`` and
``scots.md`` with medians next to published figures of SCOTS and Dionysos.jl.

    python benchmarks/scots.py --runs 3
    python benchmarks/scots.py --specs vehicle-maze --runs 1
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from common import MARK, ROOT, machine_info, run_fresh, write_results

SPECS = ("vehicle-maze", "dcdc")

# Published figures (seconds), on other machines; SCOTS v0.2's sparse engine, -O3, on a
# machine of this kind, for side-by-side reference.
REFERENCE = {
    "vehicle-maze": {"SCOTS (BDD)": (117.5, 480.4), "Dionysos.jl": (8.6, 6.5),
                     "SCOTS v0.2 sparse": (3.7, 0.27)},
    "dcdc": {"SCOTS (BDD)": (None, None, 93.0), "Dionysos.jl": (None, None, 4.8),
             "SCOTS v0.2 sparse": (0.39, 0.007)},
}
TARGET = {"vehicle-maze": 15.0, "dcdc": 5.0}


def worker(spec: str) -> dict[str, Any]:
    """Abstraction and synthesis of one spec in this process."""
    import resource

    from mas_bdd.io.spec import load_spec
    from mas_bdd.mas import synthesize

    problem = load_spec(spec)
    t0 = time.perf_counter()
    result = synthesize(problem, "monolithic")
    wall = time.perf_counter() - t0
    (agent,) = result.agents
    model = agent.model
    t = result.times
    c = result.controller
    return {
        "status": "ok",
        "realizable": result.realizable,
        "message": result.message,
        "cells": model.num_cells,
        "inputs": len(model.inputs),
        "transitions": model.num_transitions(),
        # cells with a winning (cell, automaton state), as SCOTS counts its domain
        "domain": None if c is None else result.ctx.count(
            result.ctx.exist(c.domain(), [agent.q]), list(model.x)),
        "abstraction": t["abstraction"],
        "synthesis": t["translation"] + t["local"] + t["compose"] + t["global"],
        "total": t["total"],
        "wall": wall,
        "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def summarise(runs: list[dict[str, Any]], specs: list[str]) -> list[dict[str, Any]]:
    out = []
    for name in specs:
        mine = [r for r in runs if r["spec"] == name]
        ok = [r for r in mine if r["status"] == "ok"]
        row: dict[str, Any] = {"spec": name, "runs": len(mine), "ok": len(ok)}
        if ok:
            for key in ("abstraction", "synthesis", "total"):
                row[key] = statistics.median(r[key] for r in ok)
            for key in ("cells", "inputs", "transitions", "domain", "realizable"):
                row[key] = ok[0][key]
            row["max_rss_mb"] = max(r["max_rss_mb"] for r in ok)
        else:
            row["status"] = mine[0]["status"] if mine else "not run"
        out.append(row)
    return out


def _s(t: Any) -> str:
    return "–" if t is None else (f"{t:.3f}" if t < 100 else f"{t:,.1f}")


def markdown(data: dict[str, Any]) -> str:
    mach, cfg = data["machine"], data["config"]
    lines = [
        "# SCOTS benchmarks",
        "",
        f"Medians over {cfg['runs']} run(s), each in a fresh process (timeout "
        f"{cfg['timeout']:g} s), monolithic method (one agent); seconds.",
        "",
        "| spec | ok/runs | realizable | cells | inputs | transitions | domain | abstraction "
        "| synthesis | total | target | max RSS (MB) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in data["medians"]:
        if not row["ok"]:
            lines.append(f"| {row['spec']} | 0/{row['runs']} | {row['status']} |"
                         + " – |" * 9)
            continue
        lines.append(
            f"| {row['spec']} | {row['ok']}/{row['runs']} | "
            f"{'yes' if row['realizable'] else 'no'} | {row['cells']:,} | {row['inputs']} | "
            f"{row['transitions']:,} | {row['domain'] or 0:,} | {_s(row['abstraction'])} | "
            f"{_s(row['synthesis'])} | {_s(row['total'])} | < {TARGET[row['spec']]:g} | "
            f"{row['max_rss_mb']:.0f} |")
    lines += ["", "Published figures (abstraction + synthesis, or total), other machines:", ""]
    for name in cfg["specs"]:
        for tool, figs in REFERENCE[name].items():
            text = (f"{_s(figs[2])} total" if len(figs) == 3
                    else f"{_s(figs[0])} + {_s(figs[1])}")
            lines.append(f"- {name}, {tool}: {text}")
    lines += ["", "Here: " + ", ".join([
        f"nproc {mach['nproc']}", f"CPU {mach['cpu'] or 'unknown'}",
        f"Python {mach['python']}", f"BDD backend {mach['dd_backend']} (dd {mach['dd']})",
        f"commit {mach['commit'] or 'unknown'}", f"{mach['date']}"]) + ".", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--specs", nargs="+", default=list(SPECS), choices=SPECS)
    ap.add_argument("--timeout", type=float, default=1800.0)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    ap.add_argument("--worker", metavar="SPEC", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(MARK + json.dumps(worker(args.worker)), flush=True)
        return 0
    if args.runs < 1:
        print("--runs must be at least 1", file=sys.stderr)
        return 2
    runs = []
    for k in range(args.runs):
        for name in args.specs:
            print(f"[scots] {name} run {k + 1}/{args.runs} ...", file=sys.stderr, end=" ",
                  flush=True)
            spec = ROOT / "specs" / f"{name}.toml"
            rec = {"spec": name, "run": k,
                   **run_fresh(Path(__file__), ["--worker", str(spec)], args.timeout)}
            runs.append(rec)
            print(f"{rec['total']:.3f} s" if rec["status"] == "ok" else rec["status"],
                  file=sys.stderr)
    data = {"machine": machine_info(),
            "config": {"runs": args.runs, "specs": args.specs, "timeout": args.timeout},
            "reference": REFERENCE, "runs": runs,
            "medians": summarise(runs, args.specs)}
    written = write_results(args.out, "scots", data, markdown(data))
    print(f"[scots] wrote {written[0]} and {written[1]}", file=sys.stderr)
    return 1 if any(r["status"] == "error" for r in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
