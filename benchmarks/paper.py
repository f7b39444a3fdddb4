"""Reproduce the timing comparison of the paper (Sundarsingh, Das, Saoud, Jagtap, Table I):
the proposed three-step method against the monolithic baseline on the 2- and 3-agent
experiments of ``specs/paper-N-agents.toml``.

Every run is a fresh Python process (no BDD cache or manager shared between runs), with a
per-run timeout that records ``"timeout"`` instead of hanging.  Writes
``benchmarks/results/paper.json`` (machine, every run, medians) and
``benchmarks/results/paper.md`` (a table of medians next to the paper's numbers).

    python benchmarks/paper.py --agents 2 --runs 3
    python benchmarks/paper.py --agents 2 3 --methods proposed monolithic --timeout 1800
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

STEPS = ("abstraction", "translation", "local", "compose", "global", "total")

# Table I of the paper: MATLAB implementation on an AMD Ryzen 9 5950X (seconds)
REFERENCE = {
    "machine": "MATLAB, AMD Ryzen 9 5950X",
    "times": {
        "2": {"proposed": 32.11, "monolithic": 170.24},
        "3": {"proposed": 85985.0, "monolithic": None},
    },
    "notes": {"3": {"monolithic": "> 4 weeks (not finished)"}},
}


# ---------------------------------------------------------------- one run (child)


def worker(spec: str, method: str, layout: str) -> dict[str, Any]:
    """One synthesis in this process; the record the parent collects."""
    import resource

    from mas_bdd.io.spec import load_spec
    from mas_bdd.mas import synthesize

    problem = load_spec(spec)
    t0 = time.perf_counter()
    result = synthesize(problem, method, layout=layout)
    wall = time.perf_counter() - t0
    c = result.controller
    t1 = time.perf_counter()
    controller = None if c is None else {
        "size": c.size(), "domain": c.domain_size(), "bdd_nodes": c.bdd_nodes,
    }
    record: dict[str, Any] = {
        "status": "ok",
        "realizable": result.realizable,
        "failed_step": result.failed_step,
        "message": result.message,
        "times": {k: result.times[k] for k in STEPS},
        "wall": wall,
        "metrics_time": time.perf_counter() - t1,
        "controller": controller,
        "gamma": problem.gamma,
        "backend": result.ctx.backend_name,
        "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }
    return record


def run_child(spec: Path, method: str, layout: str, timeout: float) -> dict[str, Any]:
    """Run :func:`worker` in a fresh interpreter; timeouts and crashes become records."""
    return run_fresh(Path(__file__), ["--worker", str(spec), method, "--layout", layout],
                     timeout)


# ---------------------------------------------------------------- summary


def summarise(runs: list[dict[str, Any]], agents: list[int],
              methods: list[str]) -> list[dict[str, Any]]:
    """Medians of every time over the runs that finished, per (N, method)."""
    out = []
    for n in agents:
        for m in methods:
            mine = [r for r in runs if r["agents"] == n and r["method"] == m]
            ok = [r for r in mine if r["status"] == "ok"]
            row: dict[str, Any] = {
                "agents": n, "method": m, "runs": len(mine), "ok": len(ok),
                "timeouts": sum(r["status"] == "timeout" for r in mine),
                "errors": sum(r["status"] == "error" for r in mine),
            }
            if ok:
                row["times"] = {k: statistics.median(r["times"][k] for r in ok) for k in STEPS}
                row["elapsed"] = statistics.median(r["elapsed"] for r in ok)
                row["max_rss_mb"] = max(r["max_rss_mb"] for r in ok)
                real = {r["realizable"] for r in ok}
                row["realizable"] = real.pop() if len(real) == 1 else "varies"
                ctrls = [json.dumps(r["controller"], sort_keys=True) for r in ok]
                row["controller"] = ok[0]["controller"]
                row["controller_consistent"] = len(set(ctrls)) == 1
                row["failed_step"] = ok[0]["failed_step"]
            else:
                row["times"] = "timeout" if row["timeouts"] else "error"
            out.append(row)
    return out


def _fmt(t: Any) -> str:
    if t is None:
        return "–"
    if isinstance(t, str):
        return t
    return f"{t:.3f}" if t < 100 else f"{t:,.1f}"


def markdown(data: dict[str, Any]) -> str:
    mach, cfg = data["machine"], data["config"]
    lines = [
        "# Paper benchmark: proposed vs monolithic",
        "",
        f"Medians over {cfg['runs']} run(s) per row, each in a fresh process "
        f"(timeout {cfg['timeout']:g} s); times in seconds from `result.times`.",
        "",
        "| N | method | ok/runs | realizable | abstraction | translation | local | compose "
        "| global | total | paper total | controller size | domain | BDD nodes | max RSS (MB) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in data["medians"]:
        n, m = str(row["agents"]), row["method"]
        ref = REFERENCE["times"].get(n, {}).get(m)
        note = REFERENCE["notes"].get(n, {}).get(m)
        paper = note if note else ("–" if ref is None else f"{ref:,g}")
        times = row["times"]
        if isinstance(times, dict):
            cols = [_fmt(times[k]) for k in STEPS]
        else:
            limit = f"> {cfg['timeout']:g}" if times == "timeout" else times
            cols = ["–"] * (len(STEPS) - 1) + [limit]
        c = row.get("controller")
        sizes = ([f"{c['size']:,}", f"{c['domain']:,}", f"{c['bdd_nodes']:,}"] if c
                 else ["–", "–", "–"])
        if c and not row.get("controller_consistent", True):
            sizes[0] += " (varies)"
        real = row.get("realizable", "–")
        if real is False:
            real = f"no ({row.get('failed_step')})"
        elif real is True:
            real = "yes"
        rss = f"{row['max_rss_mb']:.0f}" if "max_rss_mb" in row else "–"
        lines.append(f"| {n} | {m} | {row['ok']}/{row['runs']} | {real} | "
                     + " | ".join(cols) + f" | {paper} | " + " | ".join(sizes) + f" | {rss} |")
    lines += ["", "Speed-up of the proposed method (monolithic total / proposed total):", ""]
    for n in cfg["agents"]:
        tot = {r["method"]: r["times"] for r in data["medians"] if r["agents"] == n}
        p, mo = tot.get("proposed"), tot.get("monolithic")
        if isinstance(p, dict) and isinstance(mo, dict) and p["total"] > 0:
            ours = f"{mo['total'] / p['total']:.2f}×"
        else:
            ours = "n/a"
        ref = REFERENCE["times"].get(str(n), {})
        if ref.get("proposed") and ref.get("monolithic"):
            theirs = f"{ref['monolithic'] / ref['proposed']:.2f}×"
        else:
            theirs = "> 28× (monolithic did not finish in 4 weeks)" if n == 3 else "n/a"
        lines.append(f"- N = {n}: here {ours}; paper {theirs}")
    lines += [
        "",
        f"Paper: {REFERENCE['machine']}.  "
        "Here: " + ", ".join([
            f"nproc {mach['nproc']}",
            f"CPU {mach['cpu'] or 'unknown'}",
            f"Python {mach['python']}",
            f"BDD backend {mach['dd_backend']} (dd {mach['dd']})",
            f"{mach['platform']}",
            f"commit {mach['commit'] or 'unknown'}",
            f"{mach['date']}",
        ]) + ".",
        "",
    ]
    return "\n".join(lines)


# ---------------------------------------------------------------- main


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3, help="runs per (N, method) (default 3)")
    ap.add_argument("--agents", type=int, nargs="+", default=[2, 3], choices=[2, 3],
                    help="numbers of agents: specs/paper-N-agents.toml (default 2 3)")
    ap.add_argument("--methods", nargs="+", default=["proposed", "monolithic"],
                    choices=["proposed", "monolithic"])
    ap.add_argument("--timeout", type=float, default=1800.0,
                    help="seconds per run before it is recorded as a timeout (default 1800)")
    ap.add_argument("--layout", default="agents", choices=["agents", "interleaved"],
                    help="BDD variable layout passed to synthesize (default agents)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results",
                    help="directory for paper.json and paper.md")
    ap.add_argument("--worker", nargs=2, metavar=("SPEC", "METHOD"), help=argparse.SUPPRESS)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.worker:
        record = worker(args.worker[0], args.worker[1], args.layout)
        print(MARK + json.dumps(record), flush=True)
        return 0
    if args.runs < 1:
        print("--runs must be at least 1", file=sys.stderr)
        return 2
    agents = sorted(set(args.agents))
    methods = list(dict.fromkeys(args.methods))
    runs: list[dict[str, Any]] = []
    for n in agents:
        spec = ROOT / "specs" / f"paper-{n}-agents.toml"
        for k in range(args.runs):
            for m in methods:  # interleaved, so drift of the machine hits both methods
                print(f"[paper] N={n} {m} run {k + 1}/{args.runs} ...", file=sys.stderr,
                      end=" ", flush=True)
                rec = run_child(spec, m, args.layout, args.timeout)
                rec = {"agents": n, "method": m, "run": k, "spec": str(spec.relative_to(ROOT)),
                       **rec}
                runs.append(rec)
                total = rec["times"]["total"] if rec["status"] == "ok" else None
                print(rec["status"] if total is None else f"{total:.3f} s", file=sys.stderr)
    data = {
        "machine": machine_info(),
        "config": {"runs": args.runs, "agents": agents, "methods": methods,
                   "timeout": args.timeout, "layout": args.layout},
        "reference": REFERENCE,
        "runs": runs,
        "medians": summarise(runs, agents, methods),
    }
    written = write_results(args.out, "paper", data, markdown(data))
    print(f"[paper] wrote {written[0]} and {written[1]}", file=sys.stderr)
    return 1 if any(r["status"] == "error" for r in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
