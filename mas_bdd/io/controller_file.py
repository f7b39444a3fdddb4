"""Controller files: a synthesised controller saved, and loaded again without synthesis.

A controller file is a zip archive of ``controller.json`` (the metadata) and one BDD per
``bdd/<key>.dddmp``, in CUDD's DDDMP text format (``dd.cudd``'s ``dump`` and ``load``,
which match variables by name).  The metadata holds the problem the controller was made
for (grids, inputs, regions, tasks, barriers; the dynamics only through the spec file's
hash, as they may be code), each agent's automaton as HOA text, the variable layout (name,
cardinality, bits and post-state bits of every integer variable the controller reads, and
the bit order), which BDDs are the controller's parts, the atoms' must/may cell sets and
the joint memory's update, and per BDD a SHA-256 of its file, its support and its number
of satisfying assignments, so a BDD that does not read back as saved is an error.

Loading declares the same variables on a fresh :class:`~mas_bdd.symbolic.Context` in
the saved order, reads the BDDs, and gives a :class:`LoadedController` whose
:meth:`~LoadedController.act` is the refined controller's
(:class:`~mas_bdd.sim.refined.RefinedController`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
import zipfile
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mas_bdd.abstraction import Grid, Region
from mas_bdd.automata import HOAError, from_hoa, to_hoa
from mas_bdd.files import atomic_path
from mas_bdd.mas import Problem, Result
from mas_bdd.sim.refined import RefinedAgent, RefinedController
from mas_bdd.symbolic import BDDNode, Context, IntVar
from mas_bdd.synthesis import Controller, Memory

FORMAT = "mas-bdd controller"
VERSION = 1
META = "controller.json"


class ControllerFileError(ValueError):
    """A controller file that cannot be written or read, or was made for another spec."""


@dataclass(frozen=True)
class LoadedController:
    """A controller read from a file: the refined controller C = Ĉ∘Q, the synthesis
    method that made it, the regions each agent's task avoids, and the spec's hash."""

    refined: RefinedController
    method: str
    avoided: dict[str, set[str]]
    spec_sha256: str | None

    def act(self, x: Sequence[np.ndarray], q: Sequence[int] | None = None,
            m: int | None = None) -> list[tuple[int, ...]]:
        """The allowed input index tuples (see :meth:`RefinedController.act`)."""
        return self.refined.act(x, q, m)

    def inputs(self, choice: Sequence[int]) -> list[np.ndarray]:
        """The input vectors of one tuple of :meth:`act` (one array per agent)."""
        return self.refined.inputs(choice)


def _problem_record(problem: Problem) -> dict[str, Any]:
    """What a controller file records of its problem (as JSON values), to tell whether a
    problem is the one the controller was made for; the dynamics are left out."""
    record = {
        "name": problem.name,
        "gamma": float(problem.gamma),
        "barriers": [[b.first, b.second, float(b.distance), float(b.lipschitz)]
                     for b in problem.barriers],
        "agents": [{
            "name": a.name,
            "task": a.formula,
            "automaton": None if a.automaton is None else to_hoa(a.automaton),
            "grid": {"lower": a.grid.lower, "upper": a.grid.upper, "eta": a.grid.eta,
                     "periodic": a.grid.periodic},
            "inputs": np.asarray(a.inputs, dtype=float).tolist(),
            "regions": [[r.name, r.lo, r.hi, r.dims] for r in a.regions],
            "position_dims": a.position_dims,
            "initial": [float(v) for v in a.initial],
        } for a in problem.agents],
    }
    return json.loads(json.dumps(record))  # tuples as lists, as they read back


# ---------------------------------------------------------------------------- saving
def save_controller(result: Result, path: str | Path,
                    spec_path: str | Path | None = None) -> None:
    """Write the controller of a realisable ``result`` to ``path``; with ``spec_path``
    (the spec file it was synthesised from) record the hash of that file's text."""
    path = Path(path)
    if result.controller is None:
        raise ValueError("cannot save the controller of an unrealisable result")
    ctx = result.ctx
    if ctx.backend_name != "dd.cudd":
        raise ControllerFileError(f"cannot write controller file {path}: controller files "
                                  "hold BDDs in CUDD's DDDMP format, and this result was "
                                  f"built with {ctx.backend_name}")
    roots = _Roots()
    meta = _metadata(result, RefinedController.of(result), roots)
    meta["spec_sha256"] = None if spec_path is None else _spec_hash(spec_path)
    bits = [b for v in meta["variables"] for b in (*v["bits"], *(v["post"] or ()))]
    meta["order"] = sorted(bits, key=ctx.bdd.level_of_var)
    stray = set().union(*(ctx.bdd.support(u) for u in roots.nodes)) - set(bits)
    if stray:
        raise ValueError(f"the controller reads bits outside its variables: {sorted(stray)[:4]}")
    meta["bdds"], files = _dump(ctx, roots)
    _write_zip(path, json.dumps(meta, indent=1), files)


