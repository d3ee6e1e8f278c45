"""Offline validation of an `eegrasp/plan@1` document before `send` opens any port (§6 step 1).

The driver reads plans on its own (it must not import the planner): schema, status, motor names
and order, finite numbers, references inside the plan's limits, caps, grasp depth, trajectory
shape and speed. Every failure is one `InputError` line naming the file, the field and the fix.
"""

from __future__ import annotations

import hashlib
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from eegrasp.driver.frames import FINGERS, MOTORS
from eegrasp.driver.stream import PlanPath
from eegrasp.errors import InputError
from eegrasp.plan import parse_plan_document

MAX_CURRENT_MA = 636  # HERI II continuous torque limit 3.3 N·m (primitives.md §7)
STIFFNESS = 1.981511  # N·m per rad of motor position error
TORQUE_LIMIT = 3.3  # N·m continuous
DEPTH_LIMIT = TORQUE_LIMIT / STIFFNESS  # ≈ 1.665 rad of reference depth beyond contact
HARD_MAX = (2.5, 2.5, 2.5, 2.0)  # HERI II hard motor limits (rad)


@dataclass(frozen=True)
class PlanInput:
    """A validated plan, reduced to what the driver streams."""

    name: str  # file path, or "<stdin>"
    sha256: str
    limits: np.ndarray  # (4, 2) rad
    path: PlanPath
    caps_ma: tuple[int, int, int, int]  # 0 = the device's max_current
    contact_angles: dict[int, float]  # motor index → motor angle at contact (from the plan)
    warnings: tuple[str, ...]


def read_plan_bytes(source: str) -> tuple[str, bytes]:
    """Read the plan read-only from a path or `-` (stdin); return (display name, bytes)."""
    if source == "-":
        return "<stdin>", sys.stdin.buffer.read()
    p = Path(source)
    try:
        with open(p, "rb") as fh:
            return str(p), fh.read()
    except FileNotFoundError:
        raise InputError.at(
            p,
            None,
            "plan file not found",
            "give the path of a plan written by `eegrasp plan`, or - for stdin",
        ) from None
    except OSError as exc:
        raise InputError.at(p, None, f"cannot read the plan: {exc.strerror}", "check the path") from None


