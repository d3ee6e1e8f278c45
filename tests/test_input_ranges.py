"""Values a hand, object, cloud or primitives file may give that no hand can use: refused with one line
naming the file, the field and the fix (exit 2), where they used to end in an internal error (exit 1),
a silently wrong plan or a reason that blamed something else."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import PROFILES
from tests.test_hand_inputs import assert_one_line_error, check_main

REPO = Path(__file__).resolve().parents[1]
BALL = "superquadric: {size: [3, 3, 3], exponents: [1, 1], unit: cm}\npose: {position: [0, 0, 0.225], unit: m}\n"
# the two-finger gripper's own test box (a pinch it plans `ok` with its shipped data)
JAW_BOX = ("superquadric: {size: [1.5, 2, 2], exponents: [0.2, 0.2], unit: cm}\n"
           "pose: {position: [0, 0, 0.1], unit: m}\nmass: 0.1\n")


def _file(tmp_path: Path, name: str, text: str) -> str:
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _two_finger(tmp_path: Path, old: str, new: str) -> str:
    text = (PROFILES / "two_finger.yaml").read_text()
    assert old in text
    return _file(tmp_path, "gripper.yaml", text.replace(old, new))


@pytest.mark.parametrize(("extra", "needles"), [
    ("mass: 1.0e+300\n", ["mass", "out of range", "at most 1e+06"]),  # 1e154 kg and up overflowed the residual
    ("mass: 1.0\ngravity: [0, 0, 1.0e+300]\n", ["gravity[2]", "≤ 1000"]),
    ("wrench: [0, 0, -1.0e+300, 0, 0, 0]\n", ["wrench[2]", "≤ 1e+06"]),
])
def test_a_load_no_hand_holds_is_refused(tmp_path: Path, capsys, extra: str, needles: list[str]) -> None:
    obj = _file(tmp_path, "heavy.yaml", BALL + extra)
    code, out, err = check_main(["plan", str(PROFILES / "heri_ii.yaml"), obj], capsys)
    assert_one_line_error(code, out, err, "heavy.yaml", *needles)


def test_a_huge_wrench_option_is_refused(tmp_path: Path, capsys) -> None:
    obj = _file(tmp_path, "ball.yaml", BALL)
    code, out, err = check_main(["plan", str(PROFILES / "heri_ii.yaml"), obj, "--wrench", "0,0,-1e200,0,0,0"], capsys)
    assert_one_line_error(code, out, err, "--wrench", "out of range")


def test_a_heavy_but_finite_load_is_a_plan_that_says_why(tmp_path: Path, capsys) -> None:
    """At the bound the plan is an answer (no_grasp: the residual is the weight), not an error."""
    obj = _file(tmp_path, "m.yaml", BALL + "mass: 1.0e+5\n")
    code, out, _ = check_main(["plan", str(PROFILES / "heri_ii.yaml"), obj], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["status"] == "no_grasp" and "no admissible contact forces" in doc["reason"]


@pytest.mark.parametrize(("scale", "needles"), [(1e160, ["from the palm", "--unit"]), (1e-300, ["spans only"])])
def test_a_cloud_at_an_impossible_scale_is_refused(tmp_path: Path, capsys, scale: float, needles: list[str]) -> None:
    cloud = tmp_path / "c.npy"
    np.save(cloud, np.random.default_rng(0).normal(size=(500, 3)) * scale)
    code, out, err = check_main(["fit", str(cloud)], capsys)
    assert_one_line_error(code, out, err, "c.npy", *needles)


def test_profile_friction_is_bounded_as_an_objects_is(tmp_path: Path, capsys) -> None:
    """μ = 100 made the force problem ill-conditioned (solved at 50 and 1000, not at 100)."""
    prof = _two_finger(tmp_path, "  friction: 0.8\n", "  friction: 100.0\n")
    code, out, err = check_main(["check", prof], capsys)
    assert_one_line_error(code, out, err, "gripper.yaml", "friction", "0 < μ ≤ 10")


def test_zero_friction_is_named_as_such(tmp_path: Path, capsys) -> None:
    prof = _two_finger(tmp_path, "  friction: 0.8\n", "  friction: 0.0\n")
    obj = _file(tmp_path, "box.yaml", JAW_BOX)
    code, out, err = check_main(["plan", prof, obj], capsys)
    assert_one_line_error(code, out, err, "friction", "friction 0", "> 0")
    assert "no friction coefficient" not in err  # it used to say none was given


def test_a_force_limit_below_the_contact_force_is_refused_not_blamed_on_the_moment(tmp_path: Path, capsys) -> None:
    """force_limit 0 gave `no_grasp` blaming two point contacts' moment; with 40 N the same contacts hold."""
    prof = _two_finger(tmp_path, "  force_limit: 40.0\n", "  force_limit: 0.0\n")
    obj = _file(tmp_path, "box.yaml", JAW_BOX)
    code, out, err = check_main(["plan", prof, obj], capsys)
    assert_one_line_error(code, out, err, "force_limit", "0.1 N")
    ok = _two_finger(tmp_path, "  force_limit: 40.0\n", "  force_limit: 40.0\n")
    code, out, _ = check_main(["plan", ok, obj], capsys)
    assert code == 0 and json.loads(out)["status"] == "ok"


