"""Continuous-time dynamics ``ẋ = f(x, u) + d`` sampled at τ, with growth-bound reach boxes.

The reach set of a cell ``c + [-η/2, η/2]`` under a constant input ``u`` is covered by the
box ``φ(τ, c, u) ± r(τ)``, where ``r`` solves the comparison system ``ṙ = L(u) r + w``,
``r(0) = η/2``, and ``L(u)`` bounds the Jacobian of ``f``: ``L_ii(u) ≥ ∂f_i/∂x_i`` and
``L_ij(u) ≥ |∂f_i/∂x_j|`` for ``i ≠ j`` on the states the trajectories visit, with
``|d_i| ≤ w_i``. Then ``r(τ) = e^{L(u)τ} η/2 + ∫₀^τ e^{L(u)s} w ds`` is a growth bound
(Reissig, Weber, Rungger, IEEE TAC 2017, Thm. VIII.5) and the abstraction built from the
boxes is related to the sampled system by a feedback refinement relation (Thm. VIII.4).
As in SCOTS (Rungger, Zamani, HSCC 2016) the centre and the radius are integrated with
RK4, so the boxes are sound up to RK4's error, which ``substeps`` makes small.

Two declarations let the abstraction skip work without changing its boxes. A dimension
in ``invariant`` is one that ``f`` does not read (a robot's position): the flow then
commutes with shifts along it, ``φ(τ, x + s e_d, u) = φ(τ, x, u) + s e_d``, so reach boxes
need integrating once per cell of the other dimensions (:meth:`Continuous.refute_invariance`
tests the claim on random shifts). ``affine`` gives ``f(x, u) = A(u) x + b(u)`` in closed
form: the flow is then the exact ``e^{A τ} x + ∫₀^τ e^{A s} b ds`` instead of RK4.

Cells are half-open, so on a dimension that evolves on its own (its row of ``L(u)`` is
zero off the diagonal and it has no disturbance: ``ẋ_d = g(x_d, u)``, a 1-D flow, which
preserves order) the image of ``[a, b)`` is ``[φ(a), φ(b))``: the box is open above there,
and a heading that only turns does not spill into the next cell when it lands on an edge.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mas_bdd.abstraction.dynamics import ReachBoxes

VectorField = Callable[[np.ndarray, np.ndarray], np.ndarray]
JacobianBound = Callable[[np.ndarray], np.ndarray]
AffineField = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

CHUNK_POINTS = 1 << 15  # (input, cell) pairs integrated at once: bounds working memory


def _rk4(
    rhs: Callable[[np.ndarray], np.ndarray], x: np.ndarray, tau: float, substeps: int
) -> np.ndarray:
    """Classical fourth-order Runge–Kutta over ``[0, τ]`` in ``substeps`` equal steps."""
    h = tau / substeps
    for _ in range(substeps):
        k1 = rhs(x)
        k2 = rhs(x + (h / 2) * k1)
        k3 = rhs(x + (h / 2) * k2)
        k4 = rhs(x + h * k3)
        x = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def expm(m: np.ndarray) -> np.ndarray:
    """Matrix exponential of small square matrices (stacked on leading axes): Taylor
    series after scaling by a power of two, then squaring back."""
    m = np.asarray(m, dtype=float)
    norm = float(np.abs(m).sum(axis=-1).max(initial=0.0))
    halvings = max(0, int(np.ceil(np.log2(norm))) + 1) if norm > 0 else 0
    a = m / 2.0**halvings
    out = term = np.broadcast_to(np.eye(m.shape[-1]), m.shape)
    for k in range(1, 20):
        term = term @ a / k
        out = out + term
    for _ in range(halvings):
        out = out @ out
    return out


def _affine_map(e: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``e[:n, :n] x + e[:n, n]`` for ``e`` of shape ``(..., n+1, n+1)`` and states ``x``
    of shape ``(..., n)``, broadcasting their leading axes.

    Up to two dimensions one product or the sum of two is the same float in any order,
    so columns of numpy arithmetic give exactly ``einsum("...ij,...j->...i")`` without
    its slow broadcasting loop (ten times faster on the DC-DC grid); beyond, einsum's
    own order of summation (its SIMD lanes) is kept by calling it.
    """
    n = x.shape[-1]
    if n > 2:
        return np.einsum("...ij,...j->...i", e[..., :n, :n], x) + e[..., :n, n]
    out = np.empty((*np.broadcast_shapes(e.shape[:-2], x.shape[:-1]), n))
    for i in range(n):
        acc = e[..., i, 0] * x[..., 0]
        if n == 2:
            acc += e[..., i, 1] * x[..., 1]
        np.add(acc, e[..., i, n], out=out[..., i])
    return out


