"""The grasp scenario in MuJoCo: approach, close, settle, release under gravity, disturb.

The object starts welded at its planned pose; the motors follow the plan's references (open →
pre-grasp → final, smooth ramps); the weld is released and gravity acts; then a disturbance force
is applied along +x, −x, +y, −y, +z, −z in turn. The object is held when, after release, it stays
within `max_displacement` and `max_rotation_deg` of the pose it had when it was released.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from eegrasp.sim.mjcf import MjcfModel
from eegrasp.vec import vec3

DISTURBANCE_AXES: tuple[tuple[str, tuple[float, float, float]], ...] = (
    ("+x", (1.0, 0.0, 0.0)),
    ("-x", (-1.0, 0.0, 0.0)),
    ("+y", (0.0, 1.0, 0.0)),
    ("-y", (0.0, -1.0, 0.0)),
    ("+z", (0.0, 0.0, 1.0)),
    ("-z", (0.0, 0.0, -1.0)),
)


@dataclass(frozen=True)
class Timeline:
    """Phase durations in seconds (default total: 2.0 s of simulated time)."""

    approach: float = 0.3  # open → pre-grasp, object welded
    close: float = 0.4  # pre-grasp → final, object welded
    settle: float = 0.2  # hold final, object welded
    gravity: float = 0.5  # weld released, gravity only
    disturbance: float = 0.1  # each of the six disturbance directions

    @property
    def total(self) -> float:
        """Simulated time of the whole scenario."""
        return self.approach + self.close + self.settle + self.gravity + 6 * self.disturbance


@dataclass(frozen=True)
class Criteria:
    """When an object counts as held: bounds on its motion after release."""

    max_displacement: float = 0.01  # m
    max_rotation_deg: float = 10.0


@dataclass(frozen=True)
class MotorRefs:
    """Motor references of the scenario, in the hand's actuator order."""

    open: np.ndarray
    pregrasp: np.ndarray
    final: np.ndarray


@dataclass
class PhaseStats:
    """Motion of the object during one phase, relative to the pose at release."""

    name: str
    start: float
    end: float
    max_displacement: float = 0.0
    max_rotation_deg: float = 0.0
    end_displacement: float = 0.0
    end_rotation_deg: float = 0.0
    force: tuple[float, float, float] | None = None


@dataclass
class ScenarioResult:
    """Everything the report needs from one run."""

    phases: list[PhaseStats]
    held: bool
    held_gravity: bool
    release_pose_error: float  # m, pose at release vs planned pose (weld compliance)
    contact_forces: dict[str, np.ndarray]  # finger (or "palm") → mean force on the object, world frame
    contact_links: dict[str, list[str]]
    contact_points: dict[str, np.ndarray]  # finger → normal-force-weighted mean contact point
    motor_positions: np.ndarray  # at the end of the settle phase
    motor_torques: np.ndarray  # actuator forces, mean over the force window
    steps: int
    timestep: float
    wall_time: float
    compile_time: float
    gravity_force: np.ndarray
    qpos_at_release: np.ndarray = field(default_factory=lambda: np.zeros(0))  # full state, for a keyframe
    ctrl_final: np.ndarray = field(default_factory=lambda: np.zeros(0))


