"""The native translator against the lasso semantics of LTL, plus small structural checks."""

import random
from dataclasses import replace

import pytest
from lassos import random_lasso
from seeds import fresh

from mas_bdd.automata import AcceptanceKind
from mas_bdd.ltl import (
    LTLSyntaxError,
    Op,
    conj,
    disj,
    holds_on_lasso,
    is_safety_cosafety_combination,
    neg,
    parse,
    random_formula,
)
from mas_bdd.translate import BACKENDS, TranslationError, translate
from mas_bdd.translate.spot import spot_available

SAFE_OPS = {Op.AND, Op.OR, Op.X, Op.G, Op.R, Op.W}
COSAFE_OPS = {Op.AND, Op.OR, Op.X, Op.F, Op.U, Op.M}




def filtered_formula(rng, atoms):
    """A random formula over all operators, kept only if it lies in the fragment."""
    while True:
        f = random_formula(rng, rng.randint(2, 12), atoms)
        if is_safety_cosafety_combination(f):
            return f


def grammar_formula(rng, atoms):
    """A random Boolean combination of random safe and co-safe formulas."""
    parts = [
        random_formula(rng, rng.randint(1, 6), atoms, rng.choice([SAFE_OPS, COSAFE_OPS]))
        for _ in range(rng.randint(1, 3))
    ]
    parts = [neg(p) if rng.random() < 0.3 else p for p in parts]
    f = parts[0]
    for p in parts[1:]:
        f = conj(f, p) if rng.random() < 0.5 else disj(f, p)
    return f


def check_against_semantics(f, rng, atoms, lassos):
    """Translate f; check the automaton's shape, its verdicts and its state names."""
    aut = translate(f)
    assert aut.is_deterministic() and aut.is_complete() and aut.is_weak(), f
    assert aut.aps == tuple(sorted(f.atoms()))
    assert aut.acceptance.kind in (AcceptanceKind.BUCHI, AcceptanceKind.ALL)
    for _ in range(lassos):
        prefix, loop = random_lasso(rng, atoms)
        expected = holds_on_lasso(f, prefix, loop)
        assert aut.accepts_lasso(prefix, loop) == expected, (str(f), prefix, loop)
        # The state reached after the prefix is named by the obligation left for the rest.
        q = aut.initial
        for letter in prefix:
            q = aut.step(q, letter)
        residual = parse(aut.state_names[q])
        assert holds_on_lasso(residual, [], loop) == expected, (str(f), prefix, loop)
    return aut


@pytest.mark.parametrize("seed", range(8))
def test_filtered_random_formulas_and_negations(seed):
    rng = random.Random(fresh(seed))
    for _ in range(25):
        atoms = ["a", "b", "c", "d"][: rng.randint(2, 4)]
        f = filtered_formula(rng, atoms)
        check_against_semantics(f, rng, atoms, lassos=4)
        check_against_semantics(neg(f), rng, atoms, lassos=4)


@pytest.mark.parametrize("seed", range(4))
def test_grammar_random_formulas_and_negations(seed):
    rng = random.Random(fresh(100 + seed))
    for _ in range(25):
        atoms = ["p", "q", "r"][: rng.randint(2, 3)]
        f = grammar_formula(rng, atoms)
        assert is_safety_cosafety_combination(f)
        check_against_semantics(f, rng, atoms, lassos=4)
        check_against_semantics(neg(f), rng, atoms, lassos=4)


EXAMPLES = [
    "F t & G !(o1 | o2)",
    "F(a & F b) & G !o",
    "!o U t",
    "G(a -> X b)",
    "(F a) | (G b)",
    "F a & F b & G !c",
    "(a W b) & X X c",
    "a M (b | X c)",
    "F(a & X X b) | G(a -> X !b)",
    "a <-> F b",
    "X a xor G b",
    "true",
    "false",
]


@pytest.mark.parametrize("text", EXAMPLES)
def test_examples_against_semantics(text):
    f = parse(text)
    atoms = sorted(f.atoms()) or ["a"]
    rng = random.Random(fresh(text))
    check_against_semantics(f, rng, atoms, lassos=60)
    check_against_semantics(neg(f), rng, atoms, lassos=60)


