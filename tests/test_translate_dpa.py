"""The full-LTL parity translator against the lasso semantics of LTL, plus shape checks."""

import random

import pytest
from lassos import random_lasso
from seeds import fresh

from mas_bdd.automata import AcceptanceKind
from mas_bdd.ltl import (
    FALSE,
    TRUE,
    Formula,
    Op,
    holds_on_lasso,
    neg,
    nnf,
    parse,
    random_formula,
    simplify,
)
from mas_bdd.translate.dpa import translate_dpa
from mas_bdd.translate.dpa_af import AfEngine
from mas_bdd.translate.dpa_reduce import reduce_colours

ATOMS = ["a", "b", "c", "d"]




def check_shape(aut, f):
    assert aut.is_deterministic() and aut.is_complete(), f
    assert aut.aps == tuple(sorted(f.atoms()))
    kind = aut.acceptance.kind
    if kind in (AcceptanceKind.PARITY_MIN_EVEN, AcceptanceKind.PARITY_MIN_ODD):
        assert all(len(m) == 1 for m in aut.marks), f  # one colour per state
        used = set().union(*aut.marks)
        assert min(used) == 0 and used == set(range(aut.acceptance.num_sets)), f
    else:
        assert kind in (AcceptanceKind.BUCHI, AcceptanceKind.COBUCHI, AcceptanceKind.ALL), f
    for out in aut.edges:  # one edge per destination
        assert len({d for _, d in out}) == len(out)


def check_against_semantics(f, rng, atoms, lassos):
    aut = translate_dpa(f)
    check_shape(aut, f)
    for _ in range(lassos):
        prefix, loop = random_lasso(rng, atoms)
        expected = holds_on_lasso(f, prefix, loop)
        assert aut.accepts_lasso(prefix, loop) == expected, (str(f), prefix, loop)
        q = aut.initial  # the state reached after the prefix is named by a residual
        for letter in prefix:
            q = aut.step(q, letter)
        residual = parse(aut.state_names[q])
        assert holds_on_lasso(residual, [], loop) == expected, (str(f), prefix, loop)
    return aut


@pytest.mark.parametrize("seed", range(6))
def test_random_formulas_and_negations(seed):
    """6 x 45 formulas x 2 (with negation) x 10 lassos = 5,400 (formula, lasso) pairs."""
    rng = random.Random(fresh(1000 + seed))
    for _ in range(45):
        atoms = ATOMS[: rng.randint(3, 4)]
        f = random_formula(rng, rng.randint(1, 15), atoms)
        for g in (f, neg(f)):
            check_against_semantics(g, rng, atoms, lassos=10)


def test_small_sweep_of_size_15_formulas():
    rng = random.Random(fresh(77))
    for _ in range(15):
        f = random_formula(rng, 15, ATOMS)
        check_against_semantics(f, rng, ATOMS, lassos=8)


@pytest.mark.parametrize("text", [
    "GF a", "FG a", "GF a -> GF b", "(GF a -> GF b) & (GF c -> GF d)", "FG a | GF b",
    "G(a -> X(b U c))", "a U (b R c)", "G(a M b) | F(c W d)", "X X !a", "true", "false",
    "GF(a & X b) <-> FG c", "(a U b) xor G F c", "F(a & G !b)",
    "F(a xor F b) <-> G(c xor X d)", "(a xor G F b) xor (F G c <-> (d W a))",
    "G(a <-> F b) & F(a xor G c)", "!(X a <-> X !a) U (b xor (G c <-> true))",
])
def test_typical_formulas(text):
    f = parse(text)
    rng = random.Random(fresh(text))
    for g in (f, neg(f)):
        check_against_semantics(g, rng, ATOMS, lassos=60)


