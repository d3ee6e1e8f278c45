"""Motor positions from contact forces (paper eqs. 3–5).

τ_c = Jᵀ f (finger joint torques producing the contact forces), τ_a = Tᵀ τ_c (actuator torques
through the transmission) and q_target = q_contact + K_a⁻¹ τ_a. The hand's `point_jacobian`
already returns J·T = ∂p/∂q_a, so τ_a = Σ_i (J_i T)ᵀ f_i.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from eegrasp.arrays import cross

if TYPE_CHECKING:
    from eegrasp.hand.model import Finger, Hand


@dataclass(frozen=True)
class MotorTargets:
    """The grasp phase's motor values: actuator torque, the delta it needs and the final target."""

    torque: np.ndarray  # τ_a (na,) N·m
    delta: np.ndarray  # K_a⁻¹ τ_a (na,) rad
    final: np.ndarray  # q_contact + delta, clipped to the limits (na,)
    clipped: float  # largest amount any target was moved to stay inside its limits (rad)


def actuator_torques(jacobians: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """τ_a = Σ_i J_aᵢᵀ f_i for actuator Jacobians (n, 3, na) and forces on the object (n, 3)."""
    jacobians = np.asarray(jacobians, dtype=float)
    forces = np.asarray(forces, dtype=float)
    return np.einsum("ikj,ik->j", jacobians, forces)


def joint_torques(joint_jacobian: np.ndarray, force: np.ndarray) -> np.ndarray:
    """τ_c = Jᵀ f for one contact: joint Jacobian (3, nj), force (3,) → (nj,) (eq. 3)."""
    return np.asarray(joint_jacobian, dtype=float).T @ np.asarray(force, dtype=float)


def through_transmission(transmission: np.ndarray, tau_c: np.ndarray) -> np.ndarray:
    """τ_a = Tᵀ τ_c: joint torques (nj,) through T = ∂q/∂q_a (nj, na) to actuator torques (eq. 4)."""
    return np.asarray(transmission, dtype=float).T @ np.asarray(tau_c, dtype=float)


def motor_targets(
    q_contact: np.ndarray, tau_a: np.ndarray, stiffness: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> MotorTargets:
    """q_target = q_contact + K_a⁻¹ τ_a (eq. 5), kept inside the actuator limits."""
    q_contact = np.asarray(q_contact, dtype=float)
    tau_a = np.asarray(tau_a, dtype=float)
    stiffness = np.asarray(stiffness, dtype=float)
    delta = tau_a / stiffness
    raw = q_contact + delta
    final = np.clip(raw, lower, upper)
    clipped = float(np.max(np.abs(final - raw), initial=0.0))
    return MotorTargets(tau_a + 0.0, delta + 0.0, final + 0.0, clipped)


def contact_jacobians(hand: Hand, poses: np.ndarray, fingers: list[Finger]) -> tuple[np.ndarray, np.ndarray]:
    """Planning points (n, 3) and geometric Jacobians J (n, 3, nj) of several fingers from ONE set of
    link poses (n_links, 4, 4): column j is z_j × (p − o_j) for a revolute joint, z_j for a prismatic
    one (z_j, o_j: the joint's axis and origin in the child link's frame), zero off the finger's path."""
    offsets = np.array([np.asarray(f.contact_offset, dtype=float) for f in fingers]).reshape(len(fingers), 3)
    return point_jacobians(hand, poses, [f.contact_link for f in fingers], offsets)


def point_jacobians(hand: Hand, poses: np.ndarray, links: list[str], local_points: np.ndarray) -> tuple[
        np.ndarray, np.ndarray]:
    """Points (n, 3) and geometric Jacobians J (n, 3, nj) of points fixed in `links` (the touching
    points of the pad model, in each link's frame), from ONE set of link poses (n_links, 4, 4)."""
    nj = len(hand.joints)
    pts = np.empty((len(links), 3))
    J = np.zeros((len(links), 3, nj))
    for k, link in enumerate(links):
        T = poses[hand.link_index[link]]
        p = T[:3, :3] @ np.asarray(local_points[k], dtype=float) + T[:3, 3]
        pts[k] = p
        for i in hand.path_joints(link):
            jt = hand.joints[i]
            if jt.type == "fixed":
                continue
            Tc = poses[hand.link_index[jt.child]]
            z = Tc[:3, :3] @ np.asarray(jt.axis, dtype=float)
            J[k, :, i] = z if jt.type == "prismatic" else cross(z, p - Tc[:3, 3])
    return pts, J
