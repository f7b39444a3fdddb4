"""Spec families: ring-swap keeps today's files at the default size and scales with
--size; random-swap is seeded, spaced, clear of obstacles and every target reachable
(against networkx); unicycle-swap's abstraction is nondeterministic; the geometry is
read back from the loaded specs; small members are realisable; bad input is a clear
error naming the argument (exit status 2 through ``cmd_gen``)."""

from __future__ import annotations

import argparse
import hashlib
import math
import tomllib
from dataclasses import replace
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from mas_bdd.abstraction import Approximation, SymbolicModel, cell_mask, declare_agent
from mas_bdd.io import load_spec
from mas_bdd.io.families import (
    FAMILIES,
    FamilyError,
    add_gen_parser,
    family_text,
    ring_capacity,
    ring_swap,
    write_family,
)
from mas_bdd.io.families.random_swap import reachable
from mas_bdd.ltl import parse
from mas_bdd.ltl.parser import MAX_DEPTH
from mas_bdd.mas import all_pairs, synthesize
from mas_bdd.sim import simulate
from mas_bdd.symbolic import Context

CENTRE = np.array([10.0, 10.0])
COUNTS = range(2, 9)
# sha256 of `ring_swap(n)` for n = 2..11 as generated at commit 794d375, before --size
RING_SWAP_SHA256 = {
    2: "89a5cf66bb1b7129ce5d92c38c83f0316d95745e707e86caaa62192ce48e7b78",
    3: "1fa1d28a8d5b6a2726660f0c5afdd1c9e183449292ef783b4d5dadb38fcae978",
    4: "27f33eea674466a92ab781a84693eec13a4034029ffa37001cbf2eee00ca0fc8",
    5: "1e60c27e92594a383f5effa02f5df340b8c67d9f378ae3c8f1d5611ba1297708",
    6: "efd631ecf92bb94726c81e1553eb5c512078aafc4f88cd7f445304ceef8e0d1e",
    7: "1359ede26a844d597875d1cf9c12567f3d8939c2e764881fefdec002e883dc80",
    8: "6acdd2bfeaf6ae91e707bb6b7f50e7bb21f5e4fd29a9188dc1c1a51411772894",
    9: "f6d0dddc12552e8adc5a66e6d3f3f6aac212f133ba44f3baccc5db032d0e0265",
    10: "f4ad1f6fa25dca1c2658186c460a3f40c7d7eb4d84cfa1aae49b8fade7d7443c",
    11: "80facd15f6133bf700ab8dec0aad36de0f5048037ffb387acf32eaf3ea7740ec",
}


@pytest.fixture(scope="module", params=COUNTS)
def loaded(request, tmp_path_factory):
    n = request.param
    path = write_family("ring-swap", n, tmp_path_factory.mktemp("ring") / f"ring-{n}.toml")
    return n, load_spec(path)


def region(agent, name: str):
    (r,) = [r for r in agent.regions if r.name == name]
    return r


def mask(agent, name: str, how: Approximation) -> np.ndarray:
    return cell_mask(agent.grid, region(agent, name), how)


def positions(agent) -> np.ndarray:
    """The cell centres' positions, shape (*grid.shape, 2)."""
    c = agent.grid.centres().reshape(*agent.grid.shape, agent.grid.dim)
    return c[..., list(agent.position_dims)]


def cells_around(agent, centre: np.ndarray, radius: float = 1) -> np.ndarray:
    """The cells whose centres lie within ∞-distance ``radius`` of ``centre``."""
    return np.max(np.abs(positions(agent) - centre), axis=-1) <= radius + 1e-9


def least_gap(points: list[np.ndarray]) -> float:
    return min(np.max(np.abs(s - t)) for i, s in enumerate(points) for t in points[i + 1:])


def load(tmp_path, family: str, n: int, **options):
    return load_spec(write_family(family, n, tmp_path / f"{family}-{n}.toml", **options))


# ---------------------------------------------------------------- ring-swap at S = 21


