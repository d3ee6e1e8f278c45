"""Hostile input that used to crash, hang or eat memory: geometry, structure, special files, counts."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from tests.conftest import PROFILES, ROSEE, run_cli
from tests.test_hand_inputs import assert_one_line_error, check_main

TET = "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0.01\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n"
SRDF = """<robot name="m"><group name="f1"><chain base_link="base" tip_link="tip"/></group>
<group name="f2"><chain base_link="base" tip_link="tip2"/></group></robot>"""


def mesh_urdf(mesh: str, scale: str = "1 1 1") -> str:
    """A two-finger URDF whose first fingertip is the mesh `mesh`."""
    limit = '<axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/>'
    return f"""<robot name="m"><link name="base"/>
<link name="tip"><collision><geometry><mesh filename="{mesh}" scale="{scale}"/></geometry></collision></link>
<link name="tip2"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
<joint name="j" type="revolute"><parent link="base"/><child link="tip"/>{limit}</joint>
<joint name="j2" type="revolute"><parent link="base"/><child link="tip2"/><origin xyz="0.05 0 0"/>{limit}</joint>
</robot>"""


def _hand(tmp_path: Path, mesh_name: str, mesh_text: str | None, scale: str = "1 1 1") -> Path:
    if mesh_text is not None:
        (tmp_path / mesh_name).write_text(mesh_text)
    (tmp_path / "m.urdf").write_text(mesh_urdf(mesh_name, scale))
    (tmp_path / "m.srdf").write_text(SRDF)
    return tmp_path / "m.urdf"


@pytest.mark.parametrize(
    ("mesh", "text", "scale", "needles"),
    [
        ("p.obj", "v 0.01 0.01 0.01\n" * 3 + "f 1 2 3\n", "1 1 1", ["degenerate"]),
        ("n.obj", TET.replace("v 0 0 0.01", "v nan 0 0.01"), "1 1 1", ["non-finite"]),
        ("i.obj", TET.replace("v 0 0 0.01", "v inf 0 0.01"), "1 1 1", ["non-finite"]),
        ("t.obj", TET, "1e300 1e300 1e300", ["scale"]),
        ("t.obj", TET, "1e-9 1e-9 1e-9", ["scale"]),
        ("t.obj", TET, "nan 1 1", ["scale"]),
        ("t.obj", TET, "2000 2000 2000", ["over 10.0 m"]),
        ("t.obj", TET.replace("f 2 3 4", "f 2 3 9"), "1 1 1", []),
    ],
    ids=["one-point", "nan-vertex", "inf-vertex", "scale-1e300", "scale-tiny", "scale-nan", "too-big", "bad-index"],
)
def test_bad_geometry_refused_by_check(tmp_path: Path, capsys, mesh: str, text: str, scale: str,
                                       needles: list[str]) -> None:
    code, out, err = check_main(["check", str(_hand(tmp_path, mesh, text, scale))], capsys)
    assert_one_line_error(code, out, err, "m.urdf", "collision[0]", *needles)


def test_dae_unit_zero_refused(tmp_path: Path, capsys) -> None:
    daes = sorted(ROSEE.rglob("*.dae"))
    if not daes:
        pytest.skip("no reference COLLADA mesh")
    text = re.sub(r"<unit[^>]*/>", '<unit meter="0" name="x"/>', daes[0].read_text(errors="replace"), count=1)
    code, out, err = check_main(["check", str(_hand(tmp_path, "u.dae", text))], capsys)
    assert_one_line_error(code, out, err, "unit meter='0'")


def test_good_mesh_still_accepted(tmp_path: Path, capsys) -> None:
    code, out, err = check_main(["check", str(_hand(tmp_path, "t.obj", TET))], capsys)
    assert code == 0, err


def test_extract_refuses_what_check_refuses(tmp_path: Path) -> None:
    p = _hand(tmp_path, "p.obj", "v 0.01 0.01 0.01\n" * 3 + "f 1 2 3\n")
    r = run_cli("extract", str(p), "--samples-tight", "10", timeout=60)
    assert r.returncode == 2, r.stderr
    assert r.stdout == "" and len(r.stderr.splitlines()) == 1 and "degenerate" in r.stderr


CYCLE = """<robot name="c"><link name="base"/>
<link name="a"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
<link name="b"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
<limit lower="0" upper="1" effort="1" velocity="1"/></joint>
<joint name="j2" type="revolute"><parent link="b"/><child link="a"/><axis xyz="0 0 1"/>
<limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"""


def test_joint_cycle_refused_before_srdf_walk(tmp_path: Path) -> None:
    (tmp_path / "c.urdf").write_text(CYCLE)
    (tmp_path / "c.srdf").write_text('<robot name="c"><group name="f1"><chain base_link="base" tip_link="a"/>'
                                     '</group><group name="f2"><chain base_link="base" tip_link="b"/></group></robot>')
    r = run_cli("check", str(tmp_path / "c.urdf"), timeout=30)  # used to loop for ever
    assert r.returncode == 2 and "cycle" in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr


@pytest.mark.parametrize("what", ["hand", "object"])
def test_fifo_refused(tmp_path: Path, capsys, what: str) -> None:
    fifo = tmp_path / ("f.yaml")
    os.mkfifo(fifo)
    args = ["check", str(fifo)] if what == "hand" else ["plan", str(PROFILES / "two_finger.yaml"), str(fifo)]
    code, out, err = check_main(args, capsys)  # used to block for ever on open()
    assert_one_line_error(code, out, err, "FIFO", "regular file")


@pytest.mark.parametrize("cmd", [["simulate"], ["send", "--port", "/dev/null"], ["emulate", "--contact-plan"]])
def test_plan_fifo_refused(tmp_path: Path, capsys, monkeypatch, cmd: list[str]) -> None:
    """A plan path that is a FIFO would block the read for ever (stdin is `-`)."""
    monkeypatch.chdir(tmp_path)  # send's default run log goes to the working folder, not the checkout
    fifo = tmp_path / "plan.json"
    os.mkfifo(fifo)
    args = [cmd[0], str(fifo), *cmd[1:]] if cmd[0] != "emulate" else [*cmd, str(fifo)]
    code, out, err = check_main(args, capsys)
    assert_one_line_error(code, out, err, "plan.json", "not a regular file")


def test_device_refused(capsys) -> None:
    code, out, err = check_main(["check", "/dev/zero"], capsys)
    assert_one_line_error(code, out, err, "/dev/zero", "not a regular file")


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["plan", "P", "O", "--samples", "1000000"], ["--samples", "10000"]),
        (["plan", "P", "O", "--cone-edges", "100000"], ["--cone-edges", "64"]),
        (["plan", "P", "O", "--seed", "-1"], ["--seed"]),
        (["extract", "P", "--samples-tight", "100000000"], ["--samples-tight", "200000"]),
        (["extract", "P", "--samples-multi", "0"], ["--samples-multi"]),
        (["extract", "P", "--grid-points", "100000"], ["--grid-points", "1001"]),
        (["extract", "P", "--grid-points", "500"], ["--grid-points", "2000000"]),
        (["extract", "P", "--grid-max-dof", "50"], ["--grid-max-dof", "6"]),
    ],
    ids=["samples", "cone-edges", "seed", "samples-tight", "samples-multi-0", "grid-points", "grid-total",
         "grid-dof"],
)
def test_count_bounds(capsys, args: list[str], needles: list[str]) -> None:
    args = [str(PROFILES / "two_finger.yaml") if a == "P" else str(PROFILES.parent / "objects" / "sphere.yaml")
            if a == "O" else a for a in args]
    code, out, err = check_main(args, capsys)
    assert_one_line_error(code, out, err, *needles)
