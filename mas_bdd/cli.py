"""The ``mas-bdd`` command line: ``run`` a spec file, ``simulate`` a saved controller,
``translate`` formulas, convert an ``automaton``.

Exit status: 0 success, 1 unrealisable task, 2 bad input, 3 out of memory (``run
--memory``).  Errors are one paragraph, never a traceback.
"""

from __future__ import annotations

import argparse
import csv
import gc
import io
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from mas_bdd.abstraction import Approximation, LabellingError, cell_mask
from mas_bdd.automata import (
    Automaton,
    GraphvizNotFound,
    HOAError,
    from_hoa,
    to_dot,
    to_hoa,
    to_json,
    to_svg,
    write_hoa_stream,
)
from mas_bdd.bench.cli import add_bench_parser
from mas_bdd.cli_verify import add_verify_parser
from mas_bdd.io import (
    ControllerFileError,
    SpecError,
    load_controller,
    load_spec,
    save_controller,
    spec_error,
    summary,
    write_json,
)
from mas_bdd.io.families import add_gen_parser
from mas_bdd.ltl import Formula, LTLSyntaxError, Polarity, ap_polarities, parse
from mas_bdd.mas import (
    STEPS,
    BarrierError,
    Condition,
    Layout,
    Method,
    Problem,
    ProblemError,
    synthesize,
)
from mas_bdd.progress import ProgressBar
from mas_bdd.sim import SimulationError, plots, simulate
from mas_bdd.sim.closed_loop import simulate_refined
from mas_bdd.synthesis import ControllerKind
from mas_bdd.translate import BACKENDS, TranslationError, translate

METHOD_GROUPS = {"both": [Method.PROPOSED, Method.MONOLITHIC], "all": list(Method)}
"""``--method`` words that run several methods one after another."""

# What synthesis raises for input it cannot use (as opposed to an unrealisable task,
# which is a result) is a ProblemError naming the agent and field; spec_error() turns it
# into the spec file's field.
INPUT_ERRORS = (SpecError, LTLSyntaxError, TranslationError, BarrierError, LabellingError)


def _fail(message: str, status: int) -> int:
    print(f"mas-bdd: {message}", file=sys.stderr)
    return status


def _table(rows: list[dict]) -> str:
    head = ["method", *STEPS, "total", "size", "domain", "nodes", "steps", "min dist"]
    lines = [head]
    for r in rows:
        c = r["controller"] or {}
        s = r["simulation"] or {}
        md = s.get("min_distance")
        lines.append([r["method"], *(f"{r['times'][k]:.3f}" for k in (*STEPS, "total")),
                      str(c.get("size", "-")), str(c.get("domain", "-")),
                      str(c.get("bdd_nodes", "-")), str(s.get("steps", "-")),
                      "-" if md is None else f"{md:g}"])
    widths = [max(len(row[k]) for row in lines) for k in range(len(head))]
    return "\n".join("  ".join(v.rjust(w) for v, w in zip(row, widths, strict=True))
                     for row in lines)


def _hint(problem: Problem) -> str:
    """Why a task may be unrealisable, when the cause is easy to see: a region the task
    must visit that contains no whole cell (its inner approximation is empty)."""
    for a in problem.agents:
        if a.automaton is not None:
            continue
        polarity = ap_polarities(parse(a.formula))
        for r in a.regions:
            if (polarity.get(r.name) is Polarity.POSITIVE
                    and not cell_mask(a.grid, r, Approximation.INNER).any()):
                return (f" (region {r.name!r}, which agent {a.name!r} must reach, contains no "
                        "whole cell of its grid, so no cell is labelled with it; enlarge the "
                        "region or refine eta)")
    return ""


