"""Bad hand input: one line on stderr naming the file, the place and the fix; exit 2; no traceback."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

from tests.conftest import PROFILES, ROSEE_CONFIGS, rosee_or_skip, run_cli

GOOD = """
name: tiny
kinematics:
  root: palm
  links:
    - name: palm
    - name: f1
      collision: [{sphere: {radius: 0.01}}]
    - name: f2
      collision: [{box: {size: [0.01, 0.01, 0.01]}}]
  joints:
    - {name: j1, type: revolute, parent: palm, child: f1, axis: [0, 0, 1], limits: {lower: 0, upper: 1},
       origin: {xyz: [0.05, 0, 0]}}
    - {name: j2, type: revolute, parent: palm, child: f2, axis: [0, 0, 1], limits: {lower: 0, upper: 1},
       origin: {xyz: [-0.05, 0, 0]}, mimic: {joint: j1, expression: "0.5*x^2"}}
fingers:
  - {name: a, tip: f1}
  - {name: b, tip: f2}
opposing_finger: b
"""


def check_main(args: list[str], capsys) -> tuple[int, str, str]:
    """Run `eegrasp ARGS` in-process (fast) and return (exit code, stdout, stderr)."""
    from eegrasp.cli import main

    old = sys.argv
    sys.argv = ["eegrasp", *args]
    try:
        main()
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    finally:
        sys.argv = old
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code: int, out: str, err: str, *needles: str) -> None:
    assert code == 2, err
    assert out == ""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("eegrasp: error: ")
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])


def write(tmp_path: Path, text: str, name: str = "hand.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_good_profile_loads(tmp_path: Path, capsys) -> None:
    code, out, err = check_main(["check", str(write(tmp_path, GOOD))], capsys)
    assert code == 0, err
    assert "fingers (2)" in out and "j2" in out


@pytest.mark.parametrize(
    ("mutate", "needles"),
    [
        (lambda s: s.replace("name: tiny", "name: [tiny"), ["YAML syntax error", "line"]),
        (lambda s: s.replace("opposing_finger: b", "opposing_fingr: b"), ["unknown field", "opposing_finger"]),
        (lambda s: s.replace("limits: {lower: 0, upper: 1},\n       origin: {xyz: [0.05",
                             "limts: {lower: 0, upper: 1},\n       origin: {xyz: [0.05"), ["limits"]),
        (lambda s: s.replace("name: tiny\n", ""), ["name", "required field is missing"]),
        (lambda s: s.replace("lower: 0, upper: 1},\n       origin: {xyz: [0.05", "lower: .nan, upper: 1},\n"
                             "       origin: {xyz: [0.05"), ["joints[0].limits.lower", "finite"]),
        (lambda s: s.replace("lower: 0, upper: 1},\n       origin: {xyz: [0.05", "lower: 2, upper: 1},\n"
                             "       origin: {xyz: [0.05"), ["lower limit 2.0 > upper 1.0", "j1"]),
        (lambda s: s.replace("parent: palm, child: f1", "parent: plam, child: f1"), ["undeclared link 'plam'",
                                                                                      "palm"]),
        (lambda s: s.replace("mimic: {joint: j1,", "mimic: {joint: j9,"), ["unknown joint 'j9'", "j2"]),
        (lambda s: s.replace('expression: "0.5*x^2"', "expression: \"__import__('os').system('touch /tmp/x')\""),
         ["nlFunPos", "j2", "not allowed"]),
        (lambda s: s.replace('expression: "0.5*x^2"', 'expression: "x^2^2"'), ["chained"]),
        (lambda s: s.replace("tip: f1}", "tip: f9}"), ["tip 'f9'"]),
        (lambda s: s.replace("opposing_finger: b", "opposing_finger: c"), ["opposing finger 'c'"]),
        (lambda s: s.replace("{sphere: {radius: 0.01}}", "{sphere: {radius: -0.01}}"), ["sphere", "> 0"]),
        (lambda s: s.replace("{sphere: {radius: 0.01}}", "{mesh: {file: nowhere.stl}}"),
         ["nowhere.stl", "not found"]),
        (lambda s: s.replace("type: revolute, parent: palm, child: f1", "type: hinge, parent: palm, child: f1"),
         ["type"]),
        (lambda s: s + "extra: &a [1]\nmore: *a\n", ["aliases"]),
    ],
    ids=["yaml-syntax", "unknown-field", "unknown-nested-field", "missing-name", "nan-limit", "lower>upper",
         "undeclared-link", "mimic-unknown", "nlfunpos-injection", "nlfunpos-chained", "bad-tip", "bad-opposing",
         "negative-size", "missing-mesh", "bad-joint-type", "yaml-alias"],
)
def test_bad_profile(tmp_path: Path, capsys, mutate, needles) -> None:
    path = write(tmp_path, mutate(GOOD))
    code, out, err = check_main(["check", str(path)], capsys)
    assert_one_line_error(code, out, err, str(path), *needles)


def test_injection_executes_nothing(tmp_path: Path, capsys) -> None:
    marker = tmp_path / "pwned"
    path = write(tmp_path, GOOD.replace('expression: "0.5*x^2"', f"expression: \"__import__('os').system('touch "
                                        f"{marker}')\""))
    code, out, err = check_main(["check", str(path)], capsys)
    assert_one_line_error(code, out, err, "not allowed")
    assert not marker.exists()


def test_unknown_field_suggests_nearest(tmp_path: Path, capsys) -> None:
    path = write(tmp_path, GOOD.replace("opposing_finger: b", "opposing_fingr: b"))
    code, out, err = check_main(["check", str(path)], capsys)
    assert "did you mean 'opposing_finger'" in err


def test_kinematic_cycle(tmp_path: Path, capsys) -> None:
    text = GOOD.replace("fingers:", "    - {name: j3, type: fixed, parent: f2, child: f1}\nfingers:", 1)
    code, out, err = check_main(["check", str(write(tmp_path, text))], capsys)
    assert_one_line_error(code, out, err, "f1")
    cyc = GOOD.replace("    - name: palm\n", "    - name: palm\n    - name: loop\n").replace(
        "fingers:", "    - {name: k1, type: fixed, parent: loop, child: palm}\n"
                    "    - {name: k2, type: fixed, parent: f1, child: loop}\nfingers:", 1)
    code, out, err = check_main(["check", str(write(tmp_path, cyc, "cyc.yaml"))], capsys)
    assert_one_line_error(code, out, err, "cycle")


def test_mimic_cycle(tmp_path: Path, capsys) -> None:
    text = GOOD.replace("limits: {lower: 0, upper: 1},\n       origin: {xyz: [0.05, 0, 0]}}",
                        "limits: {lower: 0, upper: 1},\n       origin: {xyz: [0.05, 0, 0]}, mimic: {joint: j2}}")
    code, out, err = check_main(["check", str(write(tmp_path, text))], capsys)
    assert_one_line_error(code, out, err, "mimic cycle", "j1", "j2")


@pytest.mark.parametrize("content", [b"", b"   \n\n", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(256))],
                         ids=["empty", "blank", "binary"])
def test_empty_and_binary_files(tmp_path: Path, capsys, content: bytes) -> None:
    p = tmp_path / "hand.yaml"
    p.write_bytes(content)
    code, out, err = check_main(["check", str(p)], capsys)
    assert_one_line_error(code, out, err, str(p))


def test_very_large_file_bounded(tmp_path: Path, capsys) -> None:
    p = tmp_path / "huge.yaml"
    with open(p, "wb") as fh:
        fh.seek(200 * 1024 * 1024)
        fh.write(b"\n")  # sparse 200 MB file
    t0 = time.monotonic()
    code, out, err = check_main(["check", str(p)], capsys)
    assert time.monotonic() - t0 < 5.0
    assert_one_line_error(code, out, err, "limit")


def test_missing_file(capsys) -> None:
    code, out, err = check_main(["check", "/nonexistent/hand.yaml"], capsys)
    assert_one_line_error(code, out, err, "not found")


def test_urdf_missing_mesh_names_uri_and_map(tmp_path: Path, capsys) -> None:
    rosee_or_skip()
    urdf = (ROSEE_CONFIGS / "urdf" / "heri_II.urdf").read_text()
    p = tmp_path / "heri_II.urdf"
    p.write_text(urdf)
    (tmp_path / "heri_II.srdf").write_text((ROSEE_CONFIGS / "srdf" / "heri_II.srdf").read_text())
    code, out, err = check_main(["check", str(p)], capsys)  # no package map
    assert_one_line_error(code, out, err, "package://end_effector", "--package")
    code, out, err = check_main(["check", str(p), "--package", f"end_effector={tmp_path}"], capsys)
    assert_one_line_error(code, out, err, "not found", "end_effector=")


def test_srdf_group_naming_unknown_link(tmp_path: Path, capsys) -> None:
    rosee_or_skip()
    p = tmp_path / "two_finger.urdf"
    p.write_text((ROSEE_CONFIGS / "urdf" / "two_finger.urdf").read_text())
    srdf = (ROSEE_CONFIGS / "srdf" / "two_finger.srdf").read_text().replace("left_fingertip", "left_fingertop")
    (tmp_path / "two_finger.srdf").write_text(srdf)
    code, out, err = check_main(["check", str(p)], capsys)
    assert_one_line_error(code, out, err, "two_finger.srdf", "left_fingertop", "left_fingertip")


XACRO = """<?xml version="1.0"?>
<robot xmlns:xacro="http://ros.org/wiki/xacro" name="x">
  <xacro:property name="len" value="0.1"/>
  <link name="base"/>
  <link name="tip"><collision><geometry><box size="${len} 0.01 0.01"/></geometry></collision></link>
  <link name="tip2"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="tip"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="${EXPR}" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="base"/><child link="tip2"/><axis xyz="0 0 1"/>
    <origin xyz="0.2 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""
