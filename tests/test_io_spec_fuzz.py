"""Mutation fuzzing of the spec loader and of ``mas-bdd run`` (deterministic, seeded).

Every shipped spec (and one synthetic spec with affine and integrator dynamics, an input
grid, periodic dimensions and a barrier over named pairs) is parsed with ``tomllib``; each
key path is deleted or given a value of another type, a non-finite, negative, zero or huge
number, a list of another length, an unknown key, a malformed or unknown-atom formula...
and written back with the small TOML writer below.  The only acceptable outcomes are a
:class:`SpecError` naming the file (and the field, for the fields checked exhaustively), a
loaded problem whose synthesis gives a result or a :class:`ProblemError`, and from the
command line exit status 0-3 with no traceback.

The bugs the fuzzer found (and that were then fixed) keep one minimal reproduction each
in the tests at the end.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import random
import re
import shutil
import subprocess
import sys
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mas_bdd.cli import _collect_cycles, main
from mas_bdd.io import SpecError, load_spec
from mas_bdd.mas import ProblemError, synthesize

SPECS = Path(__file__).resolve().parent.parent / "specs"
SHIPPED = sorted(p.name for p in SPECS.glob("*.toml"))
HOA = (SPECS / "automata" / "patrol.hoa").read_text()

# A small 2-agent spec exercising what no shipped spec uses.
SYNTHETIC = """
name = "synthetic"
[arena]
lower = [0, 0]
upper = [6, 6]
eta = [1, 1]
position_dims = [0, 1]
inputs = [[0, 1], [1, 0], [0, -1], [-1, 0]]
[regions]
obs = [[2.6, 3.4], [2.6, 3.4]]
t = [[4.5, 6.5], [4.5, 6.5]]
[[agents]]
name = "a"
initial = [0, 0]
task = "F t & G !obs"
dynamics = { type = "affine", A = [[1, 0], [0, 1]], B = [[1, 0], [0, 1]], c = [0, 0] }
periodic = [false, false]
[[agents]]
name = "b"
initial = [6, 0]
task = "F t & G !obs"
inputs = { lower = [-1, -1], upper = [1, 1], eta = [1, 1] }
dynamics = { type = "integrator", tau = 1.0, disturbance = [0.0, 0.0], substeps = 2 }
periodic = [true, false]
[barrier]
distance = 1
lipschitz = 2
gamma = 0.5
pairs = [["a", "b"]]
"""


def base(name: str) -> str:
    return SYNTHETIC if name == "synthetic" else (SPECS / name).read_text()


# ---------------------------------------------------------------- a tiny TOML writer
def _key(k: str) -> str:
    return '"' + k.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        out = []
        for c in v:
            if c in '"\\':
                out.append("\\" + c)
            elif ord(c) < 0x20 or ord(c) == 0x7F:
                out.append(f"\\u{ord(c):04x}")
            else:
                out.append(c)
        return '"' + "".join(out) + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"no TOML for {type(v).__name__}")


def dumps(doc: dict[str, Any]) -> str:
    """``doc`` as TOML: one top-level key per line, tables and arrays of tables inline."""
    return "".join(f"{_key(k)} = {_value(v)}\n" for k, v in doc.items())


# ---------------------------------------------------------------- mutations
Path_ = tuple[str | int, ...]
OTHERS: list[Any] = ["", "x", 0, -1, 1, 2, 10**18, 1.5, -0.5, 1e300, math.nan, math.inf,
                     -math.inf, True, False, [], [1], [1, 2, 3], ["a", "b"], [[1, 2]], {},
                     {"x": 1}]
FORMULA_EDITS = (" &", " & nosuchregion", "(", ")", "F", "G !", "X X X X X X a", "UPPER",
                 " ", "\u00e9", "twice", "single_integrator", "automata/patrol.hoa",
                 "../nonexistent.hoa", "specs", "true", "false", "!" * 50 + "a")


def _paths(node: Any, prefix: Path_ = ()) -> Iterator[Path_]:
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


def _get(doc: Any, path: Path_) -> Any:
    for p in path:
        doc = doc[p]
    return doc


def _edit(s: str, e: str) -> str:
    return {"(": "(" + s, ")": s + ")", "UPPER": s.upper(), "twice": s + s}.get(
        e, e if not e.startswith(" &") else s + e)


def mutations(doc: dict[str, Any]) -> Iterator[tuple[Path_, str, dict[str, Any]]]:
    """(key path, what was done, mutated copy) for every key path of ``doc``."""
    out: list[tuple[Path_, str, dict[str, Any]]] = []

    def put(path: Path_, what: str, new: Any) -> None:
        d = copy.deepcopy(doc)
        if new is _DELETE:
            del _get(d, path[:-1])[path[-1]]
        else:
            _get(d, path[:-1])[path[-1]] = copy.deepcopy(new)
        out.append((path, what, d))

    for path in _paths(doc):
        if not path:
            continue
        value = _get(doc, path)
        put(path, "delete", _DELETE)
        for o in OTHERS:
            if not (type(o) is type(value) and o == value):
                put(path, repr(o), o)
        if isinstance(value, int | float) and not isinstance(value, bool):
            for what, o in (("negated", -value), ("x1000", value * 1000),
                            ("+0.5", value + 0.5), ("/3", value / 3), ("tiny", value * 1e-12)):
                put(path, what, o)
        if isinstance(value, list) and value:
            if len(value) > 1:
                put(path, "drop-last", value[:-1])
            put(path, "dup-last", value + value[-1:])
            put(path, "reversed", value[::-1])
        if isinstance(value, dict):
            put(path, "extra-key", {**value, "zzz_unknown": 1})
        if isinstance(value, str):
            for e in FORMULA_EDITS:
                if _edit(value, e) != value:
                    put(path, f"str {e!r}", _edit(value, e))
    agents = doc.get("agents")
    if isinstance(agents, list) and agents:
        d = copy.deepcopy(doc)
        d["agents"].append(copy.deepcopy(agents[0]))
        out.append((("agents",), "duplicate-agent", d))
    out.append(((), "extra-top-key", {**copy.deepcopy(doc), "zzz_unknown": 1}))
    yield from out


_DELETE = object()


def field_of(path: Path_) -> str:
    """A key path as SpecError spells a field: ``agents[0].initial[1]``."""
    s = ""
    for p in path:
        s += f"[{p}]" if isinstance(p, int) else (f".{p}" if s else p)
    return s


@pytest.fixture
def spec_dir(tmp_path: Path) -> Path:
    shutil.copytree(SPECS / "automata", tmp_path / "automata")
    return tmp_path


def write(folder: Path, doc: dict[str, Any], name: str = "spec.toml") -> Path:
    path = folder / name
    path.write_text(dumps(doc), encoding="utf-8")
    return path


def small(problem) -> bool:
    """Cheap enough to synthesise inside the fuzz loop."""
    return all(a.grid.num_cells <= 2000 and len(a.inputs) <= 50
               and getattr(a.dynamics, "substeps", 1) <= 50 for a in problem.agents)


def sample(name: str, n: int | None, seed: int = 0) -> list[tuple[Path_, str, dict]]:
    ms = list(mutations(tomllib.loads(base(name))))
    return ms if n is None or n >= len(ms) else random.Random(f"{name}:{seed}").sample(ms, n)


# ---------------------------------------------------------------- the writer itself
@pytest.mark.parametrize("name", [*SHIPPED, "synthetic"])
def test_the_writer_round_trips_every_spec(name, spec_dir):
    doc = tomllib.loads(base(name))
    assert tomllib.loads(dumps(doc)) == doc
    assert load_spec(write(spec_dir, doc, name if name != "synthetic" else "s.toml"))


# ---------------------------------------------------------------- stage 1: load_spec
LOAD_SAMPLE = {"paper-2-agents.toml": None}  # None: every mutation


@pytest.mark.parametrize("name", [*SHIPPED, "synthetic"])
def test_load_spec_fuzz(name, spec_dir):
    """Every mutation loads or raises SpecError whose text starts with the file."""
    tried = rejected = 0
    for path, what, doc in sample(name, LOAD_SAMPLE.get(name, 250)):
        spec = write(spec_dir, doc)
        tried += 1
        try:
            load_spec(spec)
        except SpecError as e:
            rejected += 1
            assert str(e).startswith(f"{spec}: "), (path, what, str(e))
            assert "Traceback" not in str(e)
    assert tried >= 200 and 0 < rejected < tried


# every numeric leaf of the paper spec, made non-finite, is named exactly
PAPER = tomllib.loads(base("paper-2-agents.toml"))
NUMBERS = [p for p in _paths(PAPER) if isinstance(_get(PAPER, p), int | float)
           and not isinstance(_get(PAPER, p), bool)]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "1", True, {}])
def test_every_numeric_leaf_with_a_bad_value_is_named(bad, spec_dir):
    assert len(NUMBERS) > 40
    for path in NUMBERS:
        doc = copy.deepcopy(PAPER)
        _get(doc, path[:-1])[path[-1]] = bad
        with pytest.raises(SpecError) as info:
            load_spec(write(spec_dir, doc))
        field = field_of(path)
        assert info.value.field == field, (path, bad, str(info.value))
        assert f"field {field!r}" in str(info.value)


@pytest.mark.parametrize("name", ["paper-2-agents.toml", "heterogeneous-2-agents.toml",
                                  "synthetic"])
def test_every_key_deleted_or_retyped_names_a_related_field(name, spec_dir):
    """Deleting a key or giving it a table/empty string names that key, a key under it,
    or (for a key only the parent knows is missing) the key's parent."""
    doc0 = tomllib.loads(base(name))
    for path in _paths(doc0):
        if not path or isinstance(path[-1], int):
            continue
        for new in (_DELETE, {}, ""):
            doc = copy.deepcopy(doc0)
            if new is _DELETE:
                del _get(doc, path[:-1])[path[-1]]
            else:
                _get(doc, path[:-1])[path[-1]] = new
            try:
                load_spec(write(spec_dir, doc))
            except SpecError as e:
                assert related(e.field, path), (path, new, str(e))