def cmd_run(args: argparse.Namespace) -> int:
    try:
        problem = load_spec(args.spec, gamma=args.gamma, eta=args.eta)
    except SpecError as e:
        return _fail(str(e), 2)
    methods = METHOD_GROUPS.get(args.method) or [Method(args.method)]
    if args.save_controller and len(methods) > 1:
        return _fail("--save-controller saves one controller; choose --method proposed, "
                     "monolithic or sequential", 2)
    out = Path(args.out) if args.out else Path("results") / problem.name
    if out.exists() and not out.is_dir():
        return _fail(f"--out {out}: exists and is not a folder", 2)
    rows, status = [], 0
    try:
        for method in methods:
            try:
                with ProgressBar(f"{problem.name} {method.value}", args.quiet) as bar:
                    result = synthesize(problem, method, ControllerKind(args.local),
                                        layout=args.layout, progress=bar.report,
                                        max_memory=args.memory, workers=args.workers,
                                        reordering=args.reorder, condition=args.condition,
                                        tries=args.tries)
            except ProblemError as e:
                return _fail(str(spec_error(args.spec, problem, e)), 2)
            if args.save_controller and result.realizable:
                try:
                    save_controller(result, args.save_controller, args.spec)
                except ControllerFileError as e:
                    return _fail(str(e), 2)
            sim = (simulate(result, seed=args.seed, horizon=args.horizon)
                   if result.realizable else None)
            rows.append(summary(result, sim, args.spec))
            if result.out_of_memory:
                status = 3
                cap = "" if args.memory is None else f" (--memory {args.memory / 2**30:g} GiB)"
                _fail(f"{args.spec}: {method.value} method: {result.message}{cap}", 3)
            elif not result.realizable and method is Method.SEQUENTIAL:
                status = 1
                _fail(f"{args.spec}: sequential method: no plan — {result.message}; the "
                      "method is incomplete, a joint method may still find a controller"
                      f"{_hint(problem)}", 1)
            elif not result.realizable:
                status = 1
                _fail(f"{args.spec}: {method.value} method: unrealisable — the domain became "
                      f"empty at step '{result.failed_step}': {result.message}{_hint(problem)}", 1)
            elif plots.available():
                suffix = "" if len(methods) == 1 else f"-{method.value}"
                out.mkdir(parents=True, exist_ok=True)
                avoided = set().union(*result.avoided.values())
                plots.plot_trajectories(problem, sim, out / f"trajectories{suffix}.png", avoided)
                if problem.barriers:
                    plots.plot_distances(problem, sim, out / f"distances{suffix}.png")
            del result, sim
        write_json(out / "summary.json", rows[0] if len(rows) == 1 else rows)
    except OSError as e:
        where = e.filename or out
        return _fail(f"--out {out}: cannot write {where}: {e.strerror or e}", 2)
    print(_table(rows))
    for r in rows:
        if r.get("sequential"):
            o = r["sequential"]
            print(f"sequential ({o['condition']}): planned in the order {', '.join(o['order'])}"
                  f" ({len(o['orders_tried'])} order(s) tried)")
        if r["simulation"]:
            s = r["simulation"]
            print(_sim_line(r["method"], s["reached"], s["obstacle_hits"], s["visits"]))
    print(f"wrote {out / 'summary.json'}")
    if args.save_controller and status == 0:
        print(f"wrote {args.save_controller}")
    return status


def _sim_line(method: str, reached: dict, hits: int, visits: dict) -> str:
    """The line that sums up a closed-loop simulation."""
    return f"{method}: reached {reached}, obstacle hits {hits}, visits {visits}"


def cmd_simulate(args: argparse.Namespace) -> int:
    try:
        problem = load_spec(args.spec, eta=args.eta)
        loaded = load_controller(args.controller, problem, args.spec)
    except (SpecError, ControllerFileError) as e:
        return _fail(str(e), 2)
    try:
        sim = simulate_refined(problem, loaded.refined, loaded.avoided, seed=args.seed,
                               horizon=args.horizon)
    except SimulationError as e:
        return _fail(f"{args.controller}: {e}", 2)
    print(_sim_line(loaded.method, sim.reached, sim.obstacle_hits, sim.visits))
    return 0


WRITERS = {"hoa": to_hoa, "dot": to_dot, "json": to_json, "svg": to_svg}
STREAM_FORMATS = ("hoa", "dot")
"""Formats that hold several automata one after another (the -F output)."""
STATS_HEADER = ("formula", "states", "acc_sets", "acceptance", "seconds")


def _emit(text: str, out: str | None) -> int:
    if out is None:
        sys.stdout.write(text if not text or text.endswith("\n") else text + "\n")
        return 0
    try:
        Path(out).write_text(text)
    except OSError as e:
        return _fail(f"cannot write {out}: {e.strerror}", 2)
    return 0


class _FileError(Exception):
    """Bad input in a -F file; the message names FILE, or FILE:LINE for a formula."""


def _formula_lines(path: str) -> list[tuple[str, str]]:
    """(FILE:LINE, text) of each formula of a -F file ("-": stdin); blank lines and lines
    starting with '#' are skipped."""
    name = "<stdin>" if path == "-" else path
    try:
        text = sys.stdin.read() if path == "-" else Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise _FileError(f"{name}: {e.strerror}") from e
    except UnicodeDecodeError as e:
        raise _FileError(f"{name}: cannot decode the text ({e.reason})") from e
    return [(f"{name}:{k}", line) for k, line in enumerate(text.splitlines(), start=1)
            if line.strip() and not line.lstrip().startswith("#")]


def _parse_line(where: str, text: str) -> Formula:
    try:
        return parse(text)
    except LTLSyntaxError as e:
        caret = str(e).split("\n", 1)[1]  # the line and the caret under the column
        raise _FileError(f"{where}: {e.kind} at column {e.column}: {e.message}\n"
                         f"{caret}") from None


