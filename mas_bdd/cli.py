"""The ``mas-bdd`` command line: ``run`` a spec file, ``simulate`` a saved controller,
``translate`` formulas, convert an ``automaton``, ``gen`` a family's spec, ``bench``.

Exit status: 0 success, 1 unrealisable task, 2 bad input, 3 out of memory (``run
--memory``).  Errors are one paragraph, never a traceback.  Each subcommand's handler
imports what it needs when it runs, so ``mas-bdd --help`` loads none of the synthesis
layers (nor matplotlib or Dask).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from mas_bdd import __version__
from mas_bdd.bench.cli import add_bench_parser
from mas_bdd.cli_automata import add_automaton_parsers
from mas_bdd.cli_verify import add_verify_parser
from mas_bdd.io.families import add_gen_parser

if TYPE_CHECKING:
    from mas_bdd.mas import Problem
    from mas_bdd.sim import Simulation

DESCRIPTION = ("Correct-by-construction controllers for multi-agent systems: synthesise and "
               "simulate them from a spec file, benchmark sweeps, LTL to automata.")
EPILOG = ("Exit status: 0 done, 1 unrealisable (bench: a run failed), 2 bad input, 3 out of "
          "memory (--memory).  `mas-bdd COMMAND --help` describes each command.")
METHODS = ("proposed", "monolithic", "sequential")  # mas_bdd.mas.Method
METHOD_GROUPS = {"both": METHODS[:2], "all": METHODS}
"""``--method`` words that run several methods one after another."""
CONDITIONS = ("keep", "safe-set")  # mas_bdd.mas.Condition
LOCALS = ("permissive", "progress")  # mas_bdd.synthesis.ControllerKind
LAYOUTS = ("agents", "interleaved")  # mas_bdd.mas.Layout


def _fail(message: str, status: int) -> int:
    print(f"mas-bdd: {message}", file=sys.stderr)
    return status


def _shown(value: object) -> str:
    return "-" if value is None else str(value)


def _table(rows: list[dict]) -> str:
    """Times per step (none for a simulated controller file), controller size, domain
    and BDD nodes, and the simulation's steps and closest distance, one row per method."""
    from mas_bdd.mas import STEPS

    head = ["method", *STEPS, "total", "size", "domain", "nodes", "steps", "min dist"]
    lines = [head]
    for r in rows:
        c = r["controller"] or {}
        s = r["simulation"] or {}
        md = s.get("min_distance")
        times = r["times"] or {}
        lines.append([r["method"], *(f"{times[k]:.3f}" if k in times else "-"
                                     for k in (*STEPS, "total")),
                      *(_shown(c.get(k)) for k in ("size", "domain", "bdd_nodes")),
                      _shown(s.get("steps")),
                      "-" if md is None else f"{md:g}"])
    widths = [max(len(row[k]) for row in lines) for k in range(len(head))]
    return "\n".join("  ".join(v.rjust(w) for v, w in zip(row, widths, strict=True))
                     for row in lines)


def _hint(problem: Problem) -> str:
    """Why a task may be unrealisable, when the cause is easy to see: a region the task
    must visit that contains no whole cell (its inner approximation is empty)."""
    from mas_bdd.abstraction import Approximation, cell_mask
    from mas_bdd.ltl import Polarity, ap_polarities, parse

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


def _load(args: argparse.Namespace) -> Problem:
    """The spec of ``args`` with its --gamma and --eta; its warnings (specs that do less
    than they seem to ask) on standard error.  Raises SpecError."""
    from mas_bdd.io import load_spec

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        problem = load_spec(args.spec, gamma=args.gamma, eta=args.eta)
    for w in seen:
        print(f"mas-bdd: warning: {w.message}", file=sys.stderr)
    return problem


