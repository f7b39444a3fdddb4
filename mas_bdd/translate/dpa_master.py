"""The Master Theorem's ingredients: the substitutions φ[X]ν, φ[Y]μ and the guessed jumps.

Helper of `dpa`. Following Esparza, Křetínský, Sickert ("One theorem to rule them all: a
unified translation of LTL into ω-automata", LICS 2018, Sect. 4), for an NNF formula φ, a
set X of its μ-subformulas (F, U, M) and a set Y of its ν-subformulas (G, R, W):

* φ[X]ν (a ν-formula: only G, R, W, X) replaces each μ-subformula ψ outside X by false and
  each one inside X by its weak version: F a -> true, a U b -> a' W b', a M b -> a' R b';
* φ[Y]μ (a μ-formula: only F, U, M, X) replaces each ν-subformula ψ inside Y by true and each
  one outside Y by its strong version: G a -> false, a W b -> a' U b', a R b -> a' M b'.

Master Theorem: w ⊨ φ iff for some X, Y
  (1) w_i ⊨ af(φ, w_0..w_{i-1})[X]ν for some i,
  (2) w ⊨ GF(ψ[Y]μ) for every ψ in X,
  (3) w ⊨ FG(ψ[X]ν) for every ψ in Y;
and X = {μ-subformulas holding infinitely often}, Y = {ν-subformulas holding almost always}
satisfy (1) for all large i. So a limit-deterministic automaton can follow m_i = af(φ, w_0i)
deterministically and, at a guessed time i, jump to checking the safety obligation
S = m_i[X]ν & AND_{ψ in Y} G(ψ[X]ν) (a ν-formula: it fails iff af reaches false) together with
the Büchi obligations GF(ψ[Y]μ), ψ in X (μ-formulas: met when af reaches true).

Only X, Y over subformulas of the atoms m_i depends on are guessed: the checks made are then
a subset of those for the "true" X, Y, and any guess that passes them proves w_i ⊨ m_i by the
theorem applied to m_i, hence w ⊨ φ. Of those, Y ranges only over ν-formulas inside the
formulas of X (see `Jumps._guesses`), and guesses with equal monitors share one component.

Formulas here keep `xor` and `<->` (`nnf(f, keep_xor=True)`, see `dpa_af`). The theorem is
about negation normal forms, so `x xor y` counts as (x & dual y) | (dual x & y) and `x <-> y`
as (x & y) | (dual x & dual y) (`closure`, `nu_of`, `mu_of`), with the operands in both
polarities. An obligation, a BDD, is read as the negation normal form of its Shannon
expansion, an atom it depends on negatively standing for the atom's dual
(`AfEngine.literals`, `AfEngine.substitute`). Both directions of the theorem hold for any
negation normal form equivalent to m_i: soundness as above, and completeness because w_i ⊨ ψ
implies w_i ⊨ ψ[X]ν once X holds every μ-subformula that is true somewhere in w_i, which for
large i (finitely many formulas occur) are those true infinitely often.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from itertools import combinations
from typing import Any, NamedTuple

from .._compiled import checkpoint
from ..ltl import FALSE, TRUE, Formula, Op, conj, disj, simplify
from .dpa_af import MU, NU, AfEngine, trim

__all__ = ["Component", "Jumps", "closure", "includes", "mu_of", "nu_of"]

Dual = Callable[[Formula], Formula]
"""The normal form of a formula's negation (`AfEngine.dual`)."""

_WEAK = {Op.U: Op.W, Op.M: Op.R}
_STRONG = {Op.W: Op.U, Op.R: Op.M}


def _expand(f: Formula, dual: Dual) -> Formula:
    """f = x xor y or x <-> y as a disjunction of two cases, with x and y in both
    polarities."""
    x, y = f.args
    if f.op is Op.XOR:
        return disj(conj(x, dual(y)), conj(dual(x), y))
    return disj(conj(x, y), conj(dual(x), dual(y)))


