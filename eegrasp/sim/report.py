"""The JSON report of a simulated plan: verdict, per-phase motion, contacts and forces, timing."""

from __future__ import annotations

from typing import Any

import numpy as np

from eegrasp.sim.mjcf import MjcfModel, SimSettings
from eegrasp.sim.plan_input import SimPlan
from eegrasp.sim.scenario import Criteria, ScenarioResult, Timeline

REPORT_SCHEMA = "eegrasp/sim@1"
CONTACT_FORCE_FLOOR = 1e-3  # N: below this a finger does not count as touching


def build_report(
    *,
    plan: SimPlan,
    model: MjcfModel,
    result: ScenarioResult,
    settings: SimSettings,
    timeline: Timeline,
    criteria: Criteria,
    disturbance: float,
    disturbance_fraction: float,
    mass: float,
    mass_source: str,
    gravity_source: str,
    warnings: list[str],
) -> dict[str, Any]:
    """Assemble the report dictionary (see docs/simulate.md for every field)."""
    import mujoco

    from eegrasp import __version__

    release = timeline.approach + timeline.close + timeline.settle
    phases = []
    for p in result.phases:
        entry: dict[str, Any] = {"name": p.name, "start_s": round(p.start, 9), "end_s": round(p.end, 9)}
        if p.start >= release - 1e-12:
            entry.update(
                max_displacement_m=p.max_displacement,
                max_rotation_deg=p.max_rotation_deg,
                end_displacement_m=p.end_displacement,
                end_rotation_deg=p.end_rotation_deg,
                held=bool(
                    p.max_displacement <= criteria.max_displacement and p.max_rotation_deg <= criteria.max_rotation_deg
                ),
            )
        else:
            entry["object"] = "welded at its planned pose"
        if p.force is not None:
            entry["force_n"] = list(p.force)
        phases.append(entry)

    planned = {c.finger: c for c in plan.contacts}
    touching = sorted(k for k, v in result.contact_forces.items() if float(np.linalg.norm(v)) > CONTACT_FORCE_FLOOR)
    per_finger = []
    for name in sorted(set(planned) | set(result.contact_forces)):
        sim = result.contact_forces.get(name, np.zeros(3))
        row: dict[str, Any] = {
            "finger": name,
            "simulated_force": sim,
            "simulated_magnitude": float(np.linalg.norm(sim)),
            "links": result.contact_links.get(name, []),
        }
        point = result.contact_points.get(name)
        if point is not None:
            row["simulated_point"] = point
        c = planned.get(name)
        if c is not None:
            row["planned_point"] = c.point
            if point is not None:
                row["point_offset_m"] = float(np.linalg.norm(point - c.point))
            n = c.normal / max(float(np.linalg.norm(c.normal)), 1e-12)
            row.update(
                planned_force=c.force,
                planned_magnitude=float(np.linalg.norm(c.force)),
                planned_normal_force=float(c.force @ n),
                simulated_normal_force=float(sim @ n),
            )
        per_finger.append(row)
    total = sum((v for v in result.contact_forces.values()), np.zeros(3))

    motors: dict[str, Any] = {
        "names": list(model.actuators),
        "stiffness": list(model.stiffness),
        "pregrasp_reference": plan.pregrasp,
        "final_reference": plan.final,
        "at_release": result.motor_positions,
        "simulated_torque": result.motor_torques,
    }
    if plan.grasp is not None:
        motors["planned_grasp_delta"] = plan.grasp
    if plan.torque is not None:
        motors["planned_torque"] = plan.torque

    fits = model.coupling_summary()
    max_fit = max((c["max_fit_error"] for c in fits), default=0.0)
    held_gravity = result.held_gravity
    return {
        "schema": REPORT_SCHEMA,
        "eegrasp": __version__,
        "plan": str(plan.path),
        "hand": model.hand,
        "object": {
            "name": plan.object_name,
            "mass_kg": mass,
            "mass_source": mass_source,
            "friction": [c.friction for c in plan.contacts] or None,
        },
        "held": bool(result.held),
        "held_under_gravity": bool(held_gravity),
        "criteria": {
            "max_displacement_m": criteria.max_displacement,
            "max_rotation_deg": criteria.max_rotation_deg,
            "measured_from": "object pose when the hold is released",
        },
        "gravity": {
            "vector_m_s2": list(np.asarray(settings.gravity, dtype=float)),
            "direction": gravity_source,
            "weight_n": float(np.linalg.norm(result.gravity_force)),
        },
        "disturbance": {
            "force_n": disturbance,
            "fraction_of_weight": disturbance_fraction,
            "duration_s": timeline.disturbance,
            "directions": ["+x", "-x", "+y", "-y", "+z", "-z"],
        },
        "release": {"time_s": round(release, 9), "pose_error_m": result.release_pose_error},
        "phases": phases,
        "contacts": {
            "planned_fingers": sorted(planned),
            "simulated_fingers": touching,
            "window": "mean over the last 0.1 s of the gravity phase",
            "per_finger": per_finger,
            "simulated_total_force": total,
            "weight_force": result.gravity_force,
        },
        "motors": motors,
        "couplings": {"max_fit_error": max_fit, "joints": fits},
        "simulation": {
            "mujoco": mujoco.__version__,
            "timestep_s": result.timestep,
            "steps": result.steps,
            "simulated_s": result.steps * result.timestep,
            "wall_time_s": result.wall_time,
            "compile_time_s": result.compile_time,
            "realtime_factor": (result.steps * result.timestep) / max(result.wall_time, 1e-9),
            "integrator": settings.integrator,
            "cone": settings.cone,
            "impratio": settings.impratio,
            "contact_solref": list(settings.contact_solref),
            "contact_solimp": list(settings.contact_solimp),
            "pad_torsion_m": settings.pad_torsion,
            "motor_bandwidth_rad_s": settings.motor_bandwidth,
        },
        "warnings": warnings,
    }