def test_reach_while_avoiding_has_three_states():
    aut = translate("F t & G !(o1 | o2)")
    assert aut.num_states <= 3
    assert aut.aps == ("o1", "o2", "t")
    assert aut.state_names[aut.initial] == "F t & G(!o1 & !o2)"


def test_invariant_has_a_state_and_a_sink():
    aut = translate("G !o")
    assert aut.num_states == 2
    assert aut.accepting_states() == {aut.initial}
    sink = 1 - aut.initial
    assert aut.edges[sink] == ((aut.bdd.true, sink),)
    assert aut.state_names[sink] == "false"


def test_until_keeps_explicit_true_and_false_sinks():
    aut = translate("!o U t")
    assert aut.num_states == 3
    names = set(aut.state_names)
    assert names == {"!o U t", "true", "false"}
    true_state = aut.state_names.index("true")
    assert aut.accepting_states() == {true_state}


def test_labels_partition_true_with_one_edge_per_destination():
    aut = translate("F(a & F b) & G !o")
    for out in aut.edges:
        destinations = [dst for _, dst in out]
        assert len(destinations) == len(set(destinations))


def test_universal_and_empty_languages():
    everything = translate("G(a | !a)")
    assert everything.acceptance.kind is AcceptanceKind.ALL and everything.num_states == 1
    nothing = translate("F(a & !a)")
    assert nothing.num_states == 1 and nothing.accepting_states() == frozenset()
    assert not nothing.accepts_lasso([], [frozenset({"a"})])


@pytest.mark.parametrize("text", ["G F a", "F G a", "G(a -> F b)", "a U G b", "G(a U b)"])
def test_formulas_outside_the_fragment_go_to_the_parity_construction(text):
    aut = translate(text)
    assert aut.is_deterministic() and aut.is_complete()
    assert aut.acceptance.kind is not AcceptanceKind.ALL or aut.num_states == 1
    f = parse(text)
    rng = random.Random(fresh(text))
    def word(lo: int) -> list[frozenset[str]]:
        return [frozenset(x for x in "ab" if rng.random() < 0.5)
                for _ in range(rng.randint(lo, 3))]

    for _ in range(50):
        prefix, loop = word(0), word(1)
        assert aut.accepts_lasso(prefix, loop) == holds_on_lasso(f, prefix, loop)


def test_formulas_that_simplify_into_the_fragment_are_accepted():
    aut = translate("G F true & F a")
    assert aut.accepts_lasso([], [frozenset({"a"})])


SPOT_MISSING = not spot_available()  # whether `import spot` fails


def test_backends():
    assert BACKENDS == ("native", "spot", "auto")
    auto = translate("F a", backend="auto")
    assert auto.accepts_lasso([frozenset()], [frozenset({"a"})])
    with pytest.raises(ValueError, match="native, spot, auto"):
        translate("F a", backend="ltl3ba")
    if SPOT_MISSING:
        with pytest.raises(TranslationError, match="spot"):
            translate("F a", backend="spot")
    else:
        spot = translate("F a", backend="spot")
        assert spot.accepts_lasso([frozenset()], [frozenset({"a"})])


@pytest.mark.skipif(not SPOT_MISSING, reason="Spot is installed")
def test_spot_backend_says_spot_is_not_importable():
    with pytest.raises(TranslationError, match="import spot"):
        translate("F a", backend="spot")


def test_text_input_is_parsed():
    assert translate("F a").num_states == translate(parse("F a")).num_states
    with pytest.raises(LTLSyntaxError):
        translate("F (a")


@pytest.mark.parametrize("text", EXAMPLES[:9])
def test_examples_are_minimal(text):
    """Any two states are told apart by some lasso run from each of them."""
    aut = translate(text)
    rng = random.Random(fresh(text))
    lassos = [random_lasso(rng, aut.aps) for _ in range(1500)]
    verdicts = {
        tuple(replace(aut, initial=q).accepts_lasso(p, loop) for p, loop in lassos)
        for q in range(aut.num_states)
    }
    assert len(verdicts) == aut.num_states