def _out_folder(args: argparse.Namespace, problem: Problem) -> Path:
    """--out, or results/<name>/ (the spec's name is one plain folder name, so the
    folder stays in results/), checked to be a writable folder before any work."""
    from mas_bdd.files import check_writable

    out = Path(args.out) if args.out else Path("results") / problem.name
    if out.exists() and not out.is_dir():
        raise _OutputError(f"--out {out}: exists and is not a folder")
    try:
        check_writable(out)
    except OSError as e:
        raise _OutputError(f"--out {out}: cannot write there: {e.strerror or e}") from None
    return out


class _OutputError(Exception):
    """An output folder that cannot be used; the message names it."""


def _check_animate(args: argparse.Namespace) -> None:
    from mas_bdd.sim.figures import animation_available

    if args.animate and not animation_available():
        raise _OutputError("--animate needs matplotlib and Pillow: pip install "
                           "'mas_bdd[plot]'")


def _outputs(problem: Problem, sim: Simulation, avoided: dict[str, set[str]], out: Path,
             suffix: str, args: argparse.Namespace) -> list[Path]:
    """The files of one simulation: trajectories.csv and, with matplotlib, the
    trajectory and distance plots (unless ``--no-plots``) and the GIF (``--animate``);
    their paths."""
    from mas_bdd.sim import plots
    from mas_bdd.sim.trajectories import write_trajectories

    written = [out / f"trajectories{suffix}.csv"]
    write_trajectories(problem, sim, written[0])
    if not args.no_plots and plots.available():
        written.append(out / f"trajectories{suffix}.png")
        plots.plot_trajectories(problem, sim, written[-1], avoided)
        if problem.barriers:
            written.append(out / f"distances{suffix}.png")
            plots.plot_distances(problem, sim, written[-1])
    if args.animate:
        from mas_bdd.sim.animation import animate as write_gif

        written.append(out / f"trajectories{suffix}.gif")
        write_gif(problem, sim, written[-1], avoided)
    return written


def _report(rows: list[dict], out: Path, written: list[Path]) -> None:
    """Write summary.json, then print the table, each simulation's line and the files."""
    from mas_bdd.io import write_json

    summary = out / "summary.json"
    write_json(summary, rows[0] if len(rows) == 1 else rows)
    print(_table(rows))
    for r in rows:
        if r.get("sequential"):
            o = r["sequential"]
            order, tried = ", ".join(o["order"]), len(o["orders_tried"])
            print(f"sequential ({o['condition']}): "
                  + (f"planned in the order {order} ({tried} order(s) tried)"
                     if r["realizable"] else f"no plan in {tried} order(s), the last {order}"))
        if r["simulation"]:
            s = r["simulation"]
            print(_sim_line(r["method"], s["reached"], s["obstacle_hits"], s["visits"]))
    names = [p.name for p in (summary, *written)]
    print(f"wrote {summary}" + (f" ({', '.join(names[1:])} beside it)" if written else ""))


def cmd_run(args: argparse.Namespace) -> int:
    from mas_bdd.io import ControllerFileError, SpecError, save_controller, spec_error, summary
    from mas_bdd.mas import Method, ProblemError, synthesize
    from mas_bdd.progress import ProgressBar
    from mas_bdd.sim import simulate

    try:
        problem = _load(args)
    except SpecError as e:
        return _fail(str(e), 2)
    methods = [Method(m) for m in METHOD_GROUPS.get(args.method, (args.method,))]
    if args.save_controller and len(methods) > 1:
        return _fail("--save-controller saves one controller; choose --method proposed, "
                     "monolithic or sequential", 2)
    try:
        out = _out_folder(args, problem)
        _check_animate(args)
    except _OutputError as e:
        return _fail(str(e), 2)
    rows, written, status = [], [], 0
    try:
        for method in methods:
            with ProgressBar(f"{problem.name} {method.value}", args.quiet) as bar:
                try:
                    result = synthesize(problem, method, args.local, layout=args.layout,
                                        progress=bar.report, max_memory=args.memory,
                                        workers=args.workers, reordering=args.reorder,
                                        condition=args.condition, tries=args.tries)
                except ProblemError as e:
                    return _fail(str(spec_error(args.spec, problem, e)), 2)
                if args.save_controller and result.realizable:
                    try:
                        save_controller(result, args.save_controller, args.spec)
                    except ControllerFileError as e:
                        return _fail(str(e), 2)
                sim = (simulate(result, seed=args.seed, horizon=args.horizon,
                                progress=bar.report) if result.realizable else None)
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
            else:
                suffix = "" if len(methods) == 1 else f"-{method.value}"
                written += _outputs(problem, sim, result.avoided, out, suffix, args)
            del result, sim
        _report(rows, out, written)
    except OSError as e:
        where = e.filename or out
        return _fail(f"--out {out}: cannot write {where}: {e.strerror or e}", 2)
    if args.save_controller and status == 0:
        print(f"wrote {args.save_controller}")
    return status