def related(field: str, path: Path_) -> bool:
    """``field`` is the key at ``path``, a key under it, its parent (which misses it) or
    a sibling (which no longer fits); for an arena key an agent inherits, that key of an
    agent; for a region, the task that names it."""
    want, parent = field_of(path), field_of(path[:-1])
    if field in (want, parent) or field.startswith((want + ".", want + "[")):
        return True
    if len(path) > 1 and field.startswith(parent + "."):  # a sibling that no longer fits
        return True
    if path[0] == "agents" and len(path) > 2 and field == field_of(("arena", *path[2:])):
        return True  # without the agent's own key, the arena's is used (and no longer fits)
    if path == ("arena",):  # no arena at all: the first agent misses its grid
        return field.startswith("agents[")
    if path[0] == "regions" and len(path) <= 2:  # a task then names an unknown region
        return re.fullmatch(r"agents\[\d+\]\.(task|automaton)", field) is not None
    return path[0] == "arena" and re.fullmatch(
        r"agents\[\d+\]\." + re.escape(field_of(path[1:])) + r"(\W.*)?", field) is not None


# ---------------------------------------------------------------- stage 2: synthesis
SYNTH = {"patrol-1-agent.toml": 50, "stabilise-1-agent.toml": 50,
         "patrol-automaton-1-agent.toml": 50, "paper-2-agents.toml": 12, "synthetic": 10}


