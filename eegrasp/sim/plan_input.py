"""The simulator's view of an `eegrasp/plan@1` file: a `Plan` (parsed and checked once by
`eegrasp.plan`) plus the simulator's own domain rule (status `ok`), with one-line errors."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from eegrasp.constants import GRAVITY
from eegrasp.errors import InputError
from eegrasp.plan import Plan, read_plan_source
from eegrasp.vec import vec3

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand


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
    plan: Plan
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
    grasp: np.ndarray
    torque: np.ndarray


def read_plan(path: str | Path, text: str | bytes | None = None) -> SimPlan:
    """Read (bounded), parse and check a plan file — or `text`, when given — for simulation."""
    data: bytes | str
    if text is None:
        name, data = read_plan_source(path)
    else:
        name, data = str(path), text
    path = Path(path)
    plan = Plan.parse(name, data)
    if plan.status != "ok":
        raise InputError.at(name, "status",
                            f"plan status is {plan.status!r} ({plan.reason or 'no reason given'}): nothing to simulate",
                            "simulate a plan with status 'ok'")
    o = plan.object
    return SimPlan(
        path=path,
        plan=plan,
        profile=plan.hand.profile or None,
        motors=plan.hand.motors,
        object_name=o.name,
        a=vec3(o.a),
        epsilon=(float(o.epsilon[0]), float(o.epsilon[1])),
        position=vec3(o.position),
        rotation=o.rotation,
        mass=o.mass,
        wrench=plan.wrench,
        contacts=tuple(PlanContact(c.finger, c.point, c.normal, c.friction, c.torsion_friction, c.force)
                       for c in plan.contacts),
        pregrasp=plan.motors.pregrasp,
        final=plan.motors.final,
        grasp=plan.motors.grasp,
        torque=plan.motors.torque,
    )


def object_mass(plan: SimPlan, density: float) -> tuple[float, str]:
    """Mass of the object and where it came from: the plan, the planned load, or volume × density."""
    from eegrasp.sim.sqmesh import superquadric_volume

    if plan.mass is not None:
        return plan.mass, "plan object.mass"
    f = float(np.linalg.norm(plan.wrench[:3]))
    if f > 0:
        return f / GRAVITY, f"planned load |wrench force| / {GRAVITY}"
    return density * superquadric_volume(plan.a, plan.epsilon), f"volume × density {density:g} kg/m³"


def gravity_vector(plan: SimPlan) -> tuple[np.ndarray, str]:
    """Gravity in the palm frame: along the planned load when there is one, else −z."""
    f = plan.wrench[:3]
    n = float(np.linalg.norm(f))
    if n > 0:
        return GRAVITY * f / n, "along the plan's wrench force"
    return np.array([0.0, 0.0, -GRAVITY]), "palm −z (the plan states no load)"


def check_motors(plan: SimPlan, hand: Hand, profile: str | Path) -> None:
    """The plan's motor order must be the hand's actuator order."""
    if tuple(plan.motors) != tuple(hand.actuators):
        raise InputError.at(
            plan.path,
            "hand.motors",
            f"motors {list(plan.motors)} do not match {profile}'s actuators {list(hand.actuators)}",
            "simulate with the profile the plan was made for (--profile)",
        )
