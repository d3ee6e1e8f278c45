"""Friction cones, primitive wrenches and force closure against the oracles of planner.md §9."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from eegrasp.planner.closure import (
    cone_edges,
    ferrari_canny,
    hull_distance,
    lp_closure_margin,
    primitive_wrenches,
    wrench_rank,
)

X2 = ([[1, 0, 0], [-1, 0, 0]], [[-1, 0, 0], [1, 0, 0]])  # ±x face centres, inward normals
XY4 = ([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]], [[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]])


def W_of(contacts, mu, rho=1.0, m=4, phase=0.0, tangents=None, model="point", gamma=None):
    """Primitive wrenches of (points, inward normals) about the origin."""
    P, N = (np.array(v, float) for v in contacts)
    return primitive_wrenches(P, N, mu, np.zeros(3), rho, m, model, gamma, phase, tangents)


def test_cone_edges_unit_normal_force_convention() -> None:
    """Edges are n + μ(cos θ t1 + sin θ t2): normal component exactly 1, tangential exactly μ."""
    n = np.array([[0.0, 0.0, 1.0], [1.0, 2.0, -2.0]]) / np.array([[1.0], [3.0]])
    E = cone_edges(n, [0.5, 0.8], 8, phase=0.3)
    assert E.shape == (2, 8, 3)
    normal = np.einsum("imk,ik->im", E, n)
    np.testing.assert_allclose(normal, 1.0)
    tang = np.linalg.norm(E - normal[..., None] * n[:, None, :], axis=2)
    np.testing.assert_allclose(tang, [[0.5] * 8, [0.8] * 8])
    # phase 0, normal −x: the first edge is along +t1 = e_y (the "other two axes")
    E0 = cone_edges(np.array([[-1.0, 0, 0]]), 0.5, 4)
    np.testing.assert_allclose(E0[0], [[-1, 0.5, 0], [-1, 0, -0.5], [-1, -0.5, 0], [-1, 0, 0.5]], atol=1e-15)


def test_two_antipodal_contacts_rank_5_not_closure() -> None:
    """±x face centres: nothing resists torque about the x axis (rank 5), for any μ."""
    for mu in (0.0, 0.5, 2.0):
        c = ferrari_canny(W_of(X2, mu))
        assert not c.holds and c.margin == 0.0
        assert c.rank == (5 if mu > 0 else 1)


def test_qhull_joggle_would_hide_the_rank_deficiency() -> None:
    """The trap we avoid: with QJ qhull returns a hull (and a small positive ε) for a rank-5 set."""
    W = W_of(X2, 0.5)
    assert wrench_rank(W) == 5
    hull = ConvexHull(W, qhull_options="QJ")
    assert np.min(-hull.equations[:, -1]) > 0  # a bogus positive margin
    assert ferrari_canny(W).margin == 0.0


@pytest.mark.parametrize("mu", [0.25, 0.5, 0.75, 1.0, 2.0])
def test_four_face_centres_eps_mu_over_sqrt3(mu: float) -> None:
    """±x, ±y face centres, m = 4, ρ = 1: ε = μ/√3 exactly."""
    c = ferrari_canny(W_of(XY4, mu))
    assert c.holds and c.rank == 6
    assert c.margin == pytest.approx(mu / np.sqrt(3), rel=1e-12)


def test_face_centre_oracles_phase_rho_and_three_faces() -> None:
    """Pyramid rotated 45° → 0.25; ρ = √3 → 1/6; +x, −x, +y → 1/9 (μ = 1/2)."""
    assert ferrari_canny(W_of(XY4, 0.5)).margin == pytest.approx(1 / (2 * np.sqrt(3)), abs=1e-12)
    assert ferrari_canny(W_of(XY4, 0.5, phase=np.pi / 4)).margin == pytest.approx(0.25, abs=1e-12)
    assert ferrari_canny(W_of(XY4, 0.5, rho=np.sqrt(3))).margin == pytest.approx(1 / 6, abs=1e-12)
    three = ([[1, 0, 0], [-1, 0, 0], [0, 1, 0]], [[-1, 0, 0], [1, 0, 0], [0, -1, 0]])
    assert ferrari_canny(W_of(three, 0.5)).margin == pytest.approx(1 / 9, abs=1e-12)


def equator(n_deg=(0, 120, 240)):
    """Contacts 120° apart on the unit sphere's equator (inward normals)."""
    a = np.radians(n_deg)
    P = np.stack([np.cos(a), np.sin(a), 0 * a], axis=1)
    return P, -P


