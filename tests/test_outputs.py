"""Output paths: checked before the work, written all or none, symlinks followed, modes kept."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from eegrasp.errors import InputError
from eegrasp.outputs import check_output, check_outputs, write_outputs
from tests.conftest import PROFILES, REPO, run_cli
from tests.test_hand_inputs import assert_one_line_error, check_main

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def _bad_paths(tmp_path: Path) -> dict[str, tuple[str, str]]:
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_text("x")
    return {
        "directory": (str(tmp_path / "adir"), "is a directory"),
        "trailing-slash": (str(tmp_path / "new") + "/", "ends with '/'"),
        "missing-folder": (str(tmp_path / "missing" / "p.json"), "does not exist"),
        "file-as-parent": (str(tmp_path / "afile" / "p.json"), "is a file, not a folder"),
        "name-too-long": (str(tmp_path / ("n" * 300)), "longer than"),
        "empty": ("", "empty output path"),
    }


@pytest.mark.parametrize("case", ["directory", "trailing-slash", "missing-folder", "file-as-parent", "name-too-long",
                                  "empty"])
def test_check_output_refuses(tmp_path: Path, case: str) -> None:
    raw, needle = _bad_paths(tmp_path)[case]
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(InputError, match=needle):
        check_output(raw, "-o")
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # nothing created


@pytest.mark.skipif(IS_ROOT, reason="root writes into read-only folders")
def test_check_output_read_only(tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(InputError, match="cannot write"):
            check_output(ro / "p.json", "-o")
    finally:
        ro.chmod(0o700)


def test_same_file_twice_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="same file"):
        check_outputs((tmp_path / "a.json", "-o"), (str(tmp_path / "." / "a.json"), "--mjcf"))


def test_symlink_followed_and_mode_kept(tmp_path: Path) -> None:
    target = tmp_path / "real.json"
    target.write_text("old")
    target.chmod(0o640)
    link = tmp_path / "link.json"
    link.symlink_to(target)
    path = check_output(link, "-o")
    assert path == target.resolve()
    write_outputs([(link, "new")])
    assert link.is_symlink() and target.read_text() == "new"
    assert stat.S_IMODE(target.stat().st_mode) == 0o640


def test_new_file_gets_umask_mode(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        write_outputs([(tmp_path / "n.json", "x")])
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "n.json").stat().st_mode) == 0o644


def test_all_or_none(tmp_path: Path) -> None:
    a = tmp_path / "a.json"
    a.write_text("keep")
    with pytest.raises(OSError):
        write_outputs([(a, "new"), (tmp_path / "missing" / "b.json", "x")])
    assert a.read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]  # no temp file left


@pytest.mark.parametrize("case", ["directory", "trailing-slash", "missing-folder", "file-as-parent", "name-too-long"])
def test_plan_checks_output_before_work(tmp_path: Path, capsys, case: str) -> None:
    raw, needle = _bad_paths(tmp_path)[case]
    # a missing object file proves the check ran first: the object would fail later
    code, out, err = check_main(["plan", str(PROFILES / "two_finger.yaml"), str(tmp_path / "no-object.yaml"),
                                 "-o", raw], capsys)
    assert_one_line_error(code, out, err, "-o", needle)


@pytest.mark.parametrize("case", ["directory", "trailing-slash", "missing-folder"])
def test_extract_checks_output_before_work(tmp_path: Path, capsys, case: str) -> None:
    raw, needle = _bad_paths(tmp_path)[case]
    code, out, err = check_main(["extract", str(tmp_path / "no-hand.yaml"), "-o", raw], capsys)
    assert_one_line_error(code, out, err, "-o", needle)


def test_simulate_and_model_check_outputs_first(tmp_path: Path, capsys) -> None:
    pytest.importorskip("mujoco")
    plan = REPO / "tests" / "data" / "plan_heri_ok.json"
    good = tmp_path / "scene.xml"
    code, out, err = check_main(["simulate", str(plan), "--mjcf", str(good), "-o", str(tmp_path / "nope" / "r.json")],
                                capsys)
    assert_one_line_error(code, out, err, "-o", "does not exist")
    assert not good.exists()  # the scene is not left behind
    code, out, err = check_main(["simulate", str(plan), "--mjcf", str(good), "-o", str(good)], capsys)
    assert_one_line_error(code, out, err, "same file")
    code, out, err = check_main(["model", str(tmp_path / "no-hand.yaml"), "--mjcf", str(tmp_path) + "/"], capsys)
    assert_one_line_error(code, out, err, "--mjcf", "ends with '/'")


def test_plan_output_keeps_mode_through_cli(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    out.write_text("{}")
    out.chmod(0o604)
    r = run_cli("plan", str(PROFILES / "two_finger.yaml"), str(REPO / "objects" / "sphere.yaml"), "-o", str(out),
                "--samples", "20", timeout=120)
    assert r.returncode in (0,), r.stderr
    assert stat.S_IMODE(out.stat().st_mode) == 0o604 and out.read_text() != "{}"


def test_show_and_init_refuse_an_output_that_names_a_folder(tmp_path) -> None:
    """`-o out/` (trailing slash) names a folder: one line, exit 2, nothing created (show and init alike)."""
    for args in (("show", str(PROFILES / "two_finger.yaml")), ("init", str(PROFILES / "two_finger.yaml"))):
        r = run_cli(*args, "-o", str(tmp_path / "out") + "/")
        assert r.returncode == 2 and r.stdout == "", r.stderr
        assert len(r.stderr.strip().splitlines()) == 1 and "names a folder" in r.stderr
        assert not (tmp_path / "out").exists()
