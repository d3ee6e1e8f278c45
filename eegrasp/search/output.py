"""Search results as `eegrasp/plan@1` documents (one JSON line each) and the summary document.

Each grasp is a complete plan whose `object` is the object at the pose found (position, rotation,
ZYZ Euler angles), so `send` and `simulate` take it unchanged; the extra `search` field says where it
came from and how robust it is. `timing_ms` is written as zeros (the summary has the times), so the
same search gives the same bytes.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from eegrasp import rotations
from eegrasp.jsonio import dumps
from eegrasp.plan import Plan
from eegrasp.search.run import ROBUST_METRIC, Grasp, SearchSettings

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand
    from eegrasp.jsonio import JsonObject
    from eegrasp.objects.io import ObjectSpec

SUMMARY_SCHEMA = "eegrasp/search-summary@1"


def _num(x: float) -> float:
    """A search figure rounded to 12 significant digits, as the plan's numbers are."""
    r = float(f"{float(x):.12g}")
    return 0.0 if r == 0.0 else r


def spec_at(spec: ObjectSpec, grasp: Grasp) -> ObjectSpec:
    """The object spec at the grasp's pose (the load as the plan used it)."""
    sq = spec.superquadric.with_pose(grasp.position, grasp.rotation)
    e = np.degrees(rotations.as_euler_zyz(grasp.rotation))
    euler = (float(e[0]), float(e[1]), float(e[2]))
    return dataclasses.replace(spec, superquadric=sq, euler_deg=euler, euler_convention="ZYZ",
                               wrench=np.asarray(grasp.wrench, float), mass=spec.mass)


def grasp_document(grasp: Grasp, rank: int, hand: Hand, profile: str, digest: str, spec: ObjectSpec,
                   settings: SearchSettings) -> JsonObject:
    """The plan document of one ranked grasp, with its `search` record."""
    plan = Plan.from_result(grasp.result, hand, profile, digest, spec_at(spec, grasp), settings.plan, timing=False)
    doc = plan.to_dict()
    r = grasp.robust
    doc["search"] = {
        "rank": rank,
        "candidate": grasp.candidate,
        "approach": grasp.approach,
        "standoff_depth": None if math.isnan(grasp.depth) else _num(grasp.depth),
        "seed": settings.seed,
        "robust": {
            "metric": ROBUST_METRIC,
            "perturbations": r.k,
            "pose_noise_mm": _num(settings.pose_noise[0] * 1e3),
            "pose_noise_deg": _num(math.degrees(settings.pose_noise[1])),
            # K = 0 (`--perturbations 0`): nothing was perturbed, so no probability and no percentile
            "force_closure_probability": _num(r.fc_probability) if r.k else None,
            "epsilon_q25": _num(r.epsilon_q25) if r.k else None,
            "epsilon_min": _num(r.epsilon_min) if r.k else None,
            "epsilon_mean": _num(r.epsilon_mean) if r.k else None,
            "epsilon_nominal": _num(grasp.result.margin),
            "disturbance_resisted": _num(r.disturbance),
        },
    }
    return doc


def jsonl(docs: list[JsonObject]) -> str:
    """JSON Lines: one compact document per line."""
    import json

    return "".join(json.dumps(d, separators=(",", ":"), ensure_ascii=False, allow_nan=False) + "\n" for d in docs)


def summary_document(summary: JsonObject, hand: Hand, spec: ObjectSpec, settings: SearchSettings,
                     workers: int) -> str:
    """The `--summary` JSON text."""
    s = settings
    doc = {
        "schema": SUMMARY_SCHEMA,
        "hand": hand.name,
        "object": spec.name,
        "settings": {"budget": s.budget, "time_limit_s": s.time_limit, "top": s.top, "seed": s.seed,
                     "workers": workers, "depths_per_approach": s.space.depths,
                     "approach_cone_deg": math.degrees(s.space.cone),
                     "near": None if s.space.near is None else [s.space.near[0] * 1e3, math.degrees(s.space.near[1])],
                     "per_approach": s.per_approach},
        **summary,
    }
    return dumps(doc) + "\n"
