"""TOML spec files: schema, validation with messages naming the file and field.

A spec has a ``name``, an ``[arena]`` table of defaults every agent inherits (``lower``
and ``upper`` cell centres, ``eta``, ``inputs``, ``dynamics``, ``position_dims``),
``[regions]`` mapping names to boxes ``[[lo, hi], …]`` (one pair per position dimension),
one ``[[agents]]`` table per agent (``name``, ``initial``, the task — an LTL ``task`` or
an ``automaton`` file in HOA, relative to the spec file — and any arena field to
override), an optional ``[barrier]`` (``distance``, ``lipschitz``, ``gamma``,
``pairs`` = "all" or a list of name pairs) and an optional ``priority`` (the sequential
method's planning order: every agent's name once).  ``eta`` is a list with one positive width
per dimension, or one positive number for all of them.

:func:`load_spec` checks everything that can be checked without building an abstraction.
What only the pipeline finds out (a start outside the grid or inside an avoided region,
tasks whose conjunction no game here expresses) comes back from
:func:`mas_bdd.mas.synthesize` as an exception naming the agent; :func:`spec_error` turns
it into a :class:`SpecError` naming the file and the field.
"""

from __future__ import annotations

import math
import re
import tomllib
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mas_bdd.abstraction import Continuous, Grid, Region
from mas_bdd.abstraction.budget import abstraction_bytes
from mas_bdd.automata import Automaton, AutomatonError, HOAError, for_games, from_hoa
from mas_bdd.budget import physical_bytes
from mas_bdd.io.spec_dynamics import read_dynamics
from mas_bdd.io.spec_reader import Reader, SpecError, SpecWarning, show
from mas_bdd.ltl import LTLSyntaxError, parse
from mas_bdd.mas import Agent, PairBarrier, Problem, ProblemError, all_pairs
from mas_bdd.mas.problem import check_priority

__all__ = ["SpecError", "SpecWarning", "load_spec", "spec_error"]

TOP = {"name", "description", "arena", "regions", "agents", "barrier", "priority"}
ARENA = {"lower", "upper", "eta", "inputs", "dynamics", "position_dims", "periodic",
         "between_samples"}
AGENT = ARENA | {"name", "initial", "task", "automaton"}
BARRIER = {"distance", "lipschitz", "gamma", "pairs"}


