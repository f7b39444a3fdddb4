"""The "after" function af on explicit letters, with obligations stored as BDDs.

Helper of `dpa` (the full-LTL translator). An obligation is a Boolean function over
*temporal atoms*: atomic propositions (as they occur under X) and X/F/G/U/R/W/M formulas in
negation normal form with `xor`/`<->` kept (`nnf(f, keep_xor=True)`). A formula and its
dual (the normal form of its negation) share one BDD variable: the μ-formula (F, U, M),
or for X the one of `_is_variable`, is the variable and the other its complement. So
propositionally equivalent obligations, also up to these dualities, are one BDD, and the
states of every automaton built from af are finitely many. For a letter σ (the set of true
atoms):

    a -> σ(a)    X φ -> φ    F φ -> af(φ) | F φ    G φ -> af(φ) & G φ
    φ U ψ, φ W ψ -> af(ψ) | (af(φ) & itself)       φ R ψ, φ M ψ -> af(ψ) & (af(φ) | itself)

and af is a homomorphism of the Boolean structure (`!`, `&`, `|`, `xor`, `<->`), so that
σw ⊨ S iff w ⊨ af(S, σ) (Esparza, Křetínský, Sickert, "One theorem to rule them all", LICS
2018, Sect. 3); it commutes with negation, which is why a dual may be the complement.

This is a separate, letter-explicit variant of `progression._Progression`: the DPA
construction steps many obligations on each letter, and one symbolic step per obligation
(`row`), read off letter by letter, is what makes that cheap.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..automata import new_manager
from ..ltl import FALSE, TRUE, Formula, Op, conj, disj, neg, nnf, simplify

__all__ = ["CACHE_LIMIT", "AfEngine", "MU", "NU", "trim"]

MU = frozenset({Op.F, Op.U, Op.M})
"""Least-fixpoint operators (the μ-formulas of the Master Theorem)."""
NU = frozenset({Op.G, Op.R, Op.W})
"""Greatest-fixpoint operators (the ν-formulas)."""

CACHE_LIMIT = 1 << 15
"""Entries a process-wide cache of formula rewrites (`trim`) may hold when a translation
starts."""

# The normal forms of negations, shared by all engines: a pure function of formulas, so
# translations of formulas with common subformulas (and of one formula again) share it.
_DUALS: dict[Formula, Formula] = {}
_NNF_MEMO: dict[tuple[Formula, bool], Formula] = {}

_TEMPORAL = MU | NU | {Op.X}
_BOOLEAN = frozenset({Op.AND, Op.OR, Op.XOR, Op.EQUIV})
_NEGATIVE = NU | {Op.FALSE, Op.OR, Op.EQUIV}


def trim(*caches: dict) -> None:
    """Empty each of these process-wide caches that holds more than `CACHE_LIMIT` entries
    (their values are pure functions of formulas: dropping them changes no result)."""
    for cache in caches:
        if len(cache) > CACHE_LIMIT:
            cache.clear()


def _is_variable(t: Formula) -> bool:
    """Whether the temporal atom t, rather than its dual, is a BDD variable: μ-formulas, and
    X φ when φ is (looking through further X) a μ-formula, an atom, true, a conjunction or
    an exclusive or. `dual` swaps these kinds with the others (ν-formulas, negated atoms,
    false, disjunctions, equivalences), so of t and dual(t) exactly one is a variable when
    t is in normal form; a negated non-atom inside X (from `simplify`) is its own variable.
    """
    while t.op is Op.X:
        t = t.args[0]
    if t.op is Op.NOT:
        return t.args[0].op is not Op.AP
    return t.op not in _NEGATIVE


class AfEngine:
    """Encodes normal-form formulas as BDDs over temporal atoms and steps them on explicit
    letters.

    `letters[i]` is the i-th letter (a frozenset of true atoms) over `aps`, in binary order.
    """

    def __init__(self, aps: Sequence[str]) -> None:
        self.aps = tuple(aps)
        n = len(self.aps)
        self.letters = [
            frozenset(p for k, p in enumerate(self.aps) if (i >> k) & 1) for i in range(2**n)
        ]
        # The letter variables first (top levels; temporal atoms are declared below them as
        # they appear, and the manager never reorders): a symbolic step's letter part is
        # then the top of its BDD, and its successors are the nodes below (`row`).
        self._letter_index = {f"l{k}": k for k in range(n)}
        self.mgr = new_manager(self._letter_index, scratch=True)
        self.true, self.false = self.mgr.true, self.mgr.false
        self._sym: dict[Formula, Any] = {}
        self.atom_of: dict[str, Formula] = {}
        self._var_of: dict[Formula, str] = {}
        trim(_DUALS, _NNF_MEMO)
        self._polarity: dict[Any, dict[str, tuple[bool, bool]]] = {}
        # per obligation: (variable, literal, positive?) per variable when monotone or
        # antitone in each, None when not (`substitute`)
        self._plain: dict[Any, tuple[tuple[str, Formula, bool], ...] | None] = {}
        self._implies: dict[tuple[Any, Any], bool] = {}
        self._encoded: dict[Formula, Any] = {}
        self._names: dict[Any, Formula] = {}
        self._bit = {p: 1 << k for k, p in enumerate(self.aps)}
        self._now: dict[Formula, int] = {}
        self._mask: dict[Any, int] = {}
        self._rows: dict[Any, list[Any]] = {}

    # -- encoding --------------------------------------------------------------------
    def dual(self, f: Formula) -> Formula:
        """The normal form of !f (`nnf` keeping `xor`/`<->`); dual(dual(f)) = f for f in
        normal form."""
        d = _DUALS.get(f)
        if d is None:
            d = _DUALS[f] = nnf(neg(f), keep_xor=True, memo=_NNF_MEMO)
        return d

    def _var(self, t: Formula) -> Any:
        """The BDD variable of the temporal atom t, which must be its own representative
        (an atomic proposition or a formula that `encode` maps to an unnegated variable)."""
        name = self._var_of.get(t)
        if name is None:
            name = f"t{len(self._var_of)}"
            self.mgr.declare(name)
            self._var_of[t], self.atom_of[name] = name, t
        return self.mgr.var(name)

    def encode(self, f: Formula) -> Any:
        """The normal-form formula f as a BDD over temporal atoms."""
        u = self._encoded.get(f)
        if u is None:
            op = f.op
            if op is Op.TRUE or op is Op.FALSE:
                u = self.true if op is Op.TRUE else self.false
            elif op is Op.AP:
                u = self._var(f)
            elif op is Op.NOT:
                u = ~self.encode(f.args[0])
            elif op in _BOOLEAN:
                u = self._boolean(op, self.encode(f.args[0]), self.encode(f.args[1]))
            elif op in _TEMPORAL:
                u = self._var(f) if _is_variable(f) else ~self._var(self.dual(f))
            else:
                raise ValueError(f"`{f}` is not in negation normal form")
            self._encoded[f] = u
        return u

    def _boolean(self, op: Op, a: Any, b: Any) -> Any:
        if op is Op.AND:
            return a & b
        if op is Op.OR:
            return a | b
        return self.mgr.apply("xor" if op is Op.XOR else "equiv", a, b)

    def implies(self, u: Any, v: Any) -> bool:
        """A sufficient test of whether obligation u implies v: propositionally, or u and v
        are atoms F α and F β with α implying β (so monitors F α, F β compare too)."""
        if u & ~v == self.false:  # 0.3 us in CUDD: cheaper than the cache lookup (0.4 us)
            return True
        key = (u, v)
        got = self._implies.get(key)
        if got is None:
            got = self._implies[key] = self._monitors_imply(u, v)
        return got

    def _monitors_imply(self, u: Any, v: Any) -> bool:
        """Whether u and v are atoms F α and F β with α implying β."""
        fu, fv = (self.atom_of.get(getattr(w, "var", None)) for w in (u, v))
        if fu is None or fv is None or fu.op is not Op.F or fv.op is not Op.F:
            return False
        if u != self._var(fu) or v != self._var(fv):  # not the atom alone
            return False
        return self.implies(self.encode(fu.args[0]), self.encode(fv.args[0]))

    def _support(self, u: Any) -> list[str]:
        """The variables u depends on, in the manager's order: walked in set order, the
        variables declared on the way, and so the states' names, would depend on the
        interpreter's string hashing, which changes from run to run."""
        return sorted(self.mgr.support(u), key=self.mgr.level_of_var)

    def polarities(self, u: Any) -> dict[str, tuple[bool, bool]]:
        """Per variable of u: whether u depends on it positively, and negatively."""
        got = self._polarity.get(u)
        if got is None:
            got = {}
            for v in self._support(u):  # constants as BDDs: a compose, not a cube, in dd
                hi, lo = self.mgr.let({v: self.true}, u), self.mgr.let({v: self.false}, u)
                got[v] = (hi & ~lo != self.false, lo & ~hi != self.false)
            self._polarity[u] = got
        return got

    def literals(self, u: Any) -> list[Formula]:
        """The formulas the obligation u is made of when read as a negation normal form:
        each temporal atom it depends on positively, the dual of each it depends on
        negatively."""
        out = []
        for v, (positive, negative) in self.polarities(u).items():
            if positive:
                out.append(self.atom_of[v])
            if negative:
                out.append(self.dual(self.atom_of[v]))
        return out

    def substitute(self, u: Any, image: Callable[[Formula], Any],
                   composed: dict[tuple[Any, ...], Any] | None = None) -> Any:
        """u read as a negation normal form (Shannon expansion, monotone cases folded) with
        each of its `literals` t replaced by image(t).

        Where u is monotone or antitone in every variable, that is one composition
        (v := image(t), or v := !image(dual t)), kept in `composed` (if given) by the
        tuple of images: calls for one u with other images of the same literals share it;
        otherwise the expansion is walked.
        """
        if u not in self._plain:
            polarities = self.polarities(u)
            self._plain[u] = None if any(p and n for p, n in polarities.values()) else tuple(
                (v, self.atom_of[v], True) if p else (v, self.dual(self.atom_of[v]), False)
                for v, (p, _) in polarities.items())
        plain = self._plain[u]
        if plain is None:
            return self._substitute(u, image, {})
        if not plain:  # a constant
            return u
        images = tuple(image(t) for _, t, _ in plain)
        got = None if composed is None else composed.get(images)
        if got is None:
            got = self.mgr.let({v: w if positive else ~w
                                for (v, _, positive), w in zip(plain, images, strict=True)}, u)
            if composed is not None:
                composed[images] = got
        return got

    def _substitute(self, w: Any, image: Callable[[Formula], Any], memo: dict[Any, Any]
                    ) -> Any:
        if w == self.true or w == self.false:
            return w
        r = memo.get(w)
        if r is None:
            atom = self.atom_of[w.var]
            hi, lo = (~w.high, ~w.low) if w.negated else (w.high, w.low)
            high, low = self._substitute(hi, image, memo), self._substitute(lo, image, memo)
            if lo & ~hi == self.false:  # monotone: w = lo | (v & hi)
                r = low | (image(atom) & high)
            elif hi & ~lo == self.false:  # antitone: w = hi | (!v & lo)
                r = high | (image(self.dual(atom)) & low)
            else:
                r = (image(atom) & high) | (image(self.dual(atom)) & low)
            memo[w] = r
        return r

    # -- letter masks ------------------------------------------------------------------
    def now(self, f: Formula) -> int:
        """The bit set (bit k: `aps[k]`) of the atoms that occur in f outside every X: af(f,
        σ) depends on σ through these only."""
        got = self._now.get(f)
        if got is None:
            if f.op is Op.AP:
                got = self._bit[f.name]
            elif f.op is Op.X:
                got = 0
            else:
                got = 0
                for a in f.args:
                    got |= self.now(a)
            self._now[f] = got
        return got

    def mask(self, u: Any) -> int:
        """The bit set of the atoms whose value the step of the obligation u reads: step(u,
        li) = step(u, li & mask(u)) (letters are numbered by their bits, `letters`)."""
        got = self._mask.get(u)
        if got is None:
            got = 0
            for v in self.mgr.support(u):
                got |= self.now(self.atom_of[v])
            self._mask[u] = got
        return got

    def row(self, u: Any) -> list[Any]:
        """af(u, letter li) for every letter li, from one symbolic step: u with each
        temporal atom t replaced by af(t) over letter variables (`af_symbolic`); the
        letter variables are on top, so the successor on a letter is the first node below
        them on the letter's path."""
        got = self._rows.get(u)
        if got is None and ~u in self._rows:  # af commutes with negation
            got = self._rows[u] = [~r for r in self._rows[~u]]
        if got is None:
            support = self._support(u)
            w = self.mgr.let({v: self.af_symbolic(self.atom_of[v]) for v in support}, u
                             ) if support else u
            got = [w] * len(self.letters)
            self._fill(w, 0, 0, got)
            self._rows[u] = got
        return got

    def _fill(self, w: Any, k: int, base: int, row: list[Any]) -> None:
        """row[li] for the letters li whose bits below k are `base`: the node w reached
        after deciding letter variables 0..k-1, read down the rest."""
        n = len(self.aps)
        while k < n:
            if w == self.true or w == self.false:
                break
            level = self._letter_index.get(w.var)
            if level is None:  # below the letter variables: w is the successor
                break
            if level > k:  # letter variable k is not read on this path
                self._fill(w, k + 1, base | 1 << k, row)
                k += 1
                continue
            hi, lo = (~w.high, ~w.low) if w.negated else (w.high, w.low)
            self._fill(hi, k + 1, base | 1 << k, row)
            w, k = lo, k + 1
        for rest in range(1 << (n - k)):
            row[base | rest << k] = w

    def af_symbolic(self, f: Formula) -> Any:
        """af(f, σ) with the letter σ symbolic: a BDD over letter variables (`l<k>` for
        `aps[k]`) and temporal atoms."""
        u = self._sym.get(f)
        if u is None:
            op, args = f.op, f.args
            if op is Op.TRUE or op is Op.FALSE:
                u = self.true if op is Op.TRUE else self.false
            elif op is Op.AP:
                u = self.mgr.var(f"l{self.aps.index(f.name)}")
            elif op is Op.NOT:
                u = ~self.af_symbolic(args[0])
            elif op is Op.X:
                u = self.encode(args[0])
            elif op is Op.F or op is Op.G:
                now, again = self.af_symbolic(args[0]), self.encode(f)
                u = now | again if op is Op.F else now & again
            else:
                a, b = self.af_symbolic(args[0]), self.af_symbolic(args[1])
                if op in _BOOLEAN:
                    u = self._boolean(op, a, b)
                elif op is Op.U or op is Op.W:
                    u = b | (a & self.encode(f))
                elif op is Op.R or op is Op.M:
                    u = b & (a | self.encode(f))
                else:
                    raise ValueError(f"`{f}` is not in negation normal form")
            self._sym[f] = u
        return u

    # -- the after function ------------------------------------------------------------
    def step(self, u: Any, li: int) -> Any:
        """af(u, letter li) for an obligation u (`row`)."""
        return self.row(u)[li]

    # -- readable names ----------------------------------------------------------------
    def to_formula(self, u: Any) -> Formula:
        """A formula for the obligation u (Shannon expansion, monotone cases folded)."""
        if u == self.true or u == self.false:
            return TRUE if u == self.true else FALSE
        f = self._names.get(u)
        if f is None:
            # the top variable: atoms are declared in the order of their numbers and the
            # manager never reorders, so it is the least-numbered one u depends on
            atom = self.atom_of[u.var]
            hi, lo = (~u.high, ~u.low) if u.negated else (u.high, u.low)
            high, low = self.to_formula(hi), self.to_formula(lo)
            if lo & ~hi == self.false:
                f = simplify(disj(low, conj(atom, high)))
            elif hi & ~lo == self.false:
                f = simplify(disj(high, conj(self.dual(atom), low)))
            else:
                f = simplify(disj(conj(atom, high), conj(self.dual(atom), low)))
            self._names[u] = f
        return f