@pytest.mark.parametrize("text, bound, kinds", [
    ("GF a & GF b", 3, {AcceptanceKind.BUCHI}),  # state-based Büchi needs 3
    ("FG a | FG b", 3, {AcceptanceKind.COBUCHI}),
    ("G(a -> F b) & G(c -> F d)", 6, {AcceptanceKind.BUCHI}),  # product of two
    ("F(a & G !b) | F(c & G !d)", 6, {AcceptanceKind.COBUCHI}),  # its dual
    ("FG a", 2, {AcceptanceKind.COBUCHI}),
    ("G(a -> F b)", 3, {AcceptanceKind.BUCHI}),
    ("GF a -> GF b", 4, {AcceptanceKind.PARITY_MIN_EVEN, AcceptanceKind.PARITY_MIN_ODD}),
    ("GF a", 2, {AcceptanceKind.BUCHI}),
    ("F a", 2, {AcceptanceKind.BUCHI}),
    ("G a", 2, {AcceptanceKind.BUCHI}),
    ("true", 1, {AcceptanceKind.ALL}),
    ("false", 1, {AcceptanceKind.BUCHI}),
    ("a | !a", 1, {AcceptanceKind.ALL}),
])
def test_state_counts_and_acceptance(text, bound, kinds):
    aut = translate_dpa(parse(text))
    assert aut.num_states <= bound, (text, aut.num_states)
    assert aut.acceptance.kind in kinds, (text, aut.acceptance)


@pytest.mark.parametrize("op", ["&", "|"])
def test_products_of_random_operands(op):
    """Conjunctions and disjunctions of random operands (the `dpa_product` path)."""
    rng = random.Random(fresh(ord(op)))
    for _ in range(25):
        parts = [random_formula(rng, rng.randint(3, 7), ATOMS) for _ in range(rng.randint(2, 3))]
        f = parse(f" {op} ".join(f"({p})" for p in parts))
        check_against_semantics(f, rng, ATOMS, lassos=10)


def test_a_formula_and_its_dual_are_one_variable():
    """Atoms and their duals are complements, so `F a & G !a` is false as a BDD."""
    e = AfEngine(ATOMS)
    for text, dual in [("F a", "G !a"), ("a U b", "!a R !b"), ("X(a & F b)", "X(!a | G !b)"),
                       ("F(a xor b)", "G(a <-> b)"), ("a M X c", "!a W X !c")]:
        f, g = parse(text), parse(dual)
        assert e.dual(f) == g and e.dual(g) == f
        assert e.encode(g) == ~e.encode(f), text
    assert e.encode(parse("F a & G !a")) == e.false
    assert e.encode(parse("(F a xor b) <-> (G !a <-> b)")) == e.true


def test_substitution_reads_negated_atoms_as_their_duals():
    """m = F a xor G b read as a negation normal form is (F a & F !b) | (G !a & G b)."""
    e = AfEngine(ATOMS)
    m = e.encode(parse("F a xor G b"))
    assert sorted(map(str, e.literals(m))) == ["F !b", "F a", "G !a", "G b"]
    image = {"F a": "c", "F !b": "d", "G !a": "!c", "G b": "!d"}
    got = e.substitute(m, lambda t: e.encode(parse(image[str(t)])))
    assert got == e.encode(parse("c & d | !c & !d"))


def test_parity_needs_three_colours_for_streett_pair():
    aut = translate_dpa(parse("GF a -> GF b"))
    assert aut.acceptance.num_sets == 3


def test_reduce_colours_keeps_cycle_parities():
    # 0 -> 1 -> 0 with colours 5, 8; self-loop on 1; 2 is transient into 0.
    succ = [[1], [0, 1], [0]]
    new = reduce_colours(succ, [5, 8, 3])
    assert new[0] % 2 == 1 and new[1] % 2 == 0 and new[0] < new[1]
    assert sorted(set(new)) == [1, 2]


def test_operators_all_covered():
    rng = random.Random(fresh(5))
    for op in (Op.X, Op.F, Op.G, Op.U, Op.R, Op.W, Op.M):
        ops = {op, Op.AND, Op.OR, Op.NOT}
        for _ in range(5):
            f = random_formula(rng, 9, ATOMS[:3], ops)
            check_against_semantics(f, rng, ATOMS[:3], lassos=10)