@pytest.mark.parametrize(("name", "n"), list(SYNTH.items()))
def test_loaded_mutations_synthesise_or_raise_problem_error(name, n, spec_dir):
    done = 0
    for path, what, doc in sample(name, None, seed=1):
        if done == n:
            break
        try:
            problem = load_spec(write(spec_dir, doc))
        except SpecError:
            continue
        if not small(problem):
            continue
        done += 1
        try:
            result = synthesize(problem, "proposed")
        except ProblemError as e:
            assert e.field in {None, "task", "initial", "barrier", "dynamics", "automaton"}
            continue
        assert isinstance(result.realizable, bool), (path, what)
    assert done == n


# ---------------------------------------------------------------- the HOA file
def hoa_mutations() -> list[tuple[str, str]]:
    lines = HOA.splitlines()
    out = [("empty", ""), ("header only", "HOA: v1\n")]
    for i, line in enumerate(lines):
        out.append((f"delete line {i + 1}", "\n".join(lines[:i] + lines[i + 1:])))
        out.append((f"repeat line {i + 1}", "\n".join(lines[:i + 1] + lines[i:])))
        for m in re.finditer(r"\d+", line):
            for v in ("0", "1", "3", "5", "9", "-1"):  # no huge counts: see the xfail
                new = line[:m.start()] + v + line[m.end():]
                out.append((f"line {i + 1}: {new}", "\n".join([*lines[:i], new, *lines[i + 1:]])))
        for tok in ("Inf", "Buchi", "&", "!", "t", "{0}", "[", "]", '"a"'):
            if tok in line:
                for v in ("Fin", "parity min even 2", "co-Buchi", "|", "", "f", "{1}",
                          "(", '"obs"', '"zz"'):
                    new = line.replace(tok, v, 1)
                    out.append((f"line {i + 1}: {new}",
                                "\n".join([*lines[:i], new, *lines[i + 1:]])))
    return out