SRDF = """<robot name="x"><group name="f1"><chain base_link="base" tip_link="tip"/></group>
<group name="f2"><chain base_link="base" tip_link="tip2"/></group></robot>"""


@pytest.mark.parametrize(
    ("expr", "needles"),
    [
        ("${undefined_prop}", ["xacro", "undefined_prop"]),
        ("${().__class__.__bases__[0].__subclasses__()}", ["xacro", "__"]),
        ("${python.type(1)}", ["xacro", "type"]),
        ("${xacro.load_yaml('/etc/passwd')}", ["xacro", "load_yaml"]),
    ],
    ids=["undefined-property", "dunder-escape", "type-escape", "file-read"],
)
def test_bad_xacro(tmp_path: Path, capsys, expr: str, needles: list[str]) -> None:
    p = tmp_path / "x.urdf.xacro"
    p.write_text(XACRO.replace("${EXPR}", expr))
    (tmp_path / "x.srdf").write_text(SRDF)
    code, out, err = check_main(["check", str(p)], capsys)
    assert_one_line_error(code, out, err, str(p), *needles)


def test_good_xacro_with_find_and_args(tmp_path: Path, capsys) -> None:
    pkg = tmp_path / "mypkg"
    pkg.mkdir()
    (pkg / "inc.xacro").write_text('<robot xmlns:xacro="http://ros.org/wiki/xacro">'
                                   '<xacro:property name="up" value="0.75"/></robot>')
    text = XACRO.replace('<link name="base"/>', '<xacro:arg name="scale" default="1"/>'
                         '<xacro:include filename="$(find mypkg)/inc.xacro"/><link name="base"/>')
    text = text.replace("${EXPR}", "${up * $(arg scale)}")
    p = tmp_path / "x.urdf.xacro"
    p.write_text(text)
    (tmp_path / "x.srdf").write_text(SRDF)
    prof = tmp_path / "p.yaml"
    prof.write_text("name: xhand\nkinematics:\n  xacro: x.urdf.xacro\n  srdf: x.srdf\n  packages: {mypkg: mypkg}\n"
                    "  xacro_args: {scale: '2'}\nopposing_finger: f2\n")
    from eegrasp.hand import load_hand

    hand = load_hand(prof)
    assert hand.joint("j").upper == pytest.approx(1.5)
    assert [f.name for f in hand.fingers] == ["f1", "f2"]
    code, out, err = check_main(["check", str(p), "--package", f"mypkg={pkg}"], capsys)
    assert code == 0, err
    code, out, err = check_main(["check", str(p)], capsys)
    assert_one_line_error(code, out, err, "mypkg", "--package")