@dataclass(frozen=True)
class Continuous:
    """``ẋ = f(x, u) + d``, ``|d| ≤ disturbance``, under inputs held constant for ``tau``.

    ``f(x, u)`` is vectorised: ``x`` of shape ``(..., state_dim)`` and ``u`` of shape
    ``(..., input_dim)`` with broadcasting leading axes; it returns ``ẋ`` of the broadcast
    shape (or one that broadcasts to it). ``growth(u)`` returns the Jacobian bound ``L(u)``,
    shape ``(..., state_dim, state_dim)`` (or broadcastable), nonnegative off the diagonal;
    the comparison system ``ṙ = L(u) r + w`` gives the reach-box radius. ``step`` is the
    nominal sampled system (no disturbance), for simulation.
    """

    f: VectorField
    growth: JacobianBound
    tau: float
    state_dim: int
    input_dim: int
    disturbance: float | Sequence[float] = 0.0
    substeps: int = 5
    invariant: tuple[int, ...] = ()
    affine: AffineField | None = None

    def __post_init__(self) -> None:
        for name in ("state_dim", "input_dim", "substeps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise ValueError(f"{name} must be a positive whole number, got {value!r}")
        if not (callable(self.f) and callable(self.growth)):
            raise ValueError("f and growth must be callables")
        tau = float(self.tau)
        if not np.isfinite(tau) or tau <= 0:
            raise ValueError(f"the sampling time tau must be a positive number, got {self.tau!r}")
        n = int(self.state_dim)
        w = np.asarray(self.disturbance, dtype=float)
        if w.ndim > 1 or w.size not in (1, n):
            raise ValueError(
                f"disturbance needs one bound or one per state dimension ({n}), got {w.size}"
            )
        w = np.broadcast_to(w, (n,))
        if not np.isfinite(w).all() or (w < 0).any():
            raise ValueError(f"disturbance bounds must be finite and nonnegative, got {w}")
        object.__setattr__(self, "tau", tau)
        object.__setattr__(self, "state_dim", n)
        object.__setattr__(self, "input_dim", int(self.input_dim))
        object.__setattr__(self, "substeps", int(self.substeps))
        object.__setattr__(self, "disturbance", tuple(float(v) for v in w))
        inv = tuple(self.invariant)
        if any(isinstance(d, bool) or not isinstance(d, int | np.integer) or not 0 <= d < n
               for d in inv) or len(set(inv)) != len(inv):
            raise ValueError(f"invariant must list distinct state dimensions 0..{n - 1}, "
                             f"got {list(inv)}")
        object.__setattr__(self, "invariant", tuple(sorted(int(d) for d in inv)))
        if self.affine is not None and not callable(self.affine):
            raise ValueError("affine must be a callable u -> (A(u), b(u))")

    def refute_invariance(
        self, lower: Sequence[float], upper: Sequence[float], inputs: np.ndarray,
        samples: int = 256, seed: int = 0,
    ) -> tuple[int, np.ndarray, np.ndarray, float] | None:
        """A counterexample ``(d, x, u, s)`` to the declared invariance, with
        ``f(x + s e_d, u) ≠ f(x, u)``, among random states of the box ``lower .. upper``,
        inputs and shifts up to the box's width; None when every sample agrees."""
        if not self.invariant:
            return None
        rng = np.random.default_rng(seed)
        lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        inputs = self._vectors(inputs, self.input_dim, "input").reshape(-1, self.input_dim)
        x = rng.uniform(lower, upper, (samples, self.state_dim))
        u = inputs[rng.integers(0, len(inputs), samples)]
        base = np.asarray(self.f(x, u), dtype=float)
        scale = np.abs(base).max(initial=0.0) + 1.0
        for d in self.invariant:
            width = max(float(upper[d] - lower[d]), 1.0)
            s = rng.uniform(-width, width, samples)
            moved = x.copy()
            moved[:, d] += s
            diff = np.abs(np.asarray(self.f(moved, u), dtype=float) - base).max(axis=-1)
            bad = np.flatnonzero(~(diff <= 1e-12 * scale))
            if bad.size:
                i = int(bad[0])
                return d, x[i], u[i], float(s[i])
        return None

    def step(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """State after ``tau`` from ``x`` under constant ``u`` (RK4, nominal dynamics)."""
        x = self._vectors(x, self.state_dim, "state")
        u = self._vectors(u, self.input_dim, "input")
        return self._flow(x, u)

    def reach_boxes(self, centres: np.ndarray, eta: np.ndarray, inputs: np.ndarray) -> ReachBoxes:
        """Boxes ``φ(τ, c, u) ± r(τ)`` for every (input, cell), in chunks of cells; closed,
        but open above on dimensions that evolve on their own (see below)."""
        n = self.state_dim
        centres = self._vectors(centres, n, "cell centre")
        inputs = self._vectors(inputs, self.input_dim, "input")
        eta = np.asarray(eta, dtype=float)
        if centres.ndim != 2 or inputs.ndim != 2 or eta.shape != (n,):
            raise ValueError(
                f"reach_boxes needs centres (cells, {n}), eta ({n},) and inputs "
                f"(inputs, {self.input_dim}); got {centres.shape}, {eta.shape}, {inputs.shape}"
            )
        radius = self.radius(eta, inputs)[:, None, :]
        if self.affine is not None:  # no RK4 stages to hold: one pass, one expm
            mid = self._flow(centres[None], inputs[:, None, :])
        else:
            mid = np.empty((len(inputs), len(centres), n))
            chunk = max(1, CHUNK_POINTS // max(1, len(inputs)))
            for start in range(0, len(centres), chunk):
                part = centres[None, start : start + chunk]
                mid[:, start : start + chunk] = self._flow(part, inputs[:, None, :])
        hi = np.empty(mid.shape)
        lo = mid if mid.flags.writeable else np.empty(mid.shape)
        for d in range(n):  # a column at a time: numpy loops slowly over a short last axis
            np.add(mid[..., d], radius[..., d], out=hi[..., d])
            np.subtract(mid[..., d], radius[..., d], out=lo[..., d])
        # a dimension whose row of L(u) is zero off the diagonal, without disturbance,
        # follows a 1-D flow ẋ_d = g(x_d): order-preserving, so the image of the half-open
        # interval [a, b) is [φ(a), φ(b)) and the box's upper bound is not attained
        bound = self._bound(inputs)
        coupled = (np.abs(bound) * ~np.eye(n, dtype=bool)).sum(axis=-1) > 0
        coupled |= np.asarray(self.disturbance) > 0
        return ReachBoxes(lo=lo, hi=hi, lo_closed=np.ones(n, dtype=bool),
                          hi_closed=coupled[:, None, :])

    def tube(self, centres: np.ndarray, eta: np.ndarray,
             inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Boxes ``lo .. hi`` (shape ``(substeps, inputs, cells, n)``) that together
        contain every state the system passes through over ``[0, τ]`` from each cell
        under each input, one box per RK4 substep ``[t_j, t_{j+1}]``.

        Each is the join of the reach boxes ``φ(t, c, u) ± r(t)`` at both ends (the cell
        itself at ``t = 0``), widened by ``h² / 8 · |L| M`` with ``M`` twice the largest
        ``|f|`` met at the substeps: how far a curve whose second derivative is at most
        ``|L| M`` strays from its chord over a substep ``h``.  Sound where ``|L(u)|``
        bounds ``|∂f/∂x|`` entrywise, as for every built-in model.
        """
        n = self.state_dim
        centres = self._vectors(centres, n, "cell centre")[None]
        inputs = self._vectors(inputs, self.input_dim, "input")[:, None, :]
        eta = np.asarray(eta, dtype=float)
        h = self.tau / self.substeps
        bound = self._bound(inputs[:, 0])
        w = np.asarray(self.disturbance)
        shape = (inputs.shape[0], centres.shape[1], n)
        x, r = np.broadcast_to(centres, shape), np.broadcast_to(eta / 2, (len(inputs), n))
        lo, hi = [x - r[:, None]], [x + r[:, None]]
        speed = np.zeros((len(inputs), n))
        step = dataclasses.replace(self, tau=h, substeps=1)
        for _ in range(self.substeps):
            speed = np.maximum(speed, np.abs(np.broadcast_to(self.f(x, inputs), shape))
                               .max(axis=1))
            x = step._flow(x, inputs)
            r = _rk4(lambda v: np.einsum("...ij,...j->...i", bound, v) + w, r, h, 1)
            lo.append(x - r[:, None])
            hi.append(x + r[:, None])
        margin = (h * h / 8 * np.einsum("kij,kj->ki", np.abs(bound), 2 * speed))[:, None]
        low, high = np.stack(lo), np.stack(hi)
        return (np.minimum(low[:-1], low[1:]) - margin,
                np.maximum(high[:-1], high[1:]) + margin)

    def radius(self, eta: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """Growth-bound radius ``r(τ)`` of a cell of widths ``eta``, one per input
        (shape ``(inputs, n)``); it does not depend on the cell."""
        n = self.state_dim
        inputs = self._vectors(inputs, self.input_dim, "input")
        eta = np.asarray(eta, dtype=float)
        if eta.shape != (n,) or not np.isfinite(eta).all() or (eta <= 0).any():
            raise ValueError(f"cell widths eta must be {n} positive numbers, got {eta}")
        lead = inputs.shape[:-1]
        bound = self._bound(inputs)
        w = np.asarray(self.disturbance)
        r0 = np.broadcast_to(eta / 2, (*lead, n))
        r = _rk4(lambda r: np.einsum("...ij,...j->...i", bound, r) + w, r0, self.tau,
                 self.substeps)
        if not np.isfinite(r).all() or (r < 0).any():
            raise ValueError(
                f"the growth-bound radius became negative or not finite over tau={self.tau} "
                f"(RK4 unstable for this Jacobian bound): increase substeps "
                f"(now {self.substeps})"
            )
        return r

    def _bound(self, inputs: np.ndarray) -> np.ndarray:
        """``L(u)`` per input, shape ``(..., n, n)``, checked."""
        n = self.state_dim
        lead = inputs.shape[:-1]
        bound = np.asarray(self.growth(inputs), dtype=float)
        try:
            bound = np.broadcast_to(bound, (*lead, n, n))
        except ValueError:
            raise ValueError(
                f"growth returned shape {bound.shape}, expected {(*lead, n, n)}: one "
                f"{n}×{n} Jacobian bound per input"
            ) from None
        if not np.isfinite(bound).all():
            raise ValueError("growth returned NaN or infinity in the Jacobian bound")
        negative = (bound < 0) & ~np.eye(n, dtype=bool)
        if negative.any():
            *k, i, j = (int(v) for v in np.argwhere(negative)[0])
            raise ValueError(
                f"growth returned a negative off-diagonal entry L[{i}, {j}] = "
                f"{bound[(*k, i, j)]:g} for input {inputs[tuple(k)]}: an entry (i, j) with "
                "i ≠ j must bound |∂f_i/∂x_j|"
            )
        return bound

    def _flow(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The nominal dynamics over τ (exact for an affine field, else RK4), with the
        output checked."""
        shape = (*np.broadcast_shapes(x.shape[:-1], u.shape[:-1]), self.state_dim)
        if self.affine is not None:
            return self._checked(x, u, shape, self._affine_flow(x, u, shape))

        def rhs(y: np.ndarray) -> np.ndarray:
            dy = np.asarray(self.f(y, u), dtype=float)
            try:
                return np.broadcast_to(dy, shape)
            except ValueError:
                raise ValueError(
                    f"f returned shape {dy.shape}, expected {shape}: one derivative of "
                    f"{self.state_dim} components per state and input"
                ) from None

        return self._checked(x, u, shape, _rk4(rhs, x, self.tau, self.substeps))

    def _affine_flow(self, x: np.ndarray, u: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        """``e^{Aτ} x + ∫₀^τ e^{As} b ds``, from the exponential of ``[[A, b], [0, 0]] τ``,
        taken once per input of ``u`` before broadcasting against the states."""
        n = self.state_dim
        a, b = (np.asarray(v, dtype=float) for v in self.affine(u))
        lead = u.shape[:-1]
        m = np.zeros((*lead, n + 1, n + 1))
        m[..., :n, :n] = np.broadcast_to(a, (*lead, n, n))
        m[..., :n, n] = np.broadcast_to(b, (*lead, n))
        e = expm(m * self.tau)
        return np.broadcast_to(_affine_map(e, x), shape)

    def _checked(self, x: np.ndarray, u: np.ndarray, shape: tuple[int, ...],
                 out: np.ndarray) -> np.ndarray:
        """``out`` when every state is finite; else an error naming where it failed."""
        if np.isfinite(out).all():  # one pass; the reduction over the last axis is slow
            return out
        bad = ~np.isfinite(out).all(axis=-1)
        if bad.any():
            where = tuple(int(i) for i in np.argwhere(bad)[0])
            x0 = np.broadcast_to(x, shape)[where]
            u0 = np.broadcast_to(u, (*shape[:-1], self.input_dim))[where]
            raise ValueError(
                f"f produced NaN or infinity integrating from x = {x0} under u = {u0}"
            )
        return out

    @staticmethod
    def _vectors(a: np.ndarray, dim: int, what: str) -> np.ndarray:
        a = np.asarray(a, dtype=float)
        if a.ndim == 0 or a.shape[-1] != dim:
            raise ValueError(f"{what} vectors need {dim} components, got shape {a.shape}")
        return a