def _timed(f: Formula, backend: str) -> tuple[Formula, Automaton, float]:
    """f, its automaton, and the seconds the translation took."""
    start = time.perf_counter()
    aut = translate(f, backend=backend)
    return f, aut, time.perf_counter() - start


def _translate_lines(lines: list[tuple[str, str]], backend: str
                     ) -> list[tuple[Formula, Automaton, float]]:
    done = []
    for where, text in lines:
        f = _parse_line(where, text)
        try:
            done.append(_timed(f, backend))
        except TranslationError as e:
            raise _FileError(f"{where}: {e}") from None
    return done


def _stats(done: list[tuple[Formula, Automaton, float]]) -> str:
    out = io.StringIO()
    rows = csv.writer(out, lineterminator="\n")
    rows.writerow(STATS_HEADER)
    for f, aut, seconds in done:
        acc = aut.acceptance
        rows.writerow((str(f), aut.num_states, acc.num_sets, acc.kind.value, f"{seconds:.6f}"))
    return out.getvalue()


def cmd_translate(args: argparse.Namespace) -> int:
    fmt = args.format or "hoa"
    if args.file is None:  # one formula: errors as for a task in a spec file
        try:
            done = [_timed(parse(args.formula), args.backend)]
            text = _stats(done) if args.stats else WRITERS[fmt](done[0][1])
        except (*INPUT_ERRORS, GraphvizNotFound) as e:
            return _fail(str(e), 2)
        return _emit(text, args.output)
    if not args.stats and fmt not in STREAM_FORMATS:
        return _fail(f"--format {fmt} holds one automaton; with -F use --format "
                     f"{' or '.join(STREAM_FORMATS)}, or --stats", 2)
    try:
        done = _translate_lines(_formula_lines(args.file), args.backend)
    except _FileError as e:
        return _fail(str(e), 2)
    if args.stats:
        return _emit(_stats(done), args.output)
    names = [str(f) for f, _, _ in done]
    if fmt == "hoa":
        text = write_hoa_stream((aut for _, aut, _ in done), names)
    else:
        text = "".join(to_dot(aut, name) for (_, aut, _), name in zip(done, names, strict=True))
    return _emit(text, args.output)


def cmd_automaton(args: argparse.Namespace) -> int:
    try:
        aut = from_hoa(Path(args.file).read_text())
        text = WRITERS[args.format](aut)
    except OSError as e:
        return _fail(f"{args.file}: {e.strerror}", 2)
    except (HOAError, GraphvizNotFound) as e:
        return _fail(f"{args.file}: {e}", 2)
    return _emit(text, args.output)


class _Parser(argparse.ArgumentParser):
    """Usage errors as one paragraph (exit status 2), like every other input error."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: {message} (see `{self.prog} --help`)\n")


def _gamma(text: str) -> float:
    try:
        g = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}") from None
    if not 0 < g < 1:
        raise argparse.ArgumentTypeError(f"must lie in (0, 1), got {text}")
    return g


def _positive_number(text: str, number: str, name: str) -> float:
    """A positive finite float; ``number`` and ``name`` word the two errors."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {number}, got {text!r}") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"{name} must be positive, got {text}")
    return value


def _eta(text: str) -> float:
    return _positive_number(text, "a number", "the cell width")


def _eta_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--eta", type=_eta, default=None,
                   help="cell width of every grid dimension of every agent, instead of the "
                   "spec's eta ((upper - lower) / E must be a whole number)")


def _gib(text: str) -> int:
    """A memory cap in GiB (positive, finite), as bytes."""
    return int(_positive_number(text, "a number of GiB", "the memory cap") * 2**30)


def _count(text: str) -> int:
    try:
        s = int(text)
    except ValueError:
        s = -1
    if s < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return s


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return n