def test_rosee_xacro_expands_in_process() -> None:
    root = rosee_or_skip()
    from eegrasp.hand import load_hand

    hand = load_hand(root / "configs" / "urdf" / "two_finger_mimic.urdf.xacro", packages={"end_effector": root})
    assert hand.actuators == ("base_to_left_finger",)
    assert hand.joint("base_to_left_finger").upper == pytest.approx(0.7)  # the .xacro says 0.7


def test_check_json_and_text(capsys) -> None:
    import json

    code, out, err = check_main(["check", str(PROFILES / "heri_ii.yaml"), "--json"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert [f["name"] for f in doc["fingers"]] == ["finger_1", "finger_2", "finger_3", "thumb"]
    assert [f["tip"] for f in doc["fingers"]] == ["LFP1_3", "LFP2_3", "LFP3_3", "SFP1_2"]
    assert doc["opposing_finger"] == "thumb"
    assert [a["upper"] for a in doc["actuators"]] == [0.9, 0.9, 0.9, 1.3]
    assert len(doc["mimics"]) == 11 and all(m["kind"] == "nonlinear" for m in doc["mimics"])
    assert sorted(doc["passive_joints"]) == ["BASE__LFB1", "BASE__LFB2", "BASE__LFB3", "BASE__SFB1"]
    code, out, _ = check_main(["check", str(PROFILES / "heri_ii.yaml")], capsys)
    assert "thumb" in out and "[opposing]" in out and "1.98151" in out


def test_check_cli_subprocess_and_help_is_fast() -> None:
    r = run_cli("check", str(PROFILES / "two_finger.yaml"))
    assert r.returncode == 0 and "left_slide" in r.stdout
    r = run_cli("--help")
    assert r.returncode == 0 and "check" in r.stdout
