"""The JSON report of a simulated plan: verdict, per-phase motion, contacts and forces, timing."""

from __future__ import annotations

from typing import Any

import numpy as np

from eegrasp.sim.mjcf import MjcfModel, SimSettings
from eegrasp.sim.plan_input import SimPlan
from eegrasp.sim.scenario import Criteria, ScenarioResult, Timeline

REPORT_SCHEMA = "eegrasp/sim@1"
CONTACT_FORCE_FLOOR = 1e-3  # N: below this a finger does not count as touching
LOADED_FRACTION = 0.2  # a finger is "loaded" when its planned torque is ≥ this × the largest one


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
    finger_actuators: dict[str, tuple[int, ...]] | None = None,
    pregrasp_distances: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Assemble the report dictionary (see docs/simulate.md for every field)."""
    from eegrasp import __version__

    release = timeline.approach + timeline.close + timeline.settle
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
        "held_under_gravity": bool(result.held_gravity),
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
        "phases": _phases(result, release, criteria),
        "contacts": _contacts(plan, result),
        "motors": _motors(plan, model, result),
        "plan_vs_simulation": _comparison(plan, model, result, finger_actuators or {}, pregrasp_distances),
        "couplings": _couplings(model),
        "simulation": _simulation(result, settings),
        "object_path": {"t_s": [round(float(t), 6) for t in result.object_path[:, 0]],
                        "position": [[round(float(v), 9) for v in p] for p in result.object_path[:, 1:]],
                        "frame": "palm (the simulation's world frame); the object's centre"},
        "warnings": warnings,
    }


def _phases(result: ScenarioResult, release: float, criteria: Criteria) -> list[dict[str, Any]]:
    """Per phase: its span, and after release the object's motion and whether it stayed held."""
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
    return phases


def _contacts(plan: SimPlan, result: ScenarioResult) -> dict[str, Any]:
    """Simulated contact forces and points per finger, next to the planned ones."""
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
    return {
        "planned_fingers": sorted(planned),
        "simulated_fingers": touching,
        "window": "mean over the last 0.1 s of the gravity phase",
        "per_finger": per_finger,
        "simulated_total_force": total,
        "weight_force": result.gravity_force,
    }


def _motors(plan: SimPlan, model: MjcfModel, result: ScenarioResult) -> dict[str, Any]:
    """Motor references, positions at release and torques, planned next to simulated."""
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
    return motors


def _comparison(plan: SimPlan, model: MjcfModel, result: ScenarioResult, finger_actuators: dict[str, tuple[int, ...]],
                distances: dict[str, float] | None) -> dict[str, Any]:
    """Per planned finger: where its motor stopped vs its planned contact value, its torque vs the
    planned one, its contact point vs the planned one; and the hand's penetration at the pre-grasp."""
    tau_plan = np.zeros(len(model.actuators)) if plan.torque is None else np.asarray(plan.torque, float)
    loaded_floor = LOADED_FRACTION * float(np.max(np.abs(tau_plan), initial=0.0))
    rows: list[dict[str, Any]] = []
    ratios: list[float] = []
    offsets: list[float] = []
    errors: list[float] = []
    for c in plan.contacts:
        ids = list(finger_actuators.get(c.finger, ()))
        planned_q = np.asarray(plan.pregrasp, float)[ids]
        sim_q = np.asarray(result.motor_positions, float)[ids]
        tp, ts = tau_plan[ids], np.asarray(result.motor_torques, float)[ids]
        point = result.contact_points.get(c.finger)
        loaded = bool(len(ids) and np.max(np.abs(tp)) >= loaded_floor > 0)
        ratio = [float(b / a) if abs(a) > 1e-12 else None for a, b in zip(tp, ts, strict=True)]
        offset = None if point is None else float(np.linalg.norm(point - c.point))
        error = float(np.max(np.abs(sim_q - planned_q), initial=0.0))
        ratios += [r for r in ratio if r is not None] if loaded else []
        offsets += [] if offset is None else [offset]
        errors.append(error)
        rows.append({
            "finger": c.finger,
            "motors": [model.actuators[i] for i in ids],
            "planned_contact_motor": planned_q,
            "simulated_motor_at_release": sim_q,
            "motor_error_rad": error,
            "planned_torque": tp,
            "simulated_torque": ts,
            "torque_ratio": ratio,
            "loaded": loaded,
            "point_offset_m": offset,
            "simulated_links": result.contact_links.get(c.finger, []),
        })
    out: dict[str, Any] = {
        "per_finger": rows,
        "max_motor_error_rad": max(errors, default=0.0),
        "max_point_offset_m": max(offsets, default=None),
        "loaded_torque_ratio_range": [min(ratios), max(ratios)] if ratios else None,
        "loaded": f"planned torque ≥ {LOADED_FRACTION:g} × the largest planned torque",
    }
    if distances is not None:
        deepest = min(distances.items(), key=lambda kv: kv[1], default=(None, 0.0))
        out["pregrasp_penetration"] = {
            "measure": "MuJoCo signed distance of each link's geoms to the object at motors.pregrasp",
            "max_m": max(0.0, -deepest[1]),
            "deepest_link": deepest[0] if deepest[1] < 0 else None,
            "per_link_m": {k: max(0.0, -v) for k, v in sorted(distances.items()) if v < 0},
        }
    return out


def _couplings(model: MjcfModel) -> dict[str, Any]:
    """The coupling fits and their largest error."""
    fits = model.coupling_summary()
    return {"max_fit_error": max((c["max_fit_error"] for c in fits), default=0.0), "joints": fits}


def _simulation(result: ScenarioResult, settings: SimSettings) -> dict[str, Any]:
    """Engine version, step size, effort and solver settings."""
    import mujoco

    return {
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
    }
