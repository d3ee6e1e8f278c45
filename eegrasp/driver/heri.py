"""HERI II's motor model and firmware limits: the one module the emulator's device and `send`'s
fallbacks read.

`send` checks a plan against the motor data the plan's `hand` block carries (copied from the
profile by `eegrasp plan`, so editing `profiles/heri_ii.yaml` changes what `send` checks); these
values apply only to plans that do not carry it (hand-written plans, plans from before the field).
`tests/test_constants.py` checks that they agree with `profiles/heri_ii.yaml`.
"""

from __future__ import annotations

GEAR = 138  # reduction
EFFICIENCY = 0.9
K_T = 0.0418  # N·m/A motor torque constant
R_M = 2.62  # ohm winding resistance
K_P = 1.0  # V/rad position gain, fixed in the firmware
STIFFNESS = round(GEAR * EFFICIENCY * K_T * K_P / R_M, 6)  # 1.981511 N·m per rad of position error
TORQUE_LIMIT = 3.3  # N·m continuous
TORQUE_PEAK = 5.3  # N·m peak
MAX_CURRENT_MA = 636  # continuous current (≈ TORQUE_LIMIT)
HARD_MAX_CURRENT_MA = 1021  # peak current (≈ TORQUE_PEAK)
MA_PER_RAD = K_P / R_M * 1000.0  # 381.7 mA of demand per rad of position error
TAU_S = 0.050  # s, first-order position response of the motor model
HARD_MAX = (2.5, 2.5, 2.5, 2.0)  # rad, hard motor limits (min 0)
HARD_MAX_VEL_MRAD = 1000  # mrad/s
DEPTH_LIMIT = TORQUE_LIMIT / STIFFNESS  # ≈ 1.665 rad of reference depth beyond contact
