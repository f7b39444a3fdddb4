"""Start-up of the command line: wall time of ``mas-bdd --help`` and of a one-agent run.

Each command runs in a fresh interpreter (``python -m mas_bdd.cli ...``, what the
console script does), with this checkout first on the path; with ``--baseline DIR`` (a
checkout of an older commit, e.g. ``git worktree add /tmp/old COMMIT``) the same
commands run with that checkout instead, alternating run by run, so the two are measured
side by side on the same machine state.  Medians over ``--runs``.

Writes ``<out>/startup.json`` and ``<out>/startup.md``.

    python benchmarks/startup.py --runs 9 --baseline /tmp/old
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import ROOT, machine_info, write_results

SPEC = ROOT / "specs" / "patrol-1-agent.toml"
COMMANDS = {
    "--help": ["--help"],
    "run patrol-1-agent": ["run", str(SPEC), "--quiet", "--out", "{out}"],
    "run patrol-1-agent --no-plots": ["run", str(SPEC), "--quiet", "--no-plots", "--out",
                                      "{out}"],
}


def _commit(root: Path) -> str:
    """The checkout's commit, or its folder's name where it is no git checkout (e.g. an
    export: ``git archive COMMIT | tar -x -C /tmp/base-COMMIT``)."""
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, text=True,
                              capture_output=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return root.name


def wall(root: Path, argv: list[str], out: str) -> float | None:
    """Seconds of ``python -m mas_bdd.cli ARGV`` with ``root``'s package first; None when
    ARGV is refused as a usage error (a baseline older than one of its options).

    Bytecode is written and reused, as on a user's machine (an environment with
    PYTHONDONTWRITEBYTECODE would recompile the package on every start)."""
    env = {**os.environ, "PYTHONPATH": str(root), "MPLBACKEND": "Agg"}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    args = [a.replace("{out}", out) for a in argv]
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "mas_bdd.cli", *args], cwd=tempfile.gettempdir(),
                          env=env, capture_output=True, text=True, check=False)
    seconds = time.perf_counter() - start
    if proc.returncode == 2 and "unrecognized arguments" in proc.stderr:
        return None
    if proc.returncode != 0:
        raise SystemExit(f"{root}: mas-bdd {' '.join(args)} failed: {proc.stderr[-500:]}")
    return seconds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=9)
    ap.add_argument("--baseline", type=Path, default=None,
                    help="a checkout of the commit to compare with")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results")
    args = ap.parse_args()
    roots = {"this": ROOT, **({"baseline": args.baseline.resolve()} if args.baseline else {})}
    times: dict[str, dict[str, list[float]]] = {k: {c: [] for c in COMMANDS} for k in roots}
    load = []
    with tempfile.TemporaryDirectory() as tmp:
        for root in roots.values():  # warm the file cache, not measured
            for argv in COMMANDS.values():
                wall(root, argv, tmp)
        for _ in range(args.runs):
            load.append(os.getloadavg()[0])
            for command, argv in COMMANDS.items():
                for name, root in roots.items():
                    seconds = wall(root, argv, tmp)
                    if seconds is not None:
                        times[name][command].append(seconds)
    medians = {k: {c: statistics.median(v) if v else None for c, v in per.items()}
               for k, per in times.items()}
    data = {"machine": machine_info(), "runs": args.runs,
            "commits": {k: _commit(r) for k, r in roots.items()}, "seconds": times,
            "medians": medians, "load_average": load}
    lines = ["# Start-up", "", f"`python benchmarks/startup.py --runs {args.runs}"
             + (" --baseline DIR`" if args.baseline else "`"), "",
             f"Wall time of `python -m mas_bdd.cli ...` in a fresh interpreter, median of "
             f"{args.runs} runs, alternating the checkouts run by run; load average during "
             f"the runs {min(load):.1f} to {max(load):.1f} on {os.cpu_count()} CPUs.", "",
             "| command | " + " | ".join(f"{k} ({data['commits'][k]})" for k in roots)
             + (" | ratio |" if args.baseline else " |"),
             "|---|" + "---|" * (len(roots) + bool(args.baseline))]
    for command in COMMANDS:
        got = [medians[k][command] for k in roots]
        cells = ["–" if s is None else f"{s:.3f} s" for s in got]
        if args.baseline:
            cells.append("–" if None in got else f"{got[1] / got[0]:.2f}×")
        label = command.replace("patrol-1-agent", "specs/patrol-1-agent.toml")
        lines.append(f"| `mas-bdd {label}` | " + " | ".join(cells) + " |")
    for path in write_results(args.out, "startup", data, "\n".join(lines) + "\n"):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
