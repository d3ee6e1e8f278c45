"""Superquadric: F, radial distance, normals, surface, volume and support against closed forms."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from eegrasp.objects import Superquadric, spow


def sq(a, eps, pos=(0.0, 0.0, 0.0), rot=None) -> Superquadric:
    """A superquadric with an optional pose."""
    return Superquadric(
        np.array(a, float), np.array(eps, float), np.array(pos, float), np.eye(3) if rot is None else rot
    )


AXES_AND_PLANES = np.array(
    [
        [0.05, 0.0, 0.0],
        [0.0, -0.04, 0.0],
        [0.0, 0.0, 0.03],
        [0.02, 0.0, -0.02],
        [0.0, 0.01, 0.02],
        [-0.03, 0.02, 0.0],
        [0.01, -0.02, 0.015],
        [-0.04, -0.01, -0.01],
    ]
)


def test_sphere_closed_forms_including_coordinate_planes() -> None:
    """Sphere of radius r: F = |p|²/r², d = |p| − r, outward normal p/|p|, everywhere."""
    r = 0.03
    s = sq([r, r, r], [1.0, 1.0], pos=[0.1, -0.2, 0.3])
    p = AXES_AND_PLANES + s.position
    q = AXES_AND_PLANES
    nq = np.linalg.norm(q, axis=1)
    np.testing.assert_allclose(s.inside_outside(p), nq**2 / r**2, rtol=1e-12)
    np.testing.assert_allclose(s.radial_distance(p), nq - r, atol=1e-15)
    np.testing.assert_allclose(s.normals(p), q / nq[:, None], atol=1e-12)


def test_ellipsoid_closed_forms() -> None:
    """Ellipsoid: F = Σ(x_i/a_i)², d = |p|(1 − F^−½), normal ∝ (x/a1², y/a2², z/a3²)."""
    a = np.array([0.02, 0.035, 0.05])
    s = sq(a, [1.0, 1.0])
    q = AXES_AND_PLANES
    F = np.sum((q / a) ** 2, axis=1)
    np.testing.assert_allclose(s.inside_outside(q), F, rtol=1e-12)
    # independent: the surface point along the ray is q / sqrt(F)
    surf = q / np.sqrt(F)[:, None]
    np.testing.assert_allclose(
        s.radial_distance(q), np.linalg.norm(q - surf, axis=1) * np.sign(F - 1), atol=1e-15
    )
    g = q / a**2
    np.testing.assert_allclose(s.normals(q), g / np.linalg.norm(g, axis=1)[:, None], atol=1e-12)


def test_box_like_exponents_face_values_and_normals() -> None:
    """ε = 0.1: face centres are on the surface with axis normals; along an axis d is exact."""
    a = np.array([0.0175, 0.0225, 0.03])
    s = sq(a, [0.1, 0.1])
    faces = np.vstack([np.diag(a), -np.diag(a)])
    np.testing.assert_allclose(s.inside_outside(faces), 1.0, rtol=1e-12)
    np.testing.assert_allclose(s.radial_distance(faces), 0.0, atol=1e-15)
    np.testing.assert_allclose(s.normals(faces), np.vstack([np.eye(3), -np.eye(3)]), atol=1e-12)
    # 1.5 a along x: F = 1.5^(2/ε1), d = 0.5 a1
    p = np.array([[1.5 * a[0], 0.0, 0.0]])
    np.testing.assert_allclose(s.inside_outside(p), 1.5**20, rtol=1e-10)
    np.testing.assert_allclose(s.radial_distance(p), 0.5 * a[0], rtol=1e-12)
    # a point inside a face (x = 0.9 a1, y = 0.3 a2, z = 0.2 a3): direct non-log gradient formula
    x, y, z = 0.9 * a[0], 0.3 * a[1], 0.2 * a[2]
    e1 = e2 = 0.1
    S = (x / a[0]) ** (2 / e2) + (y / a[1]) ** (2 / e2)
    gx = (2 / e1) * S ** (e2 / e1 - 1) * (x / a[0]) ** (2 / e2 - 1) / a[0]
    gy = (2 / e1) * S ** (e2 / e1 - 1) * (y / a[1]) ** (2 / e2 - 1) / a[1]
    gz = (2 / e1) * (z / a[2]) ** (2 / e1 - 1) / a[2]
    g = np.array([gx, gy, gz])
    np.testing.assert_allclose(s.normals(np.array([[x, y, z]]))[0], g / np.linalg.norm(g), atol=1e-12)


def test_normals_match_finite_differences_away_from_planes() -> None:
    """Analytic normals agree with central differences of log F on the paper's object 01."""
    R = Rotation.from_euler("ZYZ", [90, -90, 0], degrees=True).as_matrix()
    s = sq([0.0325, 0.0375, 0.027], [1.0, 0.2], pos=[0.01, 0.0, 0.22], rot=R)
    rng = np.random.default_rng(3)
    p = s.position + rng.uniform(-0.05, 0.05, (300, 3))
    q = s.to_object(p)
    p = p[np.min(np.abs(q), axis=1) > 2e-3]  # away from the coordinate planes
    h = 1e-7
    G = np.stack(
        [(s.log_inside_outside(p + h * e) - s.log_inside_outside(p - h * e)) / (2 * h) for e in np.eye(3)],
        axis=1,
    )
    G /= np.linalg.norm(G, axis=1, keepdims=True)
    np.testing.assert_allclose(s.normals(p), G, atol=1e-6)


