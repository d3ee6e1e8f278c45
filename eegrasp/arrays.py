"""numpy's `cross` and `linalg.norm` along an axis, as the same elementwise operations without their
per-call overhead (axis normalisation, moveaxis, dispatch: 20–60 µs a call, paid thousands of times
per plan on 3-vectors). Same operations in the same order, so the same bits as numpy's own."""

from __future__ import annotations

import numpy as np


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis (length 3, broadcast), as numpy.cross computes it: a1·b2 − a2·b1, …"""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def norms(x: np.ndarray, axis: int = -1, keepdims: bool = False) -> np.ndarray:
    """Euclidean norms along `axis` of a real array, as numpy.linalg.norm(x, axis=axis) computes them:
    the square root of the reduced sum of squares."""
    sq = x * x
    return np.sqrt(np.add.reduce(sq, axis=axis, keepdims=True) if keepdims else np.add.reduce(sq, axis=axis))