@pytest.mark.parametrize(("m", "eps"), [(4, 0.2579036287), (8, 0.2759251557)])
def test_three_contacts_on_the_equator(m: int, eps: float) -> None:
    """Three contacts 120° apart, μ = 0.5, t1 = e_z, phase 0: in force closure with §9's ε."""
    P, N = equator()
    c = ferrari_canny(W_of((P, N), 0.5, m=m, tangents=np.tile([0.0, 0.0, 1.0], (3, 1))))
    assert c.holds and c.margin == pytest.approx(eps, abs=1e-9)
    # the default tangent for a normal in the xy-plane is e_z: same result without tangents
    assert ferrari_canny(W_of((P, N), 0.5, m=m)).margin == pytest.approx(eps, abs=1e-9)


TETRA = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / np.sqrt(3)


def tetra_support(u: np.ndarray, mu: float) -> float:
    """Support h(u) of the tetrahedral wrench set with TRUE circular cones (unit sphere, ρ = 1).

    Contact i at p_i with inward normal −p_i applies f = −p_i + τ, τ ⊥ p_i, |τ| ≤ μ (unit normal
    force), with torque p_i × f = p_i × τ. For u = (a, b): a·f + b·(p_i × τ) = −a·p_i + τ·(a + b × p_i),
    maximised by τ along the projection of a + b × p_i on the plane ⊥ p_i:
    h_i(u) = −a·p_i + μ‖P_i a + b × p_i‖, and h(u) = max_i h_i(u).
    """
    a, b = u[:3], u[3:]
    vals = []
    for p in TETRA:
        v = a + np.cross(b, p)
        vals.append(-a @ p + mu * np.linalg.norm(v - (v @ p) * p))
    return max(vals)


def tetra_eps_by_hand(mu: float) -> tuple[float, np.ndarray]:
    """ε = μ/√2 for the tetrahedral grasp, and the direction u* where the hull is thinnest.

    Take u = (−α p_2, −β p_2), α² + β² = 1 (force and torque both along −p_2). Contact 2:
    −a·p_2 = α and P_2 a = b × p_2 = 0, so h_2 = α. Any other contact has p_i·p_2 = −1/3, so
    −a·p_i = −α/3; P_i a = −α(p_2 + p_i/3) lies in span(p_2, p_i) while b × p_i = −β p_2 × p_i is
    normal to it, and both |P_i p_2|² and |p_2 × p_i|² are 1 − 1/9 = 8/9, so
    ‖P_i a + b × p_i‖ = √(8/9)·√(α² + β²) = 2√2/3 and h_i = −α/3 + 2√2μ/3. The larger of the two
    is smallest where they cross: α + α/3 = 2√2μ/3 → α = μ/√2, h = μ/√2. So ε ≤ μ/√2 (the ball
    cannot exceed the support in any direction); that this direction is the minimiser (ε = μ/√2,
    planner.md §9) is checked numerically: the pyramid ε_m approaches it from below as m grows.
    """
    alpha = mu / np.sqrt(2.0)
    beta = np.sqrt(1.0 - alpha**2)
    p2 = TETRA[1]
    return alpha, np.concatenate([-alpha * p2, -beta * p2])


def test_regular_tetrahedron_eps_and_pyramid_bounds() -> None:
    """Tetrahedral grasp (ρ = 1, μ = 0.5): μcos(π/m)/√2 ≤ ε_m ≤ μ/√2 for any phase; → μ/√2."""
    mu = 0.5
    exact, u_star = tetra_eps_by_hand(mu)
    assert exact == pytest.approx(0.3535533905932738)
    assert tetra_support(u_star, mu) == pytest.approx(exact, abs=1e-12)  # the hand algebra
    rng0 = np.random.default_rng(7)
    for _ in range(200):  # no direction is thinner than the hand value (a sampled check)
        v = rng0.standard_normal(6)
        assert tetra_support(v / np.linalg.norm(v), mu) >= exact - 1e-12
    rng = np.random.default_rng(0)
    for m in (4, 8, 16):
        for phase in (0.0, 0.3, 1.1):
            t = rng.standard_normal((4, 3))
            c = ferrari_canny(W_of((TETRA, -TETRA), mu, m=m, phase=phase, tangents=t))
            assert c.holds
            assert mu * np.cos(np.pi / m) / np.sqrt(2) - 1e-12 <= c.margin <= exact + 1e-12
    fine = ferrari_canny(W_of((TETRA, -TETRA), mu, m=32))
    assert exact * np.cos(np.pi / 32) <= fine.margin <= exact
    assert fine.margin == pytest.approx(exact, rel=3e-3)


