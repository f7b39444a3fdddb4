"""The sweep's tasks: every input (a spec file, or a family member generated for a number
of agents) × parameters (cell width η, γ) × method × repeated run, checked before
anything runs.

The tasks run round by round (every point of run 1, then of run 2, …), so drift of the
machine hits every point alike; records are reported in :attr:`Task.order`.
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

METHODS = ("proposed", "monolithic", "sequential")
JOINT = METHODS[:2]  # the methods that solve one game over all agents
CONDITIONS = ("keep", "safe-set")  # the sequential method's, mas_bdd.mas.Condition
EXECUTORS = ("sequential", "process", "dask")  # mas_bdd.bench.executors


class BenchError(ValueError):
    """Bad input to a sweep; ``str()`` is the one-line message for the user."""


@dataclass(frozen=True)
class Input:
    """One problem of the sweep: a spec file, or a family member (``path`` None)."""

    name: str  # the spec's name
    source: str  # the spec file as given, or the family's name
    path: str | None  # the spec file, absolute (None: generated)
    text: str  # the TOML text (loaded from a temporary file where ``path`` is None)
    agents: int
    gamma: float  # the spec's own barrier.gamma


@dataclass(frozen=True)
class Options:
    """What every run of a sweep shares besides its point: BDD variable order (None: each
    method's default), dynamic reordering, simulation and its first seed, and whether the
    closed loop is verified (:func:`mas_bdd.mas.verify`)."""

    layout: str | None = None
    reordering: bool = False
    simulate: bool = True
    seed: int = 0
    verify: bool = False


@dataclass(frozen=True)
class Task:
    """One run: a method (for the sequential one, with a condition) on an input at one
    (η, γ); ``run`` counts from 1; ``eta`` None is the spec's own cell width."""

    index: int  # position in the execution order
    order: tuple[int, int, int, int, int]  # (input, η, γ, method, run): the records' order
    spec: str
    source: str
    path: str | None
    text: str
    method: str
    condition: str | None  # the sequential method's; None for the joint ones
    gamma: float
    eta: float | None
    agents: int
    run: int
    layout: str | None
    reordering: bool
    simulate: bool
    seed: int  # the simulation's seed
    verify: bool


def _load(path: str | Path, source: str, text: str, generated: bool) -> Input:
    from mas_bdd.io import SpecError, load_spec

    try:
        problem = load_spec(path)
    except SpecError as e:
        raise BenchError(str(e)) from None
    return Input(problem.name, source, None if generated else str(Path(path).resolve()), text,
                 len(problem.agents), problem.gamma)


def spec_input(path: str) -> Input:
    """A spec file, loaded (and so checked) here."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        text = ""  # load_spec names the problem
    return _load(path, path, text, generated=False)


def family_inputs(family: str, agents: Sequence[int], options: Mapping[str, int] | None = None,
                  seeds: Sequence[int] | None = None) -> list[Input]:
    """The members of ``family`` for each number of agents (ascending, without repeats)
    with the family's ``options`` (``size``, ``obstacles``) and, for each number, one
    member per seed in ``seeds`` (None: the family's default)."""
    from mas_bdd.io.families import FamilyError, family_text

    out = []
    with tempfile.TemporaryDirectory(prefix="mas-bdd-bench-") as tmp:
        for n in sorted(set(agents)):
            for seed in sorted(set(seeds)) if seeds else [None]:
                extra = dict(options or {}) | ({} if seed is None else {"seed": seed})
                try:
                    text = family_text(family, n, **extra)
                except FamilyError as e:
                    raise BenchError(str(e)) from None
                path = Path(tmp) / f"{family}-{n}-{seed}.toml"
                path.write_text(text, encoding="utf-8")
                out.append(_load(path, family, text, generated=True))
    return out


def _gammas(gammas: Sequence[float] | None) -> list[float] | None:
    if gammas is None:
        return None
    outside = [g for g in gammas if not 0 < g < 1]
    if outside:
        raise BenchError(f"γ must lie in the open interval (0, 1), got {outside[0]:g}")
    return sorted(set(gammas))


def _etas(inputs: Sequence[Input], etas: Sequence[float] | None) -> list[float | None]:
    """The cell widths, each checked against every input's grids (a width that does not
    divide a grid's extent is refused here, not in a run)."""
    if etas is None:
        return [None]
    from mas_bdd.io import SpecError, load_spec

    bad = [e for e in etas if not 0 < e < float("inf")]
    if bad:
        raise BenchError(f"η must be a positive number, got {bad[0]:g}")
    grid = sorted(set(etas))
    with tempfile.TemporaryDirectory(prefix="mas-bdd-bench-") as tmp:
        for inp in inputs:
            path = inp.path or Path(tmp) / f"{inp.name}.toml"
            if inp.path is None:
                path.write_text(inp.text, encoding="utf-8")
            for e in grid:
                try:
                    load_spec(path, eta=e)
                except SpecError as err:
                    shown = inp.path or f"{inp.source} ({inp.name})"
                    raise BenchError(f"--etas {e:g}: {shown}: {err.message}") from None
    return grid


LAYOUTS = ("agents", "interleaved")


def build_tasks(inputs: Sequence[Input], methods: Sequence[str],
                gammas: Sequence[float] | None, runs: int, options: Options = Options(),
                etas: Sequence[float] | None = None,
                conditions: Sequence[str] = CONDITIONS[:1]) -> list[Task]:
    """Every (input, η, γ, method, run), run by run, the sequential method once per
    condition; ``gammas`` None: each spec's own γ, ``etas`` None: each spec's own cells.
    Run k simulates with seed ``options.seed + k − 1``."""
    if runs < 1:
        raise BenchError(f"the number of runs must be at least 1, got {runs}")
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise BenchError(f"unknown method {unknown[0]!r}; known methods: {', '.join(METHODS)}")
    if not inputs:
        raise BenchError("nothing to run: give at least one SPEC file or --family")
    if options.layout is not None and options.layout not in LAYOUTS:
        raise BenchError(f"unknown layout {options.layout!r}; known: {', '.join(LAYOUTS)}")
    odd = [c for c in conditions if c not in CONDITIONS]
    if odd or not conditions:
        raise BenchError(f"unknown condition {odd[0] if odd else None!r}; known: "
                         f"{', '.join(CONDITIONS)}")
    grid = _gammas(gammas)
    widths = _etas(inputs, etas)
    variants = [(m, c) for m in dict.fromkeys(methods)
                for c in (dict.fromkeys(conditions) if m == "sequential" else [None])]
    tasks: list[Task] = []
    for run in range(1, runs + 1):
        for i, inp in enumerate(inputs):
            for h, e in enumerate(widths):
                for j, g in enumerate(grid if grid is not None else [inp.gamma]):
                    for k, (m, c) in enumerate(variants):
                        tasks.append(Task(len(tasks), (i, h, j, k, run), inp.name, inp.source,
                                          inp.path, inp.text, m, c, g, e, inp.agents, run,
                                          options.layout, options.reordering,
                                          options.simulate, options.seed + run - 1,
                                          options.verify))
    return tasks