def test_object01_poles_and_planes_give_finite_normals() -> None:
    """At the poles of object 01 ∇F is NaN in the naive form; the normal must be ±e_z (object frame)."""
    s = sq([0.0325, 0.0375, 0.027], [1.0, 0.2])
    poles = np.array([[0, 0, 0.027], [0, 0, -0.027], [1e-9, 0, 0.027], [0, -1e-12, -0.027]])
    n = s.normals(poles)
    assert np.all(np.isfinite(n))
    np.testing.assert_allclose(n, [[0, 0, 1], [0, 0, -1], [0, 0, 1], [0, 0, -1]], atol=1e-6)
    eq = s.surface_object(np.zeros(8), np.linspace(-np.pi, np.pi, 8, endpoint=False))
    assert np.all(np.isfinite(s.normals(eq)))
    assert np.allclose(s.normals(eq)[:, 2], 0.0, atol=1e-12)


def test_no_nan_no_overflow_for_tiny_exponents_and_far_points() -> None:
    """ε = 0.01 and points 1 km away: no warning, no NaN; F overflows to inf, d stays finite."""
    s = sq([0.02, 0.03, 0.04], [0.01, 0.01])
    p = np.array([[-1000.0, 3.0, -2.0], [-0.01, -0.02, -0.03], [0.0, 0.0, 0.0], [0.02, -0.03, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        F = s.inside_outside(p)
        d = s.radial_distance(p)
        n = s.normals(p)
    assert F[0] == np.inf and np.all(np.isfinite(d)) and np.all(np.isfinite(n))
    assert d[0] == pytest.approx(np.linalg.norm(p[0]) - np.linalg.norm([0.02, 0.00006, 0.00004]), rel=1e-3)
    assert d[2] == pytest.approx(-0.02)  # the centre: −min(a)


def test_surface_points_have_zero_distance_in_every_octant() -> None:
    """Eq. 8 with signed powers lands on F = 1 everywhere, in all eight octants."""
    R = Rotation.from_euler("xyz", [10, 20, 30], degrees=True).as_matrix()
    for eps in ([1.0, 0.2], [0.1, 0.1], [1.0, 1.0], [0.5, 1.5], [1.8, 0.3]):
        s = sq([0.03, 0.02, 0.04], eps, pos=[0.0, 0.01, 0.2], rot=R)
        eta, om = np.meshgrid(np.linspace(-1.5, 1.5, 13), np.linspace(-3.1, 3.1, 17), indexing="ij")
        pts = s.surface(eta, om)
        np.testing.assert_allclose(s.radial_distance(pts), 0.0, atol=1e-12)
        q = s.to_object(pts)
        assert len({tuple(v) for v in np.sign(np.round(q, 12)).astype(int).tolist()}) >= 8
    assert spow(np.array([-8.0]), 1 / 3)[0] == pytest.approx(-2.0)


def test_volume_closed_forms() -> None:
    """Sphere 4/3πr³, ellipsoid 4/3πabc, ε → 0 → 8abc, the paper's object 01 (planner.md §1)."""
    assert sq([0.03] * 3, [1, 1]).volume() == pytest.approx(4 / 3 * np.pi * 0.03**3, rel=1e-12)
    assert sq([0.01, 0.02, 0.03], [1, 1]).volume() == pytest.approx(4 / 3 * np.pi * 6e-6, rel=1e-12)
    assert sq([0.01, 0.02, 0.03], [0.001, 0.001]).volume() == pytest.approx(8 * 6e-6, rel=5e-3)
    assert sq([0.0325, 0.0375, 0.027], [1.0, 0.2]).volume() == pytest.approx(1.72996e-4, rel=1e-5)
    # an octahedron (ε1 = ε2 = 2): |x|/a + |y|/b + |z|/c ≤ 1 → 4abc/3
    assert sq([0.01, 0.02, 0.03], [2, 2]).volume() == pytest.approx(4 / 3 * 6e-6, rel=1e-12)
    # object 03 (ε = 0.1) against a grid count of F ≤ 1
    s = sq([0.0175, 0.0225, 0.03], [0.1, 0.1])
    n = 81
    axes = [(np.arange(n) + 0.5) / n * 2 * a - a for a in s.a]
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    inside = s.inside_outside(np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)) <= 1
    assert s.volume() == pytest.approx(inside.mean() * 8 * np.prod(s.a), rel=0.01)


def test_support_and_lowest_point_against_dense_sampling() -> None:
    """The nested dual-norm support equals the max over a dense surface grid, for several shapes."""
    rng = np.random.default_rng(5)
    u = rng.standard_normal((20, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for eps in ([1.0, 0.2], [0.1, 0.1], [1.0, 1.0], [1.6, 0.5], [2.5, 1.0]):
        R = Rotation.from_euler("ZYZ", [30, 50, -20], degrees=True).as_matrix()
        s = sq([0.03, 0.02, 0.04], eps, pos=[0.0, 0.0, 0.2], rot=R)
        E, O = np.meshgrid(
            np.linspace(-np.pi / 2, np.pi / 2, 401), np.linspace(-np.pi, np.pi, 801), indexing="ij"
        )
        pts = s.surface(E, O) - s.position
        dense = (u @ pts.T).max(axis=1)
        np.testing.assert_allclose(s.support(u), dense, rtol=2e-3, atol=1e-5)
    # a sphere of radius 3 cm at z = 0.22 has its lowest point at 0.19
    assert sq([0.03] * 3, [1, 1], pos=[0, 0, 0.22]).lowest_z() == pytest.approx(0.19)


def test_on_surface_band() -> None:
    """−gap − tol ≤ d ≤ tol: the band between the surface and the virtual inner superquadric."""
    s = sq([0.03] * 3, [1, 1])
    r = np.array([0.0269, 0.0271, 0.0299, 0.03, 0.0301])
    p = np.stack([r, 0 * r, 0 * r], axis=1)
    assert s.on_surface(p, gap=0.003, tol=1e-9).tolist() == [False, True, True, True, False]


def test_pose_consistency() -> None:
    """Moving the object and the points by the same rigid motion changes nothing; normals rotate."""
    rng = np.random.default_rng(2)
    q = rng.uniform(-0.05, 0.05, (50, 3))
    base = sq([0.03, 0.02, 0.04], [0.7, 0.3])
    R = Rotation.from_euler("ZYZ", [20, 70, 110], degrees=True).as_matrix()
    t = np.array([0.01, -0.02, 0.2])
    moved = base.with_pose(t, R)
    p = q @ R.T + t
    np.testing.assert_allclose(moved.inside_outside(p), base.inside_outside(q), rtol=1e-10)
    np.testing.assert_allclose(moved.normals(p), base.normals(q) @ R.T, atol=1e-10)


def test_invalid_values_rejected() -> None:
    """Non-positive sizes or exponents and non-rotations cannot build a Superquadric."""
    with pytest.raises(ValueError):
        sq([0.0, 1, 1], [1, 1])
    with pytest.raises(ValueError):
        sq([1, 1, 1], [1, -1])
    with pytest.raises(ValueError):
        sq([1, 1, 1], [1, 1], rot=np.diag([1.0, 1.0, -1.0]))
    s = sq([1, 1, 1], [1, 1])
    with pytest.raises(ValueError, match="read-only"):
        s.a[0] = 5.0


@settings(max_examples=60, deadline=None)
@given(
    scale=st.floats(0.01, 100.0), e1=st.floats(0.1, 2.0), e2=st.floats(0.1, 2.0), seed=st.integers(0, 10_000)
)
def test_scaling_leaves_labels_unchanged(scale: float, e1: float, e2: float, seed: int) -> None:
    """Scaling every length by one factor keeps inside/on/outside labels (d scales linearly)."""
    rng = np.random.default_rng(seed)
    s = sq([0.03, 0.02, 0.04], [e1, e2], pos=[0.0, 0.0, 0.2])
    p = s.position + rng.uniform(-0.06, 0.06, (40, 3))
    big = Superquadric(s.a * scale, s.eps, s.position * scale, s.rotation)
    d, D = s.radial_distance(p), big.radial_distance(p * scale)
    np.testing.assert_allclose(D, d * scale, rtol=1e-9, atol=1e-15 * scale)
    assert np.array_equal(s.on_surface(p, 0.003, 0.0), big.on_surface(p * scale, 0.003 * scale, 0.0))


def test_radial_distance_overestimates_true_distance_by_at_most_a_quarter() -> None:
    """Object 01: a point δ outside along the normal is exactly δ away (convex); d is 1–1.25 δ."""
    s = sq([0.0325, 0.0375, 0.027], [1.0, 0.2])
    E, O = np.meshgrid(np.linspace(-1.55, 1.55, 120), np.linspace(-3.14, 3.14, 240), indexing="ij")
    q = s.surface_object(E, O)
    n = s.normals_object(q)
    for delta in (0.001, 0.003, 0.005):
        ratio = s.radial_distance(q + delta * n) / delta
        assert ratio.min() >= 1.0 - 1e-9
        assert ratio.max() <= 1.25
    # for an ellipsoid along the axes it is exact
    e = sq([0.03, 0.02, 0.04], [1.0, 1.0])
    np.testing.assert_allclose(e.radial_distance(np.array([[0.035, 0, 0], [0, 0, -0.041]])), [0.005, 0.001])


@pytest.mark.parametrize("eps", [(3.0, 3.0), (2.5, 1.0), (1.0, 2.6), (2.0, 2.0)])
def test_non_convex_support_is_the_grid_maximum_from_its_hull(eps: tuple[float, float]) -> None:
    """ε > 2: h(u) is the max of u·x over the dense 181 × 361 surface grid. It is now taken over that
    grid's convex hull, in bounded chunks (one N × 65,341 product took 7.4 GB in `eegrasp plan`)."""
    sq = Superquadric(np.array([0.03, 0.02, 0.04]), np.array(eps), np.array([0.0, 0.0, 0.2]), np.eye(3))
    u = np.random.default_rng(1).normal(size=(700, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    grid = sq.surface_object(*np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, 181),
                                          np.linspace(-np.pi, np.pi, 361), indexing="ij"))
    brute = (u @ grid.T).max(axis=1)
    assert np.allclose(sq.support(u), brute, rtol=0, atol=1e-15)
    sp = sq.support_point_object(u)
    assert np.allclose(np.einsum("ij,ij->i", u, sp), brute, rtol=0, atol=1e-15)


def test_non_convex_support_memory_is_bounded() -> None:
    import tracemalloc

    sq = Superquadric(np.array([0.03, 0.03, 0.03]), np.array([3.0, 3.0]), np.zeros(3), np.eye(3))
    u = np.random.default_rng(2).normal(size=(2000, 3))
    sq.support(u[:1])  # the shape's grid hull, once
    tracemalloc.start()
    try:
        sq.support(u)
        sq.support_point_object(u)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50e6, peak  # was 2000 × 65,341 doubles at once: 1 GB
