"""Grasp-phase maths on hand-computed cases: force distribution, motor targets, decomposition."""

from __future__ import annotations

import numpy as np
import pytest

from eegrasp.planner.decompose import decompose
from eegrasp.planner.forces import ForceInput, ForceSolver, pyramid_edges, torque_bounds
from eegrasp.planner.motors import actuator_torques, joint_torques, motor_targets, through_transmission

R = 0.03
G = 9.81


def antipodal(wrench, tau=1.0, gamma=0.0, f_max=np.inf) -> ForceInput:
    """Two fingertips pressing a 3 cm sphere along ±x; each finger has its own actuator."""
    pts = np.array([[R, 0.0, 0.0], [-R, 0.0, 0.0]])
    J = np.zeros((2, 3, 2))
    J[0, :, 0] = [-0.05, 0.0, 0.0]  # actuator 0 pushes contact 0 towards −x (into the sphere)
    J[1, :, 1] = [0.05, 0.0, 0.0]
    return ForceInput(
        points=pts, normals=-pts / R, friction=np.array([0.5, 0.5]), torsion_friction=np.full(2, gamma),
        centre=np.zeros(3), wrench=np.asarray(wrench, dtype=float), jacobians=J,
        tau_lower=np.full(2, -tau), tau_upper=np.full(2, tau), f_min=0.1, f_max=np.full(2, f_max),
        length_scale=R,
    )


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
def test_pinch_holds_weight_with_minimal_squeeze(backend):
    """100 g: each finger carries mg/2 by friction; the least squeeze is f_n = mg/(2μ)."""
    sol = ForceSolver(cone_edges=8, backend=backend).solve(antipodal([0, 0, -0.1 * G, 0, 0, 0]))
    assert sol.feasible
    np.testing.assert_allclose(sol.forces, [[-0.981, 0, 0.4905], [0.981, 0, 0.4905]], atol=1e-6)
    np.testing.assert_allclose(sol.normal_forces, [0.981, 0.981], atol=1e-6)
    np.testing.assert_allclose(sol.actuator_torque, [0.05 * 0.981, 0.05 * 0.981], atol=1e-7)
    assert sol.residual < 1e-8


def test_same_input_same_forces_and_backends_agree():
    """The regulariser makes the solution unique: repeat solves and both backends coincide."""
    data = antipodal([0.2, 0.1, -0.5, 0.0, 0.001, 0.0])
    a = ForceSolver(backend="clarabel").solve(data)
    b = ForceSolver(backend="clarabel").solve(data)
    c = ForceSolver(backend="cvxpy").solve(data)
    assert a.feasible and c.feasible
    assert np.array_equal(a.forces, b.forces)
    np.testing.assert_allclose(a.forces, c.forces, atol=1e-5)


def test_torque_limit_makes_load_unbalanced():
    """τ ≤ 0.02 N·m caps the normal force at 0.4 N: μ·Σf_n = 0.4 N < 0.981 N, so no balance."""
    sol = ForceSolver().solve(antipodal([0, 0, -0.981, 0, 0, 0], tau=0.02))
    assert not sol.feasible
    assert sol.residual == pytest.approx(0.981 - 0.4, abs=1e-4)
    assert np.all(sol.actuator_torque <= 0.02 + 1e-7)


def test_soft_finger_resists_torsion_point_contact_cannot():
    """A moment about the line through two contacts needs torsional friction (|m| ≤ γ f_n)."""
    w = [0, 0, 0, 0.004, 0, 0]
    assert not ForceSolver(soft=False).solve(antipodal(w)).feasible
    sol = ForceSolver(soft=True).solve(antipodal(w, gamma=0.01))
    assert sol.feasible
    # moments: Σ m_i n_i = −w_τ; n_0 = −x, n_1 = +x, so m_1 − m_0 = −0.004 and |m_i| ≤ 0.01 f_n,i
    assert sol.torsion[1] - sol.torsion[0] == pytest.approx(-0.004, abs=1e-7)
    assert np.all(np.abs(sol.torsion) <= 0.01 * sol.normal_forces + 1e-9)


def test_pyramid_edges_have_unit_normal_part_and_lie_on_cone():
    """Edges are n + μ t: normal component 1, tangential length μ."""
    n = np.array([0.0, 0.6, -0.8])
    E = pyramid_edges(n, 0.4, 8)
    np.testing.assert_allclose(n @ E, np.ones(8), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(E - np.outer(n, n @ E), axis=0), 0.4, atol=1e-12)


def test_torque_bounds_take_the_tighter_of_limit_and_headroom():
    """τ_U = min(limit, K (q_max − q)), τ_L = max(−limit, K (q_min − q))."""
    lo, hi = torque_bounds(np.array([0.8, 0.1]), np.array([2.0, 2.0]), np.zeros(2), np.array([0.9, 0.9]),
                           np.array([1.0, 1.0]))
    np.testing.assert_allclose(hi, [0.2, 1.0])
    np.testing.assert_allclose(lo, [-1.0, -0.2])