def _metadata(result: Result, refined: RefinedController, roots: _Roots) -> dict[str, Any]:
    """Everything but the BDDs, which ``roots`` collects (the metadata names their keys)."""
    c, memory = refined.controller, refined.memory
    if memory is not None and memory.var not in c.state:
        raise ValueError(f"the memory {memory.var.name!r} is not part of the controller's state")
    return {
        "format": FORMAT,
        "version": VERSION,
        "problem": _problem_record(result.problem),
        "method": result.method.value,
        "avoided": {name: sorted(s) for name, s in result.avoided.items()},
        "variables": [_var_record(c.ctx, v) for v in (*c.state, *c.inputs)],
        "state": [v.name for v in c.state],
        "inputs": [v.name for v in c.inputs],
        "parts": [roots.key(part) for part in c.parts],
        "agents": [{
            "x": [v.name for v in a.x],
            "q": a.q.name,
            "automaton": to_hoa(a.automaton),
            "atoms": {ap: [roots.key(must), roots.key(may)] for ap, (must, may) in a.atoms.items()},
        } for a in refined.agents],
        "memory": None if memory is None else {
            "var": memory.var.name, "initial": memory.initial,
            "transitions": roots.key(memory.transitions)},
    }


def _dump(ctx: Context, roots: _Roots) -> tuple[dict[str, Any], dict[str, bytes]]:
    """Each BDD as DDDMP text, and what checks it on loading: its hash, support and
    number of satisfying assignments over its support."""
    records, files = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for key, u in zip(roots.keys, roots.nodes, strict=True):
            where = os.path.join(tmp, f"{key}.dddmp")
            ctx.bdd.dump(where, [u])
            files[key] = Path(where).read_bytes()
            support = sorted(ctx.bdd.support(u))
            records[key] = {"sha256": hashlib.sha256(files[key]).hexdigest(),
                            "support": support, "count": ctx.bdd.count(u, nvars=len(support))}
    return records, files


class _Roots:
    """The BDDs to write, each once, with their keys."""

    def __init__(self) -> None:
        self.keys: list[str] = []
        self.nodes: list[BDDNode] = []
        self._index: dict[BDDNode, str] = {}

    def key(self, u: BDDNode) -> str:
        if u not in self._index:
            self._index[u] = f"f{len(self.keys)}"
            self.keys.append(self._index[u])
            self.nodes.append(u)
        return self._index[u]


def _var_record(ctx: Context, v: IntVar) -> dict[str, Any]:
    try:
        post: list[str] | None = list(ctx.post(v).bits)
    except ValueError:  # an input: no post-state copy
        post = None
    return {"name": v.name, "card": v.card, "bits": list(v.bits), "post": post}


def _spec_hash(spec_path: str | Path) -> str:
    try:
        return hashlib.sha256(Path(spec_path).read_bytes()).hexdigest()
    except OSError as e:
        raise ControllerFileError(f"cannot read spec {spec_path}: {e.strerror or e}") from None