def test_arena_inputs_dynamics(loaded):
    n, p = loaded
    assert p.name == f"ring-swap-{n}-agents"
    assert [a.name for a in p.agents] == [f"a{k}" for k in range(1, n + 1)]
    for a in p.agents:
        assert tuple(a.grid.lower) == (0, 0) and tuple(a.grid.upper) == (20, 20)
        assert a.grid.shape == (21, 21) and tuple(a.grid.eta) == (1, 1)
        assert sorted(map(tuple, a.inputs.tolist())) == sorted(
            [(s * m, 0) for s in (-1, 1) for m in (1, 2)]
            + [(0, s * m) for s in (-1, 1) for m in (1, 2)])
        x = np.array([3.0, 4.0])
        assert np.allclose(a.dynamics.step(x, np.array([2.0, -1.0])), [5.0, 3.0])


def test_starts_evenly_spaced_on_the_circle(loaded):
    n, p = loaded
    for k, a in enumerate(p.agents):
        start = np.array(a.initial)
        assert np.array_equal(start, np.round(start))  # a cell centre
        angle = 2 * math.pi * k / n
        exact = CENTRE + 9 * np.array([math.cos(angle), math.sin(angle)])
        assert np.max(np.abs(start - exact)) <= 0.5  # rounded to the nearest centre
    assert least_gap([np.array(a.initial) for a in p.agents]) >= 4  # d + L·η/2: in Ŝ


def test_targets_antipodal_3x3(loaded):
    n, p = loaded
    for k, a in enumerate(p.agents, 1):
        antipode = 2 * CENTRE - np.array(a.initial)
        target = region(a, f"t{k}")
        assert np.array_equal(target.lo, antipode - 1.5)
        assert np.array_equal(target.hi, antipode + 1.5)
        inner = mask(a, f"t{k}", Approximation.INNER)
        assert inner.sum() == 9
        assert np.array_equal(inner, cells_around(a, antipode))
        assert a.formula == f"F t{k} & G !obs"


def test_obstacle_and_barriers(loaded):
    n, p = loaded
    for a in p.agents:
        obs = region(a, "obs")
        assert (obs.lo, obs.hi) == ((8.6, 8.6), (11.4, 11.4))
        assert np.array_equal(mask(a, "obs", Approximation.OUTER), cells_around(a, CENTRE))
    assert p.barriers == all_pairs([a.name for a in p.agents], 3, 2)
    assert p.gamma == 0.5


def test_default_size_keeps_the_files_byte_identical():
    for n, digest in RING_SWAP_SHA256.items():
        assert hashlib.sha256(ring_swap(n).encode()).hexdigest() == digest, n
        assert family_text("ring-swap", n, size=21) == ring_swap(n)


def test_text_is_toml_with_the_same_agents():
    raw = tomllib.loads(ring_swap(4))
    assert [a["initial"] for a in raw["agents"]] == [[19, 10], [10, 19], [1, 10], [10, 1]]
    assert raw["regions"]["t1"] == [[-0.5, 2.5], [8.5, 11.5]]
    assert family_text("ring-swap", 4) == ring_swap(4)
    assert set(FAMILIES) == {"ring-swap", "random-swap", "unicycle-swap"}


def test_two_agents_swap_safely(tmp_path):
    """Proposed method on N = 2 (N = 3 takes more than 10 minutes here)."""
    problem = load(tmp_path, "ring-swap", 2)
    result = synthesize(problem, "proposed")
    assert result.realizable, (result.failed_step, result.message)
    for seed in (0, 1):
        sim = simulate(result, seed=seed)
        assert sim.reached == {"a1": True, "a2": True}
        assert sim.min_distance >= 3
        assert sim.obstacle_hits == 0


# ---------------------------------------------------------------- ring-swap on S × S


