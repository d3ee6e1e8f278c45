"""Superquadric surface meshes and closed-form volumes, for the simulated object."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from eegrasp.objects.superquadric import Superquadric
from eegrasp.objects.superquadric import spow as _spow


def superquadric_mesh(
    a: Sequence[float] | np.ndarray, epsilon: Sequence[float] | np.ndarray, n_eta: int = 24, n_omega: int = 48
) -> tuple[np.ndarray, np.ndarray]:
    """Closed triangle mesh (vertices (V,3), faces (F,3), outward winding) of a superquadric.

    Parametric form (eq. 8 of the paper): x = a1 c(η)^ε1 c(ω)^ε2, y = a2 c(η)^ε1 s(ω)^ε2,
    z = a3 s(η)^ε1, with signed powers; η in (−π/2, π/2) on `n_eta − 1` rings plus the two poles,
    ω on `n_omega` meridians.
    """
    a = np.asarray(a, dtype=float)
    e1, e2 = (float(v) for v in epsilon)
    eta = np.linspace(-math.pi / 2, math.pi / 2, n_eta + 1)[1:-1]
    omega = np.linspace(-math.pi, math.pi, n_omega, endpoint=False)
    E, W = np.meshgrid(eta, omega, indexing="ij")
    ce, se = _spow(np.cos(E), e1), _spow(np.sin(E), e1)
    x = a[0] * ce * _spow(np.cos(W), e2)
    y = a[1] * ce * _spow(np.sin(W), e2)
    z = a[2] * se
    rings = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    south = np.array([[0.0, 0.0, -a[2]]])
    north = np.array([[0.0, 0.0, a[2]]])
    V = np.concatenate([rings, south, north])
    n_r = len(eta)
    s_idx, n_idx = n_r * n_omega, n_r * n_omega + 1
    faces: list[tuple[int, int, int]] = []

    def vid(i: int, j: int) -> int:
        return i * n_omega + (j % n_omega)

    for j in range(n_omega):
        faces.append((s_idx, vid(0, j + 1), vid(0, j)))
        faces.append((n_idx, vid(n_r - 1, j), vid(n_r - 1, j + 1)))
        for i in range(n_r - 1):
            v00, v01, v10, v11 = vid(i, j), vid(i, j + 1), vid(i + 1, j), vid(i + 1, j + 1)
            faces.append((v00, v01, v11))
            faces.append((v00, v11, v10))
    return V, np.asarray(faces, dtype=np.int64)


def mesh_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume of a closed triangle mesh (positive for outward winding)."""
    v0, v1, v2 = vertices[faces[:, 0]], vertices[faces[:, 1]], vertices[faces[:, 2]]
    return float(np.einsum("ij,ij->i", v0, np.cross(v1, v2)).sum() / 6.0)


def superquadric_volume(a: Sequence[float] | np.ndarray, epsilon: Sequence[float] | np.ndarray) -> float:
    """Closed-form volume of the solid with semi-axes `a` and exponents `epsilon` (`Superquadric.volume`)."""
    return Superquadric(a=np.asarray(a, dtype=float), eps=np.asarray(epsilon, dtype=float)).volume()
