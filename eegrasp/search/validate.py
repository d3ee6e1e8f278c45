"""`--validate`: each printed grasp replayed in MuJoCo exactly as `eegrasp simulate` would.

The document is read back through simulate's own plan reader (so what is validated is what is
printed), simulated with the default hold test, and gains `simulation`: held, held under gravity,
the object's largest displacement and rotation. The grasps that held are printed first (each group
keeps its robust rank, `search.rank`); the summary gets the held fraction of the validated grasps.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from eegrasp.jsonio import JsonObject


def validate_documents(docs: list[JsonObject], profile: Path, srdf: Path | None, packages: dict[str, Path],
                       summary: JsonObject, trust_xacro: bool = False) -> None:
    """Simulate every document (in place: adds `simulation`); record the held fraction in `summary`."""
    import time

    from eegrasp.hand import load_hand
    from eegrasp.sim.plan_input import read_plan
    from eegrasp.sim.simulate import SimulateOptions, simulate_plan

    t = time.perf_counter()
    hand = load_hand(profile, srdf=srdf, packages=packages, collision=True, trust_xacro=trust_xacro)
    held = 0
    for doc in docs:
        plan = read_plan(Path(f"<search rank {doc['search']['rank']}>"), json.dumps(doc))
        report, _ = simulate_plan(plan, hand, profile, SimulateOptions())
        doc["simulation"] = verdict(report)
        held += bool(report["held"])
    docs.sort(key=lambda d: not d["simulation"]["held"])  # stable: held grasps first, each group in rank order
    summary["validation"] = {"validated": len(docs), "held": held,
                             "held_fraction": round(held / len(docs), 4) if docs else None,
                             "order": "held grasps first, then the rest; each group in robust rank order"}
    times = summary["time_s"]
    times["validate"] = round(time.perf_counter() - t, 4)
    times["total"] = round(times["total"] + times["validate"], 4)  # the whole command's time, as printed


def verdict(report: JsonObject) -> JsonObject:
    """The part of a simulate report a search document carries."""
    phases = [p for p in report.get("phases", []) if "max_displacement_m" in p]
    return {
        "held": bool(report["held"]),
        "held_under_gravity": bool(report["held_under_gravity"]),
        "max_displacement_m": max((float(p["max_displacement_m"]) for p in phases), default=0.0),
        "max_rotation_deg": max((float(p["max_rotation_deg"]) for p in phases), default=0.0),
        "criteria": report.get("criteria"),
        "simulator": "mujoco " + str(report.get("simulation", {}).get("mujoco", "")),
    }
