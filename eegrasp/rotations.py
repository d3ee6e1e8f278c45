"""Rotation matrices from Euler angles, quaternions and axis-angle, in plain numpy.

The object reader and the pose search need only a handful of conversions; importing
`scipy.spatial.transform` for them costs ~0.24 s of start-up (it pulls in scipy.spatial and
scipy.linalg), more than a whole plan. Conventions are scipy's, so files mean the same thing:
an upper-case sequence ("ZYZ") is intrinsic (R = R_a(α) R_b(β) R_c(γ)), a lower-case one ("xyz")
extrinsic (R = R_c(γ) R_b(β) R_a(α)); quaternions are scalar-last (x, y, z, w). Batched on the
first axis where it matters (the search builds thousands of poses at once).
"""

from __future__ import annotations

import numpy as np

_AXES = {"x": 0, "y": 1, "z": 2}


def elementary(axis: str, angle: float) -> np.ndarray:
    """The 3 × 3 rotation by `angle` (rad) about the coordinate axis 'x', 'y' or 'z'."""
    k = _AXES[axis.lower()]
    c, s = np.cos(angle), np.sin(angle)
    i, j = (k + 1) % 3, (k + 2) % 3
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def from_euler(seq: str, angles: np.ndarray | list[float] | tuple[float, ...]) -> np.ndarray:
    """scipy's `Rotation.from_euler(seq, angles).as_matrix()` for one 3-angle sequence (radians)."""
    if len(seq) != 3 or not (seq.isupper() or seq.islower()) or any(c.lower() not in _AXES for c in seq):
        raise ValueError(f"unknown Euler sequence {seq!r}")
    a = np.asarray(angles, dtype=float).reshape(3)
    mats = [elementary(c, v) for c, v in zip(seq, a, strict=True)]
    if seq.isupper():  # intrinsic: rotate about the moving axes, left to right
        return mats[0] @ mats[1] @ mats[2]
    return mats[2] @ mats[1] @ mats[0]


def as_euler_zyz(R: np.ndarray) -> np.ndarray:
    """Intrinsic Z-Y-Z angles (rad) of a rotation matrix: θ ∈ [0, π]; at gimbal lock the third is 0.

    Matches scipy's `as_euler("ZYZ")` (which also sets the third angle to zero at θ = 0 or π).
    """
    R = np.asarray(R, dtype=float)
    theta = float(np.arccos(np.clip(R[2, 2], -1.0, 1.0)))
    if abs(np.sin(theta)) > 1e-7:
        return np.array([np.arctan2(R[1, 2], R[0, 2]), theta, np.arctan2(R[2, 1], -R[2, 0])])
    if R[2, 2] > 0:  # θ = 0: R = Rz(φ + ψ)
        return np.array([np.arctan2(R[1, 0], R[0, 0]), 0.0, 0.0])
    return np.array([np.arctan2(-R[0, 1], R[1, 1]), np.pi, 0.0])  # θ = π: R = Rz(φ) Ry(π) Rz(ψ)


def from_quat(q: np.ndarray | list[float]) -> np.ndarray:
    """Rotation matrix of a quaternion (x, y, z, w), normalised first."""
    x, y, z, w = np.asarray(q, dtype=float).reshape(4) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def axis_angle(axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rodrigues: rotations (N, 3, 3) by `angles` (N,) about unit `axes` (N, 3)."""
    u = np.atleast_2d(np.asarray(axes, dtype=float))
    t = np.asarray(angles, dtype=float).reshape(-1)
    K = np.zeros((u.shape[0], 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -u[:, 2], u[:, 1], -u[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = u[:, 2], -u[:, 1], u[:, 0]
    s, c = np.sin(t)[:, None, None], (1.0 - np.cos(t))[:, None, None]
    return np.eye(3)[None] + s * K + c * (K @ K)


def align(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotations (N, 3, 3) taking unit vectors u (3,) or (N, 3) onto unit vectors v (N, 3), the shortest way.

    Antiparallel pairs rotate by π about an axis perpendicular to u (deterministic choice).
    """
    v = np.atleast_2d(np.asarray(v, dtype=float))
    u = np.broadcast_to(np.asarray(u, dtype=float), v.shape)
    axis = np.cross(u, v)
    s = np.linalg.norm(axis, axis=1)
    c = np.sum(u * v, axis=1)
    perp = np.cross(u, np.eye(3)[np.argmin(np.abs(u), axis=1)])
    axis = np.where((s > 1e-12)[:, None], axis, perp)
    axis = axis / np.linalg.norm(axis, axis=1, keepdims=True)
    return axis_angle(axis, np.arctan2(s, c))


def random_rotations(rng: np.random.Generator, n: int, max_angle: float) -> np.ndarray:
    """n rotations (n, 3, 3) about uniformly random axes by angles uniform in [0, max_angle] (rad)."""
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return axis_angle(axes, rng.uniform(0.0, max_angle, size=n))
