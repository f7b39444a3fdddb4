"""The compiled modules (setup.py, mas_bdd/_compiled.py): an extension is used only with
the source it was built from, compiled and pure Python give the same automata, and a
long compiled translation still stops on Ctrl-C."""

from __future__ import annotations

import hashlib
import importlib
import importlib.machinery
import json
import os
import random
import signal
import subprocess
import sys
import time

import pytest

from mas_bdd._compiled import _Finder, _hashes, compiled_modules
from mas_bdd.automata import to_hoa
from mas_bdd.ltl import parse, random_formula
from mas_bdd.translate import translate

SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]


@pytest.fixture
def package(tmp_path, monkeypatch):
    """A package `stalepkg` whose module m has a source (X = 1) and an 'extension' that
    is not one: importing it fails, so a successful import of m came from the source."""
    root = tmp_path / "stalepkg"
    root.mkdir()
    (root / "__init__.py").write_text("")
    (root / "m.py").write_text("X = 1\n")
    (root / f"m{SUFFIX}").write_bytes(b"not a shared object")
    monkeypatch.syspath_prepend(str(tmp_path))
    yield root
    for name in [n for n in sys.modules if n == "stalepkg" or n.startswith("stalepkg.")]:
        del sys.modules[name]
    _hashes.cache_clear()


def _import_with(package, record, monkeypatch):
    monkeypatch.setattr(sys, "meta_path", [_Finder("stalepkg", record), *sys.meta_path])
    importlib.invalidate_caches()
    sys.modules.pop("stalepkg.m", None)
    return importlib.import_module("stalepkg.m")


def _record(path, source_text: str):
    path.write_text(json.dumps({"stalepkg.m": hashlib.sha256(source_text.encode()).hexdigest()}))
    return path


def test_an_extension_built_from_another_source_is_not_used(package, tmp_path, monkeypatch):
    record = _record(tmp_path / "old.json", "X = 0\n")  # built before the source changed
    with pytest.warns(RuntimeWarning, match="not built from m.py as it is now"):
        assert _import_with(package, record, monkeypatch).X == 1


def test_an_extension_without_a_record_is_not_used(package, tmp_path, monkeypatch):
    with pytest.warns(RuntimeWarning, match="source is used"):
        assert _import_with(package, tmp_path / "missing.json", monkeypatch).X == 1


def test_an_extension_built_from_this_source_is_used(package, tmp_path, monkeypatch):
    record = _record(tmp_path / "now.json", "X = 1\n")
    with pytest.raises(ImportError):  # the finder chose the (broken) extension
        _import_with(package, record, monkeypatch)


def test_pure_python_is_asked_for(package, tmp_path, monkeypatch):
    record = _record(tmp_path / "now.json", "X = 1\n")
    monkeypatch.setenv("MAS_BDD_PURE_PYTHON", "1")
    assert _import_with(package, record, monkeypatch).X == 1


PURE = """
import json, sys
from mas_bdd._compiled import compiled_modules
from mas_bdd.automata import to_hoa
from mas_bdd.ltl import parse
from mas_bdd.translate import translate
texts = json.loads(sys.stdin.read())
hoa = [to_hoa(translate(parse(t), transition_based=tb)) for t in texts for tb in (False, True)]
print(json.dumps({"compiled": compiled_modules(), "hoa": hoa}))
"""


def test_compiled_and_pure_python_give_the_same_automata():
    rng = random.Random(11)
    texts = [str(random_formula(rng, 12, ("a", "b", "c"))) for _ in range(60)]
    texts += ["GF a & GF b", "G(a -> F b) & FG c", "(a U b) W G c", "F(a & X G b) | G F c"]
    here = [to_hoa(translate(parse(t), transition_based=tb)) for t in texts for tb in (False, True)]
    if not compiled_modules():
        pytest.skip("nothing is compiled in this installation")
    env = {**os.environ, "MAS_BDD_PURE_PYTHON": "1"}
    out = subprocess.run([sys.executable, "-c", PURE], input=json.dumps(texts), env=env,
                         capture_output=True, text=True, check=True)
    pure = json.loads(out.stdout)
    assert pure["compiled"] == []
    assert pure["hoa"] == here


LONG = """
import sys
from mas_bdd.ltl import parse
from mas_bdd.translate import translate
f = parse("(GF a1 & GF a2 & GF a3 & GF a4 & GF a5) <-> (GF b1 & GF b2 & FG b3 & FG b4)")
print("started", flush=True)
try:
    translate(f)
    print("finished")
except KeyboardInterrupt:
    print("interrupted")
"""


def test_ctrl_c_stops_a_long_translation():
    """Compiled code runs no signal handler by itself; its loops' checkpoints do."""
    proc = subprocess.Popen([sys.executable, "-c", LONG], stdout=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.stdout.readline().strip() == "started"
    time.sleep(1.5)  # the translation takes minutes
    proc.send_signal(signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail("the translation ran on for 10 s after Ctrl-C")
    assert out.strip() == "interrupted"
