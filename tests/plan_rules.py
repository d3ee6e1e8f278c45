"""An independent checker of the `eegrasp/plan@1` rules (plan-schema.md), sharing NO planner code.

It reads only the JSON document: its own superquadric formula (log domain), its own normals (central
differences of the degree-1 homogeneous gauge F^(ε1/2)), its own friction-cone, equilibrium and
force-closure checks (rank 6 and a strictly positive combination of 64-edge pyramid wrenches that
sums to zero, one LP), and its own P·η product.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.optimize import linprog

REQUIRED = ("schema", "eegrasp", "status", "reason", "warnings", "hand", "object", "settings", "wrench",
            "contacts", "force_closure", "equilibrium_residual", "motors", "primitives", "timing_ms")
CONTACT_KEYS = ("finger", "point", "normal", "friction", "torsion", "torsion_friction", "force",
                "motors_at_contact")


def _all_finite(x: Any, path: str, out: list[str]) -> None:
    """Every number in the document is a finite JSON number."""
    if isinstance(x, dict):
        for k, v in x.items():
            _all_finite(v, f"{path}.{k}", out)
    elif isinstance(x, list):
        for i, v in enumerate(x):
            _all_finite(v, f"{path}[{i}]", out)
    elif isinstance(x, float) and not math.isfinite(x):
        out.append(f"{path}: non-finite number")


def gauge(obj: dict[str, Any], p_palm: np.ndarray) -> np.ndarray:
    """G = F^(ε1/2) at palm points: 1 on the surface, homogeneous of degree 1 in object coordinates."""
    a = np.asarray(obj["a"], float)
    e1, e2 = (float(v) for v in obj["epsilon"])
    R = np.asarray(obj["rotation"], float)
    q = (np.atleast_2d(p_palm) - np.asarray(obj["position"], float)) @ R  # object frame
    with np.errstate(divide="ignore"):
        lx, ly, lz = (np.log(np.abs(q[:, k]) / a[k]) for k in range(3))
    lxy = np.logaddexp(2.0 / e2 * lx, 2.0 / e2 * ly) * (e2 / e1)
    logF = np.logaddexp(lxy, 2.0 / e1 * lz)
    return np.exp(0.5 * e1 * logF)


def radial_distance(obj: dict[str, Any], p_palm: np.ndarray) -> np.ndarray:
    """|p − c| (1 − 1/G): distance to the surface along the ray from the centre, negative inside."""
    r = np.linalg.norm(np.atleast_2d(p_palm) - np.asarray(obj["position"], float), axis=1)
    return r * (1.0 - 1.0 / gauge(obj, p_palm))


def outward_normal(obj: dict[str, Any], p: np.ndarray) -> np.ndarray:
    """∇G/|∇G| by central differences (h = 1e-7 of the largest semi-axis)."""
    h = 1e-7 * max(obj["a"])
    g = np.array([(gauge(obj, p + h * e)[0] - gauge(obj, p - h * e)[0]) / (2 * h) for e in np.eye(3)])
    return g / np.linalg.norm(g)


def _pyramid(n: np.ndarray, mu: float, m: int = 64) -> np.ndarray:
    """Unit-normal-force edges of an m-edge pyramid inscribed in the cone (own tangent basis)."""
    t1 = np.cross(n, [0.3, 0.5, 0.8])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    th = 2 * np.pi * (np.arange(m) + 0.5) / m
    return n + mu * (np.cos(th)[:, None] * t1 + np.sin(th)[:, None] * t2)


def in_force_closure(points: np.ndarray, normals_in: np.ndarray, mu: np.ndarray, c: np.ndarray,
                     gamma: np.ndarray | None = None) -> bool:
    """Rank 6 and a strictly positive combination summing to zero (origin inside the wrench hull)."""
    rows = []
    for i, (p, n) in enumerate(zip(points, normals_in, strict=True)):
        for f in _pyramid(n, float(mu[i])):
            rows.append(np.concatenate([f, np.cross(p - c, f)]))
        if gamma is not None and gamma[i] > 0:
            for s in (1.0, -1.0):
                rows.append(np.concatenate([n, np.cross(p - c, n) + s * gamma[i] * n]))
    W = np.array(rows)
    W[:, 3:] /= max(np.max(np.linalg.norm(points - c, axis=1)), 1e-9)
    if np.linalg.matrix_rank(W, tol=1e-9) < 6:
        return False
    res = linprog(np.zeros(len(W)), A_eq=W.T, b_eq=np.zeros(6), bounds=[(1.0, None)] * len(W), method="highs")
    return res.status == 0


def check_plan(doc: dict[str, Any], P_tol: float = 1e-8, eq_tol: float = 1e-6) -> list[str]:
    """Every violation of plan-schema.md's rules in `doc` (empty list: the plan is valid)."""
    out: list[str] = []
    for k in REQUIRED:
        if k not in doc:
            out.append(f"missing field {k}")
    if out:
        return out
    _all_finite(doc, "plan", out)
    if doc["schema"] != "eegrasp/plan@1":
        out.append("schema is not eegrasp/plan@1")
    status = doc["status"]
    if status not in ("ok", "no_grasp"):
        out.append(f"unknown status {status}")
    if (status == "ok") != (doc["reason"] is None):
        out.append("reason must be null exactly when status is ok")
    obj = doc["object"]
    R = np.asarray(obj["rotation"], float)
    if not (np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0):
        out.append("object.rotation is not a rotation")
    lower = np.array([lim[0] for lim in doc["hand"]["motor_limits"]], float)
    upper = np.array([lim[1] for lim in doc["hand"]["motor_limits"]], float)
    na = len(doc["hand"]["motors"])
    gap = float(doc["settings"]["surface_gap"])
    c = np.asarray(obj["position"], float)
    contacts = doc["contacts"]
    if status == "no_grasp" and contacts:
        out.append("a no_grasp plan has contacts")
    soft = doc["settings"]["contact_model"] == "soft"
    F = np.zeros(3)
    M = np.zeros(3)
    for i, ct in enumerate(contacts):
        where = f"contacts[{i}] ({ct.get('finger')})"
        missing = [k for k in CONTACT_KEYS if k not in ct]
        if missing:
            out.append(f"{where}: missing {missing}")
            continue
        p, n, f = (np.asarray(ct[k], float) for k in ("point", "normal", "force"))
        d = float(radial_distance(obj, p[None])[0])
        if not (-gap - 1e-6 <= d <= 1e-6):
            out.append(f"{where}: point {d * 1e3:.4f} mm from the surface (band {gap * 1e3} mm)")
        if abs(np.linalg.norm(n) - 1) > 1e-9:
            out.append(f"{where}: normal is not unit")
        ang = math.degrees(math.acos(min(1.0, float(-n @ outward_normal(obj, p)))))
        if ang > 0.5:
            out.append(f"{where}: normal is {ang:.3f}° from the inward surface normal")
        fn = float(f @ n)
        ft = float(np.linalg.norm(f - fn * n))
        if fn < 0:
            out.append(f"{where}: negative normal force {fn}")
        if ft > float(ct["friction"]) * fn * (1 + 1e-7) + 1e-9:
            out.append(f"{where}: force outside its friction cone ({ft:.6g} > {ct['friction']} × {fn:.6g})")
        tors = float(ct["torsion"])
        if not soft and tors != 0.0:
            out.append(f"{where}: torsion on a point contact")
        if abs(tors) > float(ct["torsion_friction"]) * fn * (1 + 1e-7) + 1e-12:
            out.append(f"{where}: torsion {tors} exceeds γ·f_n")
        mq = np.asarray(ct["motors_at_contact"], float)
        if mq.shape != (na,) or np.any(mq < lower - 1e-12) or np.any(mq > upper + 1e-12):
            out.append(f"{where}: motors_at_contact outside the limits")
        F += f
        M += np.cross(p - c, f) + tors * n
    w = np.asarray(doc["wrench"], float)
    if status == "ok":
        res = math.hypot(float(np.linalg.norm(F + w[:3])), float(np.linalg.norm(M + w[3:])))
        if res > eq_tol * (1 + float(np.linalg.norm(w))):
            out.append(f"forces do not balance the wrench: residual {res:.3g}")
        if abs(res - float(doc["equilibrium_residual"])) > 1e-6:
            out.append(f"equilibrium_residual {doc['equilibrium_residual']} differs from the recomputed {res:.3g}")
    fc = doc["force_closure"]
    if fc["holds"]:
        if status == "ok":
            pts = np.array([ct["point"] for ct in contacts], float)
            nrm = np.array([ct["normal"] for ct in contacts], float)
            mu = np.array([ct["friction"] for ct in contacts], float)
            gam = np.array([ct["torsion_friction"] for ct in contacts], float) if soft else None
            if not in_force_closure(pts, nrm, mu, c, gam):
                out.append("force_closure.holds is true but the contacts are not in force closure")
        if not fc["margin"] > 0:
            out.append("force closure claimed with a zero margin")
    if status == "ok" and len(contacts) == 2 and not soft and fc["holds"]:
        out.append("two point contacts claimed to be in force closure")
    motors = doc["motors"]
    for k in ("pregrasp", "grasp", "final", "torque"):
        if len(motors[k]) != na:
            out.append(f"motors.{k} has {len(motors[k])} values for {na} motors")
    for k in ("pregrasp", "final"):
        q = np.asarray(motors[k], float)
        if np.any(q < lower - 1e-12) or np.any(q > upper + 1e-12):
            out.append(f"motors.{k} outside the motor limits")
    q_pre, q_grasp, q_final = (np.asarray(motors[k], float) for k in ("pregrasp", "grasp", "final"))
    if np.max(np.abs(q_pre + q_grasp - q_final)) > 1e-9:
        out.append("motors.final is not pregrasp + grasp")
    prims = doc["primitives"]
    cols = {p["id"]: np.asarray(p["vector"], float) for p in prims["available"]}
    for k in ("pregrasp", "grasp", "final"):
        q = np.zeros(na)
        for e in prims[k]:
            if e["id"] not in cols:
                out.append(f"primitives.{k}: unknown primitive {e['id']}")
                continue
            if abs(e["intention"] * e["intensity"] - e["eta"]) > 1e-9 or not 0 <= e["intensity"] <= 1:
                out.append(f"primitives.{k}.{e['id']}: eta is not intention × intensity with intensity in [0, 1]")
            q += cols[e["id"]] * e["eta"]
        if k == "final" and np.max(np.abs(q - np.asarray(motors["final"], float))) > P_tol:
            out.append(f"P·eta_final differs from motors.final by {np.max(np.abs(q - motors['final'])):.3g}")
    return out


def assert_valid(doc: dict[str, Any]) -> None:
    """Fail with every violated rule listed."""
    problems = check_plan(doc)
    assert not problems, "plan violates its schema rules:\n  " + "\n  ".join(problems)
