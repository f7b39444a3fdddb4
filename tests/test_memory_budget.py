"""``--memory`` caps the whole process, abstraction arrays included, in fresh processes:
a run stays below the cap (the process's own peak resident memory, VmHWM), a grid whose arrays
cannot fit is refused at step 'abstraction' before they exist (exit 3, the estimate
named), and a grid no machine here can abstract is bad input (exit 2, the field and the
cell count named)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from mas_bdd.abstraction import Grid
from mas_bdd.abstraction.budget import abstraction_bytes, chunk_within, labelling_bytes
from mas_bdd.abstraction.model import CHUNK
from mas_bdd.symbolic import Context

pytestmark = [
    pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="reads /proc"),
    pytest.mark.skipif(Context().backend_name != "dd.cudd", reason="the cap is CUDD's"),
]
MIB = 2**20


def spec(tmp_path: Path, upper: str, eta: str = "[1, 1]", inputs: int = 8) -> Path:
    """One agent on ``0 .. upper`` that starts in its target (little synthesis)."""
    moves = [[dx, dy] for dx in range(-2, 3) for dy in range(-2, 3) if (dx, dy) != (0, 0)]
    path = tmp_path / "grid.toml"
    path.write_text(textwrap.dedent(f"""\
        name = "grid"
        [arena]
        lower = [0, 0]
        upper = {upper}
        eta = {eta}
        inputs = {moves[:inputs]}
        [regions]
        t1 = [[-0.5, 2.5], [-0.5, 2.5]]
        [[agents]]
        name = "a1"
        initial = [0, 0]
        task = "F t1"
        """))
    return path


PEAK = """\
import atexit, re, sys
from pathlib import Path

def peak():  # VmHWM: this program's peak, not the forking test process's (ru_maxrss)
    status = Path("/proc/self/status").read_text()
    Path(sys.argv[1]).write_text(re.search(r"VmHWM:\\s*(\\d+) kB", status).group(1))

atexit.register(peak)
from mas_bdd.cli import main
sys.exit(main(sys.argv[2:]))
"""


def run_capped(argv: list[str], tmp_path: Path, timeout: float = 120) -> tuple[int, str, int]:
    """Exit status, standard error and peak resident bytes of ``mas-bdd ARGV`` (its own
    high-water mark, written as it exits); killed after ``timeout`` seconds."""
    peak = tmp_path / "peak.kb"
    proc = subprocess.run([sys.executable, "-c", PEAK, str(peak), *argv], timeout=timeout,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc.returncode, proc.stderr, int(peak.read_text()) * 1024


def test_a_capped_run_stays_below_the_cap(tmp_path):
    # 256 x 256 cells x 16 inputs: the default block (2**20 codes) alone takes ~140 MiB of
    # arrays, more than this cap leaves beside the interpreter; built in smaller blocks
    cap = 0.12
    path = spec(tmp_path, "[255, 255]", inputs=16)
    status, err, peak = run_capped(["run", str(path), "--memory", str(cap), "--quiet",
                                    "--out", str(tmp_path / "out")], tmp_path)
    assert status in (0, 3), err
    assert peak <= cap * 2**30, f"peak {peak / MIB:.0f} MiB above the cap; {err}"
    if status == 3:
        assert "out of memory at step" in err


def test_arrays_that_cannot_fit_are_refused_before_they_exist(tmp_path):
    path = spec(tmp_path, "[10000, 10000]")
    status, err, peak = run_capped(["run", str(path), "--memory", "0.3", "--quiet",
                                    "--out", str(tmp_path / "out")], tmp_path, timeout=60)
    assert status == 3, err
    assert "out of memory at step 'abstraction'" in err
    assert "10,001 × 10,001 cells" in err and "MiB of arrays" in err
    assert peak < 0.3 * 2**30


@pytest.mark.parametrize(("upper", "eta", "cells"), [
    ("[10, 10]", "[0.0001, 0.0001]", "10,000,200,001 cells (100,001 × 100,001)"),
    ("[1e12, 1e12]", "[1, 1]", "1,000,000,000,001 × 1,000,000,000,001"),
])
def test_a_grid_beyond_the_machine_is_bad_input(tmp_path, capsys, upper, eta, cells):
    from mas_bdd.cli import main

    path = spec(tmp_path, upper, eta)
    assert main(["run", str(path), "--quiet", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: field 'arena.eta'" in err and cells in err
    assert "arena.upper" in err and "GiB of memory" in err


def test_the_estimate_grows_with_the_grid_and_blocks_shrink_with_the_room():
    small, large = Grid((0, 0), (99, 99), (1, 1)), Grid((0, 0), (999, 999), (1, 1))
    assert labelling_bytes(large, 1) > 50 * labelling_bytes(small, 1)
    assert labelling_bytes(small, 0) == 0
    assert abstraction_bytes(large, 8, 1, chunk=2**12) < abstraction_bytes(large, 8, 1)
    assert chunk_within(large, 10**12) == CHUNK
    assert chunk_within(large, 64 * MIB) < CHUNK
    assert chunk_within(large, 0) >= 2**12


def test_the_barrier_terms_reserve_their_arrays_too(tmp_path):
    # a 3,000-cell-wide corridor: each agent's abstraction is small, but the gaps between
    # the two agents' cell centres are a 3,000 x 3,000 table (~200 MiB of arrays)
    path = tmp_path / "corridor.toml"
    path.write_text(textwrap.dedent("""\
        name = "corridor"
        [arena]
        lower = [0, 0]
        upper = [2999, 9]
        eta = [1, 1]
        inputs = [[-1, 0], [1, 0], [0, -1], [0, 1]]
        [regions]
        t1 = [[-0.5, 2.5], [-0.5, 2.5]]
        t2 = [[2996.5, 2999.5], [6.5, 9.5]]
        [[agents]]
        name = "a1"
        initial = [0, 0]
        task = "F t1"
        [[agents]]
        name = "a2"
        initial = [2999, 9]
        task = "F t2"
        [barrier]
        distance = 3
        """))
    status, err, peak = run_capped(["run", str(path), "--memory", "0.25", "--quiet",
                                    "--out", str(tmp_path / "out")], tmp_path)
    assert status == 3, err
    assert ("out of memory at step 'compose': building the barrier terms of 'a1' and 'a2'"
            in err)
    assert peak <= 0.25 * 2**30


def test_bdds_that_fill_the_room_left_by_arrays_reach_the_cap_by_name():
    """Inside a reservation the manager's cap is lowered; an operation failing there is
    the cap reached (named), and the cap is restored after."""
    from mas_bdd.budget import CapReached, reserve, resident_bytes

    ctx = Context(max_memory=resident_bytes() + 200 * MIB)
    full = ctx.manager_cap
    x, y = ctx.declare_block([("x", 2**11), ("y", 2**11)])
    truth = np.random.default_rng(0).random((2**11, 2**11)) < 0.5  # ~25 MiB of BDD
    room = 8 * MIB  # what the "arrays" leave the manager
    with pytest.raises(CapReached, match="a test: its BDDs reached the"), \
            reserve(ctx, ctx.max_memory - resident_bytes() - room, "a test"):
        ctx.table([x, y], truth)
    assert ctx.manager_cap == full
