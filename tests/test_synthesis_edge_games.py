"""Games on the edges of transition-based automata, against two oracles.

Random models (random affine dynamics on a 4 x 4 torus with several successors and
letters ambiguous on the cells a region cuts, or deterministic moves and exact letters,
which the fixpoints take a shortcut on) times random deterministic complete
transition-based Büchi and co-Büchi automata.  On each:

* the edge game's winning region equals the explicit solver's on the explicit product
  graph (plain Python: successors with the colour of the automaton edge each letter
  takes, read from the generator's own marks), and, carried over to the state-based
  product, the state-based game's (``buchi`` / ``solve_cobuchi``) on ``state_based()``;
* the progress controller allows only admissible inputs, exactly on the winning region,
  and its explicit closed loop stays there and accepts on every path: no cycle of bad
  transitions (Büchi), no cycle through a bad transition (co-Büchi).

Parity games on edges (3 or 4 colours of 0..6) against Zielonka's recursion on the explicit
game graph and the state-based parity game on the split automaton, their controller by
its explicit closed loop (no cycle of odd least colour).

Then whole one-agent runs on the shipped specs and on parity tasks: the same cells won
as with state-based automata, and the independent verifier (which reads the
state-based automaton) accepts the controller.
"""

from __future__ import annotations

import dataclasses
import itertools
import random
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from seeds import fresh

from mas_bdd.abstraction import (
    Affine,
    Approximation,
    Grid,
    Region,
    SymbolicModel,
    cell_mask,
    declare_agent,
    single_integrator,
)
from mas_bdd.automata import Acceptance, AcceptanceKind, Automaton, for_games
from mas_bdd.automata.bdd import new_manager
from mas_bdd.io.spec import load_spec
from mas_bdd.mas import synthesize, verify
from mas_bdd.mas.setup import Clock, translate_tasks
from mas_bdd.progress import Reporter
from mas_bdd.symbolic import Context
from mas_bdd.synthesis import Game, ProductAgent, buchi, solve_cobuchi
from mas_bdd.synthesis.edge_games import edge_buchi, edge_cobuchi, solve_edges

APS = ("p", "r")
LETTERS = [dict(zip(APS, v, strict=True)) for v in itertools.product((False, True), repeat=2)]
SPECS = Path(__file__).resolve().parent.parent / "specs"


def random_automaton(rng: random.Random, buchi_kind: bool) -> Automaton:
    """A deterministic complete automaton over p, r with marks {0} or {} on its edges,
    both used; each letter of each state picks a destination and a mark."""
    bdd = new_manager(APS)
    n = rng.randint(1, 4)
    marked = rng.uniform(0.2, 0.8)
    while True:
        edges, marks = [], []
        for q in range(n):
            by: dict[tuple[int, bool], object] = {}
            for lt in LETTERS:
                dst = q if rng.random() < 0.3 else rng.randrange(n)
                key = (dst, rng.random() < marked)
                by[key] = by.get(key, bdd.false) | bdd.cube(lt)
            edges.append([(label, dst) for (dst, _), label in by.items()])
            marks.append([frozenset({0}) if m else frozenset() for (_, m) in by])
        used = {m for out in marks for m in out}
        if len(used) == 2:
            kind = AcceptanceKind.BUCHI if buchi_kind else AcceptanceKind.COBUCHI
            return Automaton(APS, bdd, n, 0, edges, Acceptance(kind, 1), edge_marks=marks)


