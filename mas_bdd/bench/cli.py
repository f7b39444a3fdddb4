"""``mas-bdd bench``: sweep spec files (or a family over numbers of agents) × methods × η
× γ × repeated runs, each run in a fresh process under a time and memory cap, and write
NAME.json, NAME.csv, NAME.md and plots.

Exit status: 0 every run ended (ok, unrealisable, timeout or out-of-memory), 1 some run
failed with an error, 2 bad input (one line on standard error).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from mas_bdd.bench.grid import (
    CONDITIONS,
    EXECUTORS,
    JOINT,
    LAYOUTS,
    METHODS,
    BenchError,
    Input,
    Options,
    Task,
    build_tasks,
    family_inputs,
    spec_input,
)


def _number(kind: type, check, what: str):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not check(value):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text}")
        return value
    return parse


_gamma = _number(float, lambda g: 0 < g < 1, "a number in the open interval (0, 1)")
_positive = _number(float, lambda v: v > 0, "a positive number")
_eta = _number(float, lambda v: 0 < v < float("inf"), "a positive cell width")
_runs = _number(int, lambda n: n >= 1, "an integer of at least 1")
_agents = _number(int, lambda n: True, "an integer")
_seed = _number(int, lambda n: n >= 0, "a non-negative integer")


def add_bench_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``bench`` to the ``mas-bdd`` subcommands."""
    from mas_bdd.io.families import FAMILIES

    p = subparsers.add_parser(
        "bench", help="benchmark sweep: specs × methods × η × γ × runs, in fresh processes",
        description=__doc__.split("\n\n")[0].replace("``", ""))
    p.add_argument("specs", nargs="*", metavar="SPEC", help="spec files")
    p.add_argument("--family", default=None,
                   help=f"also a generated family ({', '.join(sorted(FAMILIES))}) ...")
    p.add_argument("--agents", type=_agents, nargs="+", default=None, metavar="N",
                   help="... for these numbers of agents")
    p.add_argument("--size", type=_agents, default=None, metavar="S",
                   help="... on an S × S arena (see `mas-bdd gen --help`)")
    p.add_argument("--obstacles", type=_agents, default=None, metavar="K",
                   help="... with K obstacles (random-swap)")
    p.add_argument("--family-seeds", type=_agents, nargs="+", default=None, metavar="R",
                   help="... one member per seed R (random-swap)")
    p.add_argument("--methods", nargs="+", choices=METHODS, default=list(JOINT),
                   help="methods (default: the joint ones, proposed and monolithic)")
    p.add_argument("--conditions", nargs="+", choices=CONDITIONS, default=list(CONDITIONS[:1]),
                   help="the sequential method's pair conditions, each a point of the sweep "
                   "(default: keep)")
    p.add_argument("--gammas", type=_gamma, nargs="+", default=None, metavar="G",
                   help="values of the barrier's γ in (0, 1) (default: each spec's own)")
    p.add_argument("--etas", type=_eta, nargs="+", default=None, metavar="E",
                   help="cell widths η: each sets every grid dimension of every agent "
                   "(default: each spec's own eta)")
    p.add_argument("--runs", type=_runs, default=3, help="runs per point (default 3)")
    p.add_argument("--timeout", type=_positive, default=900.0, metavar="SECONDS",
                   help="wall-clock cap per run, then status timeout (default 900)")
    p.add_argument("--memory", type=_positive, default=None, metavar="GB",
                   help="memory cap per run in GiB (address space and resident memory), "
                   "then status out-of-memory (default: none)")
    p.add_argument("--executor", choices=EXECUTORS, default="process",
                   help="where runs go: one after another, a local process pool "
                   "(default), or Dask")
    p.add_argument("--workers", type=_runs, default=None, metavar="K",
                   help="concurrent runs of the process pool or Dask LocalCluster "
                   "(default: the CPU count)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (with --executor dask; default: a "
                   "LocalCluster)")
    p.add_argument("--out", default=None, metavar="DIR/NAME",
                   help="write DIR/NAME.json, .csv, .md and plots (default "
                   "results/bench-<first spec>)")
    p.add_argument("--seed", type=_seed, default=0,
                   help="the simulation of run k uses seed SEED + k - 1 (default 0)")
    p.add_argument("--layout", choices=LAYOUTS, default=None,
                   help="BDD variable order of every run (default: each method's, see "
                   "`mas-bdd run --help`)")
    p.add_argument("--reorder", action="store_true",
                   help="let CUDD reorder the BDD variables dynamically in every run")
    p.add_argument("--no-simulate", dest="simulate", action="store_false",
                   help="skip the closed-loop simulation")
    p.add_argument("--stop-at-cap", action="store_true",
                   help="with --executor sequential: a point that reaches the time or "
                   "memory cap is not run with more agents (recorded as skipped)")
    p.add_argument("--verify", action="store_true",
                   help="check every controller's closed loop exactly (`mas-bdd verify`), "
                   "recording the verdict and its time")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar and no summary (errors only)")
    p.add_argument("--resume", action="store_true",
                   help="keep the runs already recorded in NAME.json (same point, same "
                   "options) and run only the rest; the files are rewritten after every "
                   "run, so a stopped sweep loses only the runs in flight")
    p.set_defaults(func=cmd_bench)
    return p