def _write_zip(path: Path, meta: str, files: dict[str, bytes]) -> None:
    """The archive, written atomically (:mod:`mas_bdd.files`: no half-written file)."""
    try:
        with atomic_path(path, durable=True) as tmp, \
                zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(META, meta)
            for key, data in files.items():
                z.writestr(f"bdd/{key}.dddmp", data)
    except OSError as e:
        raise ControllerFileError(f"cannot write controller file {path}: "
                                  f"{e.strerror or e}") from None


# ---------------------------------------------------------------------------- loading
def load_controller(path: str | Path, problem: Problem | None = None,
                    spec_path: str | Path | None = None) -> LoadedController:
    """Read a controller file on a fresh Context.  With ``spec_path`` the spec file's
    text must hash as recorded; with ``problem`` it must be the recorded problem
    (dynamics aside).  Any failure is a :class:`ControllerFileError`."""
    path = Path(path)
    meta, members = _read_zip(path)
    if meta.get("format") != FORMAT:
        raise ControllerFileError(f"controller file {path} is not a mas-bdd controller file "
                                  "(its controller.json names no such format)")
    if meta.get("version") != VERSION:
        raise ControllerFileError(f"controller file {path} is not a version-{VERSION} "
                                  f"mas-bdd controller file (it says version "
                                  f"{meta.get('version')!r}): save it again with this "
                                  "mas-bdd")
    try:
        if spec_path is not None:
            _check_hash(path, meta, spec_path)
        if problem is not None:
            _check_problem(path, meta, problem)
    except _Damaged as e:
        raise ControllerFileError(f"controller file {path} is damaged: {e}") from None
    try:
        ctx = Context(backend="cudd")
    except RuntimeError:
        raise ControllerFileError(f"cannot read controller file {path}: its BDDs are in "
                                  "CUDD's DDDMP format, and dd.cudd cannot be loaded here "
                                  "(install dd with CUDD)") from None
    try:
        return _build(ctx, meta, members)
    except _Damaged as e:
        raise ControllerFileError(f"controller file {path} is damaged: {e}") from None


class _Damaged(Exception):
    """A part of a controller file that does not read back; the message says which."""


@contextlib.contextmanager
def _reading(what: str) -> Iterator[None]:
    """Failures while reading ``what`` as a :class:`_Damaged` in plain words: a missing
    member or field by its name, anything else as ``what`` that cannot be read."""
    try:
        yield
    except _Damaged:
        raise
    except KeyError as e:
        key = e.args[0] if e.args else "?"
        missing = (f"{key} is missing" if isinstance(key, str) and key.startswith("bdd/")
                   else f"{META} lacks {key!r} ({what})")
        raise _Damaged(missing) from None
    except (TypeError, ValueError, IndexError, AttributeError, RuntimeError, HOAError):
        raise _Damaged(f"{what} cannot be read (the file was edited or cut short?)") from None


