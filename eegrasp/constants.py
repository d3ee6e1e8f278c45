"""Physical constants and the tolerances that recur across modules (one source for each).

SI units. A tolerance used by a single function stays there, named; the ones shared by the planner,
the plan readers and the simulator live here so they cannot drift apart.
"""

from __future__ import annotations

GRAVITY = 9.80665  # m/s², standard gravity (ISO 80000-3): object weights, the simulator's gravity

ROTATION_TOL = 1e-6  # ‖RᵀR − I‖ entries and det R: a 3×3 matrix read from a file is a rotation
LIMIT_TOL = 1e-9  # rad (or m): a motor reference within its limits up to rounding
RESIDUAL_TOL = 1e-9  # a residual (decomposition, clipping) below this is exact, no warning
SAME_VALUE_TOL = 1e-12  # two actuator values this close are the same value

MAX_FRICTION = 10.0  # the largest pad–object friction coefficient a profile or an object file may give
MAX_FRICTION_SAFETY = 10.0  # the largest friction safety factor (forces in the cones of μ / F) accepted
SEARCH_FRICTION_SAFETY = 2.0  # `eegrasp search`'s forces use μ / 2: minimal grips (factor 1) slip in MuJoCo
