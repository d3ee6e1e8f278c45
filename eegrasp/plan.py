"""The plan document `eegrasp/plan@1` (docs/plan.md): a `PlanResult` as deterministic JSON.

Every vector is in the palm frame and SI units. Numbers are rounded to 12 significant digits so the
bytes do not depend on the last bits of a BLAS reduction; `timing_ms` is the only field that varies
between runs (write it as zeros with `timing=False` for byte-identical files).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from eegrasp import __version__
from eegrasp.jsonio import dumps

SCHEMA = "eegrasp/plan@1"
DIGITS = 12
EDGE_CONVENTION = ("edges n + mu (cos t t1 + sin t t2) with unit normal force; t1 = least-aligned palm "
                   "axis projected on the tangent plane, t2 = n x t1")


def _num(x: float) -> float:
    """A finite float rounded to DIGITS significant digits (−0.0 written as 0.0)."""
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"non-finite number {x!r} in a plan")
    if x == 0.0:
        return 0.0
    r = float(f"{x:.{DIGITS}g}")
    return 0.0 if r == 0.0 else r


def _vec(a: Any) -> Any:
    """Nested lists of rounded floats from an array-like."""
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0:
        return _num(float(arr))
    return [_vec(v) for v in arr]


def _etas(result: Any, which: str) -> list[dict[str, Any]]:
    """The decomposition of one motor vector, one entry per primitive with η ≠ 0."""
    d = result.decompositions[which]
    out = []
    for p, eta, alpha, beta in zip(result.primitives, d.eta, d.intention, d.intensity, strict=True):
        if eta != 0.0:
            out.append({"id": p.id, "intention": _num(alpha), "intensity": _num(beta), "eta": _num(eta)})
    return out


def plan_document(
    result: Any, hand: Any, profile: str, profile_sha256: str, obj: Any, settings: Any, timing: bool = True
) -> dict[str, Any]:
    """The `eegrasp/plan@1` dictionary for a pipeline result and the inputs it came from."""
    sq = obj.superquadric
    na = hand.n_actuators
    lower, upper = np.asarray(hand.actuator_lower, float), np.asarray(hand.actuator_upper, float)
    soft = settings.contact_model == "soft"
    doc: dict[str, Any] = {
        "schema": SCHEMA,
        "eegrasp": __version__,
        "status": result.status,
        "reason": result.reason,
        "warnings": list(obj.warnings) + list(result.warnings),
        "hand": {
            "name": hand.name, "profile": profile, "sha256": profile_sha256, "motors": list(hand.actuators),
            "motor_limits": [[_num(lower[i]), _num(upper[i])] for i in range(na)],
            "opposing_finger": hand.opposing_finger,
        },
        "object": {
            "name": obj.name, "a": _vec(sq.a), "epsilon": _vec(sq.eps), "position": _vec(sq.position),
            "rotation": _vec(sq.rotation), "euler_deg": _vec(obj.euler_deg),
            "euler_convention": obj.euler_convention,
        },
        "settings": {
            "samples_per_finger": settings.samples, "surface_gap": _num(settings.gap),
            "cone_edges": settings.cone_edges, "seed": settings.seed, "contact_method": settings.contact_method,
            "contact_model": settings.contact_model, "min_normal_force": _num(settings.min_normal_force),
            "require_force_closure": settings.require_force_closure,
            "cone_convention": EDGE_CONVENTION,
        },
        "wrench": _vec(result.wrench),
        "contacts": [
            {
                "finger": c.finger, "point": _vec(c.point), "normal": _vec(c.normal),
                "friction": _num(c.friction), "torsion": _num(c.torsion if soft else 0.0),
                "torsion_friction": _num(c.torsion_friction if soft else 0.0), "force": _vec(c.force),
                "motors_at_contact": _vec(c.motors_at_contact),
            }
            for c in result.contacts
        ],
        "force_closure": {"holds": bool(result.holds),
                          "margin": _num(result.margin), "metric": result.metric,
                          "characteristic_length": _num(sq.max_semi_axis),
                          "selection": result.selection_method},
        "equilibrium_residual": _num(result.equilibrium_residual),
        "motors": {k: _vec(result.motors[k]) for k in ("pregrasp", "grasp", "final", "torque")},
        "primitives": {
            "available": [{"id": p.id, "type": p.type, "fingers": list(p.fingers), "vector": _vec(p.vector)}
                          for p in result.primitives],
            "pregrasp": _etas(result, "pregrasp"),
            "grasp": _etas(result, "grasp"),
            "final": _etas(result, "final"),
            "method": {k: result.decompositions[k].method for k in ("pregrasp", "grasp", "final")},
            "residual": {k: _num(result.decompositions[k].residual) for k in ("pregrasp", "grasp", "final")},
            "split": "eta = intention * intensity; intensity = min(|eta|, 1) (fraction of the stroke), "
                     "intention = eta / intensity (signed weight)",
        },
        "regions": [
            {"finger": r.finger, "points": len(r.points), "sampled_on_surface": r.sampled_on_surface,
             "crossings": [{"motor_value": _num(c.q), "point": _vec(c.point), "entering": c.entering}
                           for c in r.crossings],
             "stroke_at_contact": None if r.stroke_at_contact is None else _num(r.stroke_at_contact),
             "note": r.note}
            for r in result.regions
        ],
        "first_contact_order": list(result.first_contact_order),
        "penetrating_links": [{"link": link, "depth": _num(depth)} for link, depth in result.penetrating],
        "timing_ms": {k: (_num(round(v, 3)) if timing else 0.0) for k, v in result.timing_ms.items()},
    }
    return doc


def dumps_plan(doc: dict[str, Any]) -> str:
    """The plan as JSON text (2-space indent, trailing newline)."""
    return dumps(doc) + "\n"


def _reject_constant(name: str) -> Any:
    """json hook: NaN and Infinity are not plan numbers."""
    raise ValueError(f"non-finite number {name}")


def parse_plan_document(name: object, data: bytes | str) -> dict[str, Any]:
    """Parse plan bytes/text and check it is one `eegrasp/plan@1` JSON object (exit-2 errors otherwise).

    Shared by every reader of plans (`send`, `simulate`), which then check the fields they use.
    """
    from eegrasp.errors import InputError

    fix = "give a plan written by `eegrasp plan`"
    try:
        text = data.decode("utf-8") if isinstance(data, bytes) else data
        doc = json.loads(text, parse_constant=_reject_constant)
    except UnicodeDecodeError:
        raise InputError.at(name, None, "not UTF-8 text", "give a JSON plan") from None
    except json.JSONDecodeError as exc:
        raise InputError.at(name, f"line {exc.lineno}", f"not valid JSON ({exc.msg})", fix) from None
    except ValueError as exc:
        raise InputError.at(name, None, f"not valid JSON ({exc})", fix) from None
    if not isinstance(doc, dict):
        raise InputError.at(name, None, "the plan is not a JSON object", fix)
    if doc.get("schema") != SCHEMA:
        raise InputError.at(name, "schema", f"expected {SCHEMA!r}, got {doc.get('schema')!r}", fix)
    return doc
