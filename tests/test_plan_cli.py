"""`eegrasp plan` end to end: the plan JSON on stdout, -o, determinism, no_grasp answers, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import OBJECTS, PROFILES, run_cli
from tests.plan_rules import assert_valid

HERI = str(PROFILES / "heri_ii.yaml")
OBJ01 = str(OBJECTS / "object01.yaml")


@pytest.fixture(scope="module")
def heri_prims(tmp_path_factory) -> str:
    """HERI II primitives extracted once by `eegrasp extract` (JSON)."""
    out = tmp_path_factory.mktemp("prims") / "heri.json"
    r = run_cli("extract", HERI, "-o", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    return str(out)


def plan(*args: str):
    """Run `eegrasp plan ...` and return the CompletedProcess."""
    return run_cli("plan", *args)


def test_readme_command_plans_object01(heri_prims):
    """The quickstart command: ok, in force closure, valid by every rule; primitives from extract."""
    r = plan(HERI, OBJ01, "--primitives", heri_prims)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert_valid(doc)
    assert doc["status"] == "ok" and doc["force_closure"]["holds"] is True
    ids = [p["id"] for p in doc["primitives"]["available"]]
    assert {"trig[finger_1]", "trig[finger_2]", "trig[finger_3]", "trig[thumb]"} <= set(ids)
    assert any(i.startswith("pinchTight[") for i in ids)
    assert doc["timing_ms"]["total"] > 0


def test_same_inputs_same_bytes_and_output_file(heri_prims, tmp_path):
    """--no-timing: byte-identical stdout twice; -o writes the same bytes and prints nothing."""
    args = (HERI, OBJ01, "--primitives", heri_prims, "--no-timing", "--seed", "3")
    a, b = plan(*args), plan(*args)
    assert a.returncode == b.returncode == 0
    assert a.stdout == b.stdout
    out = tmp_path / "plan.json"
    c = plan(*args, "-o", str(out))
    assert c.returncode == 0 and c.stdout == ""
    assert out.read_text() == a.stdout


def test_on_the_fly_extraction_gives_the_same_plan(heri_prims):
    """Without --primitives the hand's primitives are extracted on the fly: same plan."""
    a = plan(HERI, OBJ01, "--no-timing")
    b = plan(HERI, OBJ01, "--primitives", heri_prims, "--no-timing")
    assert a.returncode == 0, a.stderr
    assert json.loads(a.stdout)["primitives"] == json.loads(b.stdout)["primitives"]


def test_options_reach_the_plan(heri_prims):
    """--samples --gap --cone-edges --contact-method --contact-model --torsion-friction --wrench."""
    r = plan(HERI, OBJ01, "--primitives", heri_prims, "--samples", "60", "--gap", "2", "--cone-edges", "6",
             "--contact-method", "milp", "--contact-model", "soft", "--torsion-friction", "0.003",
             "--wrench", "0,0,-2,0,0,0")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert_valid(doc)
    s = doc["settings"]
    assert (s["samples_per_finger"], s["surface_gap"], s["cone_edges"]) == (60, 0.002, 6)
    assert (s["contact_method"], s["contact_model"]) == ("milp", "soft")
    assert doc["wrench"] == [0.0, 0.0, -2.0, 0.0, 0.0, 0.0]
    assert all(c["torsion_friction"] == 0.003 for c in doc["contacts"])


def test_unreachable_pose_is_no_grasp_exit_0(heri_prims):
    """--pose beyond every fingertip: exit 0, status no_grasp, a reason naming the thumb, no contacts."""
    r = plan(HERI, OBJ01, "--primitives", heri_prims, "--pose", "0,0,0.45,90,-90,0")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert_valid(doc)
    assert doc["status"] == "no_grasp" and doc["contacts"] == []
    assert doc["reason"].startswith("thumb")
    assert "no_grasp" in r.stderr