def test_missing_stiffness_names_fields_the_profile_reader_accepts(tmp_path: Path, capsys) -> None:
    text = (PROFILES / "two_finger.yaml").read_text()
    prof = _file(tmp_path, "gripper.yaml", text[: text.index("\nactuators:")] + "\n")
    obj = _file(tmp_path, "box.yaml", JAW_BOX)
    code, out, err = check_main(["plan", prof, obj], capsys)
    assert_one_line_error(code, out, err, "stiffness", "actuators:", "defaults:")


def test_zero_clearance_is_refused_and_the_smallest_allowed_plans(tmp_path: Path, capsys) -> None:
    """--clearance 0 rejected every pad plan, naming the fingers' own touching links."""
    hand, obj = str(PROFILES / "heri_ii.yaml"), str(REPO / "objects/object01.yaml")
    code, out, err = check_main(["plan", hand, obj, "--clearance", "0"], capsys)
    assert_one_line_error(code, out, err, "--clearance", "0.001 mm")
    code, out, _ = check_main(["plan", hand, obj, "--clearance", "0.001", "--no-timing"], capsys)
    assert code == 0 and json.loads(out)["status"] == "ok"


def test_primitives_outside_the_actuator_limits_are_refused(tmp_path: Path, capsys) -> None:
    hand = str(PROFILES / "heri_ii.yaml")
    prims = tmp_path / "p.json"
    code, _, _ = check_main(["extract", hand, "-o", str(prims), "--quiet"], capsys)
    assert code == 0
    doc = json.loads(prims.read_text())
    trig = next(p for p in doc["primitives"] if p["type"] == "trig" and p["fingers"] == ["thumb"])
    trig["states"][0]["positions"]["motor_thumb"] = 99.0  # limit 1.3 rad
    prims.write_text(json.dumps(doc))
    code, out, err = check_main(["plan", hand, str(REPO / "objects/object01.yaml"), "--primitives", str(prims)], capsys)
    assert_one_line_error(code, out, err, "p.json", "trig[thumb].motor_thumb", "outside", "1.3")


def test_a_one_finger_hand_is_told_why_without_empty_brackets(tmp_path: Path, capsys) -> None:
    prof = _two_finger(tmp_path, "  - {name: right, tip: right_pad, contact: {link: right_pad, offset: [0.0, 0.004, "
                       "0.0]}}\nopposing_finger: right\n", "opposing_finger: left\n")
    obj = _file(tmp_path, "box.yaml", JAW_BOX)
    code, out, _ = check_main(["plan", prof, obj], capsys)
    doc = json.loads(out)
    assert code == 0 and doc["status"] == "no_grasp"
    assert doc["reason"].endswith("a grasp needs two contact regions (the hand has one finger)"), doc["reason"]


TWO_TIPS = """<robot name="h"><link name="base"/>
<link name="tip1"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
<link name="tip2"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="tip1"/><origin xyz="0.03 0 0.05"/>
<axis xyz="0 1 0"/><limit lower="0" upper="1" LIMITS/></joint>
<joint name="j2" type="revolute"><parent link="base"/><child link="tip2"/><origin xyz="-0.03 0 0.05"/>
<axis xyz="0 -1 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"""


@pytest.mark.parametrize(("limits", "needles"), [
    ('effort="-2" velocity="1"', ["effort limit -2 is negative", "magnitude"]),
    ('effort="1" velocity="-1"', ["velocity limit -1 is negative", "magnitude"]),
])
def test_a_negative_urdf_limit_is_refused_not_read_as_none(tmp_path: Path, capsys, limits: str,
                                                           needles: list[str]) -> None:
    """A negative <limit effort> was read as "no effort in the file" (the torque limit then estimated)."""
    urdf = _file(tmp_path, "h.urdf", TWO_TIPS.replace("LIMITS", limits))
    assert_one_line_error(*check_main(["check", urdf], capsys), "h.urdf", "j1", *needles)
    ok = _file(tmp_path, "ok.urdf", TWO_TIPS.replace("LIMITS", limits.replace("-2", "0").replace("-1", "0")))
    assert check_main(["check", ok], capsys)[0] == 0  # 0: none stated, as before
