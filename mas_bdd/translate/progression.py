"""Formula progression ("after" function) computed with BDDs, and the automaton it spans.

A state is an LTL obligation: a Boolean function over *temporal atoms* (the atomic
propositions, read at the current position, and the maximal X/F/G/U/R/W/M sub-formulas),
stored as a BDD so that propositionally equivalent obligations are one state. Reading a
letter σ maps each temporal atom t to progress(t, σ):

    a -> σ(a)       X φ -> φ        F φ -> progress(φ) | F φ      G φ -> progress(φ) & G φ
    φ U ψ -> progress(ψ) | (progress(φ) & φ U ψ)    φ W ψ: the same with W
    φ R ψ -> progress(ψ) & (progress(φ) | φ R ψ)    φ M ψ: the same with M

so a word σw satisfies a state S iff w satisfies S[t := progress(t, σ)]. The letter is kept
symbolic (one BDD variable per AP), and the successors of a state are found by splitting
that BDD on the letter variables it depends on; each destination gets one edge labelled
with the union of its letters, so the result is deterministic and complete.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .._compiled import checkpoint
from ..automata import new_manager
from ..ltl import FALSE, TRUE, Formula, Op, conj, disj, neg, simplify
from .errors import TranslationError

__all__ = ["Structure", "explore"]


@dataclass
class Structure:
    """A deterministic complete transition structure, state 0 initial.

    `edges[q]` maps each destination to its label (a BDD of the automaton's manager);
    `names[q]` is the obligation of state q; `rows[q][li]`, when given, is the
    destination on letter li (bit k of li: the k-th of the manager's variables in sorted
    order, as `minimize` numbers letters).
    """

    edges: list[dict[int, Any]]
    names: list[Formula]
    rows: list[list[int]] | None = None


class _Progression:
    """Encodes formulas over temporal atoms (state variables) and letters (letter variables)."""

    def __init__(self, aps: Sequence[str]) -> None:
        self.mgr = new_manager(scratch=True)
        self.letter = {p: f"l{i}" for i, p in enumerate(aps)}
        self.mgr.declare(*self.letter.values())
        self.atom_of: dict[str, Formula] = {}
        self._var_of: dict[Formula, str] = {}
        self._progress: dict[Formula, Any] = {}
        self._formula: dict[Any, Formula] = {}

    def _var(self, t: Formula) -> Any:
        if t not in self._var_of:
            name = f"s{len(self._var_of)}"
            self.mgr.declare(name)
            self._var_of[t], self.atom_of[name] = name, t
        return self.mgr.var(self._var_of[t])

    def encode(self, f: Formula) -> Any:
        """The obligation f (NNF) as a BDD over state variables."""
        op = f.op
        if op is Op.TRUE or op is Op.FALSE:
            return self.mgr.true if op is Op.TRUE else self.mgr.false
        if op is Op.NOT:
            return ~self._var(f.args[0])
        if op is Op.AND or op is Op.OR:
            a, b = (self.encode(g) for g in f.args)
            return a & b if op is Op.AND else a | b
        return self._var(f)

    def progress(self, f: Formula) -> Any:
        """progress(f, σ) as a BDD over letter variables (σ) and state variables."""
        if f not in self._progress:
            self._progress[f] = self._compute_progress(f)
        return self._progress[f]

    def _compute_progress(self, f: Formula) -> Any:
        op, args = f.op, f.args
        if op is Op.TRUE or op is Op.FALSE:
            return self.encode(f)
        if op is Op.AP:
            return self.mgr.var(self.letter[f.name])
        if op is Op.NOT:
            return ~self.progress(args[0])
        if op is Op.X:
            return self.encode(args[0])
        if op is Op.F or op is Op.G:
            now, again = self.progress(args[0]), self._var(f)
            return now | again if op is Op.F else now & again
        now_a, now_b = self.progress(args[0]), self.progress(args[1])
        if op is Op.AND or op is Op.OR:
            return now_a & now_b if op is Op.AND else now_a | now_b
        again = self._var(f)
        if op is Op.U or op is Op.W:
            return now_b | (now_a & again)
        return now_b & (now_a | again)  # R, M

    def step(self, state: Any) -> Any:
        """The state after a symbolic letter: a BDD over letter and state variables."""
        # in level order, so that variables are declared in an order independent of hashing
        support = sorted(self.mgr.support(state), key=self.mgr.level_of_var)
        subst = {v: self.progress(self.atom_of[v]) for v in support}
        return self.mgr.let(subst, state) if subst else state

    def to_formula(self, u: Any) -> Formula:
        """A readable formula for the obligation u (Shannon expansion, monotone cases folded)."""
        if u == self.mgr.true or u == self.mgr.false:
            return TRUE if u == self.mgr.true else FALSE
        if u not in self._formula:
            self._formula[u] = self._expand(u)
        return self._formula[u]

    def _expand(self, u: Any) -> Formula:
        atom = self.atom_of[u.var]  # the top variable: its cofactors are u's children
        hi, lo = (~u.high, ~u.low) if u.negated else (u.high, u.low)
        high, low = self.to_formula(hi), self.to_formula(lo)
        if lo & ~hi == self.mgr.false:  # monotone in v: u = lo | (v & hi)
            return simplify(disj(low, conj(atom, high)))
        if hi & ~lo == self.mgr.false:  # antitone in v: u = hi | (!v & lo)
            return simplify(disj(high, conj(neg(atom), low)))
        return simplify(disj(conj(atom, high), conj(neg(atom), low)))


def explore(f: Formula, aps: Sequence[str], labels: Any, max_states: int) -> Structure:
    """The reachable progression states of the NNF formula f, with edges labelled in `labels`.

    `labels` is a BDD manager declaring the variables `aps` (which must cover f's atoms).
    TranslationError beyond `max_states` states: some formulas need exponentially many
    (`(o1 & X p1) | … | (on & X pn)` remembers which o_i held: 2^n + 2 states).
    """
    prog = _Progression(aps)
    ap_of = {v: p for p, v in prog.letter.items()}
    true, false = prog.mgr.true, prog.mgr.false
    states = [prog.encode(f)]
    index = {states[0]: 0}
    edges: list[dict[int, Any]] = []

    # per-letter rows too, for few letters (the letters of `minimize`: bits in sorted order)
    names = sorted(labels.vars)
    rows: list[list[int]] | None = [] if len(names) <= ROW_VARIABLES else None
    bit = {v: 1 << names.index(p) for v, p in ap_of.items()}
    every = (1 << len(names)) - 1
    q = 0
    while q < len(states):
        checkpoint()
        out: dict[int, Any] = {}
        row = [0] * (every + 1) if rows is not None else []
        # (successor, label so far, letter bits fixed so far, their values)
        pending = [(prog.step(states[q]), labels.true, 0, 0)]
        while pending:  # split on the letter variables the successor still depends on
            checkpoint()  # one state of a wide formula splits on many variables
            u, cond, fixed, value = pending.pop()
            # The letter variables are declared first (l0, l1, …) and the manager never
            # reorders: if u reads one, its top variable is the first of them it reads.
            letter_var = None if u in (true, false) else u.var
            if letter_var not in ap_of:
                if u not in index:
                    if len(states) == max_states:
                        raise TranslationError(
                            f"the formula's progression has more than {max_states:,} "
                            "states, the most the translator explores")
                    index[u] = len(states)
                    states.append(u)
                dst = index[u]
                out[dst] = out[dst] | cond if dst in out else cond
                if rows is not None:  # every letter with these fixed bits
                    free = every & ~fixed
                    sub = free
                    while True:
                        row[value | sub] = dst
                        if not sub:
                            break
                        sub = (sub - 1) & free
                continue
            lit = labels.var(ap_of[letter_var])
            high, low = (~u.high, ~u.low) if u.negated else (u.high, u.low)
            b = bit[letter_var]
            pending.append((low, cond & ~lit, fixed | b, value))
            pending.append((high, cond & lit, fixed | b, value | b))
        edges.append(out)
        if rows is not None:
            rows.append(row)
        q += 1
    return Structure(edges, [prog.to_formula(s) for s in states], rows)


ROW_VARIABLES = 8
"""`explore` gives per-letter rows up to this many letter variables (256 letters)."""