def _af(f, letter):
    """The after function on an explicit letter, by its textbook rules, as a formula."""
    op, args = f.op, f.args
    if op is Op.TRUE or op is Op.FALSE:
        return f
    if op is Op.AP:
        return TRUE if f.name in letter else FALSE
    if op is Op.X:
        return args[0]
    if op is Op.NOT:
        return Formula(Op.NOT, (_af(args[0], letter),))
    if op is Op.F or op is Op.G:
        return Formula(Op.OR if op is Op.F else Op.AND, (_af(args[0], letter), f))
    a, b = _af(args[0], letter), _af(args[1], letter)
    if op is Op.U or op is Op.W:
        return Formula(Op.OR, (b, Formula(Op.AND, (a, f))))
    if op is Op.R or op is Op.M:
        return Formula(Op.AND, (b, Formula(Op.OR, (a, f))))
    return Formula(op, (a, b))  # & | xor <->


def _step_explicit(e, u, letter):
    """af(u, letter): each temporal atom t of the obligation u replaced by af(t, letter)."""
    support = e.mgr.support(u)
    if not support:
        return u
    return e.mgr.let({v: e.encode(_af(e.atom_of[v], letter)) for v in support}, u)


def test_symbolic_steps_equal_letter_by_letter_steps():
    """`AfEngine.row` (one substitution with the letter symbolic, read off the BDD) equals
    substituting af(t, letter) letter by letter by the textbook rules (`_af`), on random
    obligations and their successors, also when only some atoms occur (letter variables
    skipped)."""
    rng = random.Random(fresh(16))
    for _ in range(60):
        atoms = ATOMS[:rng.randint(1, 4)]
        f = nnf(random_formula(rng, rng.randint(3, 12), atoms), keep_xor=True)
        e = AfEngine(ATOMS)
        todo, seen = [e.encode(simplify(f))], set()
        while todo and len(seen) < 30:
            u = todo.pop()
            if u in seen:
                continue
            seen.add(u)
            row = e.row(u)
            assert row == [_step_explicit(e, u, letter) for letter in e.letters], f
            todo.extend(row)


def test_edge_labels_put_each_letter_on_its_successor():
    """`dpa._automaton` builds all of a state's edge labels in one walk over the letters'
    bits (`_labels`, halves shared between states): on random explicit automata over up
    to 5 atoms, each letter's minterm lies in exactly one edge of each state, that edge
    goes to the letter's successor and carries the mark of its colour (one mark per
    colour), and equal (destination, colour) pairs share one edge."""
    from mas_bdd.translate.dpa import _automaton

    rng = random.Random(fresh(17))
    for _ in range(60):
        aps = tuple(ATOMS[:rng.randint(1, 4)]) + (("e",) if rng.random() < 0.3 else ())
        n, letters = rng.randint(1, 6), 2 ** len(aps)
        succ = [[rng.randrange(n) for _ in range(letters)] for _ in range(n)]
        # a column of one value at times, so that bits go unread
        for row in succ:
            if rng.random() < 0.5:
                bit = 1 << rng.randrange(len(aps))
                for li in range(letters):
                    row[li] = row[li & ~bit]
        colour = [[rng.choice((0, 1, 2)) for _ in range(letters)] for _ in range(n)]
        for tb in (True, False):
            cols = colour if tb else [[row[0]] * letters for row in colour]
            aut = _automaton(aps, succ, cols, [str(q) for q in range(n)], tb)
            if aut.state_names in (("true",), ("false",)):  # universal or empty: collapsed
                continue
            mark_of: dict[int, frozenset] = {}
            for q in range(n):
                pairs = list(zip(succ[q], cols[q], strict=True))
                assert len(aut.edges[q]) == len(set(pairs) if tb else {d for d, _ in pairs})
                for li in range(letters):
                    minterm = {p: bool(li >> k & 1) for k, p in enumerate(aps)}
                    hits = [k for k, (label, _) in enumerate(aut.edges[q])
                            if aut.bdd.let(minterm, label) == aut.bdd.true]
                    assert len(hits) == 1
                    k = hits[0]
                    assert aut.edges[q][k][1] == succ[q][li]
                    mark = aut.edge_marks[q][k] if tb else aut.marks[q]
                    assert mark_of.setdefault(cols[q][li], mark) == mark
