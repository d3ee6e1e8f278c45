"""Motor positions from contact forces (paper eqs. 3–5).

τ_c = Jᵀ f (finger joint torques producing the contact forces), τ_a = Tᵀ τ_c (actuator torques
through the transmission) and q_target = q_contact + K_a⁻¹ τ_a. The hand's `point_jacobian`
already returns J·T = ∂p/∂q_a, so τ_a = Σ_i (J_i T)ᵀ f_i.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