def _fail(message: str) -> int:
    print(f"mas-bdd: bench: {message}", file=sys.stderr)
    return 2


def _inputs(args: argparse.Namespace) -> list[Input]:
    if args.agents is not None and args.family is None:
        raise BenchError("--agents needs --family")
    if args.family is not None and args.agents is None:
        raise BenchError(f"--family {args.family} needs --agents N [N ...]")
    options = {o: getattr(args, o) for o in ("size", "obstacles")
               if getattr(args, o) is not None}
    if args.family is None and (options or args.family_seeds):
        raise BenchError(f"--{next(iter(options), 'family-seeds')} needs --family")
    seen: dict[str, str] = {}
    for s in args.specs:
        where = str(Path(s).resolve())
        if where in seen:
            raise BenchError(f"{s} is given twice (as {seen[where]} before)")
        seen[where] = s
    inputs = [spec_input(s) for s in args.specs]
    if args.family is not None:
        inputs += family_inputs(args.family, args.agents, options, args.family_seeds)
    names: dict[str, Input] = {}
    for inp in inputs:
        if inp.name in names:
            raise BenchError(f"{names[inp.name].source} and {inp.source} both name their spec "
                             f"{inp.name!r}; the records and tables tell specs apart by name, "
                             "so give them different names")
        names[inp.name] = inp
    return inputs


def _command(args: argparse.Namespace) -> str:
    """The command line that repeats this sweep."""
    words = ["mas-bdd", "bench", *args.specs]
    if args.family:
        words += ["--family", args.family, "--agents", *map(str, args.agents)]
        for o in ("size", "obstacles"):
            if getattr(args, o) is not None:
                words += [f"--{o}", str(getattr(args, o))]
        if args.family_seeds:
            words += ["--family-seeds", *map(str, args.family_seeds)]
    words += ["--methods", *args.methods]
    if "sequential" in args.methods:
        words += ["--conditions", *args.conditions]
    if args.gammas:
        words += ["--gammas", *(f"{g:g}" for g in args.gammas)]
    if args.etas:
        words += ["--etas", *(f"{e:g}" for e in args.etas)]
    words += ["--runs", str(args.runs), "--timeout", f"{args.timeout:g}"]
    if args.memory:
        words += ["--memory", f"{args.memory:g}"]
    words += ["--executor", args.executor]
    if args.workers:
        words += ["--workers", str(args.workers)]
    if args.scheduler:
        words += ["--scheduler", args.scheduler]
    if args.layout is not None:
        words += ["--layout", args.layout]
    if args.reorder:
        words.append("--reorder")
    if args.seed:
        words += ["--seed", str(args.seed)]
    if not args.simulate:
        words.append("--no-simulate")
    if args.verify:
        words.append("--verify")
    if args.stop_at_cap:
        words.append("--stop-at-cap")
    if args.resume:
        words.append("--resume")
    return shlex.join(words)


def _config(args: argparse.Namespace, workers: int) -> dict[str, Any]:
    return {"command": _command(args), "specs": args.specs, "family": args.family,
            "agents": sorted(set(args.agents)) if args.agents else None,
            "size": args.size, "obstacles": args.obstacles,
            "family_seeds": sorted(set(args.family_seeds)) if args.family_seeds else None,
            "methods": list(dict.fromkeys(args.methods)),
            "gammas": sorted(set(args.gammas)) if args.gammas else None,
            "etas": sorted(set(args.etas)) if args.etas else None, "runs": args.runs,
            "layout": args.layout, "reordering": args.reorder,
            "timeout": args.timeout, "memory_gb": args.memory, "executor": args.executor,
            "workers": None if args.executor == "sequential" or args.scheduler else workers,
            "scheduler": args.scheduler, "simulate": args.simulate, "seed": args.seed,
            "conditions": list(dict.fromkeys(args.conditions)), "verify": args.verify,
            "stop_at_cap": args.stop_at_cap}


class _Bar:
    """A tqdm bar over the runs on standard error (none with ``quiet`` or without tqdm)."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.bar = None
        if quiet:
            return
        try:
            from tqdm import tqdm
        except ImportError:
            return
        self.bar = tqdm(total=total, unit="run", file=sys.stderr, desc="bench",
                        dynamic_ncols=True)

    def __call__(self, record: dict[str, Any]) -> None:
        from mas_bdd.bench.records import label

        if self.bar is not None:
            eta = "" if record["eta"] is None else f" η={record['eta']:g}"
            self.bar.set_postfix_str(f"{record['spec']} {label(record)}{eta} "
                                     f"γ={record['gamma']:g}: {record['status']}",
                                     refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


RESUME_KEYS = ("layout", "reordering", "timeout", "memory_gb", "simulate", "seed", "verify",
               "stop_at_cap")
"""What a resumed sweep must share with the one it continues: everything a run's record
depends on besides its point (the executor and workers do not change a record)."""


def _run_key(record: dict[str, Any] | Task) -> tuple:
    """A run's identity: its point and its number."""
    keys = ("spec", "source", "method", "condition", "gamma", "eta", "agents", "run")
    if isinstance(record, dict):
        return tuple(record[k] for k in keys)
    return tuple(getattr(record, k) for k in keys)