def _read_zip(path: Path) -> tuple[dict[str, Any], dict[str, bytes]]:
    def fail(why: str) -> ControllerFileError:
        return ControllerFileError(f"controller file {path} {why}")

    try:
        with zipfile.ZipFile(path) as z:
            members = {name: z.read(name) for name in z.namelist()}
    except FileNotFoundError:
        raise fail("does not exist") from None
    except IsADirectoryError:
        raise fail("is a folder, not a file") from None
    except OSError as e:
        raise ControllerFileError(f"cannot read controller file {path}: "
                                  f"{e.strerror or e}") from None
    except zipfile.BadZipFile:
        raise fail("is not a controller file, or is damaged: it is not a whole zip "
                   "archive") from None
    except (zlib.error, EOFError, zipfile.LargeZipFile, NotImplementedError):
        raise fail("is damaged: a member of its zip archive does not decompress") from None
    if META not in members:
        raise fail(f"is not a controller file: its zip archive has no {META}")
    try:
        meta = json.loads(members.pop(META).decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        raise fail(f"is damaged: its {META} is not valid JSON") from None
    if not isinstance(meta, dict):
        raise fail(f"is damaged: its {META} holds no table")
    return meta, members


def _check_hash(path: Path, meta: dict[str, Any], spec_path: str | Path) -> None:
    saved = meta.get("spec_sha256")
    if saved is None:
        raise ControllerFileError(f"controller file {path} records no spec hash (it was "
                                  f"saved without its spec), so it cannot be checked "
                                  f"against {spec_path}")
    now = _spec_hash(spec_path)
    if now != saved:
        raise ControllerFileError(f"controller file {path} was made for a different spec "
                                  f"(hash {saved[:12]}…; {spec_path} hashes to {now[:12]}…)")


def _check_problem(path: Path, meta: dict[str, Any], problem: Problem) -> None:
    saved, now = meta.get("problem"), _problem_record(problem)
    where = _difference(saved, now, ())
    if where is not None:
        with _reading("the problem it records"):
            why = _mismatch(where, saved, now)
        raise ControllerFileError(f"controller file {path} was made for a different spec: "
                                  f"{why}")


def _difference(saved: Any, now: Any, where: tuple[str | int, ...]
                ) -> tuple[str | int, ...] | None:
    """The path (keys and indices) to the first place where two JSON values differ, or
    None."""
    if isinstance(saved, dict) and isinstance(now, dict):
        for k in sorted(set(saved) | set(now)):
            found = _difference(saved.get(k), now.get(k), (*where, k))
            if found is not None:
                return found
        return None
    if isinstance(saved, list) and isinstance(now, list) and len(saved) == len(now):
        for k, (a, b) in enumerate(zip(saved, now, strict=True)):
            found = _difference(a, b, (*where, k))
            if found is not None:
                return found
        return None
    return None if saved == now else where


def _show(value: Any, same: bool = False) -> str:
    """A recorded value for a message: numbers as %g; with ``same`` one number for a list
    of equal numbers (a cell width given by --eta)."""
    if same and isinstance(value, list) and value and all(v == value[0] for v in value):
        value = value[0]
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list):
        return "(" + ", ".join(_show(v) for v in value) + ")"
    return repr(value)


GRID_WORDS = {"eta": "cell width eta", "lower": "first cell centres (lower)",
              "upper": "last cell centres (upper)", "periodic": "periods"}
AGENT_WORDS = {"name": "name", "task": "task", "automaton": "automaton",
               "inputs": "inputs", "regions": "regions", "position_dims": "position_dims",
               "initial": "initial state"}


def _mismatch(where: tuple[str | int, ...], saved: dict[str, Any], now: dict[str, Any]) -> str:
    """In plain words, what differs at ``where`` between the recorded problem and the
    spec's (``_problem_record`` of each)."""
    top = where[0]
    if top == "gamma":
        return (f"it was made with gamma {_show(saved['gamma'])}, and this run has gamma "
                f"{_show(now['gamma'])} (give simulate the --gamma of the run that saved it)")
    if top == "name":
        return f"it was made for the spec named {saved['name']!r}, not {now['name']!r}"
    if top == "barriers":
        return (f"it was made with the barriers {saved['barriers']} ([agent, agent, d, L]), "
                f"and the spec has {now['barriers']}")
    ours, theirs = saved["agents"], now["agents"]
    if len(where) < 3 or len(ours) != len(theirs):
        return (f"it was made for the agents {[a['name'] for a in ours]}, and the spec has "
                f"{[a['name'] for a in theirs]}")
    k, field = where[1], where[2]
    was, has = ours[k], theirs[k]
    who = f"agent {has['name']!r}"
    if field == "grid":
        part = where[3]
        words = GRID_WORDS.get(str(part), str(part))
        hint = " (give simulate the --eta of the run that saved it)" if part == "eta" else ""
        same = part == "eta"
        return (f"it was made with the {words} {_show(was['grid'][part], same)} for {who}, "
                f"and this run has {_show(has['grid'][part], same)}{hint}")
    words = AGENT_WORDS.get(str(field), str(field))
    return (f"it was made with the {words} {_show(was[field])} for {who}, and the spec "
            f"has {_show(has[field])}")


