"""HERI II plans for the paper's objects 01, 02, 03, replayed in MuJoCo: do they hold under gravity?

Runs `eegrasp plan profiles/heri_ii.yaml objects/objectNN.yaml` and then `eegrasp simulate` on the
plan. Needs the planner and the object files (skips cleanly on a branch without them).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import OBJECTS, PROFILES, REPO, run_cli


def _plan(tmp_path: Path, name: str) -> dict:
    pytest.importorskip("mujoco")
    pytest.importorskip("eegrasp.planner.pipeline", reason="the planner is not on this branch")
    obj = OBJECTS / f"{name}.yaml"
    if not obj.is_file():
        pytest.skip(f"{obj} not present")
    out = tmp_path / f"{name}.plan.json"
    r = run_cli("plan", str(PROFILES.relative_to(REPO) / "heri_ii.yaml"), str(obj), "-o", str(out), cwd=REPO)
    assert r.returncode == 0, r.stderr
    return json.loads(out.read_text())


def _simulate(plan_path: Path) -> dict:
    r = run_cli("simulate", str(plan_path), "--json-only", cwd=REPO)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize("name", ["object01", "object02", "object03"])
def test_heri_ii_plan_holds_under_gravity(tmp_path: Path, name: str) -> None:
    """The planned grasp holds the object within 1 cm and 10° once released under gravity."""
    plan = _plan(tmp_path, name)
    assert plan["status"] == "ok", plan["reason"]
    rep = _simulate(tmp_path / f"{name}.plan.json")
    grav = rep["phases"][3]
    assert grav["name"] == "gravity"
    assert rep["held_under_gravity"] is True, (grav["max_displacement_m"], grav["max_rotation_deg"])
    assert set(rep["contacts"]["planned_fingers"]) <= set(rep["contacts"]["simulated_fingers"])
    # the fingers, not the palm, carry the weight
    assert "palm" not in rep["contacts"]["simulated_fingers"]
