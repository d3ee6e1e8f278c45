"""`eegrasp simulate` and `eegrasp model` as library calls: load, build, run, report."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from eegrasp.errors import InputError
from eegrasp.sim.clearance import link_distances
from eegrasp.sim.mjcf import MjcfModel, SceneObject, SimSettings, build_mjcf, with_keyframe
from eegrasp.sim.plan_input import SimPlan, check_motors, gravity_vector, object_mass
from eegrasp.sim.report import build_report
from eegrasp.sim.scenario import Criteria, MotorRefs, Timeline, run_scenario
from eegrasp.vec import vec3

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand


@dataclass(frozen=True)
class SimulateOptions:
    """User-facing knobs of `eegrasp simulate` (CLI options map one to one)."""

    timestep: float = 0.002
    disturbance_fraction: float = 0.25  # disturbance force = this × object weight
    max_displacement: float = 0.01
    max_rotation_deg: float = 10.0
    density: float = 500.0  # kg/m³, used only when neither the plan's mass nor its load is given
    timeline: Timeline = field(default_factory=Timeline)


def resolve_profile(plan: SimPlan, profile: Path | None) -> Path:
    """The hand profile to simulate with: --profile, else the plan's hand.profile (cwd, then plan folder)."""
    if profile is not None:
        return profile
    if not plan.profile:
        raise InputError.at(plan.path, "hand.profile", "the plan names no profile", "pass --profile PROFILE")
    p = Path(plan.profile)
    for cand in (p, plan.path.parent / p):
        if cand.is_file():
            return cand
    raise InputError.at(
        plan.path,
        "hand.profile",
        f"profile {plan.profile!r} not found (from the working folder or the plan's folder)",
        "pass --profile PROFILE",
    )


def _check_options(opt: SimulateOptions) -> None:
    """Every option in its range, each refusal naming the CLI option."""
    if not (1e-4 <= opt.timestep <= 0.01):
        raise InputError.at("--timestep", None, f"{opt.timestep} s is out of range", "use 0.0001 to 0.01 s")
    if not opt.disturbance_fraction >= 0:
        raise InputError.at("--disturbance", None, f"{opt.disturbance_fraction} is negative", "use 0 or more")
    for name, value in (("--max-displacement", opt.max_displacement), ("--max-rotation", opt.max_rotation_deg)):
        if not value > 0:
            raise InputError.at(name, None, f"{value} is not positive", "give a positive bound")
    if not opt.density > 0:
        raise InputError.at("--density", None, f"{opt.density} is not positive", "give a density in kg/m³")


def _contact_friction(plan: SimPlan, hand: Hand, profile: str | Path) -> dict[str, tuple[float, float]]:
    """(sliding, torsional) friction of each planned contact's finger; torsion from the profile where unset."""
    friction = {c.finger: (c.friction, c.torsion_friction) for c in plan.contacts}
    finger_names = {f.name for f in hand.fingers}
    for c in plan.contacts:
        if c.finger not in finger_names:
            raise InputError.at(
                plan.path,
                "contacts",
                f"finger {c.finger!r} is not a finger of {profile}",
                "simulate with the profile the plan was made for (--profile)",
            )
    # the plan's torsion coefficient counts only where given; elsewhere the profile's pad value
    return {k: (mu, gamma if gamma > 0 else _finger_torsion(hand, k)) for k, (mu, gamma) in friction.items()}


@dataclass(frozen=True)
class _Refs:
    """The scenario's motor references, clamped to the motor limits, and whether clamping changed them."""

    refs: MotorRefs
    clamped: bool


def _motor_refs(plan: SimPlan, hand: Hand) -> _Refs:
    """Open (zero, clamped), pre-grasp and final references within the hand's motor limits."""
    lo = np.asarray(hand.actuator_lower, dtype=float)
    hi = np.asarray(hand.actuator_upper, dtype=float)
    refs = MotorRefs(
        open=np.clip(np.zeros(len(lo)), lo, hi),
        pregrasp=np.clip(plan.pregrasp, lo, hi),
        final=np.clip(plan.final, lo, hi),
    )
    return _Refs(refs, bool(np.any(refs.final != plan.final) or np.any(refs.pregrasp != plan.pregrasp)))


MIN_OBJECT_SIZE_M = 1e-3  # MuJoCo's contacts and inertias need a body of at least a millimetre
MIN_OBJECT_MASS_KG = 1e-4


