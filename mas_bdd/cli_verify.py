"""``mas-bdd verify SPEC --controller FILE``: the exact check of a saved controller's closed
loop (:mod:`mas_bdd.mas.verify`), a verdict per property and the first counterexample.

Exit status 0 verified, 1 a property is violated, 2 bad input (a controller file of
another spec or method, a damaged file, a controller that does not fit its spec).
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the command line imports the layers only when a command runs
    from mas_bdd.io import LoadedController
    from mas_bdd.mas import Problem
    from mas_bdd.mas.verify import Counterexample, Mode, Verification

MODES = ("auto", "joint", "per-agent")  # mas_bdd.mas.verify.Mode, and auto


def verify_loaded(problem: Problem, loaded: LoadedController,
                  mode: Mode | str | None = None) -> Verification:
    """Verify a controller read from a file on ``problem`` (the spec it was made for),
    with the agents' abstractions built again on the file's BDD manager."""
    from mas_bdd.mas.verify import VerificationError, abstractions, verify_controller

    refined = loaded.refined
    c = refined.controller
    if not len(refined.agents) == len(c.inputs) == len(problem.agents):
        raise VerificationError(f"the controller has {len(refined.agents)} agents and "
                                f"{len(c.inputs)} inputs for the spec's "
                                f"{len(problem.agents)} agents")
    models = abstractions(problem, c.ctx, [a.x for a in refined.agents], c.inputs)
    return verify_controller(problem, c, refined.memory,
                             [(a.q, a.automaton) for a in refined.agents], models, mode)


def report(problem: Problem, v: Verification) -> str:
    """The verdicts, one line each, and the first counterexample, in cell centres."""
    reach = ", ".join(f"{k} {n}" for k, n in v.reachable.items())
    lines = [f"mode: {v.mode.value} ({v.why})", f"reachable states: {reach}"]
    width = max(len(f"{d.property} {d.subject}") for d in v.verdicts)
    for d in v.verdicts:
        name = f"{d.property} {d.subject}".strip()
        lines.append(f"  {name:<{width}}  {'holds' if d.holds else 'VIOLATED'}: {d.detail}")
    bad = v.violated()
    lines.append(f"{'verified' if not bad else f'{len(bad)} of {len(v.verdicts)} violated'} "
                 f"in {v.seconds:.2f} s")
    if bad and bad[0].counterexample is not None:
        first = bad[0]
        lines.append(f"counterexample to {first.property} {first.subject}".rstrip() + ":")
        lines += _path(problem, first.counterexample)
    return "\n".join(lines)


def _path(problem: Problem, cex: Counterexample) -> list[str]:
    agents = {a.name: a for a in problem.agents}
    lines = []
    for k, step in enumerate(cex.steps):
        parts = []
        for name in cex.agents:
            a = agents[name]
            centre = ", ".join(f"{c:g}" for c in a.grid.centre(step.cells[name]))
            move = step.inputs.get(name)
            go = "" if move is None else (
                " -> u " + "[" + ", ".join(f"{c:g}" for c in a.inputs[move]) + "]")
            parts.append(f"{name} at ({centre}) q={step.automaton[name]}{go}")
        memory = "" if step.memory is None else f"  m={step.memory}"
        lines.append(f"  step {k}: " + "; ".join(parts) + memory)
    if cex.loop is not None:
        lines.append(f"  then back to step {cex.loop}, for ever")
    return lines


def add_verify_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``verify SPEC --controller FILE`` to the ``mas-bdd`` subcommands."""
    p = subparsers.add_parser(
        "verify", help="check a saved controller's closed loop exactly",
        description="Check the closed loop of a saved controller on its spec's abstractions "
        "from the spec's initial state, without the synthesis code: no deadlock, admissible "
        "inputs, pairwise safety, avoided regions and every agent's acceptance on every "
        "branch. Exit status 0 verified, 1 violated, 2 bad input.")
    p.add_argument("spec")
    p.add_argument("--controller", metavar="FILE", required=True,
                   help="a controller file written by `run --save-controller`")
    p.add_argument("--eta", type=float, default=None,
                   help="the --eta the controller was synthesised with, if any")
    p.add_argument("--method", default=None,
                   help="refuse a controller made by another method (proposed, monolithic, ...)")
    p.add_argument("--mode", choices=MODES, default="auto",
                   help="per-agent where exact (default auto), or force one")
    p.set_defaults(func=cmd_verify)
    return p


def cmd_verify(args: argparse.Namespace) -> int:
    """``mas-bdd verify``: 0 verified, 1 violated, 2 bad input (message on stderr)."""
    from mas_bdd.io import ControllerFileError, load_controller, load_spec
    from mas_bdd.mas.verify import VerificationError

    try:
        try:
            problem = load_spec(args.spec, eta=args.eta)
        except ValueError as e:  # a SpecError, or an --eta that is no cell width
            raise VerificationError(str(e)) from None
        loaded = load_controller(args.controller, problem, args.spec)
        if args.method is not None and args.method != loaded.method:
            raise VerificationError(f"controller file {args.controller} was made by the "
                                    f"{loaded.method} method, not {args.method}")
        v = verify_loaded(problem, loaded, None if args.mode == "auto" else args.mode)
    except (ControllerFileError, VerificationError) as e:
        print(f"mas-bdd: verify: {e}", file=sys.stderr)
        return 2
    print(f"{args.controller} ({loaded.method} controller) on {args.spec}")
    print(report(problem, v))
    return 0 if v.verified else 1