def test_require_force_closure_on_the_pinch(heri_prims, tmp_path):
    """Object 03 (two point contacts) can never satisfy --require-force-closure."""
    r = plan(HERI, str(OBJECTS / "object03.yaml"), "--primitives", heri_prims, "--require-force-closure")
    assert r.returncode == 0
    doc = json.loads(r.stdout)
    assert_valid(doc)
    assert doc["status"] == "no_grasp"


def _one_line_exit_2(r) -> str:
    """The refusal contract: exit 2, nothing on stdout, one stderr line, no traceback."""
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    return lines[0]


def test_profile_without_hand_data_is_refused(rosee):
    """The reference URDF has no stiffness: exit 2 naming the field and the fix."""
    urdf = rosee / "configs/urdf/heri_II.urdf"
    line = _one_line_exit_2(plan(str(urdf), OBJ01, "--package", f"end_effector={rosee}"))
    assert "stiffness" in line and "fix:" in line


def test_profile_without_opposing_finger_is_refused(tmp_path):
    """No opposing finger in the profile: exit 2 naming opposing_finger."""
    p = tmp_path / "heri_no_thumb.yaml"
    p.write_text(Path(HERI).read_text().replace("opposing_finger: thumb\n", ""))
    assert "opposing_finger" in _one_line_exit_2(plan(str(p), OBJ01))


def test_profile_without_friction_is_refused(tmp_path):
    """No friction coefficient for the fingers: exit 2 naming friction."""
    p = tmp_path / "heri_no_mu.yaml"
    p.write_text(Path(HERI).read_text().replace("  friction: 0.5", "  # no friction"))
    assert "friction" in _one_line_exit_2(plan(str(p), OBJ01))


def test_output_folder_must_exist(tmp_path):
    """-o into a missing folder: exit 2 before any work."""
    assert "folder" in _one_line_exit_2(plan(HERI, OBJ01, "-o", str(tmp_path / "nope" / "plan.json")))


def test_rosee_folder_primitives(tmp_path):
    """--primitives DIR: a ROSEE folder written by `eegrasp extract --format rosee` plans the same."""
    d = tmp_path / "rosee"
    assert run_cli("extract", HERI, "--format", "rosee", "-o", str(d), "--quiet").returncode == 0
    r = plan(HERI, OBJ01, "--primitives", str(d), "--no-timing")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert_valid(doc)
    assert doc["status"] == "ok"


def test_primitives_of_another_hand_are_refused(tmp_path):
    """A primitives file extracted from the parallel gripper does not match HERI II's actuators."""
    other = tmp_path / "gripper.json"
    assert run_cli("extract", str(PROFILES / "two_finger.yaml"), "-o", str(other), "--quiet").returncode == 0
    line = _one_line_exit_2(plan(HERI, OBJ01, "--primitives", str(other)))
    assert "gripper.json" in line


@pytest.mark.parametrize("args,word", [
    (("--wrench", "0,0,-1"), "--wrench"),
    (("--wrench", "0,0,nan,0,0,0"), "--wrench"),
    (("--contact-method", "greedy"), "--contact-method"),
    (("--contact-model", "rigid"), "--contact-model"),
    (("--samples", "1"), "--samples"),
    (("--cone-edges", "2"), "--cone-edges"),
    (("--pose", "0,0,0.2"), "--pose"),
])
def test_bad_options_are_refused(args, word):
    """Malformed options: exit 2, one line naming the option."""
    assert word in _one_line_exit_2(plan(HERI, OBJ01, *args))


def test_soft_model_without_torsion_friction_is_refused(tmp_path):
    """--contact-model soft needs γ from the profile or --torsion-friction."""
    p = tmp_path / "heri_no_gamma.yaml"
    text = Path(HERI).read_text()
    lines = [ln for ln in text.splitlines() if not ln.strip().startswith("torsion_friction:")]
    p.write_text("\n".join(lines) + "\n")
    assert "torsion_friction" in _one_line_exit_2(plan(str(p), OBJ01, "--contact-model", "soft"))