@pytest.mark.parametrize(("size", "half"), [(11, 1), (16, 1), (31, 2), (41, 2), (61, 3)])
def test_scaled_ring(tmp_path, size, half):
    """Radius, obstacle and targets follow S: the ring one cell inside the border, the
    obstacle the (2k + 1)² central cells (k = 1, 2, 3 at radius 9, 19, 29; 2k + 2 on an
    even side), 3×3 targets at the antipodes, one free cell at least between them."""
    c = (size - 1) / 2
    cap = ring_capacity(size)
    for n in sorted({2, max(2, cap // 2), cap}):
        p = load(tmp_path, "ring-swap", n, size=size)
        assert p.name == f"ring-swap-{n}-agents" + ("" if size == 21 else f"-{size}x{size}")
        starts = [np.array(a.initial) for a in p.agents]
        a = p.agents[0]
        assert a.grid.shape == (size, size) and tuple(a.grid.upper) == (size - 1, size - 1)
        assert np.array_equal(starts[0], [size - 2, round(c)])
        for k, s in enumerate(starts):
            exact = c + (c - 1) * np.array([math.cos(2 * math.pi * k / n),
                                            math.sin(2 * math.pi * k / n)])
            assert np.max(np.abs(s - exact)) <= 0.5
        assert least_gap(starts) >= 4
        reach = half + 0.5 * (size % 2 == 0)  # from the centre to the obstacle's last cells
        obstacle = mask(a, "obs", Approximation.OUTER)
        assert np.array_equal(obstacle, cells_around(a, np.array([c, c]), reach))
        near_obstacle = cells_around(a, np.array([c, c]), reach + 1)
        for k, (b, s) in enumerate(zip(p.agents, starts, strict=True), 1):
            target = mask(b, f"t{k}", Approximation.INNER)
            assert np.array_equal(target, cells_around(b, 2 * c - s))
            assert not (target & near_obstacle).any()


def test_capacity_grows_with_the_arena():
    sizes = (11, 21, 31, 41, 61)
    caps = [ring_capacity(s) for s in sizes]
    assert caps[1] == 11 and caps == sorted(caps) and caps[-1] >= 32
    for s, m in zip(sizes, caps, strict=True):
        ring_swap(m, s)
        with pytest.raises(FamilyError, match=f"{m + 1} agents do not fit"):
            ring_swap(m + 1, s)


def test_capacity_is_the_largest_count_that_fits():
    m = ring_capacity()
    assert m == 11
    ring_swap(m)
    with pytest.raises(FamilyError, match=f"{m + 1} agents do not fit"):
        ring_swap(m + 1)
    with pytest.raises(FamilyError, match="must be an integer"):
        ring_swap(2.0)  # type: ignore[arg-type]


def test_every_count_up_to_capacity_loads(tmp_path):
    for n in range(9, ring_capacity() + 1):
        assert len(load(tmp_path, "ring-swap", n).agents) == n


# ---------------------------------------------------------------- random-swap


def moves_graph(free: np.ndarray, inputs: np.ndarray) -> nx.DiGraph:
    """The single integrator on the free cells: an edge per input staying on them."""
    g = nx.DiGraph()
    cells = {tuple(map(int, c)) for c in np.argwhere(free)}
    g.add_nodes_from(cells)
    for c in cells:
        for u in inputs.astype(int):
            d = (c[0] + u[0], c[1] + u[1])
            if d in cells:
                g.add_edge(c, d)
    return g


def check_random_arena(p, n: int, size: int, obstacles: int) -> None:
    """Everything random-swap promises, read back from the loaded spec."""
    assert len(p.agents) == n
    names = [f"o{k}" for k in range(1, obstacles + 1)]
    a = p.agents[0]
    assert a.grid.shape == (size, size)
    blocked = np.zeros(a.grid.shape, dtype=bool)
    for o in names:
        blocked |= mask(a, o, Approximation.OUTER)
    free = ~blocked
    graph = moves_graph(free, a.inputs)
    starts = [np.array(b.initial) for b in p.agents]
    centres = []
    for k, (b, s) in enumerate(zip(p.agents, starts, strict=True), 1):
        assert sorted(r.name for r in b.regions) == sorted([*names, f"t{k}"])
        assert parse(b.formula).atoms() == {*names, f"t{k}"}
        target = mask(b, f"t{k}", Approximation.INNER)
        assert target.sum() == 9  # a 3×3 block inside the arena
        centre = positions(b)[target].mean(axis=0)
        centres.append(centre)
        assert not (blocked & cells_around(b, s)).any()  # the start does not touch one
        assert not (blocked & cells_around(b, centre, 2)).any()  # nor does the target
        assert not target[tuple(s.astype(int))]  # the start is not in its own target
        assert nx.has_path(graph, tuple(s.astype(int)), tuple(centre.astype(int)))
    assert least_gap(starts) >= 5 and least_gap(centres) >= 5  # d + L·η


@pytest.mark.parametrize(("n", "size", "obstacles", "seed"), [
    (2, 10, 0, 0), (2, 21, 4, 0), (3, 21, 12, 5), (5, 16, 3, 2), (8, 30, 10, 1),
    (16, 40, 12, 3), (32, 48, 20, 4),
    (3, 16, 25, 6), (4, 20, 40, 0)])  # crowded: without the search, a target is walled off
def test_random_arenas_keep_their_promises(tmp_path, n, size, obstacles, seed):
    p = load(tmp_path, "random-swap", n, size=size, obstacles=obstacles, seed=seed)
    assert p.name == f"random-swap-{n}-agents-{size}x{size}-{obstacles}-obstacles-seed-{seed}"
    check_random_arena(p, n, size, obstacles)


def test_random_swap_is_seeded():
    one = family_text("random-swap", 6, size=30, obstacles=8, seed=7)
    assert family_text("random-swap", 6, size=30, obstacles=8, seed=7) == one
    others = {family_text("random-swap", 6, size=30, obstacles=8, seed=s) for s in range(5)}
    assert len(others) == 5
    assert family_text("random-swap", 6, size=31, obstacles=8, seed=7) != one
    assert family_text("random-swap", 2) == family_text("random-swap", 2, size=21,
                                                        obstacles=4, seed=0)


def test_many_obstacles_stay_within_the_parser_depth(tmp_path):
    """150 obstacles: the task's chains are grouped, so its tree stays shallow; the
    parser reads a flat chain as one operator too, to the same obstacles."""
    p = load(tmp_path, "random-swap", 2, size=60, obstacles=150, seed=0)
    formula = p.agents[0].formula
    assert len(parse(formula).atoms()) == 151
    depth, level = 0, {parse(formula)}
    while level:
        depth, level = depth + 1, {g for f in level for g in f.args}
    assert depth <= MAX_DEPTH // 4
    flat = " | ".join(f"o{k}" for k in range(1, 151))
    assert parse(f"F t1 & G !({flat})").atoms() == parse(formula).atoms()


def test_bfs_matches_networkx():
    rng = np.random.default_rng(3)
    inputs = np.array([(-2, 0), (-1, 0), (1, 0), (2, 0), (0, -2), (0, -1), (0, 1), (0, 2)])
    for density in (0.2, 0.4, 0.55):
        free = rng.random((15, 15)) > density
        start = tuple(int(v) for v in np.argwhere(free)[0])
        got = reachable(free, start)
        want = nx.descendants(moves_graph(free, inputs), start) | {start}
        assert {tuple(map(int, c)) for c in np.argwhere(got)} == want


def test_two_random_agents_realisable(tmp_path):
    p = load(tmp_path, "random-swap", 2, size=12, obstacles=2, seed=1)
    result = synthesize(p, "monolithic")
    assert result.realizable, (result.failed_step, result.message)
    sim = simulate(result, seed=0)
    assert sim.reached == {"a1": True, "a2": True} and sim.obstacle_hits == 0


# ---------------------------------------------------------------- unicycle-swap


def test_unicycle_geometry(tmp_path):
    for size in (17, 21, 30):
        for n in (2, 4):
            p = load(tmp_path, "unicycle-swap", n, size=size)
            c = (size - 1) / 2
            starts = [np.array(a.initial) for a in p.agents]
            assert least_gap([s[:2] for s in starts]) >= 5
            for k, (a, s) in enumerate(zip(p.agents, starts, strict=True), 1):
                assert a.grid.shape == (size, size, 32) and a.position_dims == (0, 1)
                assert a.grid.periodic[2] == pytest.approx(2 * math.pi, abs=0)
                heading = a.grid.centre(a.grid.cell_of(s))[2]
                tangent = math.atan2(s[1] - c, s[0] - c) + math.pi / 2
                assert abs(math.remainder(heading - tangent, 2 * math.pi)) <= math.pi / 32
                target = mask(a, f"t{k}", Approximation.INNER)
                assert np.array_equal(target[..., 0], cells_around(a, 2 * c - s[:2], 2)[..., 0])


def test_unicycle_abstraction_is_nondeterministic(tmp_path):
    a = load(tmp_path, "unicycle-swap", 2, size=17).agents[0]
    assert (np.asarray(a.dynamics.disturbance)[:2] > 0).all()  # sampled with a disturbance
    ctx = Context()
    x, u = declare_agent(ctx, a.name, a.grid, len(a.inputs))
    model = SymbolicModel.build(ctx, a.grid, a.inputs, a.dynamics, x, u)
    pairs = ctx.count(model.admissible, [*x, u])
    assert model.num_transitions() >= 4 * pairs  # 2 or 3 cells in x and in y
    rng = np.random.default_rng(0)
    checked = 0
    while checked < 50:
        values = {**model.cell_values(rng.integers(a.grid.shape)),
                  u: int(rng.integers(len(a.inputs)))}
        if ctx.restrict(model.admissible, values) == ctx.false:
            continue  # the reach set leaves the arena
        successors = ctx.count(ctx.restrict(model.transitions, values), model.x_post)
        assert 4 <= successors <= 9
        checked += 1


def test_lone_unicycle_reaches_its_target(tmp_path):
    p = load(tmp_path, "unicycle-swap", 2, size=17)
    result = synthesize(replace(p, agents=p.agents[:1], barriers=()), "monolithic")
    assert result.realizable, (result.failed_step, result.message)


# ---------------------------------------------------------------- bad input


def gen(*argv: str) -> int:
    parser = argparse.ArgumentParser(prog="mas-bdd")
    add_gen_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["gen", *argv])
    return args.func(args)


def test_gen_writes_stdout_and_file(capsys, tmp_path):
    assert gen("ring-swap", "--agents", "3") == 0
    assert capsys.readouterr().out == ring_swap(3)
    out = tmp_path / "r.toml"
    assert gen("ring-swap", "--agents", "5", "-o", str(out)) == 0
    assert out.read_text() == ring_swap(5)
    assert len(load_spec(out).agents) == 5
    assert gen("random-swap", "--agents", "3", "--size", "25", "--obstacles", "5",
               "--seed", "9", "-o", str(out)) == 0
    assert out.read_text() == family_text("random-swap", 3, size=25, obstacles=5, seed=9)
    assert gen("unicycle-swap", "--agents", "2", "--size", "19") == 0
    assert capsys.readouterr().out == family_text("unicycle-swap", 2, size=19)


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (("ring", "--agents", "3"),
         ["unknown family 'ring'", "known families: random-swap, ring-swap, unicycle-swap"]),
        (("ring-swap", "--agents", "1"), ["ring-swap:", "--agents", "at least 2 agents",
                                          "got 1"]),
        (("random-swap", "--agents", "-4"), ["--agents", "at least 2 agents", "got -4"]),
        (("ring-swap", "--agents", "12"),
         ["--agents: 12 agents do not fit", "21 × 21", "∞-distance 3 < 4",
          f"at most {ring_capacity()} agents", "--size"]),
        (("ring-swap", "--agents", "100000"), ["more than the 441 cells", "at most 11"]),
        (("ring-swap", "--agents", "3", "--size", "10"), ["--size must be from 11 to 256",
                                                          "got 10"]),
        (("ring-swap", "--agents", "3", "--size", "257"), ["--size", "got 257"]),
        (("ring-swap", "--agents", "36", "--size", "61"), ["36 agents do not fit",
                                                           "61 × 61", "at most 35"]),
        (("ring-swap", "--agents", "3", "--seed", "1"),
         ["ring-swap takes no --seed (its options: --size)"]),
        (("unicycle-swap", "--agents", "2", "--obstacles", "1"), ["takes no --obstacles"]),
        (("unicycle-swap", "--agents", "2", "--size", "16"), ["--size must be from 17"]),
        (("unicycle-swap", "--agents", "9", "--size", "21"),
         ["9 agents do not fit", "< 5 (d + L·η", "at most 8"]),
        (("random-swap", "--agents", "2", "--seed", "-1"), ["--seed must be at least 0",
                                                            "got -1"]),
        (("random-swap", "--agents", "2", "--obstacles", "-1"), ["--obstacles", "got -1"]),
        (("random-swap", "--agents", "2", "--size", "9"), ["--size must be from 10"]),
        (("random-swap", "--agents", "26", "--size", "21"),
         ["26 agents do not fit", "at most 25 starts", "--size"]),
        (("random-swap", "--agents", "8", "--size", "21", "--obstacles", "200"),
         ["could not place 8 agents", "after 100 draws",
          "use a larger --size or fewer --obstacles"]),
    ],
)
def test_gen_bad_input(capsys, argv, words):
    assert gen(*argv) == 2
    err = capsys.readouterr()
    assert err.out == ""
    assert err.err.startswith("mas-bdd: gen: ") and err.err.count("\n") == 1
    for w in words:
        assert w in err.err