def closure(f: Formula, dual: Dual) -> set[Formula]:
    """The subformulas of f's negation normal form with `xor`/`<->` expanded (`_expand`):
    their operands occur in both polarities, and `!g` for a non-atom g stands for dual(g).
    There are at most twice as many as f has."""
    out: set[Formula] = set()
    stack = [f]
    while stack:
        g = stack.pop()
        if g in out:
            continue
        if g.op is Op.NOT and g.args[0].op is not Op.AP:
            stack.append(dual(g.args[0]))
            continue
        out.add(g)
        stack.extend(g.args)
        if g.op is Op.XOR or g.op is Op.EQUIV:
            stack.extend(dual(a) for a in g.args)
    return out


def nu_of(f: Formula, xs: frozenset[Formula], dual: Dual,
          memo: dict[tuple[Formula, frozenset[Formula]], Formula] | None = None) -> Formula:
    """f[X]ν (unsimplified), of f's negation normal form as in `closure`; `memo` (keyed by
    subformula and xs) may be shared between calls with the same `dual`."""
    return _memoised(_nu, f, xs, dual, memo)


def _memoised(rule: Callable[[Formula, frozenset[Formula], Dual, dict], Formula],
              f: Formula, xs: frozenset[Formula], dual: Dual, memo: dict | None) -> Formula:
    """``rule(f, xs, …)`` looked up in, or else added to, ``memo`` (atoms are their own)."""
    if not f.args:
        return f
    if memo is None:
        memo = {}
    key = (f, xs)
    got = memo.get(key)
    if got is None:
        got = memo[key] = rule(f, xs, dual, memo)
    return got


def _nu(f: Formula, xs: frozenset[Formula], dual: Dual, memo: dict) -> Formula:
    op = f.op
    if op is Op.NOT:
        return f if f.args[0].op is Op.AP else nu_of(dual(f.args[0]), xs, dual, memo)
    if op is Op.XOR or op is Op.EQUIV:
        return nu_of(_expand(f, dual), xs, dual, memo)
    if op in MU:
        if f not in xs:
            return FALSE
        if op is Op.F:
            return TRUE
        return Formula(_WEAK[op], tuple(nu_of(a, xs, dual, memo) for a in f.args))
    return _rebuilt(f, tuple(nu_of(a, xs, dual, memo) for a in f.args))


def mu_of(f: Formula, ys: frozenset[Formula], dual: Dual,
          memo: dict[tuple[Formula, frozenset[Formula]], Formula] | None = None) -> Formula:
    """f[Y]μ (unsimplified), of f's negation normal form as in `closure`; `memo` as for
    `nu_of`."""
    return _memoised(_mu, f, ys, dual, memo)


def _mu(f: Formula, ys: frozenset[Formula], dual: Dual, memo: dict) -> Formula:
    op = f.op
    if op is Op.NOT:
        return f if f.args[0].op is Op.AP else mu_of(dual(f.args[0]), ys, dual, memo)
    if op is Op.XOR or op is Op.EQUIV:
        return mu_of(_expand(f, dual), ys, dual, memo)
    if op in NU:
        if f in ys:
            return TRUE
        if op is Op.G:
            return FALSE
        return Formula(_STRONG[op], tuple(mu_of(a, ys, dual, memo) for a in f.args))
    return _rebuilt(f, tuple(mu_of(a, ys, dual, memo) for a in f.args))


def _rebuilt(f: Formula, args: tuple[Formula, ...]) -> Formula:
    """f with these arguments (f itself when they are its own: nodes are hash-consed)."""
    for a, b in zip(args, f.args, strict=True):
        if a is not b:
            return Formula(f.op, args)
    return f


class Component(NamedTuple):
    """A state of the accepting (deterministic) part of the limit-deterministic automaton
    (a named tuple: made and hashed at C speed, as the construction interns many).

    `safety`: the ν-obligation S still to hold (the run dies when it becomes false);
    `monitors`: the obligations F(ψ[Y]μ), ψ in X, visited round robin; `index`, `pending`:
    the monitor being waited for and what is left of it. With no monitors every step of a
    live run is accepting (`pending` is then true).
    """

    safety: Any
    monitors: tuple[Any, ...]
    index: int
    pending: Any


