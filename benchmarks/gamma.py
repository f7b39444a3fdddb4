"""γ sweep (the paper's Fig. 1): controller size and synthesis time of both methods
against the barrier's γ, on ``specs/paper-N-agents.toml``.

Every run is a fresh Python process; per run round all γ and both methods follow one
another, so drift of the machine hits every point alike.  Writes
``benchmarks/results/gamma.json`` (per N: machine, config, every run, medians; the
entries of other N already in the file are kept), ``gamma.md`` (tables of medians) and,
with matplotlib (the ``plot`` extra), ``gamma-size.png`` and ``gamma-time.png``.

    python benchmarks/gamma.py                          # 2 agents, 3 runs, the full grid
    python benchmarks/gamma.py --agents 3 --runs 1      # ~25 s per proposed run
    python benchmarks/gamma.py --gammas 0.1 0.5 0.9 --methods proposed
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

from mas_bdd.mas import STEPS

GAMMAS = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95)
METHODS = ("proposed", "monolithic")
TIMES = (*STEPS, "total")


# ---------------------------------------------------------------- one run (child)


def worker(spec: str, method: str, gamma: float) -> dict[str, Any]:
    """One synthesis at ``gamma`` in this process; the record the parent collects."""
    import resource

    from mas_bdd.io import load_spec
    from mas_bdd.mas import synthesize

    result = synthesize(load_spec(spec, gamma=gamma), method)
    t = time.perf_counter()
    c = result.controller
    counts = None if c is None else {
        "size": c.size(), "domain": c.domain_size(), "bdd_nodes": c.bdd_nodes,
    }
    if counts is not None and method == "proposed":  # Ĉ_S, pruned by the barriers
        counts["safety_size"] = result.safety_controller().size()
    return {
        "status": "ok",
        "realizable": result.realizable,
        "failed_step": result.failed_step,
        "times": {k: result.times[k] for k in TIMES},
        "counts": counts,
        "metrics_time": time.perf_counter() - t,
        "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


# ---------------------------------------------------------------- summary


def medians(runs: list[dict[str, Any]], gammas: list[float],
            methods: list[str]) -> list[dict[str, Any]]:
    """Per (γ, method): median times over the finished runs, and their counts."""
    out = []
    for g in gammas:
        for m in methods:
            mine = [r for r in runs if r["gamma"] == g and r["method"] == m]
            ok = [r for r in mine if r["status"] == "ok"]
            row: dict[str, Any] = {"gamma": g, "method": m, "runs": len(mine), "ok": len(ok)}
            if ok:
                row["times"] = {k: statistics.median(r["times"][k] for r in ok) for k in TIMES}
                row["realizable"] = all(r["realizable"] for r in ok)
                row["failed_step"] = ok[0]["failed_step"]
                row["counts"] = ok[0]["counts"]
                row["counts_consistent"] = len({json.dumps(r["counts"]) for r in ok}) == 1
                row["max_rss_mb"] = max(r["max_rss_mb"] for r in ok)
            else:
                row["status"] = "timeout" if any(r["status"] == "timeout" for r in mine) \
                    else "error"
            out.append(row)
    return out


def _cell(row: dict[str, Any] | None, what: str) -> str:
    if row is None:
        return "–"
    if "times" not in row:
        return row["status"]
    if what == "total":
        return f"{row['times']['total']:.3f}"
    c = row["counts"]
    if c is None:
        return f"unrealisable ({row['failed_step']})" if what == "size" else "–"
    return f"{c[what]:,}" + ("" if row["counts_consistent"] else " (varies)")


COLUMNS = {"total": "total (s)", "size": "size", "safety_size": "Ĉ_S", "domain": "domain",
           "bdd_nodes": "BDD nodes"}


def _columns(method: str) -> list[str]:
    return [w for w in COLUMNS if w != "safety_size" or method == "proposed"]


def markdown(data: dict[str, Any]) -> str:
    lines = ["# γ sweep: controller size and synthesis time against γ", "",
             "Medians over fresh-process runs; times in seconds (`result.times`, total of "
             "all steps).  Size: allowed (state, input) pairs of the final controller; "
             "Ĉ_S: of the proposed method's safety controller, pruned by the barriers.", ""]
    for n, entry in sorted(data["specs"].items()):
        cfg, mach = entry["config"], entry["machine"]
        rows = {(r["gamma"], r["method"]): r for r in entry["medians"]}
        methods = cfg["methods"]
        lines += [f"## {n} agents (`{entry['spec']}`, {cfg['runs']} run(s) per point)", ""]
        head = ["γ"] + [f"{m} {COLUMNS[w]}" for m in methods for w in _columns(m)]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for g in cfg["gammas"]:
            cells = [f"{g:g}"]
            for m in methods:
                cells += [_cell(rows.get((g, m)), w) for w in _columns(m)]
            lines.append("| " + " | ".join(cells) + " |")
        lines += ["", "Machine: " + ", ".join([
            f"nproc {mach['nproc']}", f"CPU {mach['cpu'] or 'unknown'}",
            f"Python {mach['python']}", f"BDD backend {mach['dd_backend']} (dd {mach['dd']})",
            f"commit {mach['commit'] or 'unknown'}", mach["date"]]) + ".", ""]
    return "\n".join(lines)


def plot(data: dict[str, Any], out: Path) -> list[Path]:
    """γ against controller size and against synthesis time, one panel per N; on the
    time panel an unrealisable point is a cross (it has no controller size)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    specs = sorted(data["specs"].items())
    written = []
    for what, label in (("size", "controller size (state-input pairs)"),
                        ("time", "synthesis time (s)")):
        fig, axes = plt.subplots(1, len(specs), figsize=(5.5 * len(specs), 4), squeeze=False)
        for ax, (n, entry) in zip(axes[0], specs, strict=True):
            for m in entry["config"]["methods"]:
                done = [r for r in entry["medians"] if r["method"] == m and "times" in r]
                if what == "size":
                    pts = [(r["gamma"], r["counts"]["size"]) for r in done if r["counts"]]
                else:
                    pts = [(r["gamma"], r["times"]["total"]) for r in done]
                if not pts:
                    continue
                (line,) = ax.plot(*zip(*pts, strict=True), "o-", label=m, markersize=4)
                lost = [(r["gamma"], r["times"]["total"]) for r in done if not r["counts"]]
                if what == "time" and lost:
                    ax.plot(*zip(*lost, strict=True), "x", color=line.get_color(),
                            markersize=9, label=f"{m}: unrealisable")
            ax.set_title(f"{n} agents")
            ax.set_xlabel("γ")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            ax.legend()
        path = out / f"gamma-{what}.png"
        fig.savefig(path, dpi=120, bbox_inches="tight")
        plt.close(fig)
        written.append(path)
    return written