def test_gen_unwritable_output(capsys, tmp_path):
    where = tmp_path / "missing" / "r.toml"
    assert gen("ring-swap", "--agents", "2", "-o", str(where)) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"mas-bdd: gen: cannot write {where}")


def test_gen_through_the_command_line(tmp_path, capsys):
    from mas_bdd.cli import main

    out = tmp_path / "ring.toml"
    assert main(["gen", "ring-swap", "--agents", "3", "-o", str(out)]) == 0
    assert len(load_spec(out).agents) == 3
    assert main(["gen", "ring-swop", "--agents", "3"]) == 2
    assert "known families: random-swap, ring-swap" in capsys.readouterr().err


# ---------------------------------------------------------------- through mas-bdd bench


def test_bench_members_per_size_and_seed():
    from mas_bdd.bench.grid import family_inputs

    inputs = family_inputs("random-swap", [3, 2, 3], {"size": 12, "obstacles": 2}, [1, 0])
    assert [(i.agents, i.name) for i in inputs] == [
        (n, f"random-swap-{n}-agents-12x12-2-obstacles-seed-{s}") for n in (2, 3) for s in (0, 1)]
    for i in inputs:
        assert i.text == family_text("random-swap", i.agents, size=12, obstacles=2,
                                     seed=int(i.name.rsplit("-", 1)[1]))
    (ring,) = family_inputs("ring-swap", [2], {"size": 31})
    assert ring.text == ring_swap(2, 31)


def test_bench_runs_a_sized_seeded_member(tmp_path, capsys):
    import json

    from mas_bdd.cli import main

    prefix = tmp_path / "b"
    argv = ["bench", "--family", "random-swap", "--agents", "2", "--size", "12",
            "--obstacles", "2", "--family-seeds", "1", "--methods", "monolithic", "--runs",
            "1", "--no-simulate", "--executor", "sequential", "--quiet", "--out", str(prefix)]
    assert main(argv) == 0
    data = json.loads(prefix.with_suffix(".json").read_text())
    (r,) = data["runs"]
    assert (r["spec"], r["status"]) == ("random-swap-2-agents-12x12-2-obstacles-seed-1", "ok")
    assert "--size 12 --obstacles 2 --family-seeds 1" in data["config"]["command"]
    assert main(["bench", "--family", "ring-swap", "--agents", "2", "--obstacles", "2"]) == 2
    assert "ring-swap takes no --obstacles" in capsys.readouterr().err
    paper = Path(__file__).resolve().parents[1] / "specs" / "paper-2-agents.toml"
    assert main(["bench", str(paper), "--size", "30"]) == 2
    assert "--size needs --family" in capsys.readouterr().err
