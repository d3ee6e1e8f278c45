"""MuJoCo's own measure of a plan's pre-grasp: how deep each hand link sits inside the object.

The hand is posed at a motor vector (couplings on their fitted polynomials, passive joints at rest,
the object at its planned pose) and every hand geom's signed distance to the object geom is taken
with `mj_geomDistance` (negative: penetration). This is independent of the planner's own geometry
code: it uses the compiled model's primitives, convex mesh hulls and the object's mesh.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from eegrasp.sim.mjcf import MjcfModel

PROBE_DISTANCE = 0.01  # m: distances beyond this are reported as this


def pose_hand(m: Any, d: Any, model: MjcfModel, motors: np.ndarray) -> None:
    """Set the hand's joints for motor vector `motors` (couplings by their polynomials) and forward."""
    import mujoco

    for i, a in enumerate(model.actuators):
        d.qpos[int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, a)])] = float(motors[i])
    for c in model.couplings:
        jadr = int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, c.joint)])
        x = 0.0
        if c.source is not None:
            x = float(d.qpos[int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, c.source)])])
        d.qpos[jadr] = float(np.polynomial.polynomial.polyval(x, np.asarray(c.coef)))
    mujoco.mj_forward(m, d)


def link_distances(model: MjcfModel, motors: np.ndarray, compiled: Any = None) -> dict[str, float]:
    """Smallest signed distance (m) of each hand link's geoms to the object at `motors` (capped at
    PROBE_DISTANCE; negative = penetration)."""
    import mujoco

    m = compiled if compiled is not None else mujoco.MjModel.from_xml_string(model.xml)
    d = mujoco.MjData(m)
    pose_hand(m, d, model, np.asarray(motors, dtype=float))
    obj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "object")
    link_of_body = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b): link for link, b in model.body_of_link.items()}
    out: dict[str, float] = {}
    fromto = np.zeros(6)
    for g in range(m.ngeom):
        link = link_of_body.get(int(m.geom_bodyid[g]))
        if g == obj or link is None:
            continue
        dist = float(mujoco.mj_geomDistance(m, d, g, obj, PROBE_DISTANCE, fromto))
        out[link] = min(out.get(link, PROBE_DISTANCE), dist)
    return out