def random_model(rng: random.Random, deterministic: bool):
    """A random model on a 4 x 4 torus, with atoms p, r on random boxes (may: the cells
    meeting it; must: the same, or the cells inside it); ``deterministic``: a single
    integrator moving by whole cells, with exact atoms (a deterministic product)."""
    ctx = Context()
    grid = Grid((0.0, 0.0), (3.0, 3.0), (1.0, 1.0), periodic=(4.0, 4.0))
    # fewer choices where the controller sees every letter coming, so that not all wins
    moves = rng.sample([(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)],
                       rng.randint(2, 3) if deterministic else 5)
    if deterministic:
        dyn, inputs = single_integrator(2), np.array(moves, dtype=float)
    else:
        # near the identity: the reach boxes are a little wider than a cell and rarely
        # aligned with the grid, so some inputs have several successors
        a = np.eye(2) + np.array([[rng.uniform(-.05, .05) for _ in range(2)]
                                  for _ in range(2)])
        inputs = np.array([(dx + rng.uniform(-.3, .3), dy + rng.uniform(-.3, .3))
                           for dx, dy in moves])
        dyn = Affine(a, np.eye(2), [rng.uniform(-.1, .1), rng.uniform(-.1, .1)])
    x, u = declare_agent(ctx, "a", grid, len(inputs))
    model = SymbolicModel.build(ctx, grid, inputs, dyn, x, u)
    masks = {}
    for ap in APS:
        lo = (rng.uniform(-0.5, 2.5), rng.uniform(-0.5, 2.5))
        region = Region(ap, lo, (lo[0] + rng.uniform(0.6, 2), lo[1] + rng.uniform(0.6, 2)))
        may = cell_mask(grid, region, Approximation.OUTER)
        # exact (one letter per cell) or ambiguous on the cells the region cuts
        exact = deterministic or rng.random() < 0.5
        must = may if exact else cell_mask(grid, region, Approximation.INNER)
        masks[ap] = (must, may)
    atoms = {ap: (model.cell_predicate(must), model.cell_predicate(may))
             for ap, (must, may) in masks.items()}
    return ctx, grid, model, masks, atoms


def letters_at(masks, cell) -> list[dict[str, bool]]:
    values = [[True] if must[cell] else [False, True] if may[cell] else [False]
              for must, may in (masks[ap] for ap in APS)]
    return [dict(zip(APS, v, strict=True)) for v in itertools.product(*values)]


def edge_taken(aut: Automaton, q: int, letter) -> tuple[int, bool]:
    """The destination of q's edge on ``letter`` and whether it carries set 0."""
    (hit,) = [(dst, 0 in aut.edge_marks[q][i]) for i, (label, dst) in enumerate(aut.edges[q])
              if aut.bdd.let(letter, label) == aut.bdd.true]
    return hit


def explicit_product(ctx, grid, model, aut, masks, edges=True):
    """Allowed inputs and successors ``(state, good)`` of the explicit product. With
    ``edges`` a transition is good when its automaton edge is marked (Büchi) or unmarked
    (co-Büchi); else, on a state-based automaton, when it enters a state whose colour is
    even (marked for Büchi, unmarked for co-Büchi)."""
    buchi_kind = aut.acceptance.kind is AcceptanceKind.BUCHI

    def step(q, letter):
        if edges:
            dst, marked = edge_taken(aut, q, letter)
            return dst, marked == buchi_kind
        dst = aut.step(q, letter)
        return dst, (0 in aut.marks[dst]) == buchi_kind

    states = [(*c, q) for c in itertools.product(*(range(n) for n in grid.shape))
              for q in range(aut.num_states)]
    succ: dict = {}
    for t in ctx.values(model.transitions, [*model.x, model.u, *model.x_post]):
        cell, k, nxt = t[:2], t[2], t[3:]
        for q in range(aut.num_states):
            for lt in letters_at(masks, nxt):
                dst, good = step(q, lt)
                succ.setdefault(((*cell, q), k), set()).add(((*nxt, dst), good))
    allowed = {s: sorted(k for (s2, k) in succ if s2 == s) for s in states}
    return states, allowed, succ


def explicit_winning(states, allowed, succ, buchi_kind: bool) -> set:
    """νZ.μY (Büchi) or μY.νZ (co-Büchi) of CPre((good ∧ Z) ∨ Y), on explicit sets."""
    def cpre(z, y):
        return {s for s in states if any(
            all((g and t in z) or t in y for t, g in succ[(s, k)]) for k in allowed[s])}

    if buchi_kind:
        z = set(states)
        while True:
            y: set = set()
            while (nxt := cpre(z, y)) != y:
                y = nxt
            if y == z:
                return z
            z = y
    y = set()
    while True:
        z = set(states)
        while (nxt := cpre(z, y)) != z:
            z = nxt
        if z == y:
            return y
        y = z