def test_hoa_file_fuzz(spec_dir):
    spec = spec_dir / "spec.toml"
    shutil.copy(SPECS / "patrol-automaton-1-agent.toml", spec)
    muts = hoa_mutations()
    synth = set(random.Random(2).sample(range(len(muts)), 40))
    outcomes = set()
    for k, (what, text) in enumerate(muts):
        (spec_dir / "automata" / "patrol.hoa").write_text(text + "\n")
        try:
            problem = load_spec(spec)
        except SpecError as e:
            assert str(e).startswith(f"{spec}: field 'agents[0].automaton'"), (what, str(e))
            outcomes.add("SpecError")
            continue
        if k in synth:
            try:
                outcomes.add(synthesize(problem).realizable)
            except ProblemError:
                outcomes.add("ProblemError")
    assert len(muts) > 500 and {"SpecError", True} <= outcomes


# ---------------------------------------------------------------- stage 3: the CLI
def run_cli(spec: Path, tmp: Path, capsys) -> tuple[int, str]:
    with contextlib.redirect_stdout(io.StringIO()):
        status = main(["run", str(spec), "--out", str(tmp / "out"), "--quiet",
                       "--horizon", "30"])
    return status, capsys.readouterr().err


@pytest.mark.parametrize(("name", "rejects", "loads"), [
    ("patrol-1-agent.toml", 15, 5), ("stabilise-1-agent.toml", 15, 5),
    ("paper-2-agents.toml", 10, 3)])
def test_cli_exit_status_on_mutations(name, rejects, loads, spec_dir, capsys):
    """What load_spec rejects is exit status 2 with one "mas-bdd: FILE: ..." paragraph;
    what loads runs to 0, 1 or 2 — never a traceback."""
    rejected = loaded = 0
    for _, what, doc in sample(name, None, seed=3):
        if rejected >= rejects and loaded >= loads:
            break
        spec = write(spec_dir, doc)
        try:
            problem = load_spec(spec)
        except SpecError as e:
            if rejected >= rejects:
                continue
            rejected += 1
            status, err = run_cli(spec, spec_dir, capsys)
            assert status == 2 and err == f"mas-bdd: {e}\n", (what, err)
            continue
        if loaded >= loads or not small(problem):
            continue
        loaded += 1
        status, err = run_cli(spec, spec_dir, capsys)
        assert status in (0, 1, 2) and "Traceback" not in err, (what, status, err)
    assert (rejected, loaded) == (rejects, loads)


# ---------------------------------------------------------------- the bugs found
def paper(tmp_path: Path, *edits: tuple[str, str]) -> Path:
    text = base("paper-2-agents.toml")
    for old, new in edits:
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


def test_long_task_formula(tmp_path):
    # a chain of & of any length is one level; nesting beyond the limit is refused
    task = " & ".join(["G !obs1"] * 1000)
    load_spec(paper(tmp_path, ('task = "F t1 & G !(obs1 | obs2)"', f'task = "{task}"')))
    task = "G(" * 101 + "obs1" + ")" * 101
    path = paper(tmp_path, ('task = "F t1 & G !(obs1 | obs2)"', f'task = "{task}"'))
    with pytest.raises(SpecError, match=r"agents\[0\]\.task(.|\n)*nested more than \d+ levels"):
        load_spec(path)


@pytest.mark.parametrize("kind", ["integrator", "unicycle", "omnidirectional"])
def test_continuous_model_without_tau(tmp_path, kind):
    path = paper(tmp_path, ('dynamics = "single_integrator"', f'dynamics = {{ type = "{kind}" }}'))
    with pytest.raises(SpecError, match="tau"):
        load_spec(path)


