"""Hand data estimated from what a plain URDF or MJCF states, for hands without a profile.

The planner needs a stiffness per actuator and a friction per finger; a maker's URDF has at most
`<limit effort velocity>`, an MJCF has actuator gains and force ranges. The rules (docs/profiles.md,
"Estimated hand data"), each estimate carrying its source so `eegrasp init` can comment it:

- torque limit: the URDF `effort` (MJCF actuator `forcerange`) when every actuator states one > 0;
  otherwise none (the planner then bounds torques by the motor headroom only);
- stiffness: the MJCF position actuator's `kp` when given; else the torque limit reached at half the
  joint range of position error (HERI II's real servo: 3.3 N·m at 1.67 rad of ~3.3); with no effort,
  1 N·m (10 N for prismatic actuators) at half the range;
- friction: the MJCF tip geoms' sliding friction when given (exactly 1, MuJoCo's default, counts as
  not given), else 0.5 (rubber or plastic pads).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from eegrasp.hand.model import Hand, HandData

DEFAULT_FRICTION = 0.5
MUJOCO_DEFAULT_MU = 1.0  # a geom friction of exactly MuJoCo's default is read as "not stated"
DEFAULT_TORQUE = {"revolute": 1.0, "continuous": 1.0, "prismatic": 10.0}


@dataclass(frozen=True)
class ActuatorSource:
    """What a file states about one actuator: position gain, force range (None when absent)."""

    kp: float | None = None
    force_limit: float | None = None


@dataclass(frozen=True)
class Estimates:
    """Estimated hand data with the source of every value (one line each)."""

    stiffness: np.ndarray
    stiffness_source: tuple[str, ...]
    torque_limit: np.ndarray | None
    torque_source: str
    friction: dict[str, float]
    friction_source: dict[str, str]

    def summary(self) -> str:
        """One sentence naming every estimated quantity and its source."""
        srcs = sorted(set(self.stiffness_source))
        fr = sorted({f"{v:g} ({self.friction_source[k]})" for k, v in self.friction.items()})
        return (f"stiffness from {'; '.join(srcs)}; torque limit {self.torque_source}; "
                f"friction {', '.join(fr)}")


def estimate(hand: Hand, sources: dict[str, ActuatorSource] | None = None,
             friction: dict[str, float] | None = None, friction_source: str = "MJCF geom friction",
             file_kind: str = "URDF") -> Estimates:
    """Estimate stiffness, torque limits and friction for `hand` from its joints and file sources."""
    sources = sources or {}
    lo, hi = np.asarray(hand.actuator_lower, float), np.asarray(hand.actuator_upper, float)
    limits: list[float | None] = []
    for name in hand.actuators:
        src = sources.get(name)
        if src is not None and src.force_limit is not None and src.force_limit > 0:
            limits.append(src.force_limit)
        else:
            eff = hand.joint(name).effort
            limits.append(eff if eff is not None and math.isfinite(eff) and eff > 0 else None)
    from_mjcf = any(s.force_limit for s in sources.values())
    if all(v is not None for v in limits):
        tl: np.ndarray | None = np.array(limits, dtype=float)
        t_src = "= " + ("the MJCF actuator forcerange" if from_mjcf else (
            "the MJCF joint actuatorfrcrange" if file_kind == "MJCF" else "the URDF <limit effort>"))
    else:
        tl = None
        t_src = "none (the file states no effort for some actuators: bounded by the motor headroom)"
    k = np.empty(hand.n_actuators)
    ks: list[str] = []
    for i, name in enumerate(hand.actuators):
        src = sources.get(name)
        half = 0.5 * float(hi[i] - lo[i]) if hi[i] > lo[i] else 1.0
        if src is not None and src.kp is not None and src.kp > 0:
            k[i], why = src.kp, "the MJCF position actuator kp"
        elif tl is not None:
            k[i], why = tl[i] / half, "the torque limit reached at half the joint range of position error"
        else:
            jt = hand.joint(name).type
            k[i] = DEFAULT_TORQUE.get(jt, 1.0) / half
            why = (f"{DEFAULT_TORQUE.get(jt, 1.0):g} {'N' if jt == 'prismatic' else 'N·m'} at half the joint "
                   "range of position error (no effort in the file)")
        ks.append(why)
    fr: dict[str, float] = {}
    fsrc: dict[str, str] = {}
    for f in hand.fingers:
        if friction and f.name in friction and friction[f.name] > 0 and friction[f.name] != MUJOCO_DEFAULT_MU:
            fr[f.name], fsrc[f.name] = float(friction[f.name]), friction_source
        else:
            fr[f.name], fsrc[f.name] = DEFAULT_FRICTION, "default for rubber or plastic pads"
    return Estimates(k, tuple(ks), tl, t_src, fr, fsrc)


def with_estimates(hand: Hand, est: Estimates) -> Hand:
    """`hand` with the estimated stiffness, torque limit and friction filled where it has none."""
    data = hand.data
    new = HandData(stiffness=data.stiffness if data.stiffness is not None else est.stiffness,
                   torque_limit=data.torque_limit if data.torque_limit is not None else est.torque_limit,
                   torque_peak=data.torque_peak, max_current_ma=data.max_current_ma,
                   motor_constants=dict(data.motor_constants))
    fingers = tuple(f if f.friction is not None else dataclasses.replace(f, friction=est.friction[f.name])
                    for f in hand.fingers)
    return dataclasses.replace(hand, data=new, fingers=fingers)
