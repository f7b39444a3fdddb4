"""The SCOTS benchmarks: the kinematic vehicle in a maze (reach-avoid) and the DC-DC
boost converter (invariance), from ``specs/vehicle-maze.toml`` and ``specs/dcdc.toml``,
beside SCOTS v0.2 run on the same machine.

Every run is a fresh process, ours and SCOTS's interleaved.  Ours records cells, inputs,
transitions, the domain (cells won at the initial automaton state, and those of them
outside the target, as SCOTS counts), the abstraction and synthesis times, peak RSS and
BDD nodes; cases: both benchmarks, the vehicle at η = 0.1 and 0.05 on every dimension
(8× and 64× the cells), and the vehicle kept safe between sampling instants.  With
``--scots DIR`` (SCOTS v0.2's examples built there, see ``SCOTS_BINARIES``) SCOTS's own
abstraction and synthesis times, transitions, domain and peak RSS are recorded too.
Writes ``benchmarks/results/scots.json`` and ``scots.md`` with medians next to
published figures of SCOTS and Dionysos.jl.

    python benchmarks/scots.py --runs 3 --timeout 1500 --scots /work/ref/scots/bin
    python benchmarks/scots.py --cases vehicle-maze --runs 1
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from common import MARK, ROOT, machine_info, run_fresh, write_results

CASES: dict[str, dict[str, Any]] = {  # name -> spec and overrides
    "vehicle-maze": {"spec": "vehicle-maze"},
    "dcdc": {"spec": "dcdc"},
    "vehicle-maze-between": {"spec": "vehicle-maze", "between_samples": True},
    "vehicle-maze-eta0.1": {"spec": "vehicle-maze", "eta": 0.1},
    "vehicle-maze-eta0.05": {"spec": "vehicle-maze", "eta": 0.05},
}
DEFAULT = ("vehicle-maze", "dcdc", "vehicle-maze-between", "vehicle-maze-eta0.1",
           "vehicle-maze-eta0.05")
ONCE = ("vehicle-maze-between", "vehicle-maze-eta0.1", "vehicle-maze-eta0.05")  # slow: one run
SCOTS_BINARIES = {  # case -> SCOTS v0.2 example (built with -O3; eta edited for the others)
    "vehicle-maze": "vehicle", "dcdc": "dcdc",
    "vehicle-maze-eta0.1": "vehicle-eta0.1", "vehicle-maze-eta0.05": "vehicle-eta0.05",
}

# Published figures (seconds: abstraction, synthesis), on other machines.
REFERENCE = {
    "vehicle-maze": {"SCOTS (BDD)": (117.5, 480.4), "Dionysos.jl": (8.6, 6.5)},
    "dcdc": {"SCOTS (BDD)": (None, 93.0), "Dionysos.jl": (None, 4.8)},
}


def worker(case: str) -> dict[str, Any]:
    """Abstraction and synthesis of one case in this process."""
    import dataclasses
    import resource

    from mas_bdd.io.results import domain_cells
    from mas_bdd.io.spec import load_spec
    from mas_bdd.mas import synthesize
    from mas_bdd.sim.refined import RefinedController

    conf = CASES[case]
    problem = load_spec(ROOT / "specs" / f"{conf['spec']}.toml", eta=conf.get("eta"))
    if conf.get("between_samples"):
        problem = dataclasses.replace(problem, agents=tuple(
            dataclasses.replace(a, between_samples=True) for a in problem.agents))
    t0 = time.perf_counter()
    result = synthesize(problem, "proposed")
    wall = time.perf_counter() - t0
    (agent,) = result.agents
    model, ctx, c = agent.model, result.ctx, result.controller
    t = result.times
    outside = None
    if c is not None and "target" in agent.atoms:  # SCOTS leaves the target out
        start, won = agent.initial_states(), c.domain()
        cells = ctx.forall(~start | won, [agent.q]) & ~agent.atoms["target"][1]
        outside = ctx.count(cells, list(model.x))
    return {
        "status": "ok",
        "realizable": result.realizable,
        "cells": model.num_cells,
        "inputs": len(model.inputs),
        "transitions": model.num_transitions(),
        "domain": domain_cells(RefinedController.of(result)),
        "domain_outside_target": outside,
        "product_states": None if c is None else c.domain_size(),
        "relation_nodes": ctx.nodes(model.transitions),
        "controller_nodes": None if c is None else c.bdd_nodes,
        "peak_live_nodes": ctx.peak_live_nodes(),
        "abstraction": t["abstraction"],
        "synthesis": t["translation"] + t["local"] + t["compose"] + t["global"],
        "total": t["total"],
        "wall": wall,
        "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def run_scots(binary: Path, timeout: float) -> dict[str, Any]:
    """One run of a SCOTS example in a scratch folder (it writes its controller there):
    its two ``Elapsed time`` lines, transitions, domain and the process's peak RSS."""
    with tempfile.TemporaryDirectory() as tmp, open(Path(tmp) / "out", "w+") as log:
        t0 = time.perf_counter()
        proc = subprocess.Popen([str(binary)], cwd=tmp, stdout=log, stderr=subprocess.STDOUT)
        timer = threading.Timer(timeout, proc.kill)
        timer.start()
        _, status, usage = os.wait4(proc.pid, 0)  # its own peak RSS, not other children's
        proc.returncode = status
        expired = not timer.is_alive()
        timer.cancel()
        wall = time.perf_counter() - t0
        log.seek(0)
        out = log.read()
    if expired:
        return {"status": "timeout", "timeout": timeout}
    times = [float(v) for v in re.findall(r"Elapsed time is ([0-9.eE+-]+) seconds", out)]
    found = {k: re.search(p, out) for k, p in (
        ("transitions", r"Number of transitions: (\d+)"),
        ("domain", r"Winning domain size: (\d+)"))}
    if len(times) != 2 or not all(found.values()):
        return {"status": "error", "output": out[-2000:]}
    return {"status": "ok", "abstraction": times[0], "synthesis": times[1],
            "total": sum(times), "wall": wall, "max_rss_mb": usage.ru_maxrss / 1024,
            **{k: int(m.group(1)) for k, m in found.items()}}