def test_input_grid_with_a_tiny_eta(tmp_path):
    inputs = "inputs = [[-2, 0], [-1, 0], [1, 0], [2, 0], [0, -2], [0, -1], [0, 1], [0, 2]]"
    path = paper(tmp_path, (inputs, "inputs = { lower = [-1, -1], upper = [1, 1], "
                                    "eta = [1e-12, 1] }"))
    with pytest.raises(SpecError, match="arena.inputs"):
        load_spec(path)


def test_input_list_too_long(tmp_path, monkeypatch):
    monkeypatch.setattr("mas_bdd.io.spec.MAX_INPUTS", 5)  # the paper's list has eight
    with pytest.raises(SpecError, match=r"arena\.inputs(.|\n)*8 inputs; at most 5"):
        load_spec(paper(tmp_path))


def test_cli_grid_beyond_the_machine_without_memory_cap(tmp_path, capsys):
    """10^13 cells cannot be abstracted on any machine here: bad input, refused before
    any work, naming the field and the cell count (it used to run out of memory in the
    abstraction)."""
    text = base("patrol-1-agent.toml").replace("eta = [1, 1]", "eta = [1e-12, 1]")
    path = tmp_path / "spec.toml"
    path.write_text(text)
    status, err = run_cli(path, tmp_path, capsys)
    assert status == 2 and "field 'arena.eta'" in err and "10,000,000,000,001 × 11" in err, err
    assert "--memory" not in err and "Traceback" not in err


@pytest.mark.parametrize("body", ["return u[..., 5]", "return {}['k']"])
def test_user_model_raising_lookup_error(tmp_path, capsys, body):
    (tmp_path / "bad_model.py").write_text(
        "import numpy as np\n\n\ndef f(x, u):\n    " + body + "\n\n\n"
        "def growth(u):\n    return np.zeros((*u.shape[:-1], 2, 2))\n")
    path = paper(tmp_path, ('dynamics = "single_integrator"',
                            'dynamics = { type = "python", f = "bad_model:f", '
                            'growth = "bad_model:growth", tau = 1.0 }'))
    sys.modules.pop("bad_model", None)
    escaped = None
    try:
        status, err = run_cli(path, tmp_path, capsys)
    except Exception as e:  # the bug: report it after freeing its BDDs
        escaped = f"{type(e).__name__}: {e}"
    finally:
        sys.modules.pop("bad_model", None)
    if escaped is not None:
        _collect_cycles()  # the traceback's frames held BDD nodes of a dropped manager
        pytest.fail(f"uncaught {escaped}")
    assert status == 2 and "agents[0].dynamics" in err


def test_hoa_with_a_huge_state_count(spec_dir):
    shutil.copy(SPECS / "patrol-automaton-1-agent.toml", spec_dir / "spec.toml")
    (spec_dir / "automata" / "patrol.hoa").write_text(
        HOA.replace("States: 4", "States: 1000000000"))
    code = ("import resource, sys\n"
            "resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))\n"
            "from mas_bdd.cli import main\n"
            f"sys.exit(main(['run', {str(spec_dir / 'spec.toml')!r}, '--quiet', "
            f"'--out', {str(spec_dir / 'out')!r}]))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr[-500:]


def test_huge_substeps(tmp_path):
    path = paper(tmp_path, ('dynamics = "single_integrator"',
                            'dynamics = { type = "integrator", tau = 1.0, '
                            'substeps = 1000000000000000000 }'))
    code = ("import sys\n"
            "from mas_bdd.cli import main\n"
            f"sys.exit(main(['run', {str(path)!r}, '--quiet', '--out', "
            f"{str(tmp_path / 'out')!r}]))\n")
    # with substeps = 5 this takes about 1.3 s (a fresh interpreter's imports, most of
    # it); taking the substeps would run for ever, so a bound that a loaded machine
    # never reaches still tells the two apart
    try:
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("mas-bdd run still running after 60 s")
    assert done.returncode == 2 and "substeps" in done.stderr


def test_fuzz_helpers_are_deterministic():
    a = [(p, w) for p, w, _ in sample("patrol-1-agent.toml", 30)]
    b = [(p, w) for p, w, _ in sample("patrol-1-agent.toml", 30)]
    assert a == b and len(set(a)) == 30
    assert field_of(("agents", 0, "initial", 1)) == "agents[0].initial[1]"
    assert np.isnan(tomllib.loads(dumps({"x": math.nan}))["x"])