def _sim_line(method: str, reached: dict, hits: int, visits: dict) -> str:
    """The line that sums up a closed-loop simulation."""
    return f"{method}: reached {reached}, obstacle hits {hits}, visits {visits}"


def cmd_simulate(args: argparse.Namespace) -> int:
    """A saved controller's closed loop on its spec: the table, line, plots and
    summary.json of ``run``, without synthesis."""
    from mas_bdd.io import ControllerFileError, SpecError, load_controller, simulation_summary
    from mas_bdd.progress import ProgressBar
    from mas_bdd.sim import SimulationError
    from mas_bdd.sim.closed_loop import simulate_refined

    try:
        problem = _load(args)
        loaded = load_controller(args.controller, problem, args.spec)
    except (SpecError, ControllerFileError) as e:
        return _fail(str(e), 2)
    try:
        out = _out_folder(args, problem)
        _check_animate(args)
    except _OutputError as e:
        return _fail(str(e), 2)
    try:
        with ProgressBar(f"{problem.name} {loaded.method}", args.quiet) as bar:
            sim = simulate_refined(problem, loaded.refined, loaded.avoided, seed=args.seed,
                                   horizon=args.horizon, progress=bar.report)
    except SimulationError as e:
        return _fail(f"{args.controller}: {e}", 2)
    row = simulation_summary(problem, loaded.method, loaded.refined, sim,
                             args.spec, args.controller)
    try:
        written = _outputs(problem, sim, loaded.avoided, out, "", args)
        _report([row], out, written)
    except OSError as e:
        return _fail(f"--out {out}: cannot write {e.filename or out}: {e.strerror or e}", 2)
    return 0


class _Parser(argparse.ArgumentParser):
    """Usage errors as one paragraph (exit status 2), like every other input error,
    pointing to the help of the (sub)command they concern."""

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


