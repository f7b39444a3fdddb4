"""The three-step pipeline on the paper's 2-agent experiment: the γ theorem (Ĉ_S grows
with γ), an independent numpy oracle for the barrier pruning, the conservatism of the
proposed method against the monolithic baseline, and unrealisable specs as results.

Controllers of two ``synthesize`` runs live in two BDD managers; they are compared by
copying one into the other's manager (``dd`` transfers by variable name, and both runs
declare the same names in the same order)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from mas_bdd.io.spec import load_spec
from mas_bdd.mas import STEPS, Method, Result, pair_terms, synthesize
from mas_bdd.sim import simulate
from mas_bdd.symbolic import BDDNode, Context

ROOT = Path(__file__).parents[1]
SPEC = ROOT / "specs" / "paper-2-agents.toml"
TEXT = SPEC.read_text()
RAW = tomllib.loads(TEXT)
GAMMAS = (0.1, 0.3, 0.5, 0.7, 0.9)
PAIRS = [(g1, g2) for g1 in GAMMAS for g2 in GAMMAS if g1 > g2]
TOL = 1e-9


@pytest.fixture(scope="module")
def problem():
    return load_spec(SPEC)


@pytest.fixture(scope="module")
def by_gamma(problem) -> dict[float, Result]:
    return {g: synthesize(problem.with_gamma(g), "proposed") for g in GAMMAS}


@pytest.fixture(scope="module")
def monolithic(problem) -> Result:
    return synthesize(problem, "monolithic")


def transfer(u: BDDNode, src: Context, dst: Context) -> BDDNode:
    """A node of ``src`` as a node of ``dst`` (same variable names)."""
    if src.bdd is dst.bdd:
        return u
    assert set(src.bdd.vars) == set(dst.bdd.vars)
    return src.bdd.copy(u, dst.bdd)


def subset(ctx: Context, a: BDDNode, b: BDDNode) -> bool:
    return (a & ~b) == ctx.false


@pytest.fixture(scope="module")
def common(by_gamma) -> tuple[Context, dict[float, dict[str, BDDNode]]]:
    """Ĉ_S, its domain and the final winning domain of every γ, on the γ = 0.5 manager."""
    ctx = by_gamma[0.5].ctx
    out = {}
    for g, r in by_gamma.items():
        cs = r.safety_controller()
        out[g] = {
            "cs": transfer(cs.relation, r.ctx, ctx),
            "dom": transfer(cs.domain(), r.ctx, ctx),
            "win": transfer(r.controller.domain(), r.ctx, ctx),
        }
    return ctx, out


# ---------------------------------------------------------------- the γ theorem


def test_all_gammas_realizable(by_gamma):
    for g, r in by_gamma.items():
        assert r.realizable, (g, r.failed_step, r.message)
        assert r.failed_step is None
        assert set(r.times) == {*STEPS, "total"}


@pytest.mark.parametrize(("g1", "g2"), PAIRS)
def test_gamma_theorem_inclusion(common, g1, g2):
    """Thm.: γ1 > γ2 ⇒ Ĉ_S(γ2) ⊆ Ĉ_S(γ1) and dom Ĉ_S(γ2) ⊆ dom Ĉ_S(γ1)."""
    ctx, c = common
    assert subset(ctx, c[g2]["cs"], c[g1]["cs"])
    assert subset(ctx, c[g2]["dom"], c[g1]["dom"])
    # Ĉ_B is solved on a game whose allowed inputs grow with γ: its winning set grows too
    assert subset(ctx, c[g2]["win"], c[g1]["win"])


def test_gamma_sizes_non_decreasing(by_gamma):
    sizes = [by_gamma[g].safety_controller().size() for g in GAMMAS]
    domains = [by_gamma[g].safety_controller().domain_size() for g in GAMMAS]
    wins = [by_gamma[g].controller.domain_size() for g in GAMMAS]
    assert sizes == sorted(sizes), sizes
    assert domains == sorted(domains), domains
    assert wins == sorted(wins), wins
    # the inclusion is not vacuous: pruning bites harder at small γ on this spec
    assert sizes[0] < sizes[-1]


def test_gamma_theorem_keep_terms_on_one_context(by_gamma, problem):
    """The same theorem for the barrier term alone, both α built on one Context."""
    r = by_gamma[0.5]
    (b,) = problem.barriers
    m1, m2 = (p.model for p in r.agents)
    pos = problem.agents[0].position_dims
    terms = {g: pair_terms(b, m1, pos, m2, pos, lambda x, g=g: g * x) for g in GAMMAS}
    ctx = r.ctx
    for g1, g2 in PAIRS:
        assert terms[g1].safe == terms[g2].safe
        assert subset(ctx, terms[g2].keep, terms[g1].keep), (g1, g2)
    assert terms[0.1].keep != terms[0.9].keep


def test_two_runs_share_one_context(problem):
    ctx = Context()
    r1 = synthesize(problem.with_gamma(0.3), "proposed", ctx=ctx)
    r2 = synthesize(problem.with_gamma(0.7), "proposed", ctx=ctx)
    # the theorem on γ, on one manager: Ĉ_S(0.3) ⊆ Ĉ_S(0.7), and the domains likewise
    assert r2.safety_controller().contains(r1.safety_controller())
    assert (r1.controller.domain() & ~r2.controller.domain()) == ctx.false


# ---------------------------------------------------------------- barrier oracle


def oracle_keep(c1: np.ndarray, c2: np.ndarray, alpha) -> tuple[np.ndarray, np.ndarray,
                                                                   np.ndarray]:
    """From the spec file alone: (x ∈ Ŝ, admissible input pairs, kept input pairs).

    ``c1``, ``c2``: (n, 2) cell centres.  Single integrator with inputs that are whole
    numbers of cells, so the successor of a cell under u is the cell of centre + u and
    an input is admissible iff that centre lies on the grid.  Returns arrays of shape
    (n,), (n, m, m) and (n, m, m).
    """
    arena, barrier = RAW["arena"], RAW["barrier"]
    lower, upper = np.array(arena["lower"], float), np.array(arena["upper"], float)
    eta = np.array(arena["eta"], float)
    inputs = np.array(arena["inputs"], float)
    d, lip = float(barrier["distance"]), float(barrier["lipschitz"])
    margin = lip * float(eta.max()) / 2

    def B(p, q):
        return np.max(np.abs(p - q), axis=-1) - d

    bc = B(c1, c2)
    in_s = bc - margin >= -TOL
    s1 = c1[:, None, :] + inputs[None, :, :]
    s2 = c2[:, None, :] + inputs[None, :, :]
    adm1 = np.all((s1 >= lower - TOL) & (s1 <= upper + TOL), axis=-1)
    adm2 = np.all((s2 >= lower - TOL) & (s2 <= upper + TOL), axis=-1)
    bs = B(s1[:, :, None, :], s2[:, None, :, :])
    r = np.maximum(bc - margin, 0.0)
    rhs = -np.array([alpha(float(v)) for v in r])
    cond = bs - bc[:, None, None] >= rhs[:, None, None] - TOL
    adm = adm1[:, :, None] & adm2[:, None, :]
    return in_s, adm, in_s[:, None, None] & adm & cond


def sample_cells(rng: np.random.Generator, n: int, shape: tuple[int, int]) -> np.ndarray:
    """(n, 2, 2) joint cell indices; half uniform, half with the agents close together
    (where the barrier condition actually decides)."""
    hi = np.array(shape)
    x1 = rng.integers(0, hi, size=(n, 2))
    x2 = rng.integers(0, hi, size=(n, 2))
    close = rng.random(n) < 0.5
    x2[close] = np.clip(x1[close] + rng.integers(-6, 7, size=(close.sum(), 2)), 0, hi - 1)
    return np.stack([x1, x2], axis=1)


ALPHAS = {
    "gamma=0.1": lambda r: 0.1 * r,
    "gamma=0.5": lambda r: 0.5 * r,
    "gamma=0.9": lambda r: 0.9 * r,
    "nonlinear": lambda r: 0.8 * r * r / (1 + r),  # class K∞ with α(r) < r
}


@pytest.mark.parametrize("name", sorted(ALPHAS))
def test_barrier_keep_matches_numpy_oracle(by_gamma, problem, name):
    alpha = ALPHAS[name]
    r = by_gamma[0.5]
    ctx = r.ctx
    (b,) = problem.barriers
    m1, m2 = (p.model for p in r.agents)
    pos = problem.agents[0].position_dims
    terms = pair_terms(b, m1, pos, m2, pos, alpha)
    grid = problem.agents[0].grid
    rng = np.random.default_rng(sorted(ALPHAS).index(name))
    cells = sample_cells(rng, 150, grid.shape)
    lower, eta = np.array(RAW["arena"]["lower"], float), np.array(RAW["arena"]["eta"], float)
    centres = lower + cells * eta
    in_s, adm, kept = oracle_keep(centres[:, 0], centres[:, 1], alpha)
    decisive = 0
    for k in range(len(cells)):
        x = {**m1.cell_values(cells[k, 0]), **m2.cell_values(cells[k, 1])}
        assert (ctx.restrict(terms.safe, x) == ctx.true) == in_s[k], cells[k]
        a1 = ctx.restrict(m1.admissible, x)
        a2 = ctx.restrict(m2.admissible, x)
        got_adm = set(ctx.values(a1 & a2, [m1.u, m2.u]))
        assert got_adm == set(zip(*np.nonzero(adm[k]), strict=True)), cells[k]
        got = set(ctx.values(ctx.restrict(terms.keep, x) & a1 & a2, [m1.u, m2.u]))
        want = {(int(i), int(j)) for i, j in zip(*np.nonzero(kept[k]), strict=True)}
        assert got == want, (cells[k], sorted(got ^ want)[:5])
        decisive += bool(in_s[k] and adm[k].any() and (kept[k] != adm[k]).any())
    assert decisive >= 10  # the sample reaches states where pruning removes inputs


def test_safety_controller_within_oracle(by_gamma, problem):
    """Every (x, q, u) of the pipeline's Ĉ_S passes the oracle's barrier condition."""
    r = by_gamma[0.5]
    cs = r.safety_controller()
    p1, p2 = r.agents
    grid = problem.agents[0].grid
    rng = np.random.default_rng(5)
    cells = sample_cells(rng, 150, grid.shape)
    lower, eta = np.array(RAW["arena"]["lower"], float), np.array(RAW["arena"]["eta"], float)
    centres = lower + cells * eta
    _, _, kept = oracle_keep(centres[:, 0], centres[:, 1], lambda v: 0.5 * v)
    nonempty = 0
    for k in range(len(cells)):
        state = {**p1.model.cell_values(cells[k, 0]), **p2.model.cell_values(cells[k, 1])}
        a1, a2 = problem.agents
        state[p1.q] = p1.initial_q(p1.model.cell_values(cells[k, 0]), a1.regions_at(centres[k, 0]))
        state[p2.q] = p2.initial_q(p2.model.cell_values(cells[k, 1]), a2.regions_at(centres[k, 1]))
        allowed = set(cs.allowed_inputs(state))
        want = {(int(i), int(j)) for i, j in zip(*np.nonzero(kept[k]), strict=True)}
        assert allowed <= want, (cells[k], sorted(allowed - want)[:5])
        nonempty += bool(allowed)
    assert nonempty >= 10


# ---------------------------------------------------------------- both methods


def test_both_methods_realizable(by_gamma, monolithic):
    for r in (by_gamma[0.5], monolithic):
        assert r.realizable and r.controller is not None, (r.method, r.message)
        c = r.controller
        assert c.size() > 0 and c.domain_size() > 0 and c.bdd_nodes > 0
        ctx = r.ctx
        assert ctx.restrict(c.domain(), r.initial) == ctx.true
        # the reported domain and size are those of the relation itself
        assert c.domain() == ctx.exist(c.relation, c.inputs)
        assert c.size() == ctx.count(c.relation, [*c.state, *c.inputs])
        assert c.domain_size() == ctx.count(ctx.exist(c.relation, c.inputs), list(c.state))
    assert monolithic.method is Method.MONOLITHIC
    assert by_gamma[0.5].method is Method.PROPOSED


def test_monolithic_domain_contains_proposed(by_gamma, monolithic):
    """The proposed method is more conservative: dom Ĉ_B ⊆ dom of the monolithic one."""
    prop = by_gamma[0.5]
    ctx = prop.ctx
    mono_dom = transfer(monolithic.controller.domain(), monolithic.ctx, ctx)
    assert subset(ctx, prop.controller.domain(), mono_dom)
    assert prop.controller.domain_size() <= monolithic.controller.domain_size()


def test_final_controllers_respect_safe_set(by_gamma, monolithic, problem):
    """Both final controllers live inside Ŝ; the proposed one inside Ĉ_S."""
    for r in (by_gamma[0.5], monolithic):
        ctx = r.ctx
        (b,) = problem.barriers
        m1, m2 = (p.model for p in r.agents)
        pos = problem.agents[0].position_dims
        safe = pair_terms(b, m1, pos, m2, pos, lambda v: 0.5 * v).safe
        assert subset(ctx, r.controller.domain(), safe), r.method
    prop = by_gamma[0.5]
    assert prop.safety_controller().contains(prop.controller)


@pytest.mark.parametrize("method", ["proposed", "monolithic"])
def test_controller_independent_of_variable_layout(problem, by_gamma, monolithic, method):
    """The fixpoints are sets: the BDD variable order must not change the controller."""
    agents = by_gamma[0.5] if method == "proposed" else monolithic
    inter = synthesize(problem, method, layout="interleaved")
    assert inter.realizable
    ctx = agents.ctx
    assert transfer(inter.controller.relation, inter.ctx, ctx) == agents.controller.relation


def test_progress_local_controllers_win_inside_the_permissive_ones(problem, by_gamma):
    """Progress local controllers allow fewer moves than the permissive ones, so Ĉ_S and
    the winning domain can only shrink; on the paper's spec they still win, and the
    closed loop reaches both targets without a collision or an obstacle."""
    r = synthesize(problem, "proposed", local="progress")
    assert r.realizable and r.failed_step is None, r.message
    full = by_gamma[0.5]
    ctx = full.ctx
    assert subset(ctx, transfer(r.safety_controller().relation, r.ctx, ctx),
                  full.safety_controller().relation)
    assert subset(ctx, transfer(r.controller.domain(), r.ctx, ctx), full.controller.domain())
    assert r.safety_controller().contains(r.controller)
    (b,) = problem.barriers
    for seed in range(2):
        sim = simulate(r, seed=seed)
        assert all(sim.reached.values()) and sim.obstacle_hits == 0, seed
        assert sim.min_distance >= b.distance, seed


# ---------------------------------------------------------------- unrealisable specs


def altered(tmp_path: Path, *edits: tuple[str, str]) -> Path:
    text = TEXT
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


TASK1 = 'task = "F t1 & G !(obs1 | obs2)"'
TASK2 = 'task = "F t2 & G !(obs1 | obs2)"'
T1 = "t1 = [[8.5, 10.5], [8.5, 10.5]]"
CLOSE = ("initial = [10, 0]", "initial = [2, 0]")  # centres 2 apart < d + L·η/2 = 4
# t1 walled in by obstacles two cells thick (an input moves an agent at most two cells)
WALL = (T1, f"{T1}\nwall1 = [[6.6, 8.4], [6.6, 10.5]]\nwall2 = [[6.6, 10.5], [6.6, 8.4]]")
WALLED_TASK = (TASK1, 'task = "F t1 & G !(obs1 | obs2 | wall1 | wall2)"')
# agent 2 must stay forever next to t1 (cells x ∈ {9, 10}, y ∈ {7..10}), which agent 1
# must visit: each task alone is realisable, together they violate Ŝ
HOME = (T1, f"{T1}\nhome = [[8.5, 10.5], [6.5, 10.5]]")
HOME_TASK = (TASK2, 'task = "G home"')
HOME_START = ("initial = [10, 0]", "initial = [10, 8]")


def check_failed(r: Result, step: str) -> None:
    assert isinstance(r, Result)
    assert not r.realizable and r.controller is None
    assert r.failed_step == step, (r.failed_step, r.message)
    assert r.message
    assert set(r.times) == {*STEPS, "total"} and r.times["total"] >= 0


@pytest.mark.parametrize("method", ["proposed", "monolithic"])
def test_start_outside_safe_set_fails_at_compose(tmp_path, method):
    r = synthesize(load_spec(altered(tmp_path, CLOSE)), method)
    check_failed(r, "compose")


def test_walled_target_fails_locally(tmp_path):
    problem = load_spec(altered(tmp_path, WALL, WALLED_TASK))
    check_failed(synthesize(problem, "proposed"), "local")
    check_failed(synthesize(problem, "proposed", local="progress"), "local")
    # no local step in the baseline: the joint game finds it
    check_failed(synthesize(problem, "monolithic"), "global")


@pytest.mark.parametrize("method", ["proposed", "monolithic"])
def test_conflicting_tasks_fail_globally(tmp_path, method):
    problem = load_spec(altered(tmp_path, HOME, HOME_TASK, HOME_START))
    r = synthesize(problem, method)
    check_failed(r, "global")
    assert r.game is not None  # the composed system is still there to inspect


def test_pure_python_backend_gives_the_same_controller(problem):
    # the dd.autoref fallback must synthesise exactly what dd.cudd does
    cudd = synthesize(problem, "proposed", ctx=Context(backend="cudd"))
    autoref = synthesize(problem, "proposed", ctx=Context(backend="autoref"))
    assert autoref.ctx.backend_name == "dd.autoref"
    for attr in ("size", "domain_size"):
        assert getattr(autoref.controller, attr)() == getattr(cudd.controller, attr)()
    assert autoref.controller.bdd_nodes == cudd.controller.bdd_nodes