# ---------------------------------------------------------------- main


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--agents", type=int, nargs="+", default=[2], choices=[2, 3],
                    help="numbers of agents: specs/paper-N-agents.toml (default 2)")
    ap.add_argument("--gammas", type=float, nargs="+", default=list(GAMMAS),
                    help=f"values of γ (default {' '.join(map(str, GAMMAS))})")
    ap.add_argument("--runs", type=int, default=3, help="runs per point (default 3)")
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    ap.add_argument("--timeout", type=float, default=1800.0,
                    help="seconds per run before it is recorded as a timeout (default 1800)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results",
                    help="directory for gamma.json, gamma.md and gamma-*.png")
    ap.add_argument("--worker", nargs=3, metavar=("SPEC", "METHOD", "GAMMA"),
                    help=argparse.SUPPRESS)
    return ap


def _previous(path: Path) -> dict[str, Any]:
    """The entries already in ``gamma.json``, or none when there is no usable file."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data.get("specs", {}) if isinstance(data, dict) else {}


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.worker:
        spec, method, gamma = args.worker
        print(MARK + json.dumps(worker(spec, method, float(gamma))), flush=True)
        return 0
    if args.runs < 1:
        print("gamma.py: --runs must be at least 1", file=sys.stderr)
        return 2
    outside = [g for g in args.gammas if not 0 < g < 1]
    if outside:
        print(f"gamma.py: --gammas must lie in (0, 1), got {outside[0]:g}", file=sys.stderr)
        return 2
    gammas = sorted(set(args.gammas))
    methods = list(dict.fromkeys(args.methods))
    specs = dict(_previous(args.out / "gamma.json"))
    failed = False
    for n in sorted(set(args.agents)):
        spec = ROOT / "specs" / f"paper-{n}-agents.toml"
        runs = []
        for k in range(args.runs):
            for g in gammas:
                for m in methods:
                    print(f"[gamma] N={n} γ={g:g} {m} run {k + 1}/{args.runs} ...",
                          file=sys.stderr, end=" ", flush=True)
                    rec = run_fresh(Path(__file__), ["--worker", str(spec), m, repr(g)],
                                    args.timeout)
                    runs.append({"gamma": g, "method": m, "run": k, **rec})
                    print(f"{rec['times']['total']:.3f} s" if rec["status"] == "ok"
                          else rec["status"], file=sys.stderr)
        failed |= any(r["status"] == "error" for r in runs)
        specs[str(n)] = {
            "spec": str(spec.relative_to(ROOT)),
            "machine": machine_info(),
            "config": {"runs": args.runs, "gammas": gammas, "methods": methods,
                       "timeout": args.timeout},
            "runs": runs,
            "medians": medians(runs, gammas, methods),
        }
    data = {"specs": specs}
    written = write_results(args.out, "gamma", data, markdown(data))
    try:
        written += plot(data, args.out)
    except ImportError:
        print("[gamma] matplotlib is not installed (pip install -e '.[plot]'): no plots",
              file=sys.stderr)
    print(f"[gamma] wrote {', '.join(map(str, written))}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