def _shown(value: object) -> str:
    """An option's value in a message: ``None`` is the option left out."""
    return "its default" if value is None else repr(value)


def _resumed(prefix: Path, config: dict[str, Any]) -> dict[tuple, dict[str, Any]]:
    """The records of the sweep at ``prefix`` to keep, by run; BenchError if its options
    differ from ``config``'s."""
    from mas_bdd.bench.records import complete
    from mas_bdd.bench.report import paths, read_records

    try:
        old = read_records(prefix)
    except ValueError as e:
        raise BenchError(f"--resume: {e}") from None
    if old is None:
        return {}
    for k in RESUME_KEYS:
        if old["config"].get(k) != config[k]:
            raise BenchError(f"--resume: {paths(prefix)['json']} was made with {k} = "
                             f"{_shown(old['config'].get(k))}, this sweep has "
                             f"{_shown(config[k])}; "
                             "continue it with the same options, or give another --out")
    try:
        return {_run_key(r): complete(r) for r in old["runs"]}
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise BenchError(f"--resume: {paths(prefix)['json']}: a record cannot be read "
                         f"({e})") from None


def cmd_bench(args: argparse.Namespace) -> int:
    from mas_bdd.bench.executors import ExecutorError, default_workers, open_executor
    from mas_bdd.bench.isolate import Limits
    from mas_bdd.bench.machine import machine_info
    from mas_bdd.bench.plots import plot_all
    from mas_bdd.bench.records import complete, medians
    from mas_bdd.bench.report import markdown, paths, write_all, write_records
    from mas_bdd.files import check_writable

    if args.scheduler and args.executor != "dask":
        return _fail("--scheduler needs --executor dask")
    if args.stop_at_cap and args.executor != "sequential":
        return _fail("--stop-at-cap needs --executor sequential (runs in order)")
    try:
        inputs = _inputs(args)
        options = Options(args.layout, args.reorder, args.simulate, args.seed, args.verify)
        tasks = build_tasks(inputs, args.methods, args.gammas, args.runs, options, args.etas,
                            args.conditions)
    except BenchError as e:
        return _fail(str(e))
    prefix = Path(args.out) if args.out else Path("results") / f"bench-{inputs[0].name}"
    if prefix.is_dir():
        return _fail(f"--out {prefix}: is a folder; give DIR/NAME (files NAME.json, ...)")
    try:
        check_writable(prefix.parent)
    except OSError as e:
        return _fail(f"--out {prefix}: cannot write in {prefix.parent}: {e.strerror or e}")
    workers = args.workers or default_workers()
    config = _config(args, workers)
    try:
        kept = _resumed(prefix, config) if args.resume else {}
    except BenchError as e:
        return _fail(str(e))
    order = {_run_key(t): t.order for t in tasks}
    todo = [t for t in tasks if _run_key(t) not in kept]
    machine = machine_info()

    def data() -> dict[str, Any]:
        runs = sorted(kept.values(), key=lambda r: order.get(_run_key(r), (len(order),)))
        return {"machine": machine, "config": config, "runs": runs, "medians": medians(runs)}

    limits = Limits(args.timeout, args.memory, args.stop_at_cap)

    def finished(record: dict[str, Any]) -> None:
        bar(record)
        kept[_run_key(record)] = complete(record)
        write_records(prefix, data())

    try:
        with open_executor(args.executor, workers, args.scheduler) as run:
            bar = _Bar(len(todo), args.quiet)  # once the executor is up
            try:
                run(todo, limits, finished)
            finally:
                bar.close()
    except ExecutorError as e:
        return _fail(str(e))
    except KeyboardInterrupt:
        print(f"mas-bdd: bench: interrupted; {paths(prefix)['json']} holds the {len(kept)} "
              "finished run(s) (continue with --resume)", file=sys.stderr)
        return 130
    except OSError as e:
        return _fail(f"--out {prefix}: cannot write {e.filename or prefix}: {e.strerror or e}")
    final = data()
    try:
        written = write_all(prefix, final)
        written += plot_all(prefix, final)
    except OSError as e:
        return _fail(f"--out {prefix}: cannot write {e.filename or prefix}: {e.strerror or e}")
    if not args.quiet:
        if len(todo) < len(tasks):
            print(f"kept {len(tasks) - len(todo)} recorded run(s) of {paths(prefix)['json']}, "
                  f"ran {len(todo)}")
        print(markdown(final, f"Benchmark {prefix.name}"))
        for path in written:
            print(f"wrote {path}")
    return 1 if any(r["status"] == "error" for r in final["runs"]) else 0