def _spec_options(p: argparse.ArgumentParser) -> None:
    """SPEC, --gamma and --eta, which ``run`` and ``simulate`` share."""
    p.add_argument("spec", metavar="SPEC", help="the spec file (TOML; see the README)")
    p.add_argument("--gamma", type=_gamma, default=None,
                   help="override the spec's barrier.gamma (in (0, 1))")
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
    """The simulation and output options, which ``run`` and ``simulate`` share."""
    p.add_argument("--seed", type=_count, default=0,
                   help="seed of the simulation's input choice")
    p.add_argument("--horizon", type=_count, default=None,
                   help="simulate exactly this many steps (default: until every task's "
                   "automaton has accepted, plus 5)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default results/<name>/): summary.json, "
                   "trajectories.csv and, with matplotlib, trajectories.png and "
                   "distances.png")
    p.add_argument("--no-plots", action="store_true",
                   help="write no PNG figures (matplotlib's import and drawing are most "
                   "of a small run's time)")
    p.add_argument("--animate", action="store_true",
                   help="also write trajectories.gif, the closed loop as it moves "
                   "(matplotlib and Pillow)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress display on standard error")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="mas-bdd", description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("--version", action="version", version=f"mas-bdd {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run = sub.add_parser("run", help="synthesise, simulate and report on a spec file",
                         description="Synthesise controllers for a spec file, simulate the "
                         "closed loop, print times and sizes, and write the results.",
                         epilog=EPILOG)
    _spec_options(run)
    run.add_argument("--method", choices=[*METHODS, *METHOD_GROUPS], default="proposed",
                     help="the paper's three-step method (default), the monolithic "
                     "baseline, the sequential method (agents one by one against the tubes "
                     "of those before: many agents, from the initial states, incomplete), "
                     "both joint methods, or all three, one after the other")
    run.add_argument("--condition", choices=CONDITIONS, default="keep",
                     help="sequential method: what every pair of agents must meet, the "
                     "barrier's safe set and the CBF condition on every pair of moves "
                     "(keep, default) or the safe set alone (safe-set)")
    run.add_argument("--tries", type=_count, default=None, metavar="N",
                     help="sequential method: how many times an agent without a strategy "
                     "may move ahead of the agent blocking it (default: the number of "
                     "agents)")
    run.add_argument("--local", choices=LOCALS, default="permissive",
                     help="kind of local controller in step 1 (default permissive)")
    run.add_argument("--layout", choices=LAYOUTS, default=None,
                     help="BDD variable order: one block per agent (the joint methods' "
                     "default), or all agents' positions interleaved bit by bit (small "
                     "distance comparators; the sequential method's default)")
    run.add_argument("--reorder", action="store_true",
                     help="let CUDD reorder the BDD variables dynamically (sifting)")
    _simulation_options(run)
    run.add_argument("--save-controller", metavar="FILE", default=None,
                     help="save the synthesised controller to FILE (for `simulate`)")
    run.add_argument("--memory", type=_gib, default=None, metavar="GB",
                     help="cap this process's memory at GB GiB (the BDDs and the "
                     "abstraction's arrays): a run that reaches it stops with 'out of memory "
                     "at step ...' and exit status 3")
    run.add_argument("--workers", type=_positive, default=1, metavar="K",
                     help="solve the proposed method's local games (step 1) in up to K "
                     "processes (default 1: in this process)")
    run.set_defaults(func=cmd_run)
    si = sub.add_parser("simulate", help="simulate a saved controller on its spec file, "
                        "without synthesis",
                        description="Load a controller file written by `run "
                        "--save-controller`, check that it was made for SPEC (with the "
                        "--eta and --gamma of that run), and simulate the closed loop: the "
                        "same table, plots and summary.json as `run`.", epilog=EPILOG)
    _spec_options(si)
    si.add_argument("--controller", metavar="FILE", required=True,
                    help="a controller file written by `run --save-controller`")
    _simulation_options(si)
    si.set_defaults(func=cmd_simulate)
    add_gen_parser(sub)
    add_bench_parser(sub)
    add_verify_parser(sub)
    add_automaton_parsers(sub)
    return p


def _collect_cycles() -> None:
    """Collect garbage cycles while every CUDD manager is still referenced from here.

    Some BDD nodes end up in reference cycles (e.g. recursive closures that memoise
    nodes).  When the cycle collector frees such a cycle together with the last reference
    to its manager, it may free the manager first and CUDD prints "Still N nodes
    referenced upon shutdown" to stderr.  Holding the managers across one collection
    frees the nodes first; the managers then go cleanly when ``managers`` is dropped.
    """
    if "dd.cudd" not in sys.modules:  # no manager was ever made
        return
    import gc

    from dd.cudd import BDD

    managers = [o for o in gc.get_objects() if isinstance(o, BDD)]
    gc.collect()
    del managers


def _parse(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> Any:
    """The arguments; an option the chosen subcommand does not know is that
    subcommand's usage error (argparse leaves it to the top level)."""
    args, extra = parser.parse_known_args(argv)
    if extra:
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        sub.choices[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    try:
        args = _parse(build_parser(), argv)
    except SystemExit as e:  # usage errors and --help: argparse has printed its message
        return e.code if isinstance(e.code, int) else 2
    try:
        return args.func(args)
    finally:
        _collect_cycles()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