def test_transient_states_merge_with_equivalent_ones():
    # `a R G a` is transient here but equivalent to `G a`, which lies on a cycle.
    assert translate("X X (a R G a)").num_states == translate("X X G a").num_states == 4


def test_explore_rows_equal_label_minterms():
    """The per-letter rows of `explore` (read off its split, what `minimize` compares) put
    each destination on exactly the letters of its label's minterms, on random progression
    structures."""
    from mas_bdd.automata import new_manager
    from mas_bdd.ltl import is_safety_cosafety_combination, nnf, simplify
    from mas_bdd.translate.progression import explore

    rng = random.Random(fresh(1601))
    done = 0
    while done < 40:
        f = random_formula(rng, rng.randint(3, 12), ("a", "b", "c", "d"))
        g = simplify(nnf(f))
        aps = tuple(sorted(f.atoms()))
        if not aps or not is_safety_cosafety_combination(g):
            continue
        s = explore(g, aps, new_manager(aps), 50_000)
        names = sorted(aps)
        assert s.rows is not None, f
        for out, row in zip(s.edges, s.rows, strict=True):
            for d, label in out.items():
                for letter in label.bdd.pick_iter(label, care_vars=names):
                    li = sum(1 << k for k, v in enumerate(names) if letter[v])
                    assert row[li] == d, f
        done += 1


def test_quotient_flags_equal_the_lasso_test():
    """The quotient's SCC flags read off the merged states' flags (`quotient_flags`) equal
    deciding each SCC of the quotient by a lasso again (`weak_flags`), on random formulas
    of the safety/co-safety fragment."""
    from mas_bdd.automata import new_manager
    from mas_bdd.ltl import is_safety_cosafety_combination, nnf, simplify
    from mas_bdd.translate.minimize import minimize_blocks, quotient_flags
    from mas_bdd.translate.progression import explore
    from mas_bdd.translate.weak import weak_flags

    rng = random.Random(fresh(1602))
    done = 0
    while done < 80:
        f = random_formula(rng, rng.randint(3, 14), ("a", "b", "c"))
        g = simplify(nnf(f))
        aps = tuple(sorted(f.atoms()))
        if not is_safety_cosafety_combination(g):
            continue
        labels = new_manager(aps)
        s = explore(g, aps, labels, 50_000)
        first = weak_flags(s, g, labels)
        quotient, block = minimize_blocks(s, first)
        assert quotient_flags(s, first, quotient, block) == weak_flags(quotient, g, labels), f
        done += 1


def _distinct_pairs(s, flags):
    """The oracle for `minimize_blocks`: p, q accept different languages iff from (p, q)
    the product of the weak structure with itself reaches a pair that lies on a product
    cycle and whose components have different flags (every product cycle stays inside one
    SCC of each component). Quadratic, so only for small structures."""
    from mas_bdd.automata.digraph import cyclic, reachable, reverse, sccs

    n = len(s.edges)
    pairs = [(p, q) for p in range(n) for q in range(n)]
    number = {pair: k for k, pair in enumerate(pairs)}
    after = [[number[(dp, dq)] for dp, lp in s.edges[p].items()
              for dq, lq in s.edges[q].items() if lp & lq != lp.bdd.false]
             for p, q in pairs]
    bad = set()
    for comp in sccs(after):
        p, q = pairs[comp[0]]
        if flags[p] != flags[q] and cyclic(after, comp):
            bad.update(comp)
    return {pairs[k] for k in reachable(reverse(after), bad)}