def test_all_contacts_in_one_half_space_not_closure() -> None:
    """Contacts on the upper hemisphere only, β + atan μ < 90°: the grasp cannot resist −z."""
    mu = 0.3
    rng = np.random.default_rng(1)
    for _ in range(10):
        beta = rng.uniform(0.05, np.pi / 2 - np.arctan(mu) - 0.05, 5)
        phi = rng.uniform(-np.pi, np.pi, 5)
        P = np.stack([np.sin(beta) * np.cos(phi), np.sin(beta) * np.sin(phi), np.cos(beta)], axis=1)
        c = ferrari_canny(W_of((P, -P), mu, m=8))
        assert not c.holds and c.margin == 0.0
        assert lp_closure_margin(W_of((P, -P), mu, m=8)) == 0.0
        assert hull_distance(W_of((P, -P), mu, m=8)) > 0.0


def test_frictionless_sphere_grasps_are_never_closure() -> None:
    """μ = 0 on a sphere: every force passes through the centre, no torque at all (rank ≤ 3)."""
    rng = np.random.default_rng(2)
    for k in (3, 4, 6, 12):
        P = rng.standard_normal((k, 3))
        P /= np.linalg.norm(P, axis=1, keepdims=True)
        c = ferrari_canny(W_of((P, -P), 0.0, m=4))
        assert not c.holds and c.rank <= 3


def test_soft_finger_two_contacts_can_close() -> None:
    """Two antipodal soft contacts resist torque about their axis through γ: force closure."""
    point = ferrari_canny(W_of(X2, 0.5, m=8))
    soft = ferrari_canny(W_of(X2, 0.5, m=8, model="soft", gamma=0.2))
    assert not point.holds and soft.holds and soft.rank == 6 and soft.margin > 0
    # the torsional wrenches scale by 1/ρ like every other torque
    W = W_of(X2, 0.5, m=4, model="soft", gamma=0.2, rho=2.0)
    assert W.shape == (12, 6)
    np.testing.assert_allclose(W[4], [-1, 0, 0, -0.1, 0, 0])
    np.testing.assert_allclose(W[5], [-1, 0, 0, 0.1, 0, 0])
    # γ = 0 adds nothing that resists torsion: still not closure
    assert not ferrari_canny(W_of(X2, 0.5, m=8, model="soft", gamma=0.0)).holds


def test_lp_margin_brackets_eps() -> None:
    """t/√6 ≤ ε ≤ t on closure grasps; t = 0 exactly when not closure."""
    cases = [W_of(XY4, 0.5), W_of((TETRA, -TETRA), 0.5, m=8), W_of(equator(), 0.5, m=8)]
    for W in cases:
        eps, t = ferrari_canny(W).margin, lp_closure_margin(W)
        assert t / np.sqrt(6) - 1e-9 <= eps <= t + 1e-9
    assert lp_closure_margin(W_of(XY4, 0.5)) == pytest.approx(0.5)  # ±e_k support by hand
    assert lp_closure_margin(W_of(X2, 0.5)) == 0.0


def test_hull_distance_known_values() -> None:
    """Distance from the origin to conv(W): hand-computed sets."""
    e = np.eye(6)
    assert hull_distance(e[:2]) == pytest.approx(1 / np.sqrt(2))
    cube = np.array(np.meshgrid(*[[-0.5, 0.5]] * 6, indexing="ij")).reshape(6, -1).T
    assert hull_distance(cube + 3 * e[0]) == pytest.approx(2.5)
    assert hull_distance(cube) == 0.0
    assert hull_distance(np.array([[2.0, 1, 0, 0, 0, 0]])) == pytest.approx(np.sqrt(5))
    assert hull_distance(W_of(XY4, 0.5)) == 0.0
    assert hull_distance(W_of(X2, 0.5)) == 0.0  # the origin is in the (rank-5) hull: not closure anyway


def test_input_validation() -> None:
    """Bad model, missing γ, non-positive ρ or m are programming errors (ValueError)."""
    with pytest.raises(ValueError):
        W_of(X2, 0.5, model="sticky")
    with pytest.raises(ValueError):
        W_of(X2, 0.5, model="soft")
    with pytest.raises(ValueError):
        W_of(X2, 0.5, rho=0.0)
    with pytest.raises(ValueError):
        W_of(X2, 0.5, m=0)