def closed_loop(ctrl, state_vars, allowed, succ, winning):
    """The explicit closed loop's transitions (s, t, what succ says of them), after
    checking that the controller allows only admissible inputs, at every winning state,
    and that they stay in the winning region."""
    for s in winning:
        inputs = [k for (k,) in ctrl.allowed_inputs(dict(zip(state_vars, s, strict=True)))]
        assert inputs and set(inputs) <= set(allowed[s]), s
        for k in inputs:
            for t, mark in succ[(s, k)]:
                assert t in winning, (s, k, t)
                yield s, t, mark


def check_closed_loop(ctrl, state_vars, allowed, succ, winning, buchi_kind):
    """Inputs admissible, domain = winning, closed loop inside and accepting."""
    loop = nx.DiGraph()
    for s, t, good in closed_loop(ctrl, state_vars, allowed, succ, winning):
        loop.add_edge(s, t)
        loop[s][t].setdefault("bad", False)
        loop[s][t]["bad"] |= not good
    bad = [(s, t) for s, t, d in loop.edges(data=True) if d["bad"]]
    if buchi_kind:  # every cycle takes a good transition
        assert nx.is_directed_acyclic_graph(loop.edge_subgraph(bad))
    else:  # no cycle takes a bad one
        assert all(not nx.has_path(loop, t, s) for s, t in bad)


@pytest.mark.parametrize("deterministic", [False, True])
@pytest.mark.parametrize("buchi_kind", [True, False])
@pytest.mark.parametrize("seed", range(25))
def test_edge_games_match_explicit_and_state_based(seed, buchi_kind, deterministic):
    rng = random.Random(fresh(f"edge games {seed} {buchi_kind} {deterministic}"))
    aut = random_automaton(rng, buchi_kind)
    ctx, grid, model, masks, atoms = random_model(rng, deterministic)
    split = aut.state_based()
    (q,) = ctx.declare_block([("q", split.num_states)])
    prod = ProductAgent.build(model, aut, q, atoms)
    assert prod.edges is not None
    used = {c for c, e in enumerate(prod.edges.colours) if e != ctx.false}
    assert used <= ({0, 1} if buchi_kind else {1, 2})  # the cells' letters may miss one
    edged = prod.edges.product
    # the edge game on the automaton itself, against the explicit solver
    edge_game = Game(ctx, [edged.player()], [model.admissible])
    assert edge_game.deterministic == deterministic
    solve = edge_buchi if buchi_kind else edge_cobuchi
    ctrl = solve(edge_game, edged.accepting)
    states, allowed, succ = explicit_product(ctx, grid, model, aut, masks)
    expected = explicit_winning(states, allowed, succ, buchi_kind)
    assert set(ctx.values(ctrl.winning, list(edged.state))) == expected
    check_closed_loop(ctrl, edged.state, allowed, succ, expected, buchi_kind)
    # carried over to the split automaton: the state-based game's region, and a
    # controller whose closed loop on the explicit split product accepts
    game = Game(ctx, [prod.player()], [model.admissible])
    solved = solve_edges(game, prod)
    want = (buchi(game, prod.accepting) if buchi_kind
            else solve_cobuchi(game, prod.accepting)).winning
    assert solved.winning == want
    lifted = solved.strategy()
    assert lifted.domain() == want
    states, allowed, succ = explicit_product(ctx, grid, model, split, masks, edges=False)
    check_closed_loop(lifted, prod.state, allowed, succ, set(ctx.values(want, list(prod.state))),
                      buchi_kind)


def edge_specs() -> list[str]:
    """The shipped one-agent specs whose automaton games on edges keep."""
    out = []
    for path in sorted(SPECS.glob("*.toml")):
        problem = load_spec(path)
        if len(problem.agents) == 1 and not problem.barriers:
            ((_, aut),) = translate_tasks(problem, Clock(Reporter(None)), edges=True)
            if aut.transition_based:
                out.append(path.name)
    return out


