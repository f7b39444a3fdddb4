"""Benchmark of the exact verifier (``mas_bdd.mas.verify``) on synthesised controllers.

For each spec and method, in a fresh process: synthesise, then verify the result
``--repeat`` times (each call builds everything again: automata relations, safe sets,
reachable set, fixpoints); the median, the mode, the reachable states and the verdict.
The load average at the start of each run is recorded: the machine is shared.

Writes ``<out>/verify.json`` and ``<out>/verify.md``.

    python benchmarks/verify.py
    python benchmarks/verify.py --specs paper-2-agents --repeat 5 --out /tmp/verify
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from common import MARK, ROOT, finish, heading, run_fresh

METHODS = ("proposed", "monolithic")


def measure(spec: str, method: str, repeat: int) -> dict[str, Any]:
    """Synthesis time, and the verifier's times and findings (in this process)."""
    from mas_bdd.io.spec import load_spec
    from mas_bdd.mas import synthesize
    from mas_bdd.mas.verify import verify

    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    result = synthesize(load_spec(ROOT / "specs" / f"{spec}.toml"), method)
    synthesis = time.perf_counter() - t0
    if not result.realizable:
        return {"status": "unrealisable", "synthesis": synthesis, "load": load}
    times = []
    for _ in range(repeat):
        v = verify(result)
        times.append(v.seconds)
    return {"status": "ok", "synthesis": synthesis, "verify": times,
            "median": statistics.median(times), "mode": v.mode.value,
            "reachable": v.reachable, "verified": v.verified, "load": load}


def markdown(data: dict[str, Any]) -> str:
    lines = [
        *heading(data, "The exact verifier on synthesised controllers"),
        "Per spec and method one fresh process: synthesis, then `verify(result)` "
        f"{data['repeat']} times (median and all runs, seconds).  *load*: the 1-minute "
        "load average when the run started (the machine has "
        f"{data['machine'].get('nproc', '?')} cores and is shared, so times above the "
        "core count are stretched).",
        "",
        "| spec | method | synthesis | verify (median) | runs | mode | reachable | verdict "
        "| load |",
        "|---|---|---:|---:|---|---|---:|---|---:|",
    ]
    for row in data["rows"]:
        r = row["result"]
        if r["status"] != "ok":
            lines.append(f"| {row['spec']} | {row['method']} | | | | | | {r['status']} | |")
            continue
        reach = ", ".join(f"{k} {n:,}" for k, n in r["reachable"].items())
        runs = " ".join(f"{t:.2f}" for t in r["verify"])
        verdict = "verified" if r["verified"] else "VIOLATED"
        lines.append(f"| {row['spec']} | {row['method']} | {r['synthesis']:.1f} | "
                     f"{r['median']:.2f} | {runs} | {r['mode']} | {reach} | {verdict} | "
                     f"{r['load']:.1f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--specs", nargs="+", default=["paper-2-agents", "paper-3-agents"])
    p.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    p.add_argument("--repeat", type=int, default=3, help="verify calls per run")
    p.add_argument("--timeout", type=float, default=1800.0, help="seconds per run")
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    p.add_argument("--child", nargs=3, metavar=("SPEC", "METHOD", "REPEAT"),
                   help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        spec, method, repeat = args.child
        print(MARK + json.dumps(measure(spec, method, int(repeat))), flush=True)
        return 0
    rows = []
    for spec in args.specs:
        for method in args.methods:
            result = run_fresh(Path(__file__), ["--child", spec, method, str(args.repeat)],
                               args.timeout)
            rows.append({"spec": spec, "method": method, "result": result})
            print(spec, method, result.get("median", result["status"]), flush=True)
    return finish(args.out, "verify", argv, markdown, repeat=args.repeat, rows=rows)


if __name__ == "__main__":
    sys.exit(main())