def _random_grasp(seed: int, k: int):
    """k contacts on a unit sphere (inward normals) with random tangents."""
    rng = np.random.default_rng(seed)
    P = rng.standard_normal((k, 3))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    return P, -P, rng.standard_normal((k, 3))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(3, 5), scale=st.floats(0.01, 10.0))
def test_eps_invariant_under_rigid_motion_scaling_and_order(seed: int, k: int, scale: float) -> None:
    """ε depends on the grasp, not on the frame: rotate/translate everything, scale lengths with ρ,
    or reorder the contacts, and ε stays the same (the wrench map is orthogonal: diag(R, R))."""
    P, N, T = _random_grasp(seed, k)
    base = ferrari_canny(primitive_wrenches(P, N, 0.5, np.zeros(3), 1.0, 6, tangents=T))
    R = Rotation.random(random_state=seed).as_matrix()
    c = np.array([0.3, -0.1, 0.2])
    moved = primitive_wrenches(scale * P @ R.T + c, N @ R.T, 0.5, c, scale, 6, tangents=T @ R.T)
    assert ferrari_canny(moved).holds == base.holds
    assert ferrari_canny(moved).margin == pytest.approx(base.margin, abs=1e-9)
    perm = np.random.default_rng(seed).permutation(k)
    shuffled = primitive_wrenches(P[perm], N[perm], 0.5, np.zeros(3), 1.0, 6, tangents=T[perm])
    assert ferrari_canny(shuffled).margin == pytest.approx(base.margin, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(2, 5))
def test_lp_and_hull_distance_consistent_with_eps(seed: int, k: int) -> None:
    """On random grasps: closure ⇔ t > 0, t/√6 ≤ ε ≤ t, and closure ⇒ hull distance 0."""
    P, N, T = _random_grasp(seed, k)
    W = primitive_wrenches(P, N, 0.4, np.zeros(3), 1.0, 4, tangents=T)
    c, t = ferrari_canny(W), lp_closure_margin(W)
    assert c.holds == (t > 0)
    assert t / np.sqrt(6) - 1e-9 <= c.margin <= t + 1e-9
    if c.holds:
        assert hull_distance(W) == 0.0


def test_degenerate_sets_do_not_crash() -> None:
    """Duplicated rows, all-zero wrenches and a tiny set give answers, not qhull exceptions."""
    W = W_of(XY4, 0.5)
    dup = np.vstack([W, W, W])
    assert ferrari_canny(dup).margin == pytest.approx(ferrari_canny(W).margin, abs=1e-12)
    assert not ferrari_canny(np.zeros((10, 6))).holds
    assert not ferrari_canny(W[:3]).holds
    assert hull_distance(np.zeros((3, 6))) == 0.0


def test_qhull_failure_falls_back_to_the_lp_lower_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    """If qhull cannot build the hull, ε is reported as the guaranteed lower bound t/√6."""
    from eegrasp.planner import closure

    monkeypatch.setattr(closure, "_hull_equations", lambda W: None)
    c = closure.ferrari_canny(W_of(XY4, 0.5))
    assert c.holds and c.margin == pytest.approx(0.5 / np.sqrt(6))


@pytest.mark.parametrize("eps", [(1.0, 1.0), (0.1, 0.1), (0.1, 1.0), (1.0, 0.2), (1.5, 0.5)])
def test_face_centre_oracle_on_real_superquadrics(eps) -> None:
    """±x, ±y face centres of any superquadric (box, cylinder, ellipsoid…) with the object's own
    normals: ε = μ/√3 with half-size 1 and ρ = 1, whatever ε1, ε2 (planner.md §9)."""
    from eegrasp.objects import Superquadric

    s = Superquadric(np.array([1.0, 1.0, 1.0]), np.array(eps), np.array([0.1, 0.2, 0.3]))
    P = s.position + np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]])
    assert np.allclose(s.radial_distance(P), 0.0, atol=1e-12)
    W = primitive_wrenches(P, -s.normals(P), 0.5, s.center, 1.0, 4)
    assert ferrari_canny(W).margin == pytest.approx(0.5 / np.sqrt(3), abs=1e-12)


def test_metric_text_states_the_conventions() -> None:
    """The plan's metric string names the edge convention, ρ and, for soft fingers, the torsion."""
    from eegrasp.planner.closure import METRIC, metric

    assert metric() == METRIC and "unit normal force" in METRIC and "largest semi-axis" in METRIC
    assert "8 edges" in metric("point", 8) and "gamma" in metric("soft", 8)