def summarise(runs: list[dict[str, Any]], cases: list[str], tool: str) -> list[dict[str, Any]]:
    out = []
    for name in cases:
        mine = [r for r in runs if r["case"] == name and r["tool"] == tool]
        if not mine:
            continue
        ok = [r for r in mine if r["status"] == "ok"]
        row: dict[str, Any] = {"case": name, "tool": tool, "runs": len(mine), "ok": len(ok)}
        if ok:
            for key in ("abstraction", "synthesis", "total", "wall"):
                row[key] = statistics.median(r[key] for r in ok)
            for key in ("cells", "inputs", "transitions", "domain", "domain_outside_target",
                        "product_states", "relation_nodes", "controller_nodes", "realizable"):
                if key in ok[0]:
                    row[key] = ok[0][key]
            for key in ("max_rss_mb", "peak_live_nodes"):
                if ok[0].get(key) is not None:
                    row[key] = max(r[key] for r in ok)
        else:
            row["status"] = mine[0]["status"]
        out.append(row)
    return out


def _s(t: Any) -> str:
    return "–" if t is None else (f"{t:.2f}" if t < 100 else f"{t:,.0f}")


def _n(v: Any) -> str:
    return "–" if v is None else f"{v:,}"


def markdown(data: dict[str, Any]) -> str:
    mach, cfg = data["machine"], data["config"]
    lines = [
        "# SCOTS benchmarks",
        "",
        f"Medians over {cfg['runs']} run(s) ({', '.join(ONCE)}: one), each in a fresh "
        "process, ours and SCOTS v0.2's interleaved"
        f" (timeout {cfg['timeout']:g} s); seconds of abstraction and synthesis "
        "as each tool times them (ours: `mas-bdd run`'s times, one agent; SCOTS: its two "
        "`tic`/`toc`s), wall: the whole process from the parent.  Domain: cells won at the "
        "initial automaton state (outside the target in brackets, as SCOTS counts).",
        "",
        "| case | tool | ok/runs | transitions | domain | abstraction | synthesis | total "
        "| wall | peak RSS (MB) | relation / controller / peak live BDD nodes |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in data["medians"]:
        head = f"| {row['case']} | {row['tool']} | {row['ok']}/{row['runs']} |"
        if not row["ok"]:
            lines.append(head + f" {row['status']} |" + " – |" * 8)
            continue
        dom = _n(row.get("domain"))
        if row.get("domain_outside_target") is not None:
            dom += f" ({row['domain_outside_target']:,})"
        nodes = " / ".join(_n(row.get(k)) for k in
                           ("relation_nodes", "controller_nodes", "peak_live_nodes"))
        lines.append(
            f"{head} {_n(row['transitions'])} | {dom} | {_s(row['abstraction'])} | "
            f"{_s(row['synthesis'])} | {_s(row['total'])} | {_s(row['wall'])} | "
            f"{row['max_rss_mb']:,.0f} | {nodes if row['tool'] == 'mas-bdd' else '–'} |")
    lines += ["", "Published figures (abstraction + synthesis), other machines:", ""]
    for name, tools in REFERENCE.items():
        for tool, (a, s) in tools.items():
            lines.append(f"- {name}, {tool}: {_s(a)} + {_s(s)}")
    lines += ["", "Here: " + ", ".join([
        f"nproc {mach['nproc']}", f"CPU {mach['cpu'] or 'unknown'}",
        f"Python {mach['python']}", f"BDD backend {mach['dd_backend']} (dd {mach['dd']})",
        f"commit {mach['commit'] or 'unknown'}", f"{mach['date']}"]) + ".", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--cases", nargs="+", default=list(DEFAULT), choices=CASES)
    ap.add_argument("--scots", type=Path, help="folder with SCOTS v0.2's example binaries")
    ap.add_argument("--timeout", type=float, default=1800.0)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    ap.add_argument("--worker", metavar="CASE", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(MARK + json.dumps(worker(args.worker)), flush=True)
        return 0
    if args.runs < 1:
        print("--runs must be at least 1", file=sys.stderr)
        return 2
    runs = []
    for k in range(args.runs):
        for name in args.cases:
            if k > 0 and name in ONCE:
                continue
            jobs = [("mas-bdd", lambda n=name: run_fresh(Path(__file__), ["--worker", n],
                                                         args.timeout))]
            binary = args.scots / SCOTS_BINARIES[name] if args.scots and name in \
                SCOTS_BINARIES else None
            if binary is not None and binary.exists():
                jobs.append(("SCOTS v0.2", lambda b=binary: run_scots(b, args.timeout)))
            for tool, job in (jobs if k % 2 == 0 else jobs[::-1]):
                print(f"[scots] {name} {tool} run {k + 1}/{args.runs} ...", file=sys.stderr,
                      end=" ", flush=True)
                rec = {"case": name, "tool": tool, "run": k, **job()}
                runs.append(rec)
                print(f"{rec['total']:.2f} s" if rec["status"] == "ok" else rec["status"],
                      file=sys.stderr)
    data = {"machine": machine_info(),
            "config": {"runs": args.runs, "cases": args.cases, "timeout": args.timeout},
            "reference": REFERENCE, "runs": runs,
            "medians": [*summarise(runs, args.cases, "mas-bdd"),
                        *summarise(runs, args.cases, "SCOTS v0.2")]}
    written = write_results(args.out, "scots", data, markdown(data))
    print(f"[scots] wrote {written[0]} and {written[1]}", file=sys.stderr)
    return 1 if any(r["status"] == "error" for r in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