def _simulation_options(p: argparse.ArgumentParser) -> None:
    """--seed and --horizon, which ``run`` and ``simulate`` share."""
    p.add_argument("--seed", type=_count, default=0,
                   help="seed of the simulation's input choice")
    p.add_argument("--horizon", type=_count, default=None,
                   help="simulate exactly this many steps (default: until every task's "
                   "automaton has accepted, plus 5)")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="mas-bdd", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="synthesise, simulate and report on a spec file")
    run.add_argument("spec")
    run.add_argument("--method", choices=[*(m.value for m in Method), *METHOD_GROUPS],
                     default="proposed",
                     help="proposed (the paper's three steps, default), monolithic, "
                     "sequential (agents one by one against the tubes of those before: "
                     "many agents, from the initial states, incomplete), both (the two "
                     "joint methods) or all three")
    run.add_argument("--condition", choices=[c.value for c in Condition], default="keep",
                     help="sequential method: what a pair of agents must meet, the barrier's "
                     "safe set and the CBF condition on every pair of moves (keep, default) "
                     "or the safe set alone (safe-set)")
    run.add_argument("--tries", type=_count, default=None, metavar="N",
                     help="sequential method: how many times an agent without a strategy "
                     "may move ahead of the agent blocking it (default: the number of "
                     "agents)")
    run.add_argument("--gamma", type=_gamma, default=None,
                     help="override the spec's barrier.gamma (in (0, 1))")
    run.add_argument("--local", choices=[k.value for k in ControllerKind], default="permissive",
                     help="kind of local controller in step 1")
    _eta_option(run)
    run.add_argument("--layout", choices=[k.value for k in Layout], default=None,
                     help="BDD variable order: one block per agent (the joint methods' "
                     "default), or all agents' positions interleaved bit by bit (small "
                     "distance comparators; the sequential method's default)")
    run.add_argument("--reorder", action="store_true",
                     help="let CUDD reorder the BDD variables dynamically (sifting)")
    run.add_argument("--out", default=None, help="output folder (default results/<name>/)")
    _simulation_options(run)
    run.add_argument("--save-controller", metavar="FILE", default=None,
                     help="save the synthesised controller to FILE (for `simulate`)")
    run.add_argument("--quiet", action="store_true",
                     help="no progress display on standard error")
    run.add_argument("--memory", type=_gib, default=None, metavar="GB",
                     help="cap the BDD manager at GB GiB: a run that reaches it stops with "
                     "'out of memory at step ...' and exit status 3")
    run.add_argument("--workers", type=_positive, default=1, metavar="K",
                     help="solve the proposed method's local games (step 1) in up to K "
                     "processes (default 1: in this process)")
    run.set_defaults(func=cmd_run)
    si = sub.add_parser("simulate", help="simulate a saved controller on its spec file, "
                        "without synthesis")
    si.add_argument("spec")
    _eta_option(si)
    si.add_argument("--controller", metavar="FILE", required=True,
                    help="a controller file written by `run --save-controller`")
    _simulation_options(si)
    si.set_defaults(func=cmd_simulate)
    tr = sub.add_parser(
        "translate", help="translate LTL formulas into automata",
        description="Translate one LTL formula (Spot syntax), or each line of -F FILE, "
        "into a deterministic complete automaton. With -F the automata follow one another "
        "in one HOA stream (each named by its formula; blank lines and lines starting with "
        "'#' are skipped), or one DOT graph after another with --format dot.")
    what = tr.add_mutually_exclusive_group(required=True)
    what.add_argument("formula", nargs="?", help="the formula")
    what.add_argument("-F", "--file", metavar="FILE",
                      help="translate each formula of FILE, one per line ('-': stdin)")
    tr.add_argument("--backend", choices=list(BACKENDS), default="native",
                    help="native, spot (Spot's Python bindings), or auto (spot when it "
                    "imports, else native)")
    out = tr.add_mutually_exclusive_group()
    out.add_argument("--format", choices=sorted(WRITERS), default=None,
                     help="output format (default hoa; with -F only hoa or dot)")
    out.add_argument("--stats", action="store_true",
                     help="instead of automata, print CSV: the header "
                     f"{','.join(STATS_HEADER)}, then per formula its text, number of "
                     "states, number of acceptance sets, acceptance name and the seconds "
                     "its translation took")
    tr.add_argument("-o", "--output", default=None, help="write to this file")
    tr.set_defaults(func=cmd_translate)
    add_gen_parser(sub)
    add_verify_parser(sub)
    add_bench_parser(sub)
    au = sub.add_parser("automaton", help="convert an automaton read from a HOA file")
    au.add_argument("file")
    au.add_argument("--format", choices=sorted(WRITERS), default="dot")
    au.add_argument("-o", "--output", default=None, help="write to this file")
    au.set_defaults(func=cmd_automaton)
    return p


def _collect_cycles() -> None:
    """Collect garbage cycles while every CUDD manager is still referenced from here.

    Some BDD nodes end up in reference cycles (e.g. recursive closures that memoise
    nodes).  When the cycle collector frees such a cycle together with the last reference
    to its manager, it may free the manager first and CUDD prints "Still N nodes
    referenced upon shutdown" to stderr.  Holding the managers across one collection
    frees the nodes first; the managers then go cleanly when ``managers`` is dropped.
    """
    try:
        from dd.cudd import BDD
    except ImportError:  # pragma: no cover - no CUDD, nothing to protect
        return
    managers = [o for o in gc.get_objects() if isinstance(o, BDD)]
    gc.collect()
    del managers


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # usage errors and --help: argparse has printed its message
        return e.code if isinstance(e.code, int) else 2
    try:
        return args.func(args)
    finally:
        _collect_cycles()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
