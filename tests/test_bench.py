"""``mas-bdd bench``: every executor gives the same records (apart from the measured
fields), the files agree with each other, a time cap gives status "timeout", bad input
is one line and exit status 2, and the controller size grows with γ (the paper's
theorem) on the paper's 2-agent spec."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from mas_bdd.bench import plots
from mas_bdd.bench.records import FIELDS, MEASURED, comparable, medians
from mas_bdd.bench.report import csv_cell, handled
from mas_bdd.cli import main
from mas_bdd.mas import STEPS

ROOT = Path(__file__).resolve().parents[1]
PAPER2 = ROOT / "specs" / "paper-2-agents.toml"
PAPER3 = ROOT / "specs" / "paper-3-agents.toml"
GAMMAS = ("0.1", "0.5", "0.9")
SWEEP = (PAPER2, "--gammas", *GAMMAS, "--runs", "1")


def bench(prefix: Path, *argv) -> tuple[int, dict]:
    rc = main(["bench", *map(str, argv), "--out", str(prefix), "--quiet"])
    data = json.loads(prefix.with_name(prefix.name + ".json").read_text())
    return rc, data


@pytest.fixture(scope="module")
def sequential(tmp_path_factory) -> tuple[Path, dict]:
    """The reference sweep: paper-2-agents, 3 γ × both methods, one run each."""
    prefix = tmp_path_factory.mktemp("seq") / "sweep"
    rc, data = bench(prefix, *SWEEP, "--executor", "sequential")
    assert rc == 0, data["runs"]
    return prefix, data


def comparable_runs(data: dict) -> list[dict]:
    return [comparable(r) for r in data["runs"]]


def test_sequential_records(sequential):
    _, data = sequential
    runs = data["runs"]
    assert [(r["gamma"], r["method"]) for r in runs] == [
        (float(g), m) for g in GAMMAS for m in ("proposed", "monolithic")]
    for r in runs:
        assert list(r) == list(FIELDS)
        assert r["status"] == "ok", r
        assert (r["spec"], r["agents"], r["run"]) == ("paper-2-agents", 2, 1)
        assert r["size"] > 0 and r["domain"] > 0 and r["bdd_nodes"] > 0
        assert r["all_reached"] is True and r["min_distance"] >= 3  # the barrier's d
        assert all(r[f"time_{s}"] >= 0 for s in STEPS)
        assert r["time_total"] >= max(r[f"time_{s}"] for s in STEPS)
        assert r["peak_rss_mb"] > 0 and r["elapsed"] >= r["time_total"]
        # the controller's BDDs are alive at the end, so the manager held at least as many
        assert r["peak_live_nodes"] >= r["bdd_nodes"] and r["peak_iterate_nodes"] > 0
    assert data["config"]["gammas"] == [float(g) for g in GAMMAS]
    assert data["machine"]["nproc"] >= 1


def test_size_grows_with_gamma(sequential):
    """Theorem: a larger γ weakens the barrier condition, so more inputs are kept."""
    _, data = sequential
    sizes = [r["size"] for r in data["runs"] if r["method"] == "proposed"]
    assert len(sizes) == len(GAMMAS)
    assert sizes == sorted(sizes), sizes
    pruned = [r["safety_size"] for r in data["runs"] if r["method"] == "proposed"]
    admissible = {r["safety_size"] for r in data["runs"] if r["method"] == "monolithic"}
    assert pruned == sorted(pruned) and pruned[0] < pruned[-1], pruned  # Ĉ_S(γ) grows
    assert len(admissible) == 1 and pruned[-1] <= admissible.pop()  # pruning only removes


def test_files_agree(sequential):
    prefix, data = sequential
    with prefix.with_name("sweep.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(data["runs"])
    for row, rec in zip(rows, data["runs"], strict=True):
        assert list(row) == list(FIELDS)
        assert row == {k: csv_cell(v) for k, v in rec.items()}
    assert data["medians"] == medians(data["runs"])  # one run: the medians are the runs
    md = prefix.with_name("sweep.md").read_text()
    table = [line for line in md.splitlines() if line.startswith("| paper-2-agents |")]
    assert len(table) == len(data["medians"])
    for line, row in zip(table, data["medians"], strict=True):
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[2:5] == [row["method"], f"{row['gamma']:g}", "spec"]
        assert cells[6] == "ok"
        assert float(cells[7]) == pytest.approx(row["time_total"], abs=5e-4)
        assert int(cells[13].replace(",", "")) == row["size"]
    if plots.available():
        for what in ("size", "time"):
            assert prefix.with_name(f"sweep-gamma-{what}.png").stat().st_size > 0


def test_process_pool_matches_sequential(sequential, tmp_path, capsys):
    rc, data = bench(tmp_path / "pool", *SWEEP, "--executor", "process", "--workers", "2")
    assert rc == 0
    assert comparable_runs(data) == comparable_runs(sequential[1])
    assert capsys.readouterr() == ("", "")  # --quiet: no progress bar, no summary


def test_dask_local_cluster_matches_sequential(sequential, tmp_path):
    pytest.importorskip("dask.distributed")
    rc, data = bench(tmp_path / "dask", *SWEEP, "--executor", "dask", "--workers", "2")
    assert rc == 0
    assert comparable_runs(data) == comparable_runs(sequential[1])


def test_timeout(tmp_path):
    rc, data = bench(tmp_path / "t", PAPER3, "--methods", "proposed", "--runs", "1",
                     "--timeout", "0.5", "--no-simulate", "--executor", "sequential")
    assert rc == 0
    (r,) = data["runs"]
    assert r["status"] == "timeout" and "0.5 s" in r["message"], r
    assert r["time_total"] is None and r["size"] is None
    assert r["elapsed"] < 10
    assert data["medians"][0]["status"] == "timeout"


def test_family_member(tmp_path):
    rc, data = bench(tmp_path / "f", "--family", "ring-swap", "--agents", "2",
                     "--methods", "monolithic", "--runs", "1", "--no-simulate",
                     "--executor", "sequential")
    assert rc == 0
    (r,) = data["runs"]
    assert (r["spec"], r["source"], r["agents"], r["status"]) == (
        "ring-swap-2-agents", "ring-swap", 2, "ok")
    assert r["min_distance"] is None and r["all_reached"] is None  # not simulated


def test_eta_sweep(tmp_path):
    """η sets the cells of every run: the domain counts the cells of the finer grid."""
    rc, data = bench(tmp_path / "e", PAPER2, "--etas", "1", "0.5", "--methods", "monolithic",
                     "--runs", "1", "--no-simulate", "--executor", "sequential")
    assert rc == 0
    fine, coarse = data["runs"]
    assert (fine["eta"], coarse["eta"]) == (0.5, 1.0)  # sorted
    assert fine["status"] == coarse["status"] == "ok"
    # 21 × 21 cells per agent at η = 0.5 against 11 × 11 at η = 1 (the same bounds): the
    # joint domain grows about (441 / 121)² ≈ 13 times
    assert 10 * coarse["domain"] < fine["domain"] < 16 * coarse["domain"]
    assert data["config"]["etas"] == [0.5, 1.0]
    assert "--etas 1 0.5" in data["config"]["command"]
    md = (tmp_path / "e.md").read_text()
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in md.splitlines()
            if line.startswith("| paper-2-agents |")]
    assert [r[4] for r in rows] == ["0.5", "1"]  # the η column
    head = next([c.strip() for c in line.strip("|").split("|")] for line in md.splitlines()
                if line.startswith("| spec |"))
    largest = head.index("largest iterate")
    assert [int(r[largest].replace(",", "")) for r in rows] == [  # largest iterate
        r["peak_iterate_nodes"] for r in data["runs"]]


def test_layout_and_reordering_keep_the_controller(sequential, tmp_path):
    """Another variable order, fixed or reordered on the fly, is the same controller."""
    ref = {(r["gamma"], r["method"]): r for r in sequential[1]["runs"]}
    for extra in (["--layout", "interleaved"], ["--reorder"]):
        rc, data = bench(tmp_path / extra[0].strip("-"), PAPER2, "--gammas", "0.5",
                         "--runs", "1", "--no-simulate", "--executor", "sequential", *extra)
        assert rc == 0
        for r in data["runs"]:
            same = ref[(r["gamma"], r["method"])]
            assert (r["status"], r["size"], r["domain"]) == ("ok", same["size"], same["domain"])
            assert r["bdd_nodes"] != same["bdd_nodes"]  # the runs did use another order
        assert extra[0] in data["config"]["command"]
        assert (data["config"]["layout"], data["config"]["reordering"]) == (
            ("interleaved", False) if extra[0] == "--layout" else (None, True))


@pytest.mark.parametrize(("argv", "words"), [
    (["--family", "nope", "--agents", "2"], "unknown family 'nope'; known families: random-swap"),
    (["--family", "ring-swap", "--agents", "1"], "at least 2 agents"),
    (["--family", "ring-swap", "--agents", "99"], "agents fit"),
    (["--family", "ring-swap"], "needs --agents"),
    ([str(PAPER2), "--agents", "2"], "--agents needs --family"),
    ([str(PAPER2), "--gammas", "0"], "--gammas"),
    ([str(PAPER2), "--gammas", "0.5", "1"], "open interval (0, 1)"),
    ([str(PAPER2), "--gammas", "x"], "open interval (0, 1)"),
    ([str(PAPER2), "--runs", "0"], "--runs"),
    ([str(PAPER2), "--etas", "0"], "--etas: expected a positive cell width"),
    ([str(PAPER2), "--etas", "0.3"], "the eta override 0.3 does not fit the grid of agents[0]"),
    (["--family", "ring-swap", "--agents", "2", "--etas", "0.7"], "--etas 0.7: ring-swap"),
    ([str(PAPER2), "--layout", "random"], "invalid choice: 'random'"),
    ([str(PAPER2), "--timeout", "0"], "--timeout: expected a positive number"),
    ([str(PAPER2), "--timeout", "-3"], "--timeout"),
    ([str(PAPER2), "--memory", "0"], "--memory"),
    ([str(PAPER2), "--methods", "fast"], "invalid choice: 'fast'"),
    ([str(PAPER2), "--executor", "cloud"], "invalid choice: 'cloud'"),
    ([str(PAPER2), "--scheduler", "tcp://127.0.0.1:1"], "--scheduler needs --executor dask"),
    ([str(ROOT / "specs" / "nothing-here.toml")], "nothing-here.toml: no such file"),
    ([], "at least one SPEC"),
])
def test_bad_input(argv, words, tmp_path, capsys):
    rc = main(["bench", *argv, "--out", str(tmp_path / "x"), "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 2
    assert out == ""
    assert err.startswith("mas-bdd") and err.count("\n") == 1, err
    assert words in err, err
    assert not list(tmp_path.iterdir())  # nothing written, nothing run


def test_method_names_are_the_pipelines():
    """The sweep knows the methods without importing the pipeline (a fast ``--help``);
    its names must stay those of :class:`~mas_bdd.mas.Method`."""
    from mas_bdd.bench.grid import METHODS
    from mas_bdd.mas import Method

    assert tuple(m.value for m in Method) == METHODS


def test_bad_spec_file(tmp_path, capsys):
    spec = tmp_path / "broken.toml"
    spec.write_text(PAPER2.read_text().replace("distance = 3", "distance = -3"))
    rc = main(["bench", str(spec), "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert err.startswith(f"mas-bdd: bench: {spec}: field 'barrier.distance'"), err


def test_dask_missing(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    rc = main(["bench", str(PAPER2), "--executor", "dask", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert "install the dask extra: pip install 'mas_bdd[dask]'" in err, err


def _record(**kw) -> dict:
    base = dict.fromkeys(FIELDS)
    base.update(spec="s", source="s.toml", method="proposed", gamma=0.5, eta=None, agents=2,
                run=1,
                status="ok", message="")
    return {**base, **kw}


def test_medians_over_runs():
    runs = [_record(run=1, time_total=3.0, size=10, peak_rss_mb=50.0),
            _record(run=2, time_total=1.0, size=10, peak_rss_mb=70.0),
            _record(run=3, status="timeout", step="global"),
            _record(method="monolithic", status="unrealisable", step="global", time_total=2.0)]
    runs[0].update(peak_iterate_nodes=40, peak_live_nodes=900)
    runs[1].update(peak_iterate_nodes=60, peak_live_nodes=700)
    runs[2].update(peak_iterate_nodes=80)  # stopped at the cap: its iterate still counts
    first, second = medians(runs)
    assert (first["peak_iterate_nodes"], first["peak_live_nodes"]) == (60, 800)
    assert (first["runs"], first["status"], first["step"]) == (3, "2 ok, 1 timeout", None)
    assert (first["time_total"], first["size"], first["peak_rss_mb"]) == (2.0, 10, 60.0)
    assert not first["counts_vary"]
    assert (second["status"], second["step"], second["time_total"], second["size"]) == (
        "unrealisable", "global", 2.0, None)
    assert comparable(runs[0]).keys() == set(FIELDS) - MEASURED


def test_agents_handled_within_the_caps():
    """Per family and method the most agents whose runs all finished; none when no count
    finished; a spec file (one count) gets no line."""
    runs = [_record(source="ring-swap", agents=n, method=m, status=st)
            for n, m, st in ((2, "proposed", "ok"), (3, "proposed", "timeout"),
                             (2, "monolithic", "ok"), (3, "monolithic", "unrealisable"),
                             (4, "monolithic", "out-of-memory"))]
    runs += [_record(source="ring-swap", agents=4, method="proposed", status=st, run=k)
             for k, st in enumerate(("ok", "timeout"), 1)]  # not every run finished
    runs += [_record(source="other", agents=n, method="proposed", status="timeout")
             for n in (2, 3)]
    runs.append(_record(source="one.toml", agents=2))
    assert handled(medians(runs)) == {("ring-swap", "proposed"): 2,
                                      ("ring-swap", "monolithic"): 3,
                                      ("other", "proposed"): None}
    assert handled(medians(runs), ("ok",)) == {("ring-swap", "proposed"): 2,
                                               ("ring-swap", "monolithic"): 2,
                                               ("other", "proposed"): None}


def test_plots_of_gamma_and_agents(tmp_path):
    pytest.importorskip("matplotlib")
    rows = medians([_record(method=m, gamma=g, time_total=1 + g, size=int(100 * g))
                    for m in ("proposed", "monolithic") for g in (0.1, 0.5)]
                   + [_record(source="ring-swap", spec=f"ring-swap-{n}-agents", agents=n,
                              method=m, time_total=float(n) if n < 4 else None,
                              status="ok" if n < 4 else "timeout")
                      for m in ("proposed", "monolithic") for n in (2, 3, 4)])
    written = plots.plot_all(tmp_path / "p", {"medians": rows, "config": {"timeout": 9.0}})
    assert sorted(p.name for p in written) == ["p-agents-time.png", "p-gamma-size.png",
                                               "p-gamma-time.png"]
    assert all(p.stat().st_size > 0 for p in written)


ORPHAN = """
import sys, time
from concurrent.futures import ProcessPoolExecutor
import multiprocessing, os
from mas_bdd.bench.orphans import exit_with_parent
pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                           initializer=exit_with_parent, initargs=(os.getpid(), 0.1))
pool.submit(time.sleep, 0).result()
print(*pool._processes, flush=True)
pool.submit(time.sleep, 60)
time.sleep(60)
"""


def running(pid: int) -> bool:
    """Whether process ``pid`` still runs: a zombie (exited, not yet reaped by whoever
    adopted it) is gone, though ``os.kill(pid, 0)`` still finds it."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rpartition(")")[2].split()[0] not in ("Z", "X")  # after "pid (comm)"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc/PID/stat")
