"""`eegrasp extract` end to end: JSON and ROSEE outputs, load_primitives, bad input (exit 2, no output)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from eegrasp.errors import InputError
from tests.conftest import PROFILES, ROSEE, ROSEE_CONFIGS, run_cli

SMALL = ("--samples-tight", "400", "--samples-loose", "300", "--samples-loose-distance", "300",
         "--samples-multi", "200")


def _tfm() -> str:
    return str(ROSEE_CONFIGS / "urdf" / "two_finger_mimic.urdf")


def test_json_stdout_file_and_rosee_dir(rosee: Path, tmp_path: Path) -> None:
    """stdout JSON == -o FILE bytes; the ROSEE folder re-reads to the same primitives and matrix."""
    from eegrasp.hand import load_hand
    from eegrasp.primitives import load_primitives

    r = run_cli("extract", _tfm(), "--quiet")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    doc = json.loads(r.stdout)
    assert doc["format"] == "eegrasp-primitives/1"
    assert [p["id"] for p in doc["primitives"]] == ["singleJointMultipleTips_2[base_to_left_finger]",
                                                     "pinchLoose[finger_1,finger_2]"]
    assert doc["primitives"][1]["vector"] == [0.5]
    out = tmp_path / "p.json"
    r2 = run_cli("extract", _tfm(), "--quiet", "-o", str(out))
    assert r2.returncode == 0 and r2.stdout == "" and out.read_text() == r.stdout
    d = tmp_path / "rosee"
    r3 = run_cli("extract", _tfm(), "--format", "rosee", "-o", str(d))
    assert r3.returncode == 0, r3.stderr
    assert sorted(p.name for p in (d / "primitives").iterdir()) == ["pinchLoose.yaml",
                                                                     "singleJointMultipleTips_2.yaml"]
    run = json.loads((d / "eegrasp-run.json").read_text())
    assert run["seed"] == 0 and "pinchTight" in run["empty_types"] and run["samples"]["tight"] == 5000
    hand = load_hand(_tfm())
    a, b = load_primitives(out, hand), load_primitives(d, hand)
    assert a.ids() == b.ids()
    assert np.array_equal(a.matrix(), b.matrix())


def test_rosee_run_removes_stale_files(rosee: Path, tmp_path: Path) -> None:
    """A second run into the same folder removes primitive files the new run did not produce."""
    d = tmp_path / "out"
    two = str(ROSEE_CONFIGS / "urdf" / "two_finger.urdf")
    assert run_cli("extract", two, "--format", "rosee", "-o", str(d), "--quiet", *SMALL).returncode == 0
    assert (d / "primitives" / "trig.yaml").exists()
    assert run_cli("extract", _tfm(), "--format", "rosee", "-o", str(d), "--quiet").returncode == 0
    assert sorted(p.name for p in (d / "primitives").iterdir()) == ["pinchLoose.yaml",
                                                                     "singleJointMultipleTips_2.yaml"]


@pytest.mark.parametrize("flag", ["--samples-tight", "--samples-loose", "--samples-loose-distance",
                                  "--samples-multi"])
@pytest.mark.parametrize("value", ["0", "-5"])
def test_bad_sample_counts(rosee: Path, tmp_path: Path, flag: str, value: str) -> None:
    """Zero or negative counts: one line, exit 2, nothing written."""
    d = tmp_path / "never"
    r = run_cli("extract", _tfm(), flag, value, "--format", "rosee", "-o", str(d))
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and flag in r.stderr
    assert not d.exists()


def test_unwritable_output(rosee: Path, tmp_path: Path) -> None:
    """An output folder that cannot be created (under a regular file) → exit 2, no output."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run_cli("extract", _tfm(), "--format", "rosee", "-o", str(blocker / "out"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "not a directory" in r.stderr
    r = run_cli("extract", _tfm(), "-o", str(tmp_path / "missing" / "p.json"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stdout == ""


def test_no_fingers(rosee: Path, tmp_path: Path) -> None:
    """A hand whose SRDF defines no fingers → exit 2, one line."""
    urdf = tmp_path / "nof.urdf"
    urdf.write_text((ROSEE_CONFIGS / "urdf" / "two_finger.urdf").read_text())
    (tmp_path / "nof.srdf").write_text('<?xml version="1.0"?>\n<robot name="two_finger"></robot>\n')
    r = run_cli("extract", str(urdf), "--format", "rosee", "-o", str(tmp_path / "o"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "no fingers" in r.stderr
    assert not (tmp_path / "o").exists()


def test_tip_without_collision(tmp_path: Path) -> None:
    """A profile fingertip without collision geometry → exit 2 naming the tip; fine with --no-collision."""
    text = (PROFILES / "two_finger.yaml").read_text()
    start = text.index("    - name: left_pad\n")
    end = text.index("    - name: right_jaw\n")
    prof = tmp_path / "bare.yaml"
    prof.write_text(text[:start] + "    - name: left_pad\n" + text[end:])
    r = run_cli("extract", str(prof), "-o", str(tmp_path / "p.json"))
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and "left_pad" in r.stderr and "collision" in r.stderr
    assert not (tmp_path / "p.json").exists()
    r = run_cli("extract", str(prof), "--no-collision", "--quiet")
    assert r.returncode == 0, r.stderr
    assert [p["type"] for p in json.loads(r.stdout)["primitives"]] == ["singleJointMultipleTips_2"]


def test_malformed_rosee_directory(rosee: Path, tmp_path: Path) -> None:
    """load_primitives on a ROSEE folder with a broken file → one InputError line naming it."""
    from eegrasp.hand import load_hand
    from eegrasp.primitives import load_primitives

    d = tmp_path / "primitives"
    d.mkdir()
    (d / "trig.yaml").write_text("[finger_1]:\n  PrimitiveType: 3\n  ActionName: trig\n  JointsInvolvedCount: [\n")
    with pytest.raises(InputError, match=r"trig\.yaml.*malformed YAML") as exc:
        load_primitives(tmp_path, load_hand(_tfm()))
    assert "\n" not in exc.value.message


def test_json_for_another_hand_is_rejected(rosee: Path, tmp_path: Path) -> None:
    """Primitives extracted for one hand cannot be loaded for another (actuator names checked)."""
    from eegrasp.hand import load_hand
    from eegrasp.primitives import load_primitives

    out = tmp_path / "p.json"
    assert run_cli("extract", _tfm(), "--quiet", "-o", str(out)).returncode == 0
    other = load_hand(ROSEE_CONFIGS / "urdf" / "two_finger.urdf")
    with pytest.raises(InputError, match="of hand two_finger is missing"):
        load_primitives(out, other)


def test_progress_and_summary_on_stderr(rosee: Path) -> None:
    """Without --quiet the summary line goes to stderr; stdout stays pure JSON."""
    r = run_cli("extract", str(ROSEE_CONFIGS / "urdf" / "heri_II.urdf"), "--package", f"end_effector={ROSEE}",
                *SMALL)
    assert r.returncode == 0, r.stderr
    json.loads(r.stdout)
    assert "eegrasp: 5 primitives (trig ×4, pinchTight ×1)" in r.stderr


def test_json_round_trip_is_identical(rosee: Path, tmp_path: Path) -> None:
    """load_primitives(JSON) re-serialises to the same bytes (HERI II, with MoveItContact data)."""
    from eegrasp.hand import load_hand
    from eegrasp.primitives import dumps_set, load_primitives

    heri = ROSEE_CONFIGS / "urdf" / "heri_II.urdf"
    out = tmp_path / "h.json"
    r = run_cli("extract", str(heri), "--package", f"end_effector={ROSEE}", "--quiet", "-o", str(out), *SMALL)
    assert r.returncode == 0, r.stderr
    hand = load_hand(heri, packages={"end_effector": ROSEE})
    assert dumps_set(load_primitives(out, hand)) == out.read_text()