@pytest.mark.parametrize("with_rows", [True, False])
def test_minimize_merges_exactly_the_language_equivalent_states(with_rows):
    """`minimize_blocks` (Löding's colouring and Moore's refinement, on per-letter rows or
    on labels) puts two states in one class iff the product oracle finds no word that
    tells them apart, on the progression structures of random fragment formulas."""
    from mas_bdd.automata import new_manager
    from mas_bdd.ltl import nnf, simplify
    from mas_bdd.translate.minimize import minimize_blocks
    from mas_bdd.translate.progression import explore
    from mas_bdd.translate.weak import weak_flags

    rng = random.Random(fresh(1603 + with_rows))
    done = merged = 0
    while done < 150:
        f = random_formula(rng, rng.randint(3, 16), ("a", "b", "c"))
        g = simplify(nnf(f))
        aps = tuple(sorted(f.atoms()))
        if not aps or not is_safety_cosafety_combination(g):
            continue
        labels = new_manager(aps)
        s = explore(g, aps, labels, 50_000)
        if not with_rows:
            s = replace(s, rows=None)
        flags = weak_flags(s, g, labels)
        _, block = minimize_blocks(s, flags)
        distinct = _distinct_pairs(s, flags)
        n = len(s.edges)
        for p in range(n):
            for q in range(n):
                assert (block[p] == block[q]) == ((p, q) not in distinct), (f, p, q)
        merged += len(set(block)) < n
        done += 1
    assert merged > 10  # the structures are not all minimal already


def test_exponential_obligations_are_refused_by_their_state_count():
    """`(o1 & X p1) | … | (on & X pn)` needs 2^n + 2 states: beyond MAX_STATES a
    TranslationError names the limit (it used to run until memory ran out)."""
    from mas_bdd.translate.dpa import MAX_STATES

    text = " | ".join(f"(o{i} & X p{i})" for i in range(10))
    assert translate(text).num_states == 2**10 + 2
    wide = " | ".join(f"(o{i} & X p{i})" for i in range(17))  # 131,074 states
    with pytest.raises(TranslationError, match=f"more than {MAX_STATES:,} states"):
        translate(wide)


def test_scratch_bdds_beyond_their_cap_are_a_translation_error(monkeypatch):
    """A formula whose obligations are exponential BDDs (here the successor of the
    initial state, with letters above obligations) fails at the scratch managers' cap with
    a TranslationError, not by taking the machine's memory."""
    from mas_bdd.automata import BACKEND, bdd

    if BACKEND != "dd.cudd":
        pytest.skip("the cap is CUDD's")
    monkeypatch.setattr(bdd, "SCRATCH_MEMORY", 2**25)
    text = " | ".join(f"(o{i} & X p{i})" for i in range(40))
    with pytest.raises(TranslationError, match="outgrew the 32 MiB"):
        translate(text)


def test_automata_do_not_depend_on_the_interpreters_hashing():
    """The same formula gives the same HOA text (states, labels and names) in interpreters
    with different string hashing (`PYTHONHASHSEED`): walking BDD supports in set order
    used to declare the obligations' variables, and so name the states, differently."""
    import os
    import subprocess
    import sys

    formulas = ["G F G c <-> F(!b & c M (F d -> a))", "X !X((d M b) M !d -> c M F X a)",
                "a | X(F d R !(d | b) | G X X b)", "G(a -> F b) & F G (c | X d)"]
    code = ("import sys\nfrom mas_bdd.automata import to_hoa\n"
            "from mas_bdd.translate import translate\n"
            "for t in sys.argv[1:]:\n"
            "    print(to_hoa(translate(t)), to_hoa(translate(t, transition_based=True)))\n")
    outputs = set()
    for seed in ("1", "2", "3"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out = subprocess.run([sys.executable, "-c", code, *formulas], env=env, check=True,
                             capture_output=True, text=True).stdout
        outputs.add(out)
    assert len(outputs) == 1


def test_the_process_wide_caches_change_no_automaton(monkeypatch):
    """The rewrites the translator keeps for the whole process (`dpa_af.trim`) are pure
    functions of formulas: each formula's automaton is the same with them emptied before
    every translation and with them shared by all, translated in the other order."""
    from mas_bdd.automata import to_hoa
    from mas_bdd.translate import dpa_af

    rng = random.Random(fresh("process-wide caches"))
    texts = [str(random_formula(rng, 12, ["a", "b", "c"])) for _ in range(40)]
    shared = {t: to_hoa(translate(t)) for t in reversed(texts)}
    monkeypatch.setattr(dpa_af, "CACHE_LIMIT", 0)  # every translation starts empty
    for t in texts:
        assert to_hoa(translate(t)) == shared[t], t