def test_pool_workers_end_with_a_killed_parent():
    parent = subprocess.Popen([sys.executable, "-c", ORPHAN], stdout=subprocess.PIPE,
                              text=True)
    (worker,) = map(int, parent.stdout.readline().split())
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    for _ in range(100):  # the worker polls every 0.1 s
        if not running(worker):
            return
        time.sleep(0.1)
    os.kill(worker, signal.SIGKILL)
    pytest.fail("the pool worker outlived its killed parent by 10 s")


def test_sequential_method_per_condition_and_verified(tmp_path):
    prefix = tmp_path / "seq"
    rc, data = bench(prefix, PAPER2, "--methods", "sequential", "monolithic", "--conditions",
                     "keep", "safe-set", "--verify", "--runs", "1", "--executor", "sequential",
                     "--no-simulate")
    assert rc == 0, data["runs"]
    runs = data["runs"]
    assert [(r["method"], r["condition"]) for r in runs] == [
        ("sequential", "keep"), ("sequential", "safe-set"), ("monolithic", None)]
    for r in runs:
        assert r["status"] == "ok" and r["verified"] is True and r["time_verify"] > 0
        assert (r["safety_size"] is None) == (r["method"] == "sequential")
        assert (r["orders"] == 1) if r["method"] == "sequential" else r["orders"] is None
    assert data["config"]["verify"] and data["config"]["conditions"] == ["keep", "safe-set"]
    table = prefix.with_name("seq.md").read_text()
    assert "| sequential (safe-set) |" in table and "| monolithic |" in table
    assert "--conditions keep safe-set" in data["config"]["command"]


def test_stop_at_cap_skips_more_agents(tmp_path):
    prefix = tmp_path / "capped"
    rc, data = bench(prefix, "--family", "ring-swap", "--agents", "2", "3", "--methods",
                     "monolithic", "--timeout", "0.3", "--stop-at-cap", "--executor",
                     "sequential", "--runs", "1", "--no-simulate")
    assert rc == 0
    assert [(r["agents"], r["status"]) for r in data["runs"]] == [(2, "timeout"), (3, "skipped")]
    assert "2 agents" in data["runs"][1]["message"]
    assert main(["bench", "--family", "ring-swap", "--agents", "2", "--stop-at-cap",
                 "--out", str(tmp_path / "x"), "--quiet"]) == 2  # needs the sequential executor