@pytest.mark.parametrize("spec", edge_specs())
def test_one_agent_specs_same_cells_and_verified(spec):
    """A one-agent run of the proposed method on edges wins the same cells as the
    monolithic method (state-based automata, the conjunction's games), and its
    controller verifies."""
    problem = load_spec(SPECS / spec)
    run = synthesize(problem)
    base = synthesize(problem, method="monolithic")
    assert run.agents[0].edges is not None and base.agents[0].edges is None
    assert run.realizable == base.realizable
    if run.realizable:
        assert won_cells(run) == won_cells(base)
        assert verify(run).verified


def test_automaton_task_on_edges():
    """patrol-1-agent with its task given as the translator's transition-based automaton
    (as a spec's HOA file gives it): solved on the edges, the same cells as the formula's
    monolithic run, verified; two such agents split the automaton for the global game."""
    from mas_bdd.translate import translate

    problem = load_spec(SPECS / "patrol-1-agent.toml")
    (agent,) = problem.agents
    tb = for_games(translate(agent.formula, transition_based=True), edges=True)
    assert tb.transition_based
    given = dataclasses.replace(problem, agents=(dataclasses.replace(agent, automaton=tb),))
    run = synthesize(given)
    assert run.agents[0].edges is not None
    assert won_cells(run) == won_cells(synthesize(problem, method="monolithic"))
    assert verify(run).verified
    mono = synthesize(given, method="monolithic")
    assert mono.agents[0].edges is None and won_cells(mono) == won_cells(run)


def won_cells(result) -> int:
    """Cells won from every automaton state a run can start in there."""
    ctx, agent = result.ctx, result.agents[0]
    won = ctx.forall(~agent.initial_states() | result.controller.domain(), [agent.q])
    return ctx.count(won, list(agent.model.x))


def test_for_games_keeps_edges_where_splitting_adds_states():
    """Büchi, co-Büchi and parity edges of up to MAX_EDGE_COLOURS colours are kept where
    splitting adds states; a weak automaton (no split) is split, and so is every
    automaton without ``edges``."""
    from mas_bdd.automata.game_ready import MAX_EDGE_COLOURS, edge_colours
    from mas_bdd.translate import translate

    for text in ["GF a & GF b", "FG a", "FG a | FG b", "G(a -> F b)", "F a & G !b",
                 "GF a -> GF b", "(GF a & FG !b) | (GF b & FG !a)", "G F a & F G b",
                 "(GF a & FG b) | (GF c & FG d)"]:
        tb = translate(text, transition_based=True)
        aut = for_games(tb, edges=True)
        smaller = tb.transition_based and tb.state_based().num_states > tb.num_states
        few = tb.transition_based and max(c for out in edge_colours(tb) for c in out
                                          ) < MAX_EDGE_COLOURS
        assert aut.transition_based == (smaller and few), text
        assert not for_games(tb).transition_based
    kept = for_games(translate("(GF a & FG !b) | (GF b & FG !a)", transition_based=True),
                     edges=True)
    assert kept.transition_based and kept.acceptance.kind in (
        AcceptanceKind.PARITY_MIN_EVEN, AcceptanceKind.PARITY_MIN_ODD)
    many = translate("(GF a & FG b) | (GF c & FG d)", transition_based=True)
    assert max(c for out in edge_colours(many) for c in out) >= MAX_EDGE_COLOURS
    assert not for_games(many, edges=True).transition_based  # 5 colours: split


