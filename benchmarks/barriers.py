"""Benchmark of the barrier terms against the number of agents: why the scale stops.

On ``mas-bdd gen ring-swap --agents N`` (N = 2 … 6 by default), each in a fresh process
with a time cap, for both BDD variable orders: the BDD nodes of the joint safe set
``Ŝ = ∧ Ŝ_ij`` over all pairs, and of the kept pairs ``∧ keep_ij`` (the proposed
method's pruning, over the joint state and input) when conjoined into one BDD, with the
time each took.  These are the terms the joint fixpoints cut every iterate by: the
global game's safe set is Ŝ, and the proposed method's allowed inputs conjoin the kept
pairs with the local controllers (``Game.allowed``).

Writes ``<out>/barriers.json`` and ``<out>/barriers.md``.

    python benchmarks/barriers.py
    python benchmarks/barriers.py --agents 2 3 4 --timeout 60 --out /tmp/barriers
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from common import MARK, ROOT, machine_info, run_fresh, write_results

TERMS = ("safe", "keep")
LAYOUTS = ("interleaved", "agents")


def measure(agents: int, layout: str, term: str) -> dict[str, Any]:
    """The nodes of the conjunction of one term over all pairs (in this process)."""
    from mas_bdd.io.families import write_family
    from mas_bdd.io.spec import load_spec
    from mas_bdd.mas.pipeline import _pairs
    from mas_bdd.mas.setup import Clock, Layout, build_agents, translate_tasks
    from mas_bdd.progress import Reporter
    from mas_bdd.symbolic import Context

    with tempfile.TemporaryDirectory() as tmp:
        problem = load_spec(write_family("ring-swap", agents, Path(tmp) / "spec.toml"))
    ctx = Context()
    clock = Clock(Reporter(None))
    products, _, _ = build_agents(problem, translate_tasks(problem, clock), clock, ctx,
                                  Layout(layout))
    t0 = time.perf_counter()
    terms = _pairs(problem, products)
    pairs_time = time.perf_counter() - t0
    t0 = time.perf_counter()
    joint = ctx.true
    for t in terms:
        joint &= getattr(t, term)
    return {"status": "ok", "pairs": len(terms), "pair_nodes": len(getattr(terms[0], term)),
            "nodes": len(joint), "pairs_time": pairs_time,
            "conjoin_time": time.perf_counter() - t0}


def markdown(data: dict[str, Any]) -> str:
    lines = [
        "# Barrier terms against the number of agents",
        "",
        f"`{data['command']}` on {data['machine']['platform']}, "
        f"commit {data['machine'].get('commit', '?')}, {data['machine']['date']}.",
        "",
        "ring-swap with N agents (every pair has a barrier).  *pair*: nodes of one pair's "
        "term; *joint*: nodes of the conjunction over all pairs; *time*: seconds to build "
        "the pairs' terms + to conjoin them.  One run each, a fresh process, capped at "
        f"{data['timeout']:g} s.",
        "",
        "| agents | pairs | layout | Ŝ pair | Ŝ joint | Ŝ time | keep pair | keep joint "
        "| keep time |",
        "|---:|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for row in data["rows"]:
        cells = [str(row["agents"]), str(row["agents"] * (row["agents"] - 1) // 2),
                 row["layout"]]
        for term in TERMS:
            r = row[term]
            if r["status"] == "skipped":
                cells += ["", f"not run (timeout at N = {r['timed_out_at']})", ""]
                continue
            if r["status"] != "ok":
                cells += ["", r["status"], f"> {data['timeout']:g}"
                          if r["status"] == "timeout" else ""]
                continue
            cells += [f"{r['pair_nodes']:,}", f"{r['nodes']:,}",
                      f"{r['pairs_time']:.1f} + {r['conjoin_time']:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agents", type=int, nargs="+", default=[2, 3, 4, 5, 6])
    p.add_argument("--layouts", nargs="+", choices=LAYOUTS, default=list(LAYOUTS))
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per run")
    p.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    p.add_argument("--child", nargs=3, metavar=("N", "LAYOUT", "TERM"), help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        n, layout, term = args.child
        print(MARK + json.dumps(measure(int(n), layout, term)), flush=True)
        return 0
    rows = []
    stopped: dict[tuple[str, str], int] = {}  # (layout, term) -> N it ran out of time at
    for n in sorted(args.agents):
        for layout in args.layouts:
            row: dict[str, Any] = {"agents": n, "layout": layout}
            for term in TERMS:
                if (layout, term) in stopped:  # more pairs take longer still
                    row[term] = {"status": "skipped",
                                 "timed_out_at": stopped[(layout, term)]}
                    continue
                row[term] = run_fresh(Path(__file__), ["--child", str(n), layout, term],
                                      args.timeout)
                if row[term]["status"] == "timeout":
                    stopped[(layout, term)] = n
                print(n, layout, term, row[term].get("nodes", row[term]["status"]),
                      flush=True)
            rows.append(row)
    data = {"command": "python benchmarks/barriers.py " + " ".join(argv or sys.argv[1:]),
            "machine": machine_info(ROOT), "timeout": args.timeout, "rows": rows}
    for path in write_results(args.out, "barriers", data, markdown(data)):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
