"""``mas-bdd translate`` (LTL formulas to automata) and ``mas-bdd automaton`` (an automaton
read from HOA, written in another format).

Exit status 0 written, 2 bad input (a formula, a -F file, a HOA file, an unwritable
output); errors are one paragraph naming the file, line and column.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the command line imports the layers only when a command runs
    from mas_bdd.automata import Automaton
    from mas_bdd.ltl import Formula

FORMATS = ("dot", "hoa", "json", "svg")  # the writers of mas_bdd.automata
BACKENDS = ("native", "spot", "auto")  # mas_bdd.translate.BACKENDS
STREAM_FORMATS = ("hoa", "dot")
"""Formats that hold several automata one after another (the -F output)."""
STATS_HEADER = ("formula", "states", "acc_sets", "acceptance", "seconds")


def _fail(message: str, status: int) -> int:
    print(f"mas-bdd: {message}", file=sys.stderr)
    return status


def _writer(fmt: str) -> Callable[[Automaton], str]:
    from mas_bdd.automata import to_dot, to_hoa, to_json, to_svg

    return {"hoa": to_hoa, "dot": to_dot, "json": to_json, "svg": to_svg}[fmt]


def _emit(text: str, out: str | None) -> int:
    from mas_bdd.files import write_text

    if out is None:
        sys.stdout.write(text if not text or text.endswith("\n") else text + "\n")
        return 0
    try:
        write_text(out, text)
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
    from mas_bdd.ltl import LTLSyntaxError, parse

    try:
        return parse(text)
    except LTLSyntaxError as e:
        caret = str(e).split("\n", 1)[1]  # the line and the caret under the column
        raise _FileError(f"{where}: {e.kind} at column {e.column}: {e.message}\n"
                         f"{caret}") from None


def _timed(f: Formula, backend: str, edges: bool) -> tuple[Formula, Automaton, float]:
    """f, its automaton, and the seconds the translation took."""
    import time

    from mas_bdd.translate import translate

    start = time.perf_counter()
    aut = translate(f, backend=backend, transition_based=edges)
    return f, aut, time.perf_counter() - start


def _translate_lines(lines: list[tuple[str, str]], backend: str, edges: bool
                     ) -> list[tuple[Formula, Automaton, float]]:
    from mas_bdd.translate import TranslationError

    done = []
    for where, text in lines:
        f = _parse_line(where, text)
        try:
            done.append(_timed(f, backend, edges))
        except TranslationError as e:
            raise _FileError(f"{where}: {e}") from None
    return done


def _stats(done: list[tuple[Formula, Automaton, float]]) -> str:
    import csv
    import io

    out = io.StringIO()
    rows = csv.writer(out, lineterminator="\n")
    rows.writerow(STATS_HEADER)
    for f, aut, seconds in done:
        acc = aut.acceptance
        rows.writerow((str(f), aut.num_states, acc.num_sets, acc.kind.value, f"{seconds:.6f}"))
    return out.getvalue()


def cmd_translate(args: argparse.Namespace) -> int:
    from mas_bdd.automata import GraphvizNotFound, to_dot, write_hoa_stream
    from mas_bdd.ltl import LTLSyntaxError, parse
    from mas_bdd.translate import TranslationError

    fmt = args.format or "hoa"
    if args.file is None:  # one formula: errors as for a task in a spec file
        try:
            done = [_timed(parse(args.formula), args.backend, args.transition_based)]
            text = _stats(done) if args.stats else _writer(fmt)(done[0][1])
        except (LTLSyntaxError, TranslationError, GraphvizNotFound) as e:
            return _fail(str(e), 2)
        return _emit(text, args.output)
    if not args.stats and fmt not in STREAM_FORMATS:
        return _fail(f"--format {fmt} holds one automaton; with -F use --format "
                     f"{' or '.join(STREAM_FORMATS)}, or --stats", 2)
    try:
        done = _translate_lines(_formula_lines(args.file), args.backend,
                                args.transition_based)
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
    from mas_bdd.automata import GraphvizNotFound, HOAError, from_hoa

    try:
        aut = from_hoa(Path(args.file).read_text(encoding="utf-8"), one_start=True)
        text = _writer(args.format)(aut)
    except OSError as e:
        return _fail(f"{args.file}: {e.strerror}", 2)
    except UnicodeDecodeError as e:
        return _fail(f"{args.file}: cannot decode the text as UTF-8 ({e.reason})", 2)
    except (HOAError, GraphvizNotFound) as e:
        return _fail(f"{args.file}: {e}", 2)
    return _emit(text, args.output)


def add_automaton_parsers(sub: argparse._SubParsersAction) -> None:
    """Add ``translate`` and ``automaton`` to the ``mas-bdd`` subcommands."""
    tr = sub.add_parser(
        "translate", help="translate LTL formulas into automata",
        description="Translate one LTL formula (Spot syntax), or each line of -F FILE, "
        "into a deterministic complete automaton. With -F the automata follow one another "
        "in one HOA stream (each named by its formula; blank lines and lines starting with "
        "'#' are skipped), or one DOT graph after another with --format dot.")
    what = tr.add_mutually_exclusive_group(required=True)
    what.add_argument("formula", nargs="?", help="the formula, e.g. 'F t1 & G !obs'")
    what.add_argument("-F", "--file", metavar="FILE",
                      help="translate each formula of FILE, one per line ('-': stdin)")
    tr.add_argument("--backend", choices=BACKENDS, default="native",
                    help="native, spot (Spot's Python bindings), or auto (spot when it "
                    "imports, else native)")
    tr.add_argument("--transition-based", action="store_true",
                    help="acceptance marks on edges, as Spot's automata have them (often "
                    "fewer states); by default on states, what the games of `run` take")
    out = tr.add_mutually_exclusive_group()
    out.add_argument("--format", choices=FORMATS, default=None,
                     help="output format (default hoa; with -F only hoa or dot)")
    out.add_argument("--stats", action="store_true",
                     help="instead of automata, print CSV: the header "
                     f"{','.join(STATS_HEADER)}, then per formula its text, number of "
                     "states, number of acceptance sets, acceptance name and the seconds "
                     "its translation took")
    tr.add_argument("-o", "--output", default=None, help="write to this file")
    tr.set_defaults(func=cmd_translate)
    au = sub.add_parser("automaton", help="convert an automaton read from a HOA file",
                        description="Read an automaton in HOA v1 (e.g. from Spot, Owl or "
                        "ltl2dpa; one initial state) and write it in another format.")
    au.add_argument("file", metavar="FILE", help="the HOA file")
    au.add_argument("--format", choices=FORMATS, default="dot",
                    help="output format (default dot, for drawing; `translate` defaults to "
                    "hoa)")
    au.add_argument("-o", "--output", default=None, help="write to this file")
    au.set_defaults(func=cmd_automaton)
