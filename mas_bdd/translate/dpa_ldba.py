"""The LDBA -> DPA construction of one NNF formula, explored breadth-first on demand.

Helper of `dpa` (steps 2-4 of its method): the master automaton follows af over the
obligations (`dpa_af`); at a master state on a cycle a run may jump to the components of
the Master Theorem's guesses (`dpa_master`); a DPA state is a master state and the list
of live components by age, and a step's colour is the least event of its components
(2k+1 for one dropped at position k, 2k+2 for one at k that accepts).
"""

from __future__ import annotations

from itertools import repeat
from typing import Any

from .._compiled import checkpoint
from ..automata.digraph import cyclic, sccs
from ..ltl import Formula
from .dpa_af import AfEngine
from .dpa_master import Component, Jumps, includes

__all__ = ["Builder"]

_NO_EVENT = 1_000_001  # odd, above every position-based colour


class Builder:
    """The LDBA -> DPA construction for one NNF formula, explored breadth-first on demand.

    Components are interned: `comps[c]` is component number c, and the run list of a DPA
    state is a tuple of such numbers, so stepping and comparing states handles small ints.
    """

    def __init__(self, g: Formula, engine: AfEngine, jumps: Jumps) -> None:
        self.engine = engine  # shared by the constructions of one formula (pure caches)
        self.jumps = jumps
        self.nletters = len(self.engine.letters)
        self._master_automaton(self.engine.encode(g))
        self.comps: list[Component] = []
        self._comp_id: dict[Component, int] = {}
        # Per component and letter: -1 when it dies, else 2 * successor + (1 if accepting).
        self._comp_next: list[list[int] | None] = []
        # Per component, bit sets of the components known to cover it and of those
        # compared with it.
        self._covers: list[int] = []
        self._checked: list[int] = []
        self._jumps_of: list[tuple[int, ...] | None] = [None] * len(self.masters)
        self._runs_step: dict[tuple[int, ...], tuple[tuple[int, ...], int]] = {}
        self._with_jumps: dict[tuple[int, tuple[int, ...]], tuple[int, ...]] = {}
        # (same master SCC?, master successor, stepped run list) -> (DPA successor, colour):
        # the whole of a DPA step depends on these only, so macros that step alike share it.
        self._moves: dict[tuple[bool, int, tuple[int, ...]], tuple[int, int]] = {}
        start = (0, self._add_jumps(0, ()))
        self.macro_index = {start: 0}
        self.macros = [start]
        self.macro_succ: list[list[tuple[int, int]]] = []
        self.done = False

    # -- master automaton ---------------------------------------------------------------
    def _master_automaton(self, root: Any) -> None:
        """`masters` (obligations, root first), `master_succ`, and per master `cyclic` and
        `scc_of` (the number of its strongly connected component)."""
        e = self.engine
        self.masters = [root]
        index = {root: 0}
        self.master_succ: list[list[int]] = []
        i = 0
        while i < len(self.masters):
            checkpoint()
            out = []
            for d in e.row(self.masters[i]):
                k = index.get(d)
                if k is None:
                    k = index[d] = len(self.masters)
                    self.masters.append(d)
                out.append(k)
            self.master_succ.append(out)
            i += 1
        self.cyclic = [False] * len(self.masters)
        self.scc_of = [0] * len(self.masters)
        for k, comp in enumerate(sccs(self.master_succ, range(len(self.masters)))):
            for q in comp:
                self.scc_of[q] = k
                self.cyclic[q] = cyclic(self.master_succ, comp)

    # -- components -------------------------------------------------------------------
    def _intern(self, c: Component) -> int:
        k = self._comp_id.get(c)
        if k is None:
            k = self._comp_id[c] = len(self.comps)
            self.comps.append(c)
            self._comp_next.append(None)
            self._covers.append(0)
            self._checked.append(0)
        return k

    def _component_row(self, k: int) -> list[int]:
        """Per letter: -1 when component k dies, else 2 * its successor + 1 if the step is
        accepting, + 0 if not (one int per entry keeps the run lists' columns cheap to
        hash)."""
        row = self._comp_next[k]
        if row is None:
            c, e = self.comps[k], self.engine
            # the step reads the letter through the atoms of these obligations only
            mask = e.mask(c.safety) | e.mask(c.pending)
            for u in c.monitors:
                mask |= e.mask(u)
            seen: dict[int, int] = {}
            row = []
            for li in range(self.nletters):
                code = seen.get(li & mask)
                if code is None:
                    c2, accepting = self._step_component(c, li & mask)
                    code = seen[li & mask] = -1 if c2 < 0 else 2 * c2 + accepting
                row.append(code)
            self._comp_next[k] = row
        return row

    def _step_component(self, c: Component, li: int) -> tuple[int, bool]:
        e = self.engine
        safety = e.step(c.safety, li)
        if safety == e.false:
            return -1, False
        if not c.monitors:
            return self._intern(Component(safety, (), 0, e.true)), True
        # When a monitor is met, the next one starts at the same position (so one letter can
        # meet several); each round still needs a witness for every monitor at or after the
        # round's start. Only the completion of a round (the last monitor met) is an
        # accepting step: infinitely many rounds iff infinitely many monitors met. The next
        # round starts on the next letter.
        n = len(c.monitors)
        k, accepting = c.index, False
        pending = e.step(c.pending, li)
        while pending == e.true:
            k = (k + 1) % n
            if k == 0:
                accepting, pending = True, c.monitors[0]
                break
            pending = e.step(c.monitors[k], li)
        return self._intern(Component(safety, c.monitors, k, pending)), accepting

    def _covered(self, c: int, older: int) -> bool:
        """Whether some component in `older` (a bit set of component numbers) accepts every
        word that component c accepts.

        From any monitor state, a live component accepts exactly the words satisfying its
        safety obligation and GF of each monitored μ-formula (a pending monitor is a
        residual of F ψ, which GF ψ implies), so fewer monitors and a weaker safety
        obligation accept more.
        """
        if self._covers[c] & older:
            return True
        unchecked = older & ~self._checked[c]
        while unchecked:
            bit = unchecked & -unchecked
            unchecked ^= bit
            self._checked[c] |= bit
            if includes(self.engine, self.comps[bit.bit_length() - 1], self.comps[c]):
                self._covers[c] |= bit
                return True
        return False

    def _add_jumps(self, m: int, runs: tuple[int, ...]) -> tuple[int, ...]:
        """`runs` followed by the jumps from master m that no component already covers."""
        if not self.cyclic[m]:
            return runs
        key = (m, runs)
        got = self._with_jumps.get(key)
        if got is None:
            jumps = self._jumps_of[m]
            if jumps is None:
                jumps = self._jumps_of[m] = tuple(
                    self._intern(c) for c in self.jumps.of(self.masters[m]))
            out = list(runs)
            present = sum(1 << c for c in runs)
            for c in jumps:
                if not self._covered(c, present):
                    out.append(c)
                    present |= 1 << c
            got = self._with_jumps[key] = tuple(out)
        return got

    def _step_runs(self, stepped: tuple[int, ...]) -> tuple[tuple[int, ...], int]:
        """The run list after a letter, before the jumps, from each component's step (as in
        `_component_row`), and the colour of the step: 2k+1 for a component dropped at
        position k (it dies, or an older one covers it), 2k+2 for an accepting one at k;
        the least event counts."""
        got = self._runs_step.get(stepped)
        if got is None:
            covers, checked = self._covers, self._checked
            kept: list[int] = []
            present = 0
            event = _NO_EVENT
            for k, code in enumerate(stepped):
                c2 = code >> 1
                # `_covered`, with its two cheap answers inlined
                if code < 0 or covers[c2] & present or (
                        present & ~checked[c2] and self._covered(c2, present)):
                    if event > 2 * k + 1:
                        event = 2 * k + 1
                    continue
                if code & 1 and event > 2 * k + 2:
                    event = 2 * k + 2
                kept.append(c2)
                present |= 1 << c2
            got = self._runs_step[stepped] = (tuple(kept), event)
        return got

    # -- the DPA ----------------------------------------------------------------------
    def expand(self, limit: int) -> bool:
        """Explore until the construction is complete (True) or has `limit` DPA states."""
        macros, index, succ = self.macros, self.macro_index, self.macro_succ
        moves, scc_of = self._moves, self.scc_of
        while len(succ) < len(macros) and len(macros) < limit:
            checkpoint()
            m, runs = macros[len(succ)]
            # per letter, each component's step
            columns = (zip(*[self._component_row(c) for c in runs], strict=True) if runs
                       else repeat((), self.nletters))
            scc = scc_of[m]
            out = []
            for m2, stepped in zip(self.master_succ[m], columns, strict=True):
                same = scc_of[m2] == scc
                sig = (same, m2, stepped)
                got = moves.get(sig)
                if got is None:
                    kept, event = self._step_runs(stepped)
                    key = (m2, self._add_jumps(m2, kept if same else ()))
                    d = index.get(key)
                    if d is None:
                        d = index[key] = len(macros)
                        macros.append(key)
                    got = moves[sig] = (d, event)
                out.append(got)
            succ.append(out)
        self.done = len(succ) == len(macros)
        return self.done

    def transitions(self) -> tuple[list[list[int]], list[list[int]], list[Any]]:
        """The complete DPA: successor and colour per state and letter, and the master
        obligation per state; state 0 initial."""
        succ = [[d for d, _ in row] for row in self.macro_succ]
        colour = [[c for _, c in row] for row in self.macro_succ]
        return succ, colour, [self.masters[m] for m, _ in self.macros]
