"""What the figures show (read from the matplotlib figures before they are saved): axis
labels, start and end markers, targets in their agent's colour, region names above the
paths, the integrated flow between samples of a continuous-time model, the distance
plot's two reference lines, bench axes from zero with plain log ticks and the cap that
stopped a run, and one warning for names no installed font can draw."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from matplotlib.colors import to_rgba  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.ticker import ScalarFormatter  # noqa: E402

from mas_bdd.abstraction import Grid, Region, vehicle  # noqa: E402
from mas_bdd.io import load_spec  # noqa: E402
from mas_bdd.mas import Agent, Problem, synthesize  # noqa: E402
from mas_bdd.sim import plots as sim_plots  # noqa: E402
from mas_bdd.sim import simulate  # noqa: E402
from mas_bdd.sim.closed_loop import Simulation  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "specs" / "paper-2-agents.toml"


@pytest.fixture
def figures(monkeypatch):
    """The figures the plot functions save (and save them too)."""
    saved = []
    real = sim_plots.save

    def keep(fig, path, **kw):
        saved.append(fig)
        real(fig, path, **kw)

    monkeypatch.setattr(sim_plots, "save", keep)
    monkeypatch.setattr("mas_bdd.bench.plots.save", keep)
    return saved


@pytest.fixture(scope="module")
def paper():
    problem = load_spec(PAPER)
    result = synthesize(problem)
    return problem, result, simulate(result)


def test_trajectories_show_starts_ends_targets_and_names(paper, figures, tmp_path):
    problem, result, sim = paper
    sim_plots.plot_trajectories(problem, sim, tmp_path / "t.png", result.avoided)
    (ax,) = figures[0].axes
    assert ax.get_xlabel() == "x0" and ax.get_ylabel() == "x1"
    lines = {line.get_label(): line for line in ax.get_lines()}
    patches = [p for p in ax.patches if isinstance(p, Rectangle)]
    for i, a in enumerate(problem.agents):
        path = lines[a.name]
        colour = to_rgba(path.get_color())
        ends = [line for line in ax.get_lines() if to_rgba(line.get_color()) == colour
                and line.get_marker() in ("o", "s") and line.get_markersize() >= 8]
        points = {line.get_marker(): tuple(np.ravel(line.get_xydata())) for line in ends}
        assert points["o"] == tuple(sim.states[0, i]) and points["s"] == tuple(sim.states[-1, i])
        target = {r.name for r in a.regions} - result.avoided[a.name]
        assert target, "every paper agent has a target"
        filled = [p for p in patches if to_rgba(p.get_facecolor())[:3] == colour[:3]]
        assert len(filled) == len(target)  # its targets, in its colour
    obstacles = [p for p in patches if to_rgba(p.get_facecolor())[:3] == to_rgba("0.55")[:3]]
    assert len(obstacles) == 2
    names = {t.get_text(): t for t in ax.texts}
    assert set(names) == {"obs1", "obs2", "t1", "t2"}
    assert min(t.get_zorder() for t in names.values()) > max(
        line.get_zorder() for line in ax.get_lines())  # region names above the paths
    assert {"start", "end"} <= set(lines)


def test_distances_show_d_and_the_safe_set_margin(paper, figures, tmp_path):
    problem, _, sim = paper
    sim_plots.plot_distances(problem, sim, tmp_path / "d.png")
    (ax,) = figures[0].axes
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["a1–a2", "d = 3 (required)", "d + L·η_max/2 = 4 (cell centres, Ŝ)"]
    assert ax.get_title() == "paper-2-agents: pairwise distances"
    assert ax.get_ylim()[0] == 0
    anchor = ax.get_legend().get_bbox_to_anchor().transformed(ax.transAxes.inverted())
    assert anchor.x0 > 1  # the legend is right of the curves


def test_continuous_paths_follow_the_flow_between_samples():
    model = dataclasses.replace(vehicle(tau=0.9), substeps=20)
    grid = Grid((0.0, 0.0, -np.pi + np.pi / 8), (9.0, 9.0, np.pi - np.pi / 8),
                (1.0, 1.0, np.pi / 4), (None, None, 2 * np.pi))
    inputs = np.array([[3.0, 0.5], [3.0, -0.5]])  # speed, steering: arcs of radius 5.5
    agent = Agent("car", grid, inputs, model, "true", (), (2.0, 2.0, 0.0))
    x = [np.array([2.0, 2.0, 0.0])]
    chosen = [0, 0, 1]
    for k in chosen:
        x.append(model.step(x[-1], inputs[k]))
    states = np.array(x)
    path = sim_plots.flow_path(agent, states, np.array(chosen))
    f = sim_plots.FLOW_POINTS
    assert len(path) == 1 + f * len(chosen)
    assert np.allclose(path[::f], states)  # every sample is on the path
    for k, u in enumerate(chosen):  # the points between are the flow from x_k under u_k
        for j in range(1, f):
            exact = dataclasses.replace(model, tau=model.tau * j / f, substeps=200)
            assert np.allclose(path[k * f + j], exact.step(states[k], inputs[u]), atol=1e-4)
    middle = path[f // 2, :2]
    chord = (states[0, :2] + states[1, :2]) / 2
    assert np.linalg.norm(middle - chord) > 0.05  # a turning car is not on the chord


def test_discrete_time_paths_are_their_samples():
    problem = load_spec(PAPER)
    states = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    path = sim_plots.flow_path(problem.agents[0], states, np.array([2, 7]))
    assert np.array_equal(path, states)


def test_names_without_a_font_warn_once(tmp_path):
    grid = Grid((0.0, 0.0), (3.0, 3.0), (1.0, 1.0))
    goal = Region("目标区域", (2.0, 2.0), (3.0, 3.0))
    from mas_bdd.abstraction import single_integrator

    agent = Agent("机器人", grid, np.eye(2), single_integrator(2), "F 目标区域", (goal,),
                  (0.0, 0.0))
    problem = Problem("名字", (agent,))
    sim = Simulation(("机器人",), np.zeros((2, 1, 2)), np.zeros((1, 1), dtype=np.int64),
                     np.zeros((2, 1), dtype=np.int64), {"机器人": False}, 0, np.inf, {})
    import matplotlib

    before = list(matplotlib.rcParams["font.family"])
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        sim_plots.plot_trajectories(problem, sim, tmp_path / "t.png", set())
    assert matplotlib.rcParams["font.family"] == before  # the fallback is the plot's own
    glyphs = [w for w in seen if "Glyph" in str(w.message) or "font" in str(w.message)]
    assert len(glyphs) <= 1, [str(w.message) for w in glyphs]
    assert (tmp_path / "t.png").stat().st_size > 0


def test_bench_plots_start_at_zero_with_plain_log_ticks_and_name_the_cap(figures, tmp_path):
    from mas_bdd.bench import plots
    from mas_bdd.bench.records import FIELDS, medians

    def record(**kw):
        return {**dict.fromkeys(FIELDS), "spec": "s", "source": "s.toml", "method": "proposed",
                "gamma": 0.5, "eta": None, "agents": 2, "run": 1, "status": "ok",
                "message": "", **kw}

    rows = medians([record(method=m, gamma=g, time_total=5 + g, size=int(100 * g))
                    for m in ("proposed", "monolithic") for g in (0.1, 0.5)]
                   + [record(source="ring-swap", spec=f"ring-{n}", agents=n, method="proposed",
                             time_total=float(n) if n < 4 else None,
                             status="ok" if n < 4 else ("timeout" if n == 4 else
                                                        "out-of-memory"))
                      for n in (2, 3, 4, 5)]
                   + [record(source="ring-swap", spec=f"ring-{n}", agents=n, method="monolithic",
                             time_total=float(n), status="ok" if n < 3 else "unrealisable")
                      for n in (2, 3)])
    plots.plot_all(tmp_path / "p", {"medians": rows,
                                    "config": {"timeout": 9.0, "memory_gb": 4}})
    size, time_, agents = figures
    for fig in (size, time_):
        assert fig.axes[0].get_ylim()[0] == 0
    ax = agents.axes[0]
    assert ax.get_yscale() == "log"
    assert isinstance(ax.yaxis.get_major_formatter(), ScalarFormatter)
    labels = [t.get_text() for t in agents.legends[0].get_texts()]
    assert "proposed: not finished, time cap (9 s)" in labels
    assert "proposed: not finished, memory cap (4 GiB)" in labels
    assert "monolithic: no controller (unrealisable)" in labels
    ringed = [line for line in ax.get_lines()
              if line.get_label() == "monolithic: no controller (unrealisable)"]
    assert [tuple(line.get_xydata()[0]) for line in ringed] == [(3.0, 3.0)]