def random_parity_automaton(rng: random.Random) -> Automaton:
    """A deterministic complete min-even parity automaton over p, r with one colour on
    each edge, from a palette of 3 or 4 of the colours 0..6 (gaps, a least colour that
    may be odd), all of them used."""
    bdd = new_manager(APS)
    n = rng.randint(1, 4)
    palette = [0]
    while len({c % 2 for c in palette}) < 2:  # both parities, or the game is trivial
        palette = sorted(rng.sample(range(7), rng.randint(3, 4)))
    # uneven weights, and some states sinks of one colour, so that many games are lost
    # in part
    weights = [rng.uniform(0.1, 1) for _ in palette]
    while True:
        edges, marks = [], []
        for q in range(n):
            by: dict[tuple[int, int], object] = {}
            sink = rng.choice(palette) if n > 1 and rng.random() < 0.3 else None
            for lt in LETTERS:
                if sink is not None:
                    key = (q, sink)
                else:
                    key = (q if rng.random() < 0.3 else rng.randrange(n),
                           rng.choices(palette, weights)[0])
                by[key] = by.get(key, bdd.false) | bdd.cube(lt)
            edges.append([(label, dst) for (dst, _), label in by.items()])
            marks.append([frozenset({c}) for (_, c) in by])
        if {m for out in marks for m in out} == {frozenset({c}) for c in palette}:
            return Automaton(APS, bdd, n, 0, edges, Acceptance(
                AcceptanceKind.PARITY_MIN_EVEN, palette[-1] + 1), edge_marks=marks)


def explicit_parity(states, allowed, succ, safe) -> set:
    """The controller's winning states of the explicit product (``succ[(s, k)]``: the
    pairs (successor, colour)), by Zielonka's recursion on the game graph with a node
    per state (controller), per (state, input) (adversary) and per (state, input,
    successor, colour) (coloured, one successor); an unsafe or stuck state loses."""
    lose = ("lose",)
    owner, out, prio = {lose: 0}, {lose: [lose]}, {lose: 1}
    top = 1 + max(c for v in succ.values() for _, c in v)
    for s in states:
        owner[s], prio[s] = 0, top
        out[s] = [(s, k) for k in allowed[s]] if s in safe and allowed[s] else [lose]
        for k in allowed[s]:
            owner[(s, k)], prio[(s, k)] = 1, top
            out[(s, k)] = []
            for t, c in succ[(s, k)]:
                e = (s, k, t, c)
                owner[e], prio[e], out[e] = 0, c, [t]
                out[(s, k)].append(e)

    def attractor(player, target, nodes):
        a = set(target)
        changed = True
        while changed:
            changed = False
            for v in nodes - a:
                inside = [w for w in out[v] if w in nodes]
                if (any(w in a for w in inside) if owner[v] == player
                        else all(w in a for w in inside)):
                    a.add(v)
                    changed = True
        return a

    def solve(nodes):
        if not nodes:
            return set(), set()
        p = min(prio[v] for v in nodes)
        i = p % 2
        a = attractor(i, {v for v in nodes if prio[v] == p}, nodes)
        w = solve(nodes - a)
        if not w[1 - i]:
            return (nodes, set()) if i == 0 else (set(), nodes)
        b = attractor(1 - i, w[1 - i], nodes)
        w2 = list(solve(nodes - b))
        w2[1 - i] = w2[1 - i] | b
        return w2[0], w2[1]

    won, _ = solve(set(owner))
    return {s for s in states if s in won}


def check_parity_loop(ctrl, state_vars, allowed, succ, winning):
    """Inputs admissible, domain = winning, the closed loop stays inside, and no cycle of
    it has an odd least colour: no transition of odd colour c returns to its source
    through transitions of colour c or more."""
    loop = nx.MultiDiGraph()
    for s, t, c in closed_loop(ctrl, state_vars, allowed, succ, winning):
        loop.add_edge(s, t, colour=c)
    for c in {c for _, _, c in loop.edges(data="colour")}:
        if c % 2 == 1:
            high = nx.DiGraph([(s, t) for s, t, d in loop.edges(data="colour") if d >= c])
            for s, t, d in loop.edges(data="colour"):
                assert d != c or not nx.has_path(high, t, s), (s, t, c)


