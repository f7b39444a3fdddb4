"""Sweeps that survive: NAME.json holds every finished run as the sweep goes, --resume
runs only the rest (a sweep killed midway loses only the run in flight), an unwritable
--out is refused before the first run, duplicate specs are refused, and a Dask worker
lost mid-sweep has its run retried with the records of a sequential sweep."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from mas_bdd.bench.records import comparable
from mas_bdd.cli import main

ROOT = Path(__file__).resolve().parents[1]
PATROL = ROOT / "specs" / "patrol-1-agent.toml"
SWEEP = (str(PATROL), "--methods", "proposed", "--etas", "1", "0.5", "--no-simulate",
         "--executor", "sequential", "--quiet")


def records(prefix: Path) -> list[dict]:
    return json.loads(prefix.with_name(prefix.name + ".json").read_text())["runs"]


def keys(runs: list[dict]) -> list[tuple]:
    return [(r["eta"], r["run"]) for r in runs]


def test_resume_runs_only_what_is_missing(tmp_path, capsys):
    prefix = tmp_path / "sweep"
    assert main(["bench", *SWEEP, "--runs", "1", "--out", str(prefix)]) == 0
    first = records(prefix)
    assert keys(first) == [(0.5, 1), (1.0, 1)]  # η sorted
    assert main(["bench", *SWEEP, "--runs", "2", "--out", str(prefix), "--resume"]) == 0
    both = records(prefix)
    assert sorted(keys(both)) == [(0.5, 1), (0.5, 2), (1.0, 1), (1.0, 2)]
    kept = [r for r in both if r["run"] == 1]
    assert sorted(kept, key=lambda r: r["eta"]) == sorted(first, key=lambda r: r["eta"])
    # the same options are needed to continue
    rc = main(["bench", *SWEEP, "--runs", "2", "--out", str(prefix), "--resume", "--layout",
               "interleaved"])
    err = capsys.readouterr().err
    assert rc == 2 and "was made with layout = its default, this sweep has 'interleaved'" in err


def test_a_killed_sweep_keeps_its_finished_runs(tmp_path):
    prefix = tmp_path / "sweep"
    argv = [sys.executable, "-m", "mas_bdd.cli", "bench", *SWEEP, "--runs", "1", "--out",
            str(prefix)]
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            try:
                if len(records(prefix)) >= 1:
                    break
            except (FileNotFoundError, ValueError):
                pass
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its run in flight
        proc.wait()
    done = records(prefix)
    assert len(done) == 1, "killed after the first run, in the second"
    assert main(["bench", *SWEEP, "--runs", "1", "--out", str(prefix), "--resume"]) == 0
    after = records(prefix)
    assert sorted(keys(after)) == [(0.5, 1), (1.0, 1)]
    assert all(r in after for r in done)  # the finished runs were kept, not run again


def test_an_unwritable_out_is_refused_before_any_run(tmp_path, capsys, monkeypatch):
    (tmp_path / "file").write_text("")
    ran = []
    monkeypatch.setattr("mas_bdd.bench.executors.run_isolated", lambda *a: ran.append(a))
    rc = main(["bench", *SWEEP, "--out", str(tmp_path / "file" / "sweep")])
    err = capsys.readouterr().err
    assert (rc, ran) == (2, [])
    assert err.startswith(f"mas-bdd: bench: --out {tmp_path / 'file' / 'sweep'}: cannot "
                          "write in"), err


def test_duplicate_specs_are_refused(tmp_path, capsys):
    rc = main(["bench", str(PATROL), str(PATROL), "--out", str(tmp_path / "s")])
    assert rc == 2 and "is given twice" in capsys.readouterr().err
    copy = tmp_path / "copy.toml"
    copy.write_text(PATROL.read_text())
    rc = main(["bench", str(PATROL), str(copy), "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert rc == 2 and "both name their spec 'patrol-1-agent'" in err


def test_a_lost_dask_worker_has_its_run_retried(tmp_path):
    pytest.importorskip("dask.distributed")
    import dask

    from mas_bdd.bench.executors import open_executor
    from mas_bdd.bench.grid import Options, build_tasks, spec_input
    from mas_bdd.bench.isolate import Limits

    tasks = build_tasks([spec_input(str(PATROL))], ["proposed", "monolithic"], None, 1,
                        Options(simulate=False))
    with open_executor("sequential") as run:
        reference = run(tasks, Limits(120))
    killed = []

    def kill_a_busy_worker() -> None:
        from dask.distributed import default_client

        client = default_client()
        while not killed:
            busy = [w for w, running in client.processing().items() if running]
            if busy:
                killed.append(busy[0])
                with contextlib.suppress(Exception):  # it went before it could answer
                    client.run(os._exit, 1, workers=busy[:1])
            time.sleep(0.02)

    # Dask itself gives up on a task at once whose worker died: our retry must run it
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            open_executor("dask", 2) as run:
        threading.Thread(target=kill_a_busy_worker, daemon=True).start()
        got = run(tasks, Limits(120))
    assert killed
    assert [comparable(r) for r in got] == [comparable(r) for r in reference]
