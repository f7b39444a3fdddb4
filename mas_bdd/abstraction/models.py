"""Built-in continuous-time agent models with their Jacobian bounds (growth bounds).

Each bound ``L(u)`` satisfies ``L_ii ≥ ∂f_i/∂x_i`` and ``L_ij ≥ |∂f_i/∂x_j|`` (i ≠ j) for
every state, so the reach boxes of :class:`Continuous` are sound on the whole state space.
The vehicle and the DC-DC converter are the examples of SCOTS (Rungger, Zamani, HSCC 2016).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mas_bdd.abstraction.continuous import Continuous

Disturbance = float | Sequence[float]


def _stack(*components: np.ndarray) -> np.ndarray:
    """Components of a vector field (broadcast to one shape) along a new last axis."""
    return np.stack(np.broadcast_arrays(*components), axis=-1)


def _heading_bound(gain: np.ndarray) -> np.ndarray:
    """``L(u)`` of a planar robot whose heading θ (state 2) is driven by the input only:
    position rates depend on the state through θ alone, with ``|∂/∂θ| ≤ gain``."""
    bound = np.zeros((*np.shape(gain), 3, 3))
    bound[..., 0, 2] = gain
    bound[..., 1, 2] = gain
    return bound


# ------------------------------------------------------------------------ vehicle
def _vehicle_field(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    speed, steer = u[..., 0], u[..., 1]
    alpha = np.arctan(np.tan(steer) / 2)
    scale = speed / np.cos(alpha)
    heading = alpha + x[..., 2]
    return _stack(scale * np.cos(heading), scale * np.sin(heading), speed * np.tan(steer))


def _vehicle_bound(u: np.ndarray) -> np.ndarray:
    # |u1| / cos α = |u1|·sqrt(tan²(u2)/4 + 1), the constant of SCOTS's vehicle example
    return _heading_bound(np.abs(u[..., 0]) * np.sqrt(np.tan(u[..., 1]) ** 2 / 4 + 1))


def vehicle(tau: float = 0.3, disturbance: Disturbance = 0.0) -> Continuous:
    """SCOTS's kinematic vehicle: state (x, y, θ), input (speed u1, steering angle u2).

    With the slip angle α = atan(tan(u2)/2): ẋ = u1 cos(α+θ)/cos α,
    ẏ = u1 sin(α+θ)/cos α, θ̇ = u1 tan u2; valid for |u2| < π/2.
    """
    return Continuous(_vehicle_field, _vehicle_bound, tau, 3, 2, disturbance, invariant=(0, 1))


# ------------------------------------------------------------------------ unicycle
def _unicycle_field(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    v, omega, theta = u[..., 0], u[..., 1], x[..., 2]
    return _stack(v * np.cos(theta), v * np.sin(theta), omega)


def _unicycle_bound(u: np.ndarray) -> np.ndarray:
    return _heading_bound(np.abs(u[..., 0]))


def unicycle(tau: float, disturbance: Disturbance = 0.0) -> Continuous:
    """Unicycle: state (x, y, θ), input (speed v, turn rate ω); ẋ = v cos θ,
    ẏ = v sin θ, θ̇ = ω."""
    return Continuous(_unicycle_field, _unicycle_bound, tau, 3, 2, disturbance, invariant=(0, 1))


# ------------------------------------------------------------------------ omnidirectional
def _omni_field(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    a, b, omega = u[..., 0], u[..., 1], u[..., 2]
    c, s = np.cos(x[..., 2]), np.sin(x[..., 2])
    return _stack(a * c + b * s, a * s - b * c, omega)


def _omni_bound(u: np.ndarray) -> np.ndarray:
    # |∂ẋ/∂θ| = |−u sin θ + v cos θ| ≤ sqrt(u² + v²) (Cauchy–Schwarz), the same for ẏ
    return _heading_bound(np.hypot(u[..., 0], u[..., 1]))


def omnidirectional(tau: float, disturbance: Disturbance = 0.0) -> Continuous:
    """Omnidirectional robot: state (x, y, θ), input (u, v, ω) with body-frame velocity
    (u, v) and turn rate ω; ẋ = u cos θ + v sin θ, ẏ = u sin θ − v cos θ, θ̇ = ω."""
    return Continuous(_omni_field, _omni_bound, tau, 3, 3, disturbance, invariant=(0, 1))


# ------------------------------------------------------------------------ DC-DC converter
# SCOTS's boost converter; the second state is 5 × the capacitor voltage
XC, XL, RC, RL, RO, VS = 70.0, 3.0, 0.005, 0.05, 1.0, 1.0
DCDC_A = (
    np.array([[-RL / XL, 0.0], [0.0, -1 / (XC * (RO + RC))]]),
    np.array(
        [
            [-(RL + RO * RC / (RO + RC)) / XL, -RO / (5 * (RO + RC)) / XL],
            [5 * RO / (RO + RC) / XC, -1 / (XC * (RO + RC))],
        ]
    ),
)
DCDC_B = np.array([VS / XL, 0.0])


def _offdiagonal_abs(a: np.ndarray) -> np.ndarray:
    """The Jacobian bound of ``ẋ = A x + b``: ``A`` with its off-diagonal entries made
    nonnegative."""
    diagonal = np.eye(len(a), dtype=bool)
    return np.where(diagonal, a, np.abs(a))


DCDC_L = tuple(_offdiagonal_abs(a) for a in DCDC_A)


def _dcdc_mode_is_one(u: np.ndarray) -> np.ndarray:
    mode = u[..., 0]
    if not np.isin(mode, (1.0, 2.0)).all():
        raise ValueError(f"the dcdc input is the mode number 1 or 2, got {np.unique(mode)}")
    return mode == 1


def _dcdc_field(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    first = _dcdc_mode_is_one(u)[..., None]
    return np.where(first, x @ DCDC_A[0].T, x @ DCDC_A[1].T) + DCDC_B


def _dcdc_affine(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.where(_dcdc_mode_is_one(u)[..., None, None], *DCDC_A), DCDC_B


def _dcdc_bound(u: np.ndarray) -> np.ndarray:
    return np.where(_dcdc_mode_is_one(u)[..., None, None], *DCDC_L)


def dcdc(tau: float = 0.5, disturbance: Disturbance = 0.0) -> Continuous:
    """SCOTS's DC-DC boost converter: state (inductor current, 5 × capacitor voltage),
    input the switch mode 1 or 2 (one component); ẋ = A_mode x + b, switched affine."""
    return Continuous(_dcdc_field, _dcdc_bound, tau, 2, 1, disturbance, affine=_dcdc_affine)


# ------------------------------------------------------------------------ integrator
def _integrator_field(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    return np.broadcast_to(u, np.broadcast_shapes(x.shape, u.shape))


def _integrator_bound(u: np.ndarray) -> np.ndarray:
    dim = u.shape[-1]
    return np.zeros((*u.shape[:-1], dim, dim))


def integrator(tau: float, dim: int = 2, disturbance: Disturbance = 0.0) -> Continuous:
    """Single integrator ẋ = u in ``dim`` dimensions: the state moves by τu, and the
    reach box of a cell is exactly that cell moved (widened by τw with a disturbance)."""
    return Continuous(_integrator_field, _integrator_bound, tau, dim, dim, disturbance,
                      invariant=tuple(range(dim)))