def _num(v: Any, where: str, name: str) -> float:
    """A finite JSON number."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError.at(name, where, f"expected a finite number, got {v!r}", "write a plain JSON number")
    return float(v)


def _vec(v: Any, where: str, name: str, n: int = 4) -> np.ndarray:
    """A list of n finite numbers."""
    if not isinstance(v, list) or len(v) != n:
        raise InputError.at(
            name,
            where,
            f"expected a list of {n} numbers",
            "one value per motor, in the order " + ", ".join(MOTORS),
        )
    return np.array([_num(x, f"{where}[{i}]", name) for i, x in enumerate(v)])


def _caps(v: Any, where: str, name: str, max_current_ma: int) -> tuple[int, int, int, int]:
    """Current caps: one integer mA for all motors, or four."""
    vals = [v] * 4 if not isinstance(v, list) else v
    if len(vals) != 4:
        raise InputError.at(name, where, "expected one cap or four", "write e.g. 400 or [400, 400, 400, 400]")
    out = []
    for i, x in enumerate(vals):
        c = _num(x, f"{where}[{i}]" if isinstance(v, list) else where, name)
        if c != int(c) or c < 0:
            raise InputError.at(
                name,
                where,
                f"current cap {x!r} is not a whole number of mA ≥ 0",
                "write whole mA, 0 = the device's max_current",
            )
        if c > max_current_ma:
            raise InputError.at(
                name,
                where,
                f"current cap {int(c)} mA exceeds the profile's max current {max_current_ma} mA",
                f"use at most {max_current_ma}",
            )
        out.append(int(c))
    return out[0], out[1], out[2], out[3]


def validate_plan(
    name: str,
    data: bytes,
    *,
    max_vel: float,
    current_cap: int | None = None,
    max_current_ma: int = MAX_CURRENT_MA,
    depth_limit: float = DEPTH_LIMIT,
) -> PlanInput:
    """Check a plan document and return what `send` needs; raise InputError (exit 2) otherwise."""
    sha = hashlib.sha256(data).hexdigest()
    doc = parse_plan_document(name, data)
    status = doc.get("status")
    if status == "no_grasp":
        reason = doc.get("reason") or "no reason given"
        raise InputError.at(
            name,
            "status",
            f"the plan is no_grasp ({reason}); nothing to send",
            "plan again with another object pose",
        )
    if status != "ok":
        raise InputError.at(
            name, "status", f"expected 'ok', got {status!r}", "send only plans with status ok"
        )
    hand = doc.get("hand")
    if not isinstance(hand, dict):
        raise InputError.at(
            name, "hand", "missing or not an object", "the plan must name its hand and motors"
        )
    if hand.get("motors") != list(MOTORS):
        raise InputError.at(
            name,
            "hand.motors",
            f"expected {list(MOTORS)} (HSP/1 motor order), got {hand.get('motors')!r}",
            "plan for the HERI II profile",
        )
    ml = hand.get("motor_limits")
    if not isinstance(ml, list) or len(ml) != 4:
        raise InputError.at(name, "hand.motor_limits", "expected four [min, max] pairs", "plan again")
    limits = np.array([_vec(p, f"hand.motor_limits[{i}]", name, 2) for i, p in enumerate(ml)])
    for i, (lo, hi) in enumerate(limits):
        if not 0.0 <= lo < hi <= HARD_MAX[i]:
            raise InputError.at(
                name,
                f"hand.motor_limits[{i}]",
                f"[{lo}, {hi}] is not inside the HERI II hard limits [0, {HARD_MAX[i]}] with min < max",
                "fix the profile's limits",
            )
    motors = doc.get("motors")
    if not isinstance(motors, dict):
        raise InputError.at(name, "motors", "missing or not an object", "the plan must give motor references")
    way = []
    for key in ("pregrasp", "grasp", "final"):
        v = _vec(motors.get(key), f"motors.{key}", name)
        _inside(v, limits, f"motors.{key}", name)
        way.append(v)
    waypoints = np.array(way)
    traj_t = traj_q = None
    traj = doc.get("trajectory")
    if traj is not None:
        if (
            not isinstance(traj, dict)
            or not isinstance(traj.get("t"), list)
            or not isinstance(traj.get("q"), list)
        ):
            raise InputError.at(
                name,
                "trajectory",
                'expected {"t": [...], "q": [[...], ...]}',
                "remove it or give times and references",
            )
        ts, qs = traj["t"], traj["q"]
        if len(ts) < 2 or len(ts) != len(qs):
            raise InputError.at(
                name,
                "trajectory",
                "needs ≥ 2 points and as many times as references",
                "one time per row of q",
            )
        traj_t = np.array([_num(x, f"trajectory.t[{i}]", name) for i, x in enumerate(ts)])
        traj_q = np.array([_vec(r, f"trajectory.q[{i}]", name) for i, r in enumerate(qs)])
        if np.any(np.diff(traj_t) <= 0) or traj_t[0] < 0:
            raise InputError.at(
                name, "trajectory.t", "times must start ≥ 0 and strictly increase", "sort the samples"
            )
        for i, r in enumerate(traj_q):
            _inside(r, limits, f"trajectory.q[{i}]", name)
        speed = np.max(np.abs(np.diff(traj_q, axis=0)) / np.diff(traj_t)[:, None])
        if speed > max_vel + 1e-9:
            k = int(np.argmax(np.max(np.abs(np.diff(traj_q, axis=0)) / np.diff(traj_t)[:, None], axis=1)))
            raise InputError.at(
                name,
                f"trajectory.q[{k + 1}]",
                f"step speed {speed:.3f} rad/s exceeds max_vel {max_vel:.3f} rad/s",
                "slow the trajectory down",
            )
    if current_cap is not None:
        caps = _caps(current_cap, "--current-cap", "--current-cap", max_current_ma)
    elif doc.get("current_cap_mA") is not None:
        caps = _caps(doc["current_cap_mA"], "current_cap_mA", name, max_current_ma)
    else:
        caps = (0, 0, 0, 0)
    contacts = doc.get("contacts")
    if not isinstance(contacts, list) or not contacts:
        raise InputError.at(name, "contacts", "an ok plan must list its contacts", "plan again")
    final = waypoints[-1] if traj_q is None else traj_q[-1]
    angles: dict[int, float] = {}
    for j, c in enumerate(contacts):
        if not isinstance(c, dict) or c.get("finger") not in FINGERS:
            raise InputError.at(
                name,
                f"contacts[{j}].finger",
                f"expected one of {list(FINGERS)}",
                "plan for the HERI II profile",
            )
        i = FINGERS.index(c["finger"])
        mac = _vec(c.get("motors_at_contact"), f"contacts[{j}].motors_at_contact", name)
        depth = final[i] - mac[i]
        if depth > depth_limit + 1e-9:
            raise InputError.at(
                name,
                f"contacts[{j}]",
                f"{MOTORS[i]} goes {depth:.3f} rad beyond contact, "
                f"above torque limit / stiffness = {depth_limit:.3f} rad",
                "lower the grasp intensity",
            )
        angles[i] = float(mac[i])
    warnings = tuple(str(w) for w in doc.get("warnings") or [])
    return PlanInput(name, sha, limits, PlanPath(waypoints, traj_t, traj_q), caps, angles, warnings)


def _inside(v: np.ndarray, limits: np.ndarray, where: str, name: str) -> None:
    """References must lie inside the plan's motor limits."""
    for i, x in enumerate(v):
        lo, hi = limits[i]
        if not lo - 1e-9 <= x <= hi + 1e-9:
            raise InputError.at(
                name,
                f"{where}[{i}]",
                f"{MOTORS[i]} = {x} rad is outside its limits [{lo}, {hi}]",
                "plan again inside the hand's limits",
            )


def contact_angles_from_file(path: str) -> dict[int, float]:
    """Per-motor contact angles read from a plan's contacts (for `eegrasp emulate --contact-plan`)."""
    name, data = read_plan_bytes(path)
    doc = parse_plan_document(name, data)
    try:
        out = {}
        for j, c in enumerate(doc.get("contacts") or []):
            i = FINGERS.index(c["finger"])
            out[i] = float(_vec(c["motors_at_contact"], f"contacts[{j}].motors_at_contact", name)[i])
        return out
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise InputError.at(
            name,
            "contacts",
            f"cannot read contact angles ({exc})",
            "give a plan with contacts[].finger and motors_at_contact",
        ) from None