# Pure functions of formulas, shared by all translations of the process (`trim`): closures,
# texts (the order of guesses), and the memos of `nu_of` and `mu_of`.
_CLOSURES: dict[Formula, frozenset[Formula]] = {}
_TEXTS: dict[Formula, str] = {}
_NU_MEMO: dict[tuple[Formula, frozenset[Formula]], Formula] = {}
_MU_MEMO: dict[tuple[Formula, frozenset[Formula]], Formula] = {}


class Jumps:
    """The components a run may jump to from each master state, computed once per state."""

    def __init__(self, engine: AfEngine) -> None:
        self.e = engine
        self._cache: dict[Any, tuple[Component, ...]] = {}
        trim(_CLOSURES, _TEXTS, _NU_MEMO, _MU_MEMO)
        self._gnu: dict[tuple[Formula, frozenset[Formula]], Any] = {}
        self._fmu: dict[tuple[Formula, frozenset[Formula]], Any] = {}
        self._mu_index: dict[Formula, int] = {}
        self._rel_bits: dict[Formula, int] = {}
        self._nu_bits: dict[tuple[Formula, int], Any] = {}  # t[X]ν by (t, X ∩ relevant as bits)
        self._by_x: dict[frozenset[Formula], list[tuple[tuple[Any, ...], Any]]] = {}
        self._subsets_of: dict[tuple[Formula, ...], list[tuple[int, frozenset[Formula]]]] = {}

    def _key(self, t: Formula) -> str:
        k = _TEXTS.get(t)
        if k is None:
            k = _TEXTS[t] = str(t)
        return k

    def _subformulas(self, t: Formula) -> frozenset[Formula]:
        s = _CLOSURES.get(t)
        if s is None:
            s = _CLOSURES[t] = frozenset(closure(t, self.e.dual))
        return s

    def _mu_bits(self, mus: list[Formula]) -> list[int]:
        """A bit of its own for each μ-formula, the same in every master state."""
        index = self._mu_index
        return [1 << index.setdefault(g, len(index)) for g in mus]

    def _subset_bits(self, mus: list[Formula]) -> list[tuple[int, frozenset[Formula]]]:
        """The subsets of `mus` in the order of `_subsets`, each with the union of its
        formulas' bits (`_mu_bits`); master states of one formula share their μ-formulas
        often, so the list is kept per tuple of formulas."""
        key = tuple(mus)
        got = self._subsets_of.get(key)
        if got is None:
            bits = self._mu_bits(mus)
            got = self._subsets_of[key] = [
                (sum(bits[i] for i in c), frozenset(mus[i] for i in c))
                for k in range(len(mus) + 1) for c in combinations(range(len(mus)), k)]
        return got

    def _relevant_bits(self, t: Formula) -> int:
        """The bits (`_mu_bits`) of the μ-formulas among t's subformulas."""
        got = self._rel_bits.get(t)
        if got is None:
            mus = [g for g in self._subformulas(t) if g.op in MU]
            got = self._rel_bits[t] = sum(self._mu_bits(mus))
        return got

    def _relevant(self, t: Formula, xs: Iterable[Formula]) -> frozenset[Formula]:
        return frozenset(xs) & self._subformulas(t)

    def _nu_atom(self, t: Formula, xs: frozenset[Formula]) -> Any:
        """t[X]ν as a BDD (uncached: `_compute` keeps it by X's relevant bits)."""
        return self.e.encode(simplify(nu_of(t, self._relevant(t, xs), self.e.dual,
                                            _NU_MEMO)))

    def _g_nu(self, psi: Formula, xs: frozenset[Formula]) -> Any:
        key = (psi, self._relevant(psi, xs))
        u = self._gnu.get(key)
        if u is None:
            u = self._gnu[key] = self.e.encode(
                simplify(Formula(Op.G, (nu_of(psi, key[1], self.e.dual, _NU_MEMO),))))
        return u

    def _f_mu(self, psi: Formula, ys: frozenset[Formula]) -> Any:
        key = (psi, self._relevant(psi, ys))
        u = self._fmu.get(key)
        if u is None:
            u = self._fmu[key] = self.e.encode(
                simplify(Formula(Op.F, (mu_of(psi, key[1], self.e.dual, _MU_MEMO),))))
        return u

    def of(self, m: Any) -> tuple[Component, ...]:
        """The useful components for master state m, no one subsumed by another."""
        got = self._cache.get(m)
        if got is None:
            got = self._cache[m] = self._compute(m)
        return got

    def _compute(self, m: Any) -> tuple[Component, ...]:
        e = self.e
        if m == e.false:
            return ()
        literals = e.literals(m)
        universe: set[Formula] = set()
        for t in literals:
            universe |= self._subformulas(t)
        mus = sorted((g for g in universe if g.op in MU), key=self._key)
        # X as a bit set (`_mu_bits`); t[X]ν depends on X through relevant[t] only
        relevant = {t: self._relevant_bits(t) for t in literals}
        images = self._nu_bits
        found: dict[tuple, Any] = {}  # tail -> safety (disjunction of all safeties)
        order: list[tuple] = []
        composed: dict[tuple[Any, ...], Any] = {}  # (`AfEngine.substitute`)
        for bits, xs in self._subset_bits(mus):
            checkpoint()

            def image(t: Formula, bits: int = bits, xs: frozenset[Formula] = xs) -> Any:
                key = (t, bits & relevant[t])
                u = images.get(key)
                if u is None:
                    u = images[key] = self._nu_atom(t, xs)
                return u

            base = e.substitute(m, image, composed)
            if base == e.false:
                continue
            for monitors, guard in self._guesses(xs):
                safety = base & guard
                if safety == e.false:
                    continue
                tail = (monitors, 0, monitors[0] if monitors else e.true)
                if tail in found:
                    # Same monitors: one component with the union of the safeties accepts
                    # exactly what either does (af distributes over |, and a run of
                    # S1 | S2 dies iff both die).
                    found[tail] = found[tail] | safety
                else:
                    found[tail] = safety
                    order.append(tail)
        comps = [Component(found[t], *t) for t in order]
        kept = []
        for i, c in enumerate(comps):  # drop components another one subsumes
            for j, d in enumerate(comps):
                if j != i and includes(e, d, c) and (j < i or not includes(e, c, d)):
                    break
            else:
                kept.append(c)
        return tuple(kept)

    def _guesses(self, xs: frozenset[Formula]) -> list[tuple[tuple[Any, ...], Any]]:
        """For the guess X = xs: the monitors F(ψ[Y]μ), ψ in X, and the ν-part
        AND_{ψ in Y} G(ψ[X]ν) of the safety, for the useful Y, one entry per monitor tuple
        (the ν-parts of equal tuples joined by |).

        Only Y inside the formulas of X are useful: a ν-formula outside them changes no
        monitor and only strengthens the safety, so its component is covered by the one
        without it. The master state does not enter, so this is computed once per X.
        """
        got = self._by_x.get(xs)
        if got is not None:
            return got
        e = self.e
        inner: set[Formula] = set()
        for psi in xs:
            inner |= self._subformulas(psi)
        nus = sorted((g for g in inner if g.op in NU), key=self._key)
        ordered = sorted(xs, key=self._key)
        guards: dict[tuple[Any, ...], Any] = {}
        for ys in _subsets(nus):
            monitors: list[Any] = []
            for psi in ordered:
                u = self._f_mu(psi, ys)
                if u == e.false:
                    break
                if u != e.true and u not in monitors:
                    monitors.append(u)
            else:
                guard = e.true
                for psi in ys:
                    guard &= self._g_nu(psi, xs)
                    if guard == e.false:
                        break
                if guard != e.false:
                    key = tuple(monitors)
                    guards[key] = guards[key] | guard if key in guards else guard
        got = self._by_x[xs] = list(guards.items())
        return got


def includes(e: AfEngine, d: Component, c: Component) -> bool:
    """Whether d accepts every word that c accepts (see `dpa_ldba.Builder._covered`): c's safety
    obligation implies d's, and each monitor of d is implied by one of c's (if μ implies μ',
    GF μ implies GF μ'), as `AfEngine.implies` tells."""
    implies = e.implies
    if not implies(c.safety, d.safety):
        return False
    for dm in d.monitors:
        for cm in c.monitors:
            if implies(cm, dm):
                break
        else:
            return False
    return True


def _subsets(items: list[Formula]):
    for k in range(len(items) + 1):
        for c in combinations(items, k):
            yield frozenset(c)
