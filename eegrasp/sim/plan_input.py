"""Read the parts of an `eegrasp/plan@1` file that the simulator needs, with one-line errors."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from eegrasp.errors import InputError
from eegrasp.plan import parse_plan_document
from eegrasp.vec import vec3

GRAVITY = 9.81  # m/s²


@dataclass(frozen=True)
class PlanContact:
    """One planned contact: finger, point, inward normal, friction, planned force on the object."""

    finger: str
    point: np.ndarray
    normal: np.ndarray
    friction: float
    torsion_friction: float
    force: np.ndarray


@dataclass(frozen=True)
class SimPlan:
    """The simulator's view of a plan."""

    path: Path
    raw: dict[str, Any]
    profile: str | None
    motors: tuple[str, ...]
    object_name: str
    a: tuple[float, float, float]
    epsilon: tuple[float, float]
    position: tuple[float, float, float]
    rotation: np.ndarray
    mass: float | None  # kg, when the plan states it
    wrench: np.ndarray
    contacts: tuple[PlanContact, ...]
    pregrasp: np.ndarray
    final: np.ndarray
    grasp: np.ndarray | None
    torque: np.ndarray | None


def _numbers(path: Path, place: str, value: Any, n: int | None = None) -> np.ndarray:
    """A flat list of finite numbers (of length n, when given), or an InputError naming the field."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim != 1 or (n is not None and arr.shape != (n,)) or not np.all(np.isfinite(arr)):
        want = f"{n} numbers" if n is not None else "a list of numbers"
        raise InputError.at(
            path,
            place,
            f"expected {want}, got {json.dumps(value)[:60]}",
            "regenerate the plan with `eegrasp plan`",
        )
    return arr


def read_plan(path: str | Path, text: str | None = None) -> SimPlan:
    """Parse and check a plan file (or `text`, when given) for simulation."""
    path = Path(path)
    if text is None:
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise InputError.at(path, None, "file not found",
                                "give the path of a plan written by `eegrasp plan`") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError.at(path, None, f"cannot read: {exc}", "check the path and permissions") from None
    raw = parse_plan_document(path, text)
    if raw.get("status") != "ok":
        reason = raw.get("reason") or "no reason given"
        raise InputError.at(
            path,
            "status",
            f"plan status is {raw.get('status')!r} ({reason}): nothing to simulate",
            "simulate a plan with status 'ok'",
        )
    hand_doc = raw.get("hand")
    hand = hand_doc if isinstance(hand_doc, dict) else {}
    motors = hand.get("motors")
    if not isinstance(motors, list) or not motors or not all(isinstance(m, str) for m in motors):
        raise InputError.at(path, "hand.motors", "expected the list of motor names", "regenerate the plan")
    na = len(motors)
    obj = raw.get("object")
    if not isinstance(obj, dict):
        raise InputError.at(path, "object", "missing object", "regenerate the plan")
    a = _numbers(path, "object.a", obj.get("a"), 3)
    eps = _numbers(path, "object.epsilon", obj.get("epsilon"), 2)
    if np.any(a <= 0) or np.any(eps <= 0):
        raise InputError.at(path, "object", "semi-axes and exponents must be positive", "fix the object")
    pos = _numbers(path, "object.position", obj.get("position"), 3)
    rot = _numbers(path, "object.rotation", np.asarray(obj.get("rotation", []), dtype=object).ravel().tolist(), 9)
    R = rot.reshape(3, 3)
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise InputError.at(path, "object.rotation", "not a rotation matrix", "regenerate the plan")
    mass = obj.get("mass")
    if mass is not None:
        mass = float(_numbers(path, "object.mass", [mass], 1)[0])
        if mass <= 0:
            raise InputError.at(path, "object.mass", "must be positive", "fix the object's mass")
    wrench = _numbers(path, "wrench", raw.get("wrench", [0.0] * 6), 6)
    contacts = []
    for i, c in enumerate(raw.get("contacts") or []):
        if not isinstance(c, dict) or not isinstance(c.get("finger"), str):
            raise InputError.at(path, f"contacts[{i}]", "expected an object with a finger name", "regenerate the plan")
        contacts.append(
            PlanContact(
                finger=c["finger"],
                point=_numbers(path, f"contacts[{i}].point", c.get("point"), 3),
                normal=_numbers(path, f"contacts[{i}].normal", c.get("normal"), 3),
                friction=float(_numbers(path, f"contacts[{i}].friction", [c.get("friction", 0.5)], 1)[0]),
                torsion_friction=float(
                    _numbers(path, f"contacts[{i}].torsion_friction", [c.get("torsion_friction", 0.0)], 1)[0]
                ),
                force=_numbers(path, f"contacts[{i}].force", c.get("force"), 3),
            )
        )
    mot = raw.get("motors")
    if not isinstance(mot, dict):
        raise InputError.at(path, "motors", "missing motor references", "regenerate the plan")
    pre = _numbers(path, "motors.pregrasp", mot.get("pregrasp"), na)
    fin = _numbers(path, "motors.final", mot.get("final"), na)
    grasp = _numbers(path, "motors.grasp", mot["grasp"], na) if mot.get("grasp") is not None else None
    torque = _numbers(path, "motors.torque", mot["torque"], na) if mot.get("torque") is not None else None
    return SimPlan(
        path=path,
        raw=raw,
        profile=hand.get("profile") if isinstance(hand.get("profile"), str) else None,
        motors=tuple(motors),
        object_name=str(obj.get("name", "object")),
        a=vec3(a),
        epsilon=(float(eps[0]), float(eps[1])),
        position=vec3(pos),
        rotation=R,
        mass=mass,
        wrench=wrench,
        contacts=tuple(contacts),
        pregrasp=pre,
        final=fin,
        grasp=grasp,
        torque=torque,
    )


def object_mass(plan: SimPlan, density: float) -> tuple[float, str]:
    """Mass of the object and where it came from: the plan, the planned load, or volume × density."""
    from eegrasp.sim.sqmesh import superquadric_volume

    if plan.mass is not None:
        return plan.mass, "plan object.mass"
    f = float(np.linalg.norm(plan.wrench[:3]))
    if f > 0:
        return f / GRAVITY, "planned load |wrench force| / 9.81"
    return density * superquadric_volume(plan.a, plan.epsilon), f"volume × density {density:g} kg/m³"


def gravity_vector(plan: SimPlan) -> tuple[np.ndarray, str]:
    """Gravity in the palm frame: along the planned load when there is one, else −z."""
    f = plan.wrench[:3]
    n = float(np.linalg.norm(f))
    if n > 0:
        return GRAVITY * f / n, "along the plan's wrench force"
    return np.array([0.0, 0.0, -GRAVITY]), "palm −z (the plan states no load)"


def check_motors(plan: SimPlan, hand: Any, profile: str | Path) -> None:
    """The plan's motor order must be the hand's actuator order."""
    if tuple(plan.motors) != tuple(hand.actuators):
        raise InputError.at(
            plan.path,
            "hand.motors",
            f"motors {list(plan.motors)} do not match {profile}'s actuators {list(hand.actuators)}",
            "simulate with the profile the plan was made for (--profile)",
        )
