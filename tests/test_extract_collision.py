"""The coal collision backend against analytic answers and an independent exact depth.

Independent checks: sphere–sphere depth 2r − d; a box pair at a known overlap; the exact
penetration depth of two convex polytopes = distance from the origin to the boundary of their
Minkowski difference (scipy ConvexHull), which coal's EPA must match on the HERI II tip hulls.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from eegrasp.hand.collision import TipCollider, mesh_volume, obb_overlap
from tests.conftest import ROSEE_CONFIGS, rosee_or_skip


def _shape(kind: str, size=(), origin=None, vertices=None, faces=None):
    return SimpleNamespace(kind=kind, size=size, origin=np.eye(4) if origin is None else origin,
                           vertices=vertices, faces=faces)


def _T(xyz=(0, 0, 0), R=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = xyz
    return T


def _icosphere_like(r: float, n: int = 12):
    """A convex polyhedron (hull of a lat-long sphere), outward faces."""
    th, ph = np.meshgrid(np.linspace(0.1, np.pi - 0.1, n), np.linspace(0, 2 * np.pi, 2 * n, endpoint=False))
    pts = np.c_[np.sin(th.ravel()) * np.cos(ph.ravel()), np.sin(th.ravel()) * np.sin(ph.ravel()), np.cos(th.ravel())]
    pts = np.vstack([pts, [[0, 0, 1], [0, 0, -1]]]) * r
    hull = ConvexHull(pts)
    faces = hull.simplices.copy()
    for k, f in enumerate(faces):  # orient outward
        c = pts[f].mean(axis=0)
        nrm = np.cross(pts[f[1]] - pts[f[0]], pts[f[2]] - pts[f[0]])
        if np.dot(nrm, c) < 0:
            faces[k] = f[[0, 2, 1]]
    return pts, faces


def test_sphere_depth_is_exact() -> None:
    """Two 2 cm spheres at centre distance d penetrate by 0.04 − d; apart → no contact."""
    col = TipCollider(["a", "b"], {"a": [_shape("sphere", (0.02,))], "b": [_shape("sphere", (0.02,))]})
    for d in (0.039, 0.03, 0.01):
        c = col.contact(0, 1, _T(), _T((d, 0, 0)))
        assert c is not None and c.depth == pytest.approx(0.04 - d, abs=1e-9)
        assert abs(abs(c.normal[0]) - 1) < 1e-9
    assert col.contact(0, 1, _T(), _T((0.0401, 0, 0))) is None


def test_box_overlap_depth() -> None:
    """Axis-aligned 0.1 m cubes offset by 0.07 m on x overlap by 0.03 m; shape origins are honoured."""
    off = _T((0.0, 0.0, 0.5))
    col = TipCollider(["a", "b"], {"a": [_shape("box", (0.1, 0.1, 0.1), off)], "b": [_shape("box", (0.1, 0.1, 0.1))]})
    c = col.contact(0, 1, _T(), _T((0.07, 0.0, 0.5)))
    assert c is not None and c.depth == pytest.approx(0.03, abs=1e-9)
    assert col.contact(0, 1, _T(), _T((0.07, 0.0, 0.0))) is None


def test_cylinder_mesh_and_sphere_kinds() -> None:
    """Cylinder (radius, length along z) vs a convex mesh sphere: depth within the mesh's facet error."""
    v, f = _icosphere_like(0.02)
    col = TipCollider(["c", "m"], {"c": [_shape("cylinder", (0.01, 0.2))],
                                   "m": [_shape("mesh", vertices=v, faces=f)]})
    assert col.solids[1][0].bvh is None  # convex mesh → hull only
    c = col.contact(0, 1, _T(), _T((0.025, 0.0, 0.0)))
    assert c is not None and c.depth == pytest.approx(0.005, abs=6e-4)
    assert col.contact(0, 1, _T(), _T((0.0305, 0.0, 0.0))) is None


