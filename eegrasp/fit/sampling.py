"""Seeded surface sampling: points spread evenly over a superquadric or a triangle mesh.

Both draw triangles with probability proportional to their area and a uniform point in each, so the
density is even over the surface whatever the exponents (the parametric η-ω grid crowds points into
the edges of a box-like shape). Superquadric samples are then pushed along their ray onto the exact
surface. Used to turn a mesh into a cloud, by the benchmark and the tests, and for the coverage of
a fit.
"""

from __future__ import annotations

import numpy as np

from eegrasp.objects.superquadric import Superquadric


def sample_triangles(vertices: np.ndarray, faces: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """n points uniform over the area of a triangle mesh (V,3), (F,3) → (n,3); degenerate faces never drawn."""
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces, dtype=np.int64)]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    total = float(area.sum())
    if not np.isfinite(total) or total <= 0:
        raise ValueError("the mesh has no area")
    idx = rng.choice(len(tri), size=n, p=area / total)
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1.0
    u, v = np.where(flip, 1.0 - u, u), np.where(flip, 1.0 - v, v)
    t = tri[idx]
    return t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])


def superquadric_mesh(sq: Superquadric, n_eta: int = 48, n_omega: int = 96) -> tuple[np.ndarray, np.ndarray]:
    """A closed triangle mesh of the surface in the OBJECT frame: (V,3) vertices, (F,3) faces."""
    eta = np.linspace(-np.pi / 2, np.pi / 2, n_eta)[1:-1]
    omega = np.linspace(-np.pi, np.pi, n_omega, endpoint=False)
    E, O = np.meshgrid(eta, omega, indexing="ij")
    ring = sq.surface_object(E.ravel(), O.ravel())
    a3 = float(sq.a[2])
    verts = np.vstack([ring, [[0.0, 0.0, -a3], [0.0, 0.0, a3]]])
    m, k = n_eta - 2, n_omega
    south, north = m * k, m * k + 1
    i = np.arange(m - 1)[:, None] * k
    j = np.arange(k)[None, :]
    a, b = i + j, i + (j + 1) % k
    c, d = a + k, b + k
    quads = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    cap_s = np.stack([np.full(k, south), (np.arange(k) + 1) % k, np.arange(k)], -1)
    top = (m - 1) * k
    cap_n = np.stack([np.full(k, north), top + np.arange(k), top + (np.arange(k) + 1) % k], -1)
    return verts, np.vstack([quads, cap_s, cap_n]).astype(np.int64)


def project_to_surface(sq: Superquadric, q: np.ndarray) -> np.ndarray:
    """Object-frame points pushed along their ray through the centre onto the surface (F = 1)."""
    tmp = Superquadric(sq.a, sq.eps)
    logG = 0.5 * float(sq.eps[0]) * tmp.log_inside_outside(q)
    return q * np.exp(-logG)[:, None]


def sample_superquadric(sq: Superquadric, n: int, rng: np.random.Generator, fine: bool = True) -> np.ndarray:
    """n points spread evenly over the superquadric's surface, palm frame (n,3) (`fine=False`: a coarser mesh)."""
    verts, faces = superquadric_mesh(sq) if fine else superquadric_mesh(sq, 20, 40)
    q = sample_triangles(verts, faces, n, rng)
    return sq.to_palm(project_to_surface(sq, q))


def sample_superquadric_normals(sq: Superquadric, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Surface samples (n,3) and their outward normals (n,3), palm frame (a depth view keeps n·v < 0)."""
    p = sample_superquadric(sq, n, rng)
    return p, sq.normals(p)