def _build(ctx: Context, meta: dict[str, Any], members: dict[str, bytes]) -> LoadedController:
    """The loaded controller on ``ctx`` (fresh): variables, BDDs, automata, regions."""
    with _reading("the variables"):
        declared = _declare(ctx, meta["variables"], meta["order"])
    with _reading("the BDDs"):
        bdds = _load_bdds(ctx, meta["bdds"], members, set(ctx.bdd.vars))
    with _reading("the controller's parts"):
        state = tuple(declared[n] for n in meta["state"])
        inputs = tuple(declared[n] for n in meta["inputs"])
        controller = Controller(ctx, state, inputs, tuple(bdds[k] for k in meta["parts"]))
        mem = meta["memory"]
        memory = None if mem is None else Memory(ctx, declared[mem["var"]],
                                                 bdds[mem["transitions"]], int(mem["initial"]))
    agents = []
    with _reading("the agents"):
        pairs = list(zip(meta["agents"], meta["problem"]["agents"], strict=True))
    for k, (saved, spec) in enumerate(pairs):
        with _reading(f"agent {k}"):
            g = spec["grid"]
            automaton = saved["automaton"]
        with _reading(f"the automaton of agent {k}"):
            automaton = from_hoa(automaton)
        with _reading(f"agent {k}"):
            agents.append(RefinedAgent(
                name=spec["name"],
                ctx=ctx,
                grid=Grid(g["lower"], g["upper"], g["eta"], g["periodic"]),
                x=tuple(declared[n] for n in saved["x"]),
                q=declared[saved["q"]],
                automaton=automaton,
                atoms={ap: (bdds[must], bdds[may])
                       for ap, (must, may) in saved["atoms"].items()},
                regions=tuple(Region(n, tuple(lo), tuple(hi), tuple(dims))
                              for n, lo, hi, dims in spec["regions"]),
                inputs=np.array(spec["inputs"], dtype=float),
            ))
    with _reading("the method and the avoided regions"):
        refined = RefinedController(controller, tuple(agents), memory)
        avoided = {name: set(s) for name, s in meta["avoided"].items()}
        return LoadedController(refined, str(meta["method"]), avoided, meta["spec_sha256"])


def _declare(ctx: Context, variables: list[dict[str, Any]],
             order: list[str]) -> dict[str, IntVar]:
    """The saved integer variables, with the saved bits, in the saved bit order."""
    declared = {}
    for v in variables:
        (var,) = ctx.declare_block([(v["name"], int(v["card"]))], primed=v["post"] is not None)
        post = None if v["post"] is None else list(ctx.post(var).bits)
        if list(var.bits) != v["bits"] or post != v["post"]:
            raise _Damaged(f"variable {v['name']!r} has bits {v['bits']}, which this "
                           "version does not declare")
        declared[var.name] = var
    if sorted(order) != sorted(ctx.bdd.vars):
        raise _Damaged("the bit order does not list exactly the variables' bits")
    ctx.bdd.reorder({b: k for k, b in enumerate(order)})
    return declared


def _load_bdds(ctx: Context, records: dict[str, Any], members: dict[str, bytes],
               bits: set[str]) -> dict[str, BDDNode]:
    """Each saved BDD, checked against its hash (a malformed DDDMP file can crash CUDD),
    its support and its number of satisfying assignments."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for key, rec in records.items():
            data = members[f"bdd/{key}.dddmp"]
            if hashlib.sha256(data).hexdigest() != rec["sha256"]:
                raise _Damaged(f"BDD {key} (bdd/{key}.dddmp) does not match its hash")
            if not set(rec["support"]) <= bits:
                raise _Damaged(f"BDD {key} reads undeclared bits")
            where = os.path.join(tmp, f"{key}.dddmp")
            Path(where).write_bytes(data)
            (u,) = ctx.bdd.load(where)
            if (sorted(ctx.bdd.support(u)) != rec["support"]
                    or ctx.bdd.count(u, nvars=len(rec["support"])) != rec["count"]):
                raise _Damaged(f"BDD {key} (bdd/{key}.dddmp) does not read back as saved")
            out[key] = u
    return out