def test_concave_mesh_notch_is_not_a_contact() -> None:
    """A U-shaped (concave) mesh: a small sphere in the notch touches the hull but not the mesh."""
    # U profile extruded along z: outer 3×2, notch 1 wide and 1 deep (units of 1 cm)
    prof = np.array([[0, 0], [3, 0], [3, 2], [2, 2], [2, 1], [1, 1], [1, 2], [0, 2]], float) * 0.01
    n = len(prof)
    v = np.vstack([np.c_[prof, np.zeros(n)], np.c_[prof, np.full(n, 0.01)]])
    faces = []
    for i in range(n):
        j = (i + 1) % n
        faces += [[i, j, n + j], [i, n + j, n + i]]
    tri_bottom = [[0, 1, 4], [0, 4, 5], [1, 2, 3], [1, 3, 4], [0, 5, 6], [0, 6, 7]]  # CCW
    faces += [[a, c, b] for a, b, c in tri_bottom] + [[a + n, b + n, c + n] for a, b, c in tri_bottom]
    faces = np.array(faces)
    assert mesh_volume(v, faces) == pytest.approx(5e-6, rel=1e-9)
    col = TipCollider(["u", "s"], {"u": [_shape("mesh", vertices=v, faces=faces)], "s": [_shape("sphere", (0.003,))]})
    assert col.solids[0][0].bvh is not None  # concave: triangles checked
    assert col.contact(0, 1, _T(), _T((0.015, 0.017, 0.005))) is None  # inside the notch
    c = col.contact(0, 1, _T(), _T((0.015, 0.011, 0.005)))  # touching the notch floor (y = 0.01)
    assert c is not None and c.depth > 0


def test_obb_broad_phase_is_conservative() -> None:
    """Whenever coal finds a contact, the OBB test said 'maybe' (random box poses)."""
    rng = np.random.default_rng(5)
    m = 4000
    Ra = Rotation.random(m, random_state=1).as_matrix()
    Rb = Rotation.random(m, random_state=2).as_matrix()
    ca, cb = rng.normal(0, 0.05, (m, 3)), rng.normal(0, 0.05, (m, 3))
    ea, eb = np.tile([0.05, 0.02, 0.01], (m, 1)), np.tile([0.03, 0.03, 0.005], (m, 1))
    ov = obb_overlap(Ra, ca, ea, Rb, cb, eb)
    col = TipCollider(["a", "b"], {"a": [_shape("box", tuple(2 * ea[0]))], "b": [_shape("box", tuple(2 * eb[0]))]})
    truth = np.array([col.collides(0, 1, _T(ca[k], Ra[k]), _T(cb[k], Rb[k])) for k in range(m)])
    assert truth.any() and (~truth).any()
    assert np.all(ov[truth])
    assert (ov & ~truth).sum() < 0.5 * (~truth).sum()  # and it does prune


def test_heri_tip_depth_matches_minkowski_exact() -> None:
    """coal's EPA on the HERI II tip hulls equals the exact Minkowski-difference depth."""
    rosee_or_skip()
    from eegrasp.hand.geometry import read_stl

    mdir = ROSEE_CONFIGS / "meshes" / "heri_II"
    va, fa = read_stl(mdir / "LFP2_3.STL")
    vb, fb = read_stl(mdir / "SFP1_2.STL")
    col = TipCollider(["a", "b"], {"a": [_shape("mesh", vertices=va, faces=fa)],
                                   "b": [_shape("mesh", vertices=vb, faces=fb)]})
    ha = col.solids[0][0].points
    hb = col.solids[1][0].points
    rng = np.random.default_rng(0)
    checked = 0
    for k in range(40):
        R = Rotation.random(random_state=k).as_matrix()
        t = va.mean(axis=0) - R @ vb.mean(axis=0) + rng.normal(0, 0.004, 3)
        Tb = _T(t, R)
        c = col.contact(0, 1, _T(), Tb)
        D = (ha[:, None, :] - (hb @ R.T + t)[None, :, :]).reshape(-1, 3)
        eq = ConvexHull(D).equations
        exact = float(np.min(-eq[:, 3]))  # origin inside A ⊖ B when hulls overlap
        if c is not None:
            assert c.depth == pytest.approx(exact, rel=1e-4, abs=1e-7)
            checked += 1
    assert checked >= 20


def test_flat_mesh_does_not_crash() -> None:
    """A flat (planar) collision mesh gets a 1 µm hull thickness instead of crashing qhull."""
    v = np.array([[0, 0, 0], [0.02, 0, 0], [0.02, 0.02, 0], [0, 0.02, 0]], float)
    col = TipCollider(["a", "b"], {"a": [_shape("mesh", vertices=v, faces=np.array([[0, 1, 2], [0, 2, 3]]))],
                                   "b": [_shape("sphere", (0.005,))]})
    c = col.contact(0, 1, _T(), _T((0.01, 0.01, 0.003)))
    assert c is not None and c.depth == pytest.approx(0.002, abs=2e-6)
    assert col.contact(0, 1, _T(), _T((0.01, 0.01, 0.006))) is None