def _smooth(u: float) -> float:
    """Smoothstep ramp 0 → 1 (zero slope at both ends: no jerk at phase changes)."""
    u = min(max(u, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


def _rot_angle_deg(q0: np.ndarray, q1: np.ndarray) -> float:
    """Angle between two unit quaternions (w, x, y, z), in degrees."""
    d = abs(float(np.dot(q0, q1)))
    return math.degrees(2.0 * math.acos(min(1.0, d)))


def run_scenario(
    model: MjcfModel,
    refs: MotorRefs,
    *,
    disturbance: float,
    timeline: Timeline | None = None,
    criteria: Criteria | None = None,
    progress: Callable[[float], None] | None = None,
) -> ScenarioResult:
    """Compile `model` and run the grasp scenario; `disturbance` is the force size in newtons."""
    import mujoco

    tl = timeline or Timeline()
    crit = criteria or Criteria()
    t0 = time.perf_counter()
    m = mujoco.MjModel.from_xml_string(model.xml)
    d = mujoco.MjData(m)
    compile_time = time.perf_counter() - t0
    if model.object_body is None:
        raise ValueError("the scenario needs a model built with an object")
    obj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, model.object_body)
    obj_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "object")
    hold = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, "hold")
    act_qadr = [int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, a)]) for a in model.actuators]

    # consistent start: motors open, coupled joints on their polynomials
    for i, adr in enumerate(act_qadr):
        d.qpos[adr] = refs.open[i]
    for c in model.couplings:
        jadr = int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, c.joint)])
        x = 0.0
        if c.source is not None:
            x = float(d.qpos[int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, c.source)])])
        d.qpos[jadr] = float(np.polynomial.polynomial.polyval(x, np.asarray(c.coef)))
    d.ctrl[:] = refs.open
    mujoco.mj_forward(m, d)

    body_finger: dict[int, str] = {}
    body_link: dict[int, str] = {}
    for link, body in model.body_of_link.items():
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
        if bid >= 0:
            body_finger[bid] = model.link_finger.get(link) or "palm"
            body_link[bid] = link

    dt = float(m.opt.timestep)
    mass = float(m.body_subtreemass[obj])
    gravity_force = mass * np.asarray(m.opt.gravity, dtype=float)
    b_approach = tl.approach
    b_close = b_approach + tl.close
    b_release = b_close + tl.settle
    b_gravity = b_release + tl.gravity
    phases = [
        PhaseStats("approach", 0.0, b_approach),
        PhaseStats("close", b_approach, b_close),
        PhaseStats("settle", b_close, b_release),
        PhaseStats("gravity", b_release, b_gravity),
    ]
    for k, (label, axis) in enumerate(DISTURBANCE_AXES):
        start = b_gravity + k * tl.disturbance
        ph = PhaseStats(f"disturb {label}", start, start + tl.disturbance)
        ph.force = vec3(disturbance * v for v in axis)
        phases.append(ph)
    n_steps = round(tl.total / dt)
    planned_pos = d.xpos[obj].copy()
    ref_pos, ref_quat = d.xpos[obj].copy(), d.xquat[obj].copy()
    released = False
    release_err = 0.0
    window_start = b_gravity - min(0.1, tl.gravity / 2)
    f_sum: dict[str, np.ndarray] = {}
    p_sum: dict[str, np.ndarray] = {}  # Σ normal force · contact position
    w_sum: dict[str, float] = {}
    links_seen: dict[str, set[str]] = {}
    tau_sum = np.zeros(len(model.actuators))
    n_window = 0
    motor_at_release = np.zeros(len(model.actuators))
    qpos_at_release = d.qpos.copy()
    f6 = np.zeros(6)
    pi = 0
    report_every = max(1, n_steps // 100)

    t_loop = time.perf_counter()
    for step in range(n_steps):
        t = step * dt
        while pi < len(phases) - 1 and t >= phases[pi].end - 1e-12:
            pi += 1
        ph = phases[pi]
        if t < b_approach:
            u = _smooth(t / tl.approach) if tl.approach > 0 else 1.0
            d.ctrl[:] = refs.open + u * (refs.pregrasp - refs.open)
        elif t < b_close:
            u = _smooth((t - b_approach) / tl.close) if tl.close > 0 else 1.0
            d.ctrl[:] = refs.pregrasp + u * (refs.final - refs.pregrasp)
        else:
            d.ctrl[:] = refs.final
        if not released and t >= b_release - 1e-12:
            released = True
            if hold >= 0:
                d.eq_active[hold] = 0
            ref_pos, ref_quat = d.xpos[obj].copy(), d.xquat[obj].copy()
            release_err = float(np.linalg.norm(ref_pos - planned_pos))
            motor_at_release = np.array([d.qpos[a] for a in act_qadr])
            qpos_at_release = d.qpos.copy()
        d.xfrc_applied[obj, :3] = ph.force if ph.force is not None else 0.0
        mujoco.mj_step(m, d)

        if released:
            disp = float(np.linalg.norm(d.xpos[obj] - ref_pos))
            rot = _rot_angle_deg(ref_quat, d.xquat[obj])
            ph.max_displacement = max(ph.max_displacement, disp)
            ph.max_rotation_deg = max(ph.max_rotation_deg, rot)
            ph.end_displacement, ph.end_rotation_deg = disp, rot
        if window_start <= t < b_gravity:
            n_window += 1
            tau_sum += d.actuator_force
            for ci in range(d.ncon):
                con = d.contact[ci]
                if con.efc_address < 0 or obj_geom not in (con.geom1, con.geom2):
                    continue
                other = con.geom2 if con.geom1 == obj_geom else con.geom1
                bid = int(m.geom_bodyid[other])
                mujoco.mj_contactForce(m, d, ci, f6)
                f_world = con.frame.reshape(3, 3).T @ f6[:3]  # force of geom1 on geom2
                on_obj = f_world if con.geom2 == obj_geom else -f_world
                who = body_finger.get(bid, "palm")
                f_sum[who] = f_sum.get(who, np.zeros(3)) + on_obj
                fn = abs(float(f6[0]))
                p_sum[who] = p_sum.get(who, np.zeros(3)) + fn * con.pos
                w_sum[who] = w_sum.get(who, 0.0) + fn
                links_seen.setdefault(who, set()).add(body_link.get(bid, str(bid)))
        if progress is not None and step % report_every == 0:
            progress(step / n_steps)
    wall = time.perf_counter() - t_loop
    if progress is not None:
        progress(1.0)

    after = [p for p in phases if p.start >= b_release - 1e-12]
    ok = [p.max_displacement <= crit.max_displacement and p.max_rotation_deg <= crit.max_rotation_deg for p in after]
    return ScenarioResult(
        phases=phases,
        held=all(ok),
        held_gravity=ok[0],
        release_pose_error=release_err,
        contact_forces={k: v / max(n_window, 1) for k, v in sorted(f_sum.items())},
        contact_links={k: sorted(v) for k, v in sorted(links_seen.items())},
        contact_points={k: p_sum[k] / w_sum[k] for k in sorted(p_sum) if w_sum[k] > 0},
        motor_positions=motor_at_release,
        motor_torques=tau_sum / max(n_window, 1),
        steps=n_steps,
        timestep=dt,
        wall_time=wall,
        compile_time=compile_time,
        gravity_force=gravity_force,
        qpos_at_release=qpos_at_release,
        ctrl_final=np.asarray(refs.final, dtype=float).copy(),
    )
