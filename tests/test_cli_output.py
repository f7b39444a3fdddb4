"""What a new user meets on the command line: output folders that stay in results/,
files never half-written, the closed loop as data (trajectories.csv) and as an animation
(--animate), help texts and --version, and a start-up that loads nothing a command does
not use."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import textwrap
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest
from spec_edits import altered

import mas_bdd
from mas_bdd.cli import main

ROOT = Path(__file__).resolve().parent.parent
PATROL = ROOT / "specs" / "patrol-1-agent.toml"
PAPER = ROOT / "specs" / "paper-2-agents.toml"


def run(capsys, *argv) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err, err
    return rc, out, err


# --- item 2: the default output folder stays under results/ ----------------------------

@pytest.mark.parametrize("name", ["../../etc/evil", "/tmp/mas-bdd-evil", "..", ".hidden",
                                  "a\\b", "c:d", "tab\there"])
def test_a_spec_name_cannot_lead_outside_results(capsys, tmp_path, monkeypatch, name):
    cwd = tmp_path / "a" / "b" / "c"
    cwd.mkdir(parents=True)
    monkeypatch.chdir(cwd)
    spec = altered(tmp_path, ('name = "paper-2-agents"', f"name = {json.dumps(name)}"))
    rc, out, err = run(capsys, "run", spec, "--quiet")
    assert (rc, out) == (2, "")
    assert err.startswith(f"mas-bdd: {spec}: field 'name': "), err
    assert "one plain folder name" in err
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == [
        "a", "a/b", "a/b/c", "spec.toml"]  # nothing written anywhere
    assert not Path("/tmp/mas-bdd-evil").exists()


def test_a_plain_name_is_the_folder_under_results(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = tmp_path / "spec.toml"
    spec.write_text(PATROL.read_text().replace('name = "patrol-1-agent"',
                                               'name = "Zwei Roboter – 2"'))
    rc, out, err = run(capsys, "run", spec, "--quiet")
    assert rc == 0, err
    assert (tmp_path / "results" / "Zwei Roboter – 2" / "summary.json").is_file()


def test_an_unwritable_out_is_refused_before_synthesis(capsys, tmp_path, monkeypatch):
    (tmp_path / "file").write_text("")
    calls = []
    monkeypatch.setattr("mas_bdd.mas.synthesize", lambda *a, **k: calls.append(a))
    rc, out, err = run(capsys, "run", PATROL, "--out", tmp_path / "file" / "sub", "--quiet")
    assert (rc, out, calls) == (2, "", [])
    assert err.startswith(f"mas-bdd: --out {tmp_path / 'file' / 'sub'}: cannot write there")


# --- item 3: nothing half-written --------------------------------------------------------

WRITERS = {
    "summary.json": "from mas_bdd.io import write_json as w; write = lambda p, n: w(p, "
                    "{'x': 'y' * n})",
    "NAME.json": "from mas_bdd.bench.report import write_records as w; write = lambda p, n: "
                 "w(p.with_suffix(''), {'config': {}, 'runs': [], 'medians': [], "
                 "'pad': 'y' * n})",
    "trajectories.csv": "from mas_bdd.files import write_text as write0; write = lambda p, "
                        "n: write0(p, 'step\\n' + '1\\n' * n)",
}


@pytest.mark.skipif(not hasattr(signal, "SIGXFSZ"), reason="needs RLIMIT_FSIZE")
@pytest.mark.parametrize("target", sorted(WRITERS))
def test_a_write_killed_halfway_leaves_the_previous_file(tmp_path, target):
    """The child writes a small file, then a large one under a file-size limit: the
    kernel kills it (SIGXFSZ) in the middle of the write.  The previous file stays whole
    (before: the target was truncated to the limit)."""
    path = tmp_path / target
    code = textwrap.dedent(f"""\
        import resource, signal, sys
        from pathlib import Path
        {WRITERS[target]}
        signal.signal(signal.SIGXFSZ, signal.SIG_DFL)  # Python ignores it: be killed
        path = Path(sys.argv[1])
        write(path, 10)
        previous = path.read_bytes()
        Path(sys.argv[2]).write_bytes(previous)
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
        write(path, 100_000)
        """)
    saved = tmp_path / "previous.bin"
    p = subprocess.run([sys.executable, "-c", code, str(path), str(saved)],
                       capture_output=True, cwd=ROOT)
    assert p.returncode == -signal.SIGXFSZ, p.stderr.decode()
    assert path.read_bytes() == saved.read_bytes()
    if path.suffix == ".json":
        json.loads(path.read_text())


def test_a_controller_file_killed_halfway_leaves_the_previous_one(tmp_path):
    code = textwrap.dedent("""\
        import resource, signal, sys
        from mas_bdd.io import load_spec, save_controller
        from mas_bdd.mas import synthesize
        spec, path = sys.argv[1:]
        result = synthesize(load_spec(spec))
        save_controller(result, path, spec)
        print(len(open(path, 'rb').read()), flush=True)
        signal.signal(signal.SIGXFSZ, signal.SIG_DFL)
        resource.setrlimit(resource.RLIMIT_FSIZE, (2048, 2048))
        save_controller(result, path, spec)
        """)
    file = tmp_path / "c.mbc"
    p = subprocess.run([sys.executable, "-c", code, str(PATROL), str(file)],
                       capture_output=True, text=True, cwd=ROOT)
    assert int(p.stdout) > 2048, "the limit must cut the second write"
    assert p.returncode == -signal.SIGXFSZ, p.stderr
    from mas_bdd.io import load_controller, load_spec

    assert file.stat().st_size == int(p.stdout)
    load_controller(file, load_spec(PATROL), PATROL)  # whole, and the one saved first


# --- item 14: trajectories.csv -----------------------------------------------------------

def test_trajectories_csv_holds_the_simulated_closed_loop(capsys, tmp_path):
    from mas_bdd.io import load_spec
    from mas_bdd.mas import synthesize
    from mas_bdd.sim import simulate

    rc, _, err = run(capsys, "run", PAPER, "--seed", 3, "--out", tmp_path, "--quiet")
    assert rc == 0, err
    with (tmp_path / "trajectories.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    problem = load_spec(PAPER)
    sim = simulate(synthesize(problem), seed=3)  # the same closed loop, independently
    assert len(rows) == (sim.steps + 1) * 2
    for row in rows:
        k, i = int(row["step"]), ["a1", "a2"].index(row["agent"])
        assert [float(row["x0"]), float(row["x1"])] == sim.states[k, i].tolist()
        assert int(row["q"]) == sim.memory[k, i]
        if k < sim.steps:
            u = int(row["input"])
            assert u == sim.inputs[k, i]
            assert [float(row["u0"]), float(row["u1"])] == problem.agents[i].inputs[u].tolist()
        else:
            assert row["input"] == row["u0"] == ""
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["simulation"]["steps"] == sim.steps


# --- item 13: run --animate ---------------------------------------------------------------

def test_animate_writes_the_closed_loop_as_a_gif(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    image = pytest.importorskip("PIL.Image")
    rc, out, err = run(capsys, "run", PAPER, "--animate", "--horizon", "4", "--out", tmp_path,
                       "--quiet")
    assert rc == 0, err
    steps = json.loads((tmp_path / "summary.json").read_text())["simulation"]["steps"]
    assert steps == 4
    with image.open(tmp_path / "trajectories.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames == steps + 1
        first = np.asarray(gif.convert("RGB"))
        gif.seek(steps)
        last = np.asarray(gif.convert("RGB"))
    assert (first != last).any()  # the agents moved
    assert "trajectories.gif" in out


def test_animate_frames_are_capped():
    from mas_bdd.sim.animation import frames

    assert frames(5).tolist() == [0, 1, 2, 3, 4, 5]
    long = frames(999, limit=50)
    assert len(long) == 50 and long[0] == 0 and long[-1] == 999


# --- item 6: help and --version ------------------------------------------------------------

def test_help_is_plain_and_complete(capsys):
    rc, out, _ = run(capsys, "--help")
    assert rc == 0 and "``" not in out and "Exit status: 0 done" in out
    assert "COMMAND --help" in out
    rc, out, _ = run(capsys, "run", "--help")
    flat = " ".join(out.split())
    for words in ("SPEC the spec file",
                  "--method {proposed,monolithic,sequential,both,all} the paper's",
                  "--memory GB cap this process's memory", "--animate", "--save-controller"):
        assert words in flat, words
    rc, out, _ = run(capsys, "automaton", "--help")
    flat = " ".join(out.split())
    assert "FILE the HOA file" in flat and "default dot" in flat and "defaults to hoa" in flat
    rc, out, _ = run(capsys, "simulate", "--help")
    assert "--gamma" in out and "--out" in out and "--quiet" in out


def test_usage_hints_point_to_the_subcommand(capsys):
    rc, _, err = run(capsys, "run", PATROL, "--bogus")
    assert rc == 2
    assert err == ("mas-bdd run: unrecognized arguments: --bogus (see `mas-bdd run "
                   "--help`)\n")


def test_version(capsys):
    assert mas_bdd.__version__ == version("mas_bdd")
    rc, out, _ = run(capsys, "--version")
    assert (rc, out) == (0, f"mas-bdd {mas_bdd.__version__}\n")


def test_choices_of_the_command_line_are_the_library_s():
    from mas_bdd import cli, cli_automata
    from mas_bdd.mas import Layout
    from mas_bdd.synthesis import ControllerKind
    from mas_bdd.translate import BACKENDS

    assert tuple(k.value for k in ControllerKind) == cli.LOCALS
    assert tuple(k.value for k in Layout) == cli.LAYOUTS
    assert set(cli_automata.BACKENDS) == set(BACKENDS)
    for fmt in cli_automata.FORMATS:
        assert callable(cli_automata._writer(fmt))


# --- item 8: start-up loads only what a command uses ------------------------------------

HEAVY = ("dd", "numpy", "matplotlib", "dask", "distributed", "lark", "networkx", "tqdm")


def loaded_after(code: str) -> list[str]:
    probe = (f"import sys\n{code}\n"
             f"print(sorted({{m.split('.')[0] for m in sys.modules}} & {set(HEAVY)!r}))")
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       cwd=ROOT, timeout=60)
    assert p.returncode == 0, p.stderr
    return eval(p.stdout.strip().splitlines()[-1])


def test_help_and_import_load_no_heavy_module():
    assert loaded_after("import mas_bdd, mas_bdd.io, mas_bdd.cli") == []
    quiet = ("from mas_bdd.cli import main\nimport contextlib, io\n"
             "with contextlib.redirect_stdout(io.StringIO()):\n"
             "    for argv in (['--help'], ['run', '--help'], ['bench', '--help'], "
             "['gen', 'ring-swap', '--agents', '2']):\n"
             "        try: main(argv)\n"
             "        except SystemExit: pass")
    assert loaded_after(quiet) == []


def test_a_quiet_run_loads_neither_dask_nor_tqdm(tmp_path):
    code = (f"from mas_bdd.cli import main\n"
            f"assert main(['run', {str(PATROL)!r}, '--quiet', '--out', {str(tmp_path)!r}]) == 0")
    loaded = loaded_after(code)
    assert "dask" not in loaded and "distributed" not in loaded and "tqdm" not in loaded
    assert "dd" in loaded  # it did synthesise


def test_a_run_without_plots_loads_neither_matplotlib_nor_networkx(tmp_path):
    code = (f"from mas_bdd.cli import main\n"
            f"assert main(['run', {str(PATROL)!r}, '--quiet', '--no-plots', "
            f"'--out', {str(tmp_path)!r}]) == 0")
    assert loaded_after(code) == ["dd", "lark", "numpy"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json", "trajectories.csv"]
    code = "import mas_bdd.automata, networkx\nassert networkx.MultiDiGraph"  # dd hid it
    assert "networkx" in loaded_after(code)  # and released it


def test_an_environment_without_matplotlib_still_runs(tmp_path):
    code = textwrap.dedent(f"""\
        import importlib.util, sys
        real = importlib.util.find_spec
        importlib.util.find_spec = lambda n, *a: None if n.startswith("matplotlib") else real(n, *a)
        from mas_bdd.cli import main
        assert main(["run", {str(PATROL)!r}, "--quiet", "--out", {str(tmp_path)!r}]) == 0
        """)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=ROOT, timeout=120, env={**os.environ})
    assert p.returncode == 0, p.stderr
    assert sorted(f.name for f in tmp_path.iterdir()) == ["summary.json", "trajectories.csv"]
