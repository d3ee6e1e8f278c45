"""One source for constants: gravity is standard gravity everywhere, and the HERI II motor model the
emulator and send's fallbacks use agrees with the shipped profile."""

from __future__ import annotations

import math

import numpy as np

from tests.conftest import PROFILES


def test_gravity_is_standard_gravity_everywhere() -> None:
    """Objects' weight, the simulator's default scene gravity and plan readers all use 9.80665 m/s²."""
    from eegrasp.constants import GRAVITY
    from eegrasp.objects.io import ObjectSpec
    from eegrasp.objects.superquadric import Superquadric
    from eegrasp.sim.mjcf import SimSettings

    assert GRAVITY == 9.80665
    spec = ObjectSpec(Superquadric(np.full(3, 0.02), np.ones(2), np.array([0, 0, 0.1])), mass=2.0)
    assert spec.external_wrench()[2] == -2.0 * 9.80665
    assert SimSettings().gravity == (0.0, 0.0, -9.80665)


def test_heri_motor_model_matches_the_profile() -> None:
    """eegrasp/driver/heri.py (device model, send fallbacks) = profiles/heri_ii.yaml's hand data."""
    from eegrasp.driver import heri
    from eegrasp.hand import load_hand

    hand = load_hand(PROFILES / "heri_ii.yaml")
    d = hand.data
    np.testing.assert_array_equal(d.stiffness, [heri.STIFFNESS] * 4)
    np.testing.assert_array_equal(d.torque_limit, [heri.TORQUE_LIMIT] * 4)
    np.testing.assert_array_equal(d.torque_peak, [heri.TORQUE_PEAK] * 4)
    np.testing.assert_array_equal(d.max_current_ma, [heri.MAX_CURRENT_MA] * 4)
    mc = d.motor_constants
    assert (mc["K_t"], mc["R_M"], mc["gear"], mc["efficiency"], mc["K_p"]) == (
        heri.K_T, heri.R_M, heri.GEAR, heri.EFFICIENCY, heri.K_P)
    # the stiffness is the motor chain G·η·K_t·K_p/R_M (paper Section VII)
    assert math.isclose(138 * 0.9 * 0.0418 * 1.0 / 2.62, heri.STIFFNESS, rel_tol=1e-6)
    assert heri.MA_PER_RAD == 1000.0 / 2.62


def test_emulated_device_uses_the_motor_model() -> None:
    """The emulator's defaults are the model's values, not copies."""
    from eegrasp.driver import device, heri

    cfg = device.DeviceConfig()
    assert (cfg.hard_max, cfg.max_current_ma, cfg.hard_max_current_ma) == (
        heri.HARD_MAX, heri.MAX_CURRENT_MA, heri.HARD_MAX_CURRENT_MA)
    assert device.MA_PER_RAD is heri.MA_PER_RAD and device.TAU_S is heri.TAU_S