@pytest.mark.parametrize("deterministic", [False, True])
@pytest.mark.parametrize("seed", range(60))
def test_edge_parity_matches_zielonka_and_the_split_automaton(seed, deterministic):
    """Parity games on edges (3 or 4 colours of 0..6, some states unsafe in half the cases)
    against Zielonka's recursion on the explicit product, against the state-based parity
    game on the split automaton, and by the explicit closed loop of their controller."""
    from mas_bdd.synthesis.edge_games import edge_parity
    from mas_bdd.synthesis.parity import solve_parity

    rng = random.Random(fresh(f"edge parity {seed} {deterministic}"))
    aut = random_parity_automaton(rng)
    ctx, grid, model, masks, atoms = random_model(rng, deterministic)
    split = aut.state_based()
    (q,) = ctx.declare_block([("q", split.num_states)])
    prod = ProductAgent.build(model, aut, q, atoms)
    view = prod.edges
    assert view is not None
    edged = view.product
    cells = list(itertools.product(*(range(n) for n in grid.shape)))
    unsafe = set(rng.sample(cells, 2)) if seed % 2 else set()
    safe_cells = ctx.false
    for cell in cells:
        if cell not in unsafe:
            safe_cells |= ctx.eq(model.x[0], cell[0]) & ctx.eq(model.x[1], cell[1])
    edge_game = Game(ctx, [edged.player()], [model.admissible])
    ctrl = edge_parity(edge_game, view.colours, safe_cells)
    # the explicit product, each transition with the colour its letter's edge has
    states = [(*c, s) for c in cells for s in range(aut.num_states)]
    colours = edge_colours_of(aut)
    succ: dict = {}
    for t in ctx.values(model.transitions, [*model.x, model.u, *model.x_post]):
        cell, k, nxt = t[:2], t[2], t[3:]
        for s in range(aut.num_states):
            for lt in letters_at(masks, nxt):
                i = next(i for i, (label, _) in enumerate(aut.edges[s])
                         if aut.bdd.let(lt, label) == aut.bdd.true)
                succ.setdefault(((*cell, s), k), set()).add(
                    ((*nxt, aut.edges[s][i][1]), colours[s][i]))
    allowed = {s: sorted(k for (s2, k) in succ if s2 == s) for s in states}
    safe = {s for s in states if s[:2] not in unsafe}
    expected = explicit_parity(states, allowed, succ, safe)
    assert set(ctx.values(ctrl.winning, list(edged.state))) == expected
    check_parity_loop(ctrl, edged.state, allowed, succ, expected)
    # carried over to the split automaton: the state-based parity game's region
    game = Game(ctx, [prod.player()], [model.admissible])
    state_colour = split.min_even_colours()
    priority = [ctx.in_set(q, [s for s, c in enumerate(state_colour) if c == k])
                for k in range(max(state_colour) + 1)]
    want = solve_parity(game, priority, safe_cells).winning
    assert ctx.and_exists(ctrl.winning, view.origin, [edged.q]) == want
    if not unsafe:  # as a one-agent run solves it (two colours left: Büchi or co-Büchi)
        assert solve_edges(game, prod).winning == want


def edge_colours_of(aut: Automaton) -> list[list[int]]:
    """The generator's own colour of each edge (min-even: the mark)."""
    return [[min(m) for m in out] for out in aut.edge_marks]


@pytest.mark.parametrize("task", [
    "((G F a & F G !b) | (G F b & F G !a)) & G !(obs1 | obs2)",
    "(G F a -> G F b) & G !(obs1 | obs2) & F G !obs2",
])
def test_one_agent_parity_task_on_edges(task):
    """A parity task (three colours) of one agent: the proposed run plays the parity game
    on the edges of the transition-based automaton (2 or 3 states against 4 to 7 split),
    wins the same cells as the monolithic run on the state-based automaton, and its
    controller verifies."""
    problem = load_spec(SPECS / "patrol-1-agent.toml")
    (agent,) = problem.agents
    given = dataclasses.replace(problem, agents=(dataclasses.replace(agent, formula=task),))
    run = synthesize(given)
    edges = run.agents[0].edges
    assert edges is not None
    assert sum(e != run.ctx.false for e in edges.colours) >= 3
    base = synthesize(given, method="monolithic")
    assert base.agents[0].edges is None
    assert run.realizable == base.realizable
    assert won_cells(run) == won_cells(base) > 0
    assert verify(run).verified
