"""User models for the spec-file tests, imported by name (``user_models:...``)."""

import numpy as np


def drift(x, u):
    """ẋ = u (2-D)."""
    return np.broadcast_to(u, np.broadcast_shapes(x.shape, u.shape))


def drift_bound(u):
    return np.zeros((*u.shape[:-1], 2, 2))


def negative_bound(u):
    out = np.zeros((*u.shape[:-1], 2, 2))
    out[..., 0, 1] = -1.0
    return out


def wrong_shape_bound(u):
    return np.zeros((3, 3))


def nan_field(x, u):
    return np.full(np.broadcast_shapes(x.shape, u.shape), np.nan)


raise_on_import = None


def pendulum_like(x, u):
    """ẋ0 = u0, ẋ1 = sin(x0) + u1: reads x0, ignores x1."""
    return np.stack(np.broadcast_arrays(u[..., 0] + 0 * x[..., 0], np.sin(x[..., 0]) + u[..., 1]),
                    axis=-1)


def pendulum_like_bound(u):
    out = np.zeros((*u.shape[:-1], 2, 2))
    out[..., 1, 0] = 1.0
    return out
