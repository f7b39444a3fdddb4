"""The one BDD manager of a problem, with integer variables encoded as bit-vectors.

Every integer variable has a pre-state copy and (optionally) a post-state copy whose bits
sit directly below the pre-state bits, so renaming pre <-> post and relations such as
``x' = x + c`` stay small.  Variables declared together in one *block* have their bits
interleaved most significant bit first, which keeps comparators between them (pairwise
distances of agents) linear in the bit width instead of exponential.

Sets and relations come from numpy arrays in bulk (:class:`Tabulator`, which also gives
integer-valued functions as bit-vectors of BDDs), and comparators relate a variable to
such a bit-vector, so relations like ``lo(x) <= x' <= hi(x)`` need no table over ``x'``.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mas_bdd._dd import autoref as _autoref
from mas_bdd._dd import cudd as _cudd
from mas_bdd.budget import manager_cap

_HAVE_CUDD = _cudd is not None

BDDNode = Any  # a node (``Function``) of the context's manager
FULL = 0.9  # a failed operation with this share of CUDD's cap in use ran out of memory


@dataclass(frozen=True)
class IntVar:
    """An integer variable with values ``0 .. card-1`` stored in ``bits`` (MSB first)."""

    name: str
    card: int
    bits: tuple[str, ...]
    is_post: bool = False

    @property
    def nbits(self) -> int:
        return len(self.bits)


def bits_needed(card: int) -> int:
    """Number of bits to encode ``card`` values (at least one)."""
    if card < 1:
        raise ValueError(f"an integer variable needs at least one value, got {card}")
    return max(1, int(card - 1).bit_length())


def _post_name(name: str) -> str:
    return name + "'"


@dataclass
class Context:
    """Owns one BDD manager; declares integer variables and builds predicates over them.

    ``backend`` is ``"auto"`` (CUDD when it loads, else the pure-Python ``dd.autoref``),
    ``"cudd"`` or ``"autoref"``.  ``reordering`` switches CUDD's dynamic reordering.
    ``max_memory`` (bytes, CUDD only) caps the whole process's resident memory: the
    manager gets what the rest of the process leaves (:mod:`mas_bdd.budget`,
    which also makes room for large arrays), an operation that would grow it past its cap
    fails (:meth:`out_of_memory` then says so) and the manager stays usable.
    """

    backend: str = "auto"
    reordering: bool = False
    max_memory: int | None = None
    bdd: Any = field(init=False)
    backend_name: str = field(init=False)
    manager_cap: int | None = field(init=False, default=None)  # bytes the manager may hold
    _vars: dict[str, IntVar] = field(init=False, default_factory=dict)
    _post: dict[str, IntVar] = field(init=False, default_factory=dict)
    _below: dict[str, BDDNode] = field(init=False, default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        choice = self.backend
        if choice not in ("auto", "cudd", "autoref"):
            raise ValueError(f"unknown BDD backend {choice!r}; choose auto, cudd or autoref")
        if choice in ("auto", "cudd") and _HAVE_CUDD:
            self.bdd = _cudd.BDD()
            self.bdd.configure(reordering=self.reordering)
            self.backend_name = "dd.cudd"
            if self.max_memory is not None:
                if self.max_memory <= 0:
                    raise ValueError(f"max_memory must be positive, got {self.max_memory}")
                self.cap_manager(manager_cap(self.max_memory, self.memory_in_use()))
        elif choice == "cudd":
            raise RuntimeError("dd.cudd cannot be loaded on this machine")
        else:
            if choice == "auto":
                warnings.warn(
                    "dd.cudd could not be loaded; falling back to the slower dd.autoref",
                    RuntimeWarning,
                    stacklevel=2,
                )
            self.bdd = _autoref.BDD()
            self.backend_name = "dd.autoref"

    def memory_in_use(self) -> int | None:
        """Bytes the CUDD manager holds (None for dd.autoref)."""
        if self.backend_name != "dd.cudd":
            return None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return int(self.bdd.statistics()["mem"])

    def peak_live_nodes(self) -> int | None:
        """The peak of the CUDD manager's live nodes so far (None for dd.autoref): the
        size of the largest working set of BDDs, as CUDD samples it (at garbage
        collections and when asked)."""
        if self.backend_name != "dd.cudd":
            return None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return int(self.bdd.statistics()["peak_live_nodes"])

    def cap_manager(self, nbytes: int) -> None:
        """Cap the (CUDD) manager at ``nbytes``; :mod:`mas_bdd.budget` moves it
        while large arrays live beside the BDDs."""
        self.manager_cap = int(nbytes)
        self.bdd.configure(max_memory=self.manager_cap)

    def out_of_memory(self) -> bool:
        """Whether the manager has reached its cap (after a failed operation: CUDD
        reports the failure as a NULL result)."""
        used = self.memory_in_use()
        return (self.manager_cap is not None and used is not None
                and used >= FULL * self.manager_cap)

    # ------------------------------------------------------------------ declaring
    def declare_block(
        self, specs: Sequence[tuple[str, int]], primed: bool = True, reuse: bool = False,
        on_top: bool = False,
    ) -> list[IntVar]:
        """Declare integer variables ``(name, card)`` whose bits interleave MSB first.

        With ``primed`` each variable also gets a post-state copy ``name'`` whose bits
        follow the pre-state bits one by one.  With ``reuse``, a block declared before
        with the same names and cards is returned as it is (several runs on one
        manager).  With ``on_top`` the block goes above every variable declared so far
        (CUDD only; e.g. a clock that every later set branches on first), else below.
        Returns the pre-state variables.
        """
        if reuse and specs and all(name in self._vars for name, _ in specs):
            found = [self._vars[name] for name, _ in specs]
            if all(v.card == card and (name in self._post) == primed
                   for v, (name, card) in zip(found, specs, strict=True)):
                return found
        widths = [bits_needed(card) for _, card in specs]
        top = max(widths, default=0)
        order: list[str] = []
        made: list[IntVar] = []
        for (name, card), width in zip(specs, widths, strict=True):
            clash = {name, _post_name(name)} & ({*self._vars, *self._post_names()})
            if clash:
                raise ValueError(f"variable {name!r} clashes with declared {sorted(clash)}")
            pre = IntVar(name, card, tuple(f"{name}#{k}" for k in range(width)))
            self._vars[name] = pre
            if primed:
                post_bits = tuple(f"{_post_name(name)}#{k}" for k in range(width))
                self._post[name] = IntVar(_post_name(name), card, post_bits, is_post=True)
            made.append(pre)
        for level in range(top):
            for var, width in zip(made, widths, strict=True):
                k = level - (top - width)
                if k < 0:
                    continue
                order.append(var.bits[k])
                if primed:
                    order.append(self._post[var.name].bits[k])
        if on_top and self.backend_name == "dd.cudd":
            for level, bit in enumerate(order):
                self.bdd.insert_var(bit, level)
        else:
            self.bdd.declare(*order)
        return made

    def _post_names(self) -> set[str]:
        return {v.name for v in self._post.values()}

    def var(self, name: str) -> IntVar:
        try:
            return self._vars[name]
        except KeyError:
            raise KeyError(f"no integer variable {name!r} is declared") from None

    def post(self, var: IntVar) -> IntVar:
        """The post-state copy of a pre-state variable."""
        try:
            return self._post[var.name]
        except KeyError:
            raise ValueError(f"variable {var.name!r} has no post-state copy") from None

    # ------------------------------------------------------------------ constants
    @property
    def true(self) -> BDDNode:
        return self.bdd.true

    @property
    def false(self) -> BDDNode:
        return self.bdd.false

    # ------------------------------------------------------------------ predicates
    def eq(self, var: IntVar, value: int) -> BDDNode:
        """The predicate ``var == value``."""
        if not 0 <= value < var.card:
            raise ValueError(f"value {value} is outside 0..{var.card - 1} of {var.name!r}")
        cube = {b: bool((value >> (var.nbits - 1 - k)) & 1) for k, b in enumerate(var.bits)}
        return self.bdd.cube(cube)

    def valid(self, vars_: Iterable[IntVar]) -> BDDNode:
        """Codes that denote values (``var < card`` for each variable).  With the bits of
        many variables interleaved this set is exponential in their number (each pending
        comparison is remembered across the others' bits): to restrict a set, use
        :meth:`valid_in`."""
        return self.valid_in(self.true, vars_)

    def valid_in(self, u: BDDNode, vars_: Iterable[IntVar]) -> BDDNode:
        """``u`` restricted to codes that denote values of ``vars_``, one variable at a
        time: as small as ``u`` allows, never the whole set :meth:`valid`."""
        for v in vars_:
            if v.card < (1 << v.nbits):
                if v.name not in self._below:  # built once per variable
                    self._below[v.name] = self.table([v], np.ones(v.card, dtype=bool))
                u &= self._below[v.name]
        return u

    def table(self, vars_: Sequence[IntVar], truth: np.ndarray) -> BDDNode:
        """The BDD of a boolean array indexed by the values of ``vars_`` (in bulk).

        Codes beyond ``card`` are false; see :class:`Tabulator` for the construction.
        """
        truth = np.asarray(truth, dtype=bool)
        return self.tabulator(vars_, truth.shape).table(truth)

    def tabulator(
        self,
        vars_: Sequence[IntVar],
        shape: Sequence[int] | None = None,
        start: Sequence[int] | None = None,
    ) -> Tabulator:
        """A :class:`Tabulator` for arrays over the block of values ``start .. start +
        shape - 1`` of ``vars_`` (by default all their values)."""
        return Tabulator(self, vars_, shape, start)

    def at_least(self, var: IntVar, bits: Sequence[BDDNode]) -> BDDNode:
        """``var >= b`` for a bit-vector ``b`` of BDDs (MSB first, ``var.nbits`` long).

        A ripple comparator from the least significant bit: ``var`` wins at the first
        differing bit from the top, ties go to ``>=``.
        """
        return self._compare(var, bits, at_least=True)

    def at_most(self, var: IntVar, bits: Sequence[BDDNode]) -> BDDNode:
        """``var <= b`` for a bit-vector ``b`` of BDDs (MSB first, ``var.nbits`` long)."""
        return self._compare(var, bits, at_least=False)

    def _compare(self, var: IntVar, bits: Sequence[BDDNode], at_least: bool) -> BDDNode:
        if len(bits) != var.nbits:
            raise ValueError(f"{var.name!r} has {var.nbits} bits, the vector has {len(bits)}")
        result = self.true  # equal vectors satisfy both
        for name, b in zip(reversed(var.bits), reversed(bits), strict=True):
            # where the bits differ they decide, where they agree the lower bits do
            v = self.bdd.var(name)
            if at_least:
                result = self.bdd.ite(v, ~b | result, ~b & result)
            else:
                result = self.bdd.ite(v, b & result, b | result)
        return result

    def in_set(self, var: IntVar, values: Iterable[int]) -> BDDNode:
        """The predicate ``var in values``."""
        mask = np.zeros(var.card, dtype=bool)
        mask[list(values)] = True
        return self.table([var], mask)

    # ------------------------------------------------------------------ operations
    def bit_names(self, vars_: Iterable[IntVar]) -> list[str]:
        return [b for v in vars_ for b in v.bits]

    def exist(self, u: BDDNode, vars_: Iterable[IntVar]) -> BDDNode:
        return self.bdd.exist(self.bit_names(vars_), u)

    def forall(self, u: BDDNode, vars_: Iterable[IntVar]) -> BDDNode:
        return self.bdd.forall(self.bit_names(vars_), u)

    def and_exists(self, u: BDDNode, w: BDDNode, vars_: Iterable[IntVar]) -> BDDNode:
        """``∃ vars. u ∧ w`` in one pass where the backend offers it."""
        names = self.bit_names(vars_)
        if self.backend_name == "dd.cudd":
            return _cudd.and_exists(u, w, names)
        return self.bdd.exist(names, u & w)

    def rename(self, u: BDDNode, mapping: Mapping[IntVar, IntVar]) -> BDDNode:
        """Substitute variables bit by bit (``mapping`` from old to new variables)."""
        bits: dict[str, str] = {}
        for old, new in mapping.items():
            if old.nbits != new.nbits:
                raise ValueError(f"cannot rename {old.name!r} to {new.name!r}: widths differ")
            bits.update(zip(old.bits, new.bits, strict=True))
        return self.bdd.let(bits, u) if bits else u

    def prime(self, u: BDDNode, vars_: Iterable[IntVar]) -> BDDNode:
        """Rename pre-state variables to their post-state copies."""
        return self.rename(u, {v: self.post(v) for v in vars_})

    def unprime(self, u: BDDNode, vars_: Iterable[IntVar]) -> BDDNode:
        """Rename post-state copies back to the pre-state variables."""
        return self.rename(u, {self.post(v): v for v in vars_})

    def restrict(self, u: BDDNode, values: Mapping[IntVar, int]) -> BDDNode:
        """Cofactor: fix each variable in ``values`` to its value."""
        bits: dict[str, bool] = {}
        for var, value in values.items():
            if not 0 <= value < var.card:
                raise ValueError(f"value {value} is outside 0..{var.card - 1} of {var.name!r}")
            for k, b in enumerate(var.bits):
                bits[b] = bool((value >> (var.nbits - 1 - k)) & 1)
        return self.bdd.let(bits, u) if bits else u

    def count(self, u: BDDNode, vars_: Sequence[IntVar]) -> int:
        """Exact number of value tuples of ``vars_`` in ``u`` (invalid codes excluded)."""
        names = self.bit_names(vars_)
        support = self.bdd.support(u)
        extra = support - set(names)
        if extra:
            raise ValueError(f"count over {[v.name for v in vars_]} but the set depends on "
                             f"{sorted(extra)[:4]}")
        w = self.valid_in(u, vars_)
        if w == self.false:
            return 0
        return int(round(self.bdd.count(w, nvars=len(names))))

    def values(self, u: BDDNode, vars_: Sequence[IntVar]) -> Iterator[tuple[int, ...]]:
        """Every value tuple of ``vars_`` in ``u`` (``u`` must depend only on them)."""
        names = self.bit_names(vars_)
        w = self.valid_in(u, vars_)
        for assignment in self.bdd.pick_iter(w, care_vars=names):
            yield tuple(
                sum(int(assignment[b]) << (v.nbits - 1 - k) for k, b in enumerate(v.bits))
                for v in vars_
            )

    def nodes(self, u: BDDNode) -> int:
        """Number of BDD nodes of ``u``."""
        return int(u.dag_size)

    def nodes_shared(self, us: Sequence[BDDNode]) -> int:
        """Number of BDD nodes of several functions, shared nodes counted once."""
        if not us:
            return 0
        if self.backend_name == "dd.cudd":
            return int(_cudd.count_nodes(list(us)))
        return len(self.bdd._bdd.descendants([u.node for u in us]))

    def support_vars(self, u: BDDNode) -> set[str]:
        """Names of the integer variables (pre and post) that ``u`` depends on."""
        return {b.rsplit("#", 1)[0] for b in self.bdd.support(u)}


class Tabulator:
    """Turns dense arrays over a block of values of some variables into BDDs, in bulk.

    The block holds the values ``start[i] .. start[i] + shape[i] - 1`` of variable ``i``.
    It is widened to an aligned run of codes, so the top bits of each variable are fixed
    on it (they form :attr:`cube`) and only the free low bits are tabulated: a large
    relation can be built block by block with memory bounded by the block.

    An array is reduced level by level from the bottom: neighbouring entries pair up and
    the distinct (low, high) pairs, found by counting when they are few and by sorting
    otherwise, become the nodes of the next level up.  An integer array gives a
    multi-terminal :class:`Diagram` this way, in one pass over the array; a boolean
    function of its leaves then becomes a BDD by the same reduction over the diagram's
    (much fewer) nodes, so the Python work is one call per BDD node.
    """

    def __init__(
        self,
        ctx: Context,
        vars_: Sequence[IntVar],
        shape: Sequence[int] | None = None,
        start: Sequence[int] | None = None,
    ) -> None:
        if len({v.name for v in vars_}) != len(vars_):
            raise ValueError("a truth table may mention each variable once")
        shape = tuple(v.card for v in vars_) if shape is None else tuple(shape)
        start = (0,) * len(vars_) if start is None else tuple(start)
        if not len(shape) == len(start) == len(vars_):
            raise ValueError(f"a block over {len(vars_)} variables needs as many extents "
                             f"and starts, got {shape} and {start}")
        fixed: dict[str, bool] = {}
        free: list[str] = []
        self._pad: list[tuple[int, int]] = []
        for v, n, s in zip(vars_, shape, start, strict=True):
            if n < 1 or s < 0 or s + n > v.card:
                raise ValueError(f"block {s}..{s + n - 1} is not inside 0..{v.card - 1} "
                                 f"of {v.name!r}")
            width = bits_needed(n) if n > 1 else 0
            while (s >> width) != ((s + n - 1) >> width):
                width += 1
            top = v.nbits - width
            fixed.update((b, bool((s >> (v.nbits - 1 - k)) & 1))
                         for k, b in enumerate(v.bits[:top]))
            free.extend(v.bits[top:])
            low = s - ((s >> width) << width)
            self._pad.append((low, (1 << width) - low - n))
        self.ctx = ctx
        self.shape = shape
        self.cube: BDDNode = ctx.bdd.cube(fixed) if fixed else ctx.true
        levels = [ctx.bdd.level_of_var(b) for b in free]
        self._perm = np.argsort(levels)
        self._names = [free[i] for i in self._perm]

    def table(self, truth: np.ndarray) -> BDDNode:
        """The set of codes where ``truth`` (shaped like the block) holds; false outside."""
        diagram = self.diagram(np.asarray(truth, dtype=bool).astype(np.int8), pad=0)
        return self.cube & diagram.bdd(diagram.leaves == 1)

    def diagram(self, values: np.ndarray, pad: int | None = None) -> Diagram:
        """The multi-terminal diagram of an integer array shaped like the block.

        Codes of the aligned run outside the block take the value ``pad``, or with
        ``None`` the nearest value of the block, which keeps the diagram small where those
        codes do not matter.
        """
        values = np.asarray(values)
        if values.shape != self.shape:
            raise ValueError(f"truth table has shape {values.shape}, expected {self.shape}")
        if not (np.issubdtype(values.dtype, np.integer) or values.dtype == bool):
            raise ValueError(f"a diagram needs integer values, got {values.dtype}")
        low, high = int(values.min()), int(values.max())
        if pad is not None:  # as np.pad takes it: in the array's type
            pad = int(np.asarray(pad).astype(values.dtype))
            low, high = min(low, pad), max(high, pad)
        narrow = np.int32 if low >= -(1 << 30) and high < 1 << 30 else np.int64
        if pad is None:  # values less low, in the narrow type, on the whole aligned run
            codes = np.pad(values, self._pad, mode="edge").astype(narrow)
            codes -= narrow(low)
        else:
            codes = np.full([a + n + b for (a, b), n in zip(self._pad, self.shape, strict=True)],
                            pad - low, dtype=narrow)
            inner = [slice(a, a + n) for (a, _), n in zip(self._pad, self.shape, strict=True)]
            np.subtract(values, low, out=codes[(..., *inner)], casting="unsafe")  # a view
        leaves, ids = _distinct(codes, high - low + 1)
        # one axis per free bit, most significant first per variable; each level pairs the
        # two halves along its bit's axis (no transpose into level order)
        ids = ids.reshape((2,) * len(self._names))
        axes = list(range(len(self._names)))
        levels = []
        k = len(leaves)
        for bit in reversed(self._perm.tolist()):
            at = (slice(None),) * axes.index(bit)
            axes.remove(bit)
            half = ids[(*at, 0)]
            uniq, ids = _distinct(_pair_keys(half, ids[(*at, 1)], k), k * k)
            ids = ids.reshape(half.shape)
            levels.append(np.divmod(uniq, k))
            k = len(uniq)
        return Diagram(self.ctx, self._names, leaves + low, levels)


@dataclass(frozen=True)
class Diagram:
    """The multi-terminal diagram of an integer array over a :class:`Tabulator`'s block:
    its distinct values (``leaves``) and, from the bottom level up, the (low, high)
    children of its distinct subfunctions over the block's free bits."""

    ctx: Context
    names: list[str]  # the free bits in level order
    leaves: np.ndarray
    levels: list[tuple[np.ndarray, np.ndarray]]

    def bdd(self, truth: np.ndarray) -> BDDNode:
        """The BDD (over the free bits) of the codes whose leaf has ``truth`` (one boolean
        per leaf)."""
        truth = np.asarray(truth, dtype=bool)
        if truth.shape != self.leaves.shape:
            raise ValueError(f"{len(self.leaves)} leaves, got {truth.shape} truth values")
        bdd = self.ctx.bdd
        funcs = [self.ctx.false, self.ctx.true]
        fid = truth.astype(np.int32)
        for name, (lo, hi) in zip(reversed(self.names), self.levels, strict=True):
            k = len(funcs)
            uniq, fid = _distinct(_pair_keys(fid[lo], fid[hi], k), k * k)
            var = bdd.var(name)
            funcs = [funcs[a] if a == b else bdd.ite(var, funcs[b], funcs[a])
                     for a, b in zip(*(w.tolist() for w in np.divmod(uniq, k)), strict=True)]
        return funcs[int(fid[0])]

    def vector(self, values: np.ndarray, nbits: int) -> list[BDDNode]:
        """``nbits`` BDDs, MSB first, spelling an integer function of the leaves (one
        value in ``0 .. 2**nbits - 1`` per leaf)."""
        values = np.asarray(values)
        if values.shape != self.leaves.shape or not np.issubdtype(values.dtype, np.integer):
            raise ValueError(f"a vector needs one integer per leaf ({len(self.leaves)})")
        if values.size and (values.min() < 0 or int(values.max()) >= 1 << nbits):
            raise ValueError(f"values must lie in 0..{(1 << nbits) - 1} for {nbits} bits")
        return [self.bdd((values >> (nbits - 1 - j)) & 1) for j in range(nbits)]


def _pair_keys(low: np.ndarray, high: np.ndarray, k: int) -> np.ndarray:
    """One key per (low, high) pair of indices below ``k``, in the narrowest safe type."""
    return low.astype(np.int32 if k * k < 1 << 31 else np.int64, copy=False) * k + high


def _distinct(keys: np.ndarray, space: int) -> tuple[np.ndarray, np.ndarray]:
    """Sorted distinct values of non-negative integers below ``space``, and the index of
    each entry among them: by marking a table when ``space`` is small, else by sorting."""
    if space <= max(4 * keys.size, 256):
        seen = np.zeros(space, dtype=bool)
        seen[keys] = True
        rank = np.cumsum(seen, dtype=np.int32 if space < 1 << 31 else np.int64) - 1
        return np.flatnonzero(seen), rank[keys]
    uniq, inverse = np.unique(keys, return_inverse=True)
    return uniq, inverse.reshape(-1)