def test_motor_chain_on_a_planar_two_link_finger():
    """τ_c = Jᵀf, τ_a = Tᵀτ_c and q_t = q + τ_a/K on a hand-computed planar finger."""
    l1, l2, q1, q2 = 0.05, 0.03, 0.3, 0.5
    J = np.array([
        [-l1 * np.sin(q1) - l2 * np.sin(q1 + q2), -l2 * np.sin(q1 + q2)],
        [l1 * np.cos(q1) + l2 * np.cos(q1 + q2), l2 * np.cos(q1 + q2)],
        [0.0, 0.0],
    ])
    f = np.array([1.0, -2.0, 0.0])
    tau_c = joint_torques(J, f)
    np.testing.assert_allclose(tau_c, [J[0, 0] - 2 * J[1, 0], J[0, 1] - 2 * J[1, 1]])
    T = np.array([[1.0], [0.5]])  # joint 2 coupled at half the motor angle
    tau_a = through_transmission(T, tau_c)
    np.testing.assert_allclose(tau_a, [tau_c[0] + 0.5 * tau_c[1]])
    np.testing.assert_allclose(actuator_torques((J @ T)[None], f[None]), tau_a)
    mt = motor_targets(np.array([0.4]), tau_a, np.array([4.0]), np.array([0.0]), np.array([0.9]))
    np.testing.assert_allclose(mt.final, np.clip(0.4 + tau_a / 4.0, 0, 0.9))


HERI_P = np.array([  # trig per finger at the motor's upper limit, and a pinchTight[finger_2, thumb]
    [0.9, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.9, 0.0, 0.0, 0.6],
    [0.0, 0.0, 0.9, 0.0, 0.0],
    [0.0, 0.0, 0.0, 1.3, 0.8],
])


def test_l1_decomposition_prefers_the_pinch_when_cheaper():
    """q on motor 2 and the thumb along the pinch vector: η_pinch = 0.5 costs less than 2 trigs."""
    d = decompose(HERI_P, np.array([0.45, 0.3, 0.0, 0.4]))
    assert d.method == "l1"
    np.testing.assert_allclose(d.eta, [0.5, 0.0, 0.0, 0.0, 0.5], atol=1e-9)
    np.testing.assert_allclose(d.intention, [1, 0, 0, 0, 1])
    np.testing.assert_allclose(d.intensity * d.intention, d.eta)


def test_negative_delta_runs_a_primitive_backwards():
    """Grasp deltas may be negative: bounds [−1, 1], intention −1."""
    d = decompose(HERI_P, np.array([-0.09, 0.0, 0.0, 0.0]), lower=-1.0, upper=1.0)
    np.testing.assert_allclose(d.eta, [-0.1, 0, 0, 0, 0], atol=1e-9)
    assert d.intention[0] == -1.0 and d.intensity[0] == pytest.approx(0.1)


def test_unreachable_vector_falls_back_to_bounded_least_squares():
    """q beyond every primitive's stroke: eq. 18 is infeasible, eq. 17 reports the residual."""
    d = decompose(HERI_P[:, :4], np.array([1.2, 0.0, 0.0, 0.0]))
    assert d.method == "least_squares"
    assert d.eta[0] == pytest.approx(1.0)
    assert d.residual == pytest.approx(0.3)


def test_stacked_decomposition_equals_one_by_one():
    """One block-diagonal LP gives each vector's own L1 optimum (the objective separates)."""
    from eegrasp.planner.decompose import decompose_many

    qs = [np.array([0.45, 0.3, 0.0, 0.4]), np.array([-0.09, 0.0, 0.0, 0.0]), np.array([0.36, 0.3, 0.1, 0.4])]
    bounds = [(0.0, 1.0), (-1.0, 1.0), (0.0, 1.0)]
    many = decompose_many(HERI_P, qs, bounds)
    for d, q, (lo, hi) in zip(many, qs, bounds, strict=True):
        one = decompose(HERI_P, q, lo, hi)
        assert np.abs(d.eta).sum() == pytest.approx(np.abs(one.eta).sum(), abs=1e-9)
        np.testing.assert_allclose(HERI_P @ d.eta, q, atol=1e-9)
    # an unreachable vector makes the stack fall back to per-vector answers
    bad = decompose_many(HERI_P[:, :4], [np.array([1.2, 0, 0, 0]), np.array([0.45, 0, 0, 0])],
                         [(0.0, 1.0), (0.0, 1.0)])
    assert [d.method for d in bad] == ["least_squares", "l1"]


def test_contact_jacobians_match_the_hand_api():
    """One-pose Jacobians equal the hand's own joint_point_jacobian (HERI II and tri_dex, random poses)."""
    from eegrasp.hand import load_hand
    from eegrasp.planner.motors import contact_jacobians
    from tests.conftest import PROFILES

    rng = np.random.default_rng(0)
    for name in ("heri_ii.yaml", "tri_dex.yaml", "two_finger.yaml"):
        hand = load_hand(PROFILES / name)
        qa = hand.actuator_lower + rng.random(hand.n_actuators) * (hand.actuator_upper - hand.actuator_lower)
        qj = hand.joint_positions(qa[None, :])
        poses = hand.fk_joints(qj)[0]
        pts, J = contact_jacobians(hand, poses, list(hand.fingers))
        for k, f in enumerate(hand.fingers):
            np.testing.assert_allclose(pts[k], hand.contact_points(qa[None, :], f.name)[0], atol=1e-12)
            ref = hand.joint_point_jacobian(qj, f.contact_link, f.contact_offset)[0]
            np.testing.assert_allclose(J[k], ref, atol=1e-12)
            _, Ja = hand.point_jacobian(qa[None, :], f.contact_link, f.contact_offset)
            np.testing.assert_allclose(J[k] @ hand.transmission(qa[None, :])[0], Ja[0], atol=1e-9)