MAX_INPUTS = 2**16  # inputs of one agent: each is tabulated against every cell
def _agent(r: Reader, raw: Any, k: int, arena: Mapping[str, Any],
           regions: dict[str, tuple[tuple[float, float], ...]],
           eta_override: float | None = None) -> Agent:
    field = f"agents[{k}]"
    t = r.table(raw, field, AGENT)
    merged = {**arena, **t}
    if "task" in t and "automaton" in t:
        raise r.fail(f"{field}.task", "give exactly one of task (an LTL formula) and "
                     "automaton (a HOA file), not both")
    if "task" not in t and "automaton" not in t:
        raise r.fail(f"{field}.task", "missing: give the task as an LTL formula (task) or "
                     "as a HOA file (automaton)")
    for key in ("name", "initial", "lower", "upper", "eta", "inputs"):
        if key not in merged:
            raise r.fail(f"{field}.{key}", "missing (give it here or in [arena])"
                         if key in ARENA else "missing")
    name = r.text(merged["name"], f"{field}.name")

    def where(key: str) -> str:
        return f"{field}.{key}" if key in t else f"arena.{key}"

    lower = r.vector(merged["lower"], where("lower"))
    dim = len(lower)
    upper = r.vector(merged["upper"], where("upper"), dim, what=" (one per entry of lower)")
    raw_eta = merged["eta"]
    if isinstance(raw_eta, int | float) and not isinstance(raw_eta, bool):
        eta = (r.number(raw_eta, where("eta"), positive=True),) * dim
    elif isinstance(raw_eta, list):
        eta = r.vector(raw_eta, where("eta"), dim, positive=True,
                       what=" (one per entry of lower)")
    else:
        raise r.fail(where("eta"), f"expected a positive number or a list of {dim} positive "
                     f"numbers, got {show(raw_eta)}")
    # ``periodic = true`` is the span of the spec's own cells, which the override must fit
    periodic = _periodic(r, merged.get("periodic"), where("periodic"), lower, upper, eta)
    if eta_override is not None:
        eta = (eta_override,) * dim
    try:
        grid = Grid(lower, upper, eta, periodic)
    except ValueError as e:
        key = "upper" if "below" in str(e) else "periodic" if "period" in str(e) else "eta"
        if eta_override is not None and key != "upper":
            raise r.fail("", f"the eta override {eta_override:g} does not fit the grid of "
                         f"{field}: {e}") from None
        raise r.fail(where(key), str(e)) from None
    pos = merged.get("position_dims", list(range(min(dim, 2))))
    if (not isinstance(pos, list) or not pos
            or not all(isinstance(d, int) and not isinstance(d, bool) and 0 <= d < dim
                       for d in pos)
            or len(set(pos)) != len(pos)):
        raise r.fail(where("position_dims"), f"expected a list of distinct dimensions in "
                     f"0..{dim - 1}, got {show(pos)}")
    inputs = _inputs(r, merged["inputs"], where("inputs"))
    _check_size(r, grid, len(inputs), name, where)
    dynamics = read_dynamics(r, merged.get("dynamics", "single_integrator"),
                             where("dynamics"), grid, inputs, Path(r.path).parent)
    if dynamics.input_dim != inputs.shape[1] or dynamics.state_dim != dim:
        raise r.fail(where("dynamics"), f"dynamics with {dynamics.state_dim} states and "
                     f"{dynamics.input_dim} inputs do not fit the grid ({dim}) and inputs "
                     f"({inputs.shape[1]})")
    initial = r.vector(merged["initial"], f"{field}.initial", dim,
                       what=" (one per grid dimension)")
    if "task" in t:
        task, automaton = r.text(t["task"], f"{field}.task"), None
        try:
            atoms = parse(task).atoms()
        except LTLSyntaxError as e:
            raise r.fail(f"{field}.task", str(e)) from None
        where_task = f"{field}.task"
    else:
        where_task = f"{field}.automaton"
        automaton = _automaton(r, t["automaton"], where_task)
        task, atoms = f"automaton {t['automaton']}", set(automaton.aps)
    unknown = sorted(atoms - set(regions))
    if unknown:
        raise r.fail(where_task, f"names {', '.join(repr(a) for a in unknown)}, which "
                     f"{'is' if len(unknown) == 1 else 'are'} not a region (regions: "
                     f"{', '.join(sorted(regions)) or 'none'})")
    boxes = []
    for rname in sorted(atoms):
        box = regions[rname]
        if len(box) != len(pos):
            raise r.fail(f"regions.{rname}", f"has {len(box)} intervals but agent {name!r} has "
                         f"{len(pos)} position dimensions")
        boxes.append(Region(rname, tuple(b[0] for b in box), tuple(b[1] for b in box),
                            tuple(pos)))
    between = merged.get("between_samples", False)
    if not isinstance(between, bool):
        raise r.fail(where("between_samples"), f"expected true or false, got {show(between)}")
    if between and not isinstance(dynamics, Continuous):
        raise r.fail(where("between_samples"), "needs continuous-time dynamics (a flow over "
                     "[0, tau]); this agent's dynamics are a discrete-time map")
    return Agent(name, grid, inputs, dynamics, task, tuple(boxes), initial, tuple(pos),
                 automaton, between)


def _check_size(r: Reader, grid: Grid, num_inputs: int, name: str,
                where: Callable[[str], str]) -> None:
    """Refuse a grid whose abstraction needs more memory than the machine has (before any
    array exists), naming the fields that set its size."""
    need = abstraction_bytes(grid, num_inputs, atoms=1)
    have = physical_bytes()
    if have is None or need <= have:
        return
    cells = " × ".join(f"{n:,}" for n in grid.shape)
    gib = need / 2**30
    raise r.fail(where("eta"), f"the grid of agent {name!r} has {grid.num_cells:,} cells "
                 f"({cells}): abstracting it needs about "
                 f"{f'{gib:,.0f}' if gib < 1e6 else f'{gib:.1e}'} GiB of memory, more than "
                 f"this machine's {have / 2**30:,.0f} GiB; a larger {where('eta')} or a "
                 f"smaller {where('upper')} − {where('lower')} gives fewer cells")