def check_sim_object(plan: SimPlan, mass: float) -> None:
    """Refuse an object MuJoCo cannot simulate (tiny, massless, non-finite) with one line naming the plan."""
    a = np.asarray(plan.a, dtype=float)
    if not (np.all(np.isfinite(a)) and float(a.min()) >= MIN_OBJECT_SIZE_M):
        raise InputError.at(plan.path, "object.a", f"semi-axes {a.tolist()} m are under {MIN_OBJECT_SIZE_M} m",
                            "simulate objects of at least a millimetre")
    if not (np.isfinite(mass) and mass >= MIN_OBJECT_MASS_KG):
        raise InputError.at(plan.path, "object.mass", f"mass {mass} kg is under {MIN_OBJECT_MASS_KG} kg",
                            "give the object a mass (or a load) MuJoCo can simulate")


def simulate_plan(
    plan: SimPlan,
    hand: Hand,
    profile: str | Path,
    options: SimulateOptions | None = None,
    progress: Callable[[float], None] | None = None,
) -> tuple[dict[str, Any], str]:
    """Build the hand + object model for `plan`, run the scenario; return (report, scene MJCF).

    The scene is the simulated model with a keyframe `grasp`: the state at the instant of release.
    """
    opt = options or SimulateOptions()
    _check_options(opt)
    check_motors(plan, hand, profile)
    warnings: list[str] = list(hand.warnings)
    mass, mass_source = object_mass(plan, opt.density)
    check_sim_object(plan, mass)
    g, g_source = gravity_vector(plan)
    settings = SimSettings(
        timestep=opt.timestep,
        gravity=vec3(g),
        contact_solref=(max(0.004, 2 * opt.timestep), 1.0),
        coupling_solref=(max(0.004, 2 * opt.timestep), 1.0),
    )
    friction = _contact_friction(plan, hand, profile)
    obj = SceneObject(
        name=plan.object_name,
        a=plan.a,
        epsilon=plan.epsilon,
        position=plan.position,
        rotation=tuple(vec3(row) for row in plan.rotation),
        mass=mass,
        friction=min((c.friction for c in plan.contacts), default=0.5),
    )
    model = build_mjcf(hand, obj=obj, finger_friction=friction, settings=settings)
    warnings.extend(model.warnings)
    refs = _motor_refs(plan, hand)
    if refs.clamped:
        warnings.append("plan motor references outside the motor limits were clamped")
    timeline = opt.timeline
    criteria = Criteria(opt.max_displacement, opt.max_rotation_deg)
    disturbance = opt.disturbance_fraction * mass * float(np.linalg.norm(g))
    distances = link_distances(model, refs.refs.pregrasp)
    result = run_scenario(
        model, refs.refs, disturbance=disturbance, timeline=timeline, criteria=criteria, progress=progress
    )
    report = build_report(
        plan=plan,
        model=model,
        result=result,
        settings=settings,
        timeline=timeline,
        criteria=criteria,
        disturbance=disturbance,
        disturbance_fraction=opt.disturbance_fraction,
        mass=mass,
        mass_source=mass_source,
        gravity_source=g_source,
        warnings=warnings,
        finger_actuators={f.name: tuple(int(i) for i in f.actuator_ids) for f in hand.fingers},
        pregrasp_distances=distances,
    )
    report["profile"] = str(profile)
    scene = with_keyframe(model.xml, "grasp", result.qpos_at_release, result.ctrl_final)
    return report, scene


def _finger_torsion(hand: Hand, name: str) -> float:
    """The profile's torsional friction for a finger (0 when unset)."""
    for f in hand.fingers:
        if f.name == name:
            return float(f.torsion_friction or 0.0)
    return 0.0


def model_summary(model: MjcfModel, compiled: Any, out: Path) -> dict[str, Any]:
    """What `eegrasp model` prints: counts, couplings with fit errors, warnings."""
    return {
        "mjcf": str(out),
        "hand": model.hand,
        "bodies": int(compiled.nbody),
        "joints": int(compiled.njnt),
        "geoms": int(compiled.ngeom),
        "actuators": list(model.actuators),
        "stiffness": list(model.stiffness),
        "equalities": int(compiled.neq),
        "couplings": {
            "max_fit_error": max((c.max_error for c in model.couplings), default=0.0),
            "joints": model.coupling_summary(),
        },
        "warnings": list(model.warnings),
    }