def _automaton(r: Reader, value: Any, field: str) -> Automaton:
    """The HOA file named by ``value`` (relative to the spec's folder), game-ready (on
    its edges where games on edges take it; a run that needs states splits it then)."""
    where = Path(r.path).parent / r.text(value, field)
    try:
        text = where.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise r.fail(field, f"no such file: {where}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise r.fail(field, f"cannot read {where}: {e}") from None
    try:
        return for_games(from_hoa(text, one_start=True), edges=True)
    except HOAError as e:
        raise r.fail(field, f"{where}: {e}") from None
    except AutomatonError as e:
        raise r.fail(field, f"{where}: {e}") from None


def _periodic(r: Reader, raw: Any, field: str, lower: tuple[float, ...],
              upper: tuple[float, ...], eta: tuple[float, ...]) -> tuple[float | None, ...] | None:
    """One entry per dimension: false, true (the cells span the period: an angle grid
    ``lower = -pi + eta/2 … upper = pi - eta/2`` gets period 2π when it spans it), or the
    period as a number."""
    if raw is None:
        return None
    if not isinstance(raw, list) or len(raw) != len(lower):
        raise r.fail(field, f"expected a list of {len(lower)} entries (false, true or a "
                     f"period), got {show(raw)}")
    out: list[float | None] = []
    for d, v in enumerate(raw):
        if v is False:
            out.append(None)
        elif v is True:
            span = upper[d] - lower[d] + eta[d]
            out.append(2 * math.pi if abs(span - 2 * math.pi) <= 1e-6 * eta[d] else span)
        else:
            out.append(r.number(v, f"{field}[{d}]", positive=True))
    return tuple(out)




def _inputs(r: Reader, raw: Any, field: str) -> np.ndarray:
    """An explicit list of input vectors, or ``{lower, upper, eta}``: the grid of points
    from ``lower`` to ``upper`` in steps of ``eta`` (as the state grid's cell centres)."""
    if isinstance(raw, dict):
        t = r.table(raw, field, {"lower", "upper", "eta"})
        for key in ("lower", "upper", "eta"):
            if key not in t:
                raise r.fail(f"{field}.{key}", "missing")
        lower = r.vector(t["lower"], f"{field}.lower")
        upper = r.vector(t["upper"], f"{field}.upper", len(lower),
                         what=" (one per entry of lower)")
        eta = r.vector(t["eta"], f"{field}.eta", len(lower), positive=True,
                       what=" (one per entry of lower)")
        try:
            grid = Grid(lower, upper, eta)
        except ValueError as e:
            raise r.fail(field, str(e).replace("grid", "input grid", 1)) from None
        if grid.num_cells > MAX_INPUTS:
            raise r.fail(field, f"the input grid has {grid.num_cells:,} points "
                         f"({' x '.join(map(str, grid.shape))}); at most {MAX_INPUTS:,} are "
                         "supported (a larger eta gives fewer)")
        return grid.centres()
    if not isinstance(raw, list) or not raw:
        raise r.fail(field, f"expected a non-empty list of input vectors or a table "
                     f"{{lower, upper, eta}}, got {show(raw)}")
    if len(raw) > MAX_INPUTS:
        raise r.fail(field, f"{len(raw):,} inputs; at most {MAX_INPUTS:,} are supported")
    m = len(raw[0]) if isinstance(raw[0], list) else 0
    return np.array([r.vector(u, f"{field}[{j}]", m or None,
                              what=" (as many as the first input)")
                     for j, u in enumerate(raw)])


def _regions(r: Reader, raw: Any) -> dict[str, tuple[tuple[float, float], ...]]:
    if not isinstance(raw, dict):
        raise r.fail("regions", "expected a table of name = [[lo, hi], ...]")
    out = {}
    for name, box in raw.items():
        field = f"regions.{name}"
        if not isinstance(box, list) or not box:
            raise r.fail(field, f"expected a list of [lo, hi] intervals, got {show(box)}")
        ivs = []
        for k, iv in enumerate(box):
            lo, hi = r.vector(iv, f"{field}[{k}]", 2, what=" [lo, hi]")
            if lo > hi:
                raise r.fail(f"{field}[{k}]", f"lower bound {lo:g} exceeds upper bound {hi:g}")
            ivs.append((lo, hi))
        out[name] = tuple(ivs)
    return out


def _gamma(r: Reader, value: Any, field: str) -> float:
    g = r.number(value, field)
    if not 0 < g < 1:
        raise r.fail(field, f"must lie in (0, 1), got {g:g}")
    return g


def _barriers(r: Reader, raw: Any, names: list[str]) -> tuple[tuple[PairBarrier, ...], float]:
    if raw is None:
        if len(names) > 1:
            warnings.warn(SpecWarning(
                r.path, "barrier", f"{len(names)} agents and no [barrier] table: nothing "
                "keeps them apart (no collision avoidance); add one, or write "
                "`[barrier]` with `pairs = []` to say that this is meant"), stacklevel=4)
        return (), 0.5
    t = r.table(raw, "barrier", BARRIER)
    if t.get("pairs") == []:  # no barrier, said explicitly; a distance is then not needed
        return (), _gamma(r, t.get("gamma", 0.5), "barrier.gamma")
    if "distance" not in t:
        raise r.fail("barrier.distance", "missing")
    d = r.number(t["distance"], "barrier.distance")
    if d < 0:
        raise r.fail("barrier.distance", f"must be non-negative, got {d:g}")
    lip = r.number(t.get("lipschitz", 2.0), "barrier.lipschitz")
    if lip < 0:
        raise r.fail("barrier.lipschitz", f"must be non-negative, got {lip:g}")
    gamma = _gamma(r, t.get("gamma", 0.5), "barrier.gamma")
    pairs = t.get("pairs", "all")
    if pairs == "all":
        return all_pairs(names, d, lip), gamma
    if not isinstance(pairs, list):
        raise r.fail("barrier.pairs", f"expected \"all\" or a list of [name, name] pairs, got "
                     f"{show(pairs)}")
    out = []
    for k, p in enumerate(pairs):
        if (not isinstance(p, list) or len(p) != 2 or p[0] not in names or p[1] not in names
                or p[0] == p[1]):
            raise r.fail(f"barrier.pairs[{k}]", f"expected two different agent names from "
                         f"{', '.join(map(repr, names))}, got {show(p)}")
        out.append(PairBarrier(p[0], p[1], d, lip))
    return tuple(out), gamma


_TOML_AT = re.compile(r"\s*\(at line (\d+), column (\d+)\)$")


def _toml_error(path: str, text: str, e: tomllib.TOMLDecodeError) -> SpecError:
    """The decoder's message as ``line L, column C: …`` with the line and a caret."""
    msg = str(e)
    m = _TOML_AT.search(msg)
    if not m:
        return SpecError(path, "", f"not valid TOML: {msg}")
    line, col = int(m.group(1)), int(m.group(2))
    lines = text.splitlines()
    source = lines[line - 1] if 0 < line <= len(lines) else ""
    pad = "".join("\t" if c == "\t" else " " for c in source[: col - 1])
    return SpecError(path, "", f"line {line}, column {col}: not valid TOML: {msg[:m.start()]}"
                     f"\n  {source}\n  {pad}^")


MAX_NAME = 100  # characters of a spec's name


def _name(r: Reader, value: Any, stem: str) -> str:
    """The spec's name (the file's stem by default).  It names the default output
    folder results/<name>/, so it must be one plain folder name: a name from someone
    else's spec cannot make a run write outside results/."""
    name = r.text(value if value is not None else stem, "name")
    given = "" if value is not None else f" (the file name {stem!r}, as no name is given)"
    why = None
    if any(c in name for c in "/\\:"):
        why = "it contains '/', '\\' or ':'"
    elif any(ord(c) < 32 or ord(c) == 127 for c in name):
        why = "it contains a control character"
    elif name.startswith(".") or name != name.strip():
        why = "it starts with '.' or begins or ends with a space"
    elif len(name) > MAX_NAME:
        why = f"it is longer than {MAX_NAME} characters"
    if why is not None:
        raise r.fail("name", f"{name!r}{given} names the default output folder "
                     f"results/<name>/, so it must be one plain folder name: {why}")
    return name


def _eta_override(eta: Any) -> float:
    if (isinstance(eta, bool) or not isinstance(eta, int | float) or not math.isfinite(eta)
            or eta <= 0):
        raise ValueError(f"the eta override must be a positive number, got {eta!r}")
    return float(eta)


def load_spec(path: str | Path, gamma: float | None = None,
              alpha: Callable[[float], float] | None = None,
              eta: float | None = None) -> Problem:
    """Read and validate a spec file into a :class:`Problem`.

    ``gamma`` overrides the file's ``barrier.gamma``; ``eta`` sets the cell width of
    every dimension of every agent's grid (the arena's and the agents' own ``eta``), for
    sweeps over the resolution.  Raises :class:`SpecError` (also when the grid's bounds
    are not a whole number of cells of the new width).
    """
    if eta is not None:
        eta = _eta_override(eta)
    path = str(path)
    r = Reader(path)
    try:
        text = Path(path).read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise SpecError(path, "", "no such file") from None
    except OSError as e:
        raise SpecError(path, "", f"cannot read the file: {e.strerror or e}") from None
    except UnicodeDecodeError as e:
        raise SpecError(path, "", f"not valid TOML: the file is not UTF-8 text (byte "
                        f"{e.start})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise _toml_error(path, text, e) from None
    r.table(raw, "", TOP)
    name = _name(r, raw.get("name"), Path(path).stem)
    if "description" in raw:
        r.text(raw["description"], "description")
    arena = r.table(raw.get("arena", {}), "arena", ARENA)
    regions = _regions(r, raw.get("regions", {}))
    agents_raw = raw.get("agents")
    if not isinstance(agents_raw, list) or not agents_raw:
        raise r.fail("agents", "expected at least one [[agents]] table, got "
                     f"{'none' if agents_raw is None else show(agents_raw)}")
    agents = []
    seen: dict[str, int] = {}
    for k, a in enumerate(agents_raw):
        agent = _agent(r, a, k, arena, regions, eta)
        if agent.name in seen:
            raise r.fail(f"agents[{k}].name", f"{agent.name!r} is already the name of "
                         f"agents[{seen[agent.name]}]; agent names must be distinct")
        seen[agent.name] = k
        agents.append(agent)
    names = [a.name for a in agents]
    barriers, spec_gamma = _barriers(r, raw.get("barrier"), names)
    if gamma is not None:
        if isinstance(gamma, bool) or not isinstance(gamma, int | float) or not 0 < gamma < 1:
            raise ValueError(f"the gamma override must lie in (0, 1), got {gamma!r}")
        spec_gamma = float(gamma)
    priority = _priority(r, raw.get("priority"), names)
    return Problem(name, tuple(agents), barriers, spec_gamma, alpha, priority)


def _priority(r: Reader, raw: Any, names: list[str]) -> tuple[str, ...] | None:
    """The sequential method's planning order: every agent's name once."""
    if raw is None:
        return None
    if not isinstance(raw, list) or not all(isinstance(n, str) for n in raw):
        raise r.fail("priority", f"expected a list of agent names, got {show(raw)}")
    try:
        check_priority(raw, names)
    except ValueError as e:
        raise r.fail("priority", str(e)) from None
    return tuple(raw)


def spec_error(path: str | Path, problem: Problem, error: ProblemError) -> SpecError:
    """Name the file and field behind an input error that synthesis raised for ``problem``
    (loaded from ``path``): ``agents[k].initial``, ``agents[k].task`` or ``barrier``."""
    index = {a.name: k for k, a in enumerate(problem.agents)}
    if error.agent in index:
        field = f"agents[{index[error.agent]}].{error.field or 'task'}"
    else:
        field = error.field or ""
    return SpecError(str(path), field, str(error))
