"""ROSEE YAML: the emitter's exact layout (design §4 example), the reader, round trips, bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from eegrasp.errors import InputError
from eegrasp.primitives.model import PrimitiveSet, State, make_primitive
from eegrasp.primitives.rosee import (
    emit_file,
    emit_files,
    fmt_num,
    load_yaml_text,
    parse_entries,
    read_rosee_dir,
    write_rosee_dir,
)

SJMT_EXAMPLE = """\
base_to_left_finger:
  PrimitiveType: 6
  ActionName: singleJointMultipleTips_2
  FingersInvolved: [finger_1, finger_2]
  JointPosFurther:
    base_to_left_finger: [0.5]
  JointPosNearer:
    base_to_left_finger: [0]
"""

LOOSE_EXAMPLE = """\
[finger_1, finger_2]:
  PrimitiveType: 1
  ActionName: pinchLoose
  JointsInvolvedCount:
    base_to_left_finger: 1
  ActionState_1:
    JointStates:
      base_to_left_finger: [0.5]
    Optional:
      distance: 0.7736735356642443
"""

ACTS = ("base_to_left_finger",)


def _tfm_prims():
    sj = make_primitive("singleJointMultipleTips_2", "base_to_left_finger", ["finger_2", "finger_1"],
                        ACTS, [State(np.array([0.5]), label="JointPosFurther"),
                               State(np.array([0.0]), label="JointPosNearer")])
    pl = make_primitive("pinchLoose", ("finger_1", "finger_2"), ["finger_1", "finger_2"], ACTS,
                        [State(np.array([0.5]), optional={"distance": 0.7736735356642443})])
    return sj, pl


def test_emitter_matches_design_examples() -> None:
    """The two §4 examples are reproduced byte for byte."""
    sj, pl = _tfm_prims()
    assert emit_file([sj], ACTS) == SJMT_EXAMPLE
    assert emit_file([pl], ACTS) == LOOSE_EXAMPLE


def test_safe_load_fails_but_reader_works() -> None:
    """yaml.safe_load refuses sequence keys; our loader turns them into tuples (both key forms)."""
    with pytest.raises(yaml.constructor.ConstructorError, match="unhashable"):
        yaml.safe_load(LOOSE_EXAMPLE)
    data = load_yaml_text(LOOSE_EXAMPLE)
    assert list(data) == [("finger_1", "finger_2")]
    alt = load_yaml_text("? [finger_1, finger_2]\n: {ActionName: pinchLoose}\n")
    assert list(alt) == [("finger_1", "finger_2")]


def test_number_format() -> None:
    """Shortest round-trip numbers, exact zero as 0, exponents readable as floats by YAML 1.1."""
    assert fmt_num(0.0) == "0" and fmt_num(-0.0) == "0"
    assert fmt_num(0.7) == "0.7" and fmt_num(-0.9) == "-0.9" and fmt_num(1.0) == "1"
    assert fmt_num(1e-05) == "1.0e-05" and fmt_num(2.5e-07) == "2.5e-07"
    for x in (1e-05, 2.5e-07, 0.1 + 0.2, -3.3e20, 123456.789):
        v = yaml.safe_load(fmt_num(x))
        assert isinstance(v, float) and v == x


def test_pinch_tight_and_multi_layout_round_trip() -> None:
    """MoveItContact and DepthSum entries re-read identically, keys sorted, fields in order."""
    acts = ("j_a", "j_b", "j_c")
    contact = {"MoveItContact": {"body_name_1": "tipA", "body_name_2": "tipB", "body_type_1": 0,
                                 "body_type_2": 0, "depth": 0.0123, "normal": [0.0, 0.6, -0.8],
                                 "pos": [0.01, -0.02, 0.3]}}
    pt = make_primitive("pinchTight", ("f2", "f1"), ["f2", "f1"], ("j_a", "j_b"),
                        [State(np.array([0.1, -0.2, 0.0]), optional=contact),
                         State(np.array([0.15, -0.25, 0.0]), optional=contact)])
    mp = make_primitive("multiplePinchTight_3", ("f1", "f2", "f3"), ["f1", "f2", "f3"], acts,
                        [State(np.array([0.1, 0.2, 0.3]), optional={"DepthSum": 0.004})])
    text = emit_file([pt], acts)
    assert text.splitlines()[:4] == ["[f1, f2]:", "  PrimitiveType: 0", "  ActionName: pinchTight",
                                     "  JointsInvolvedCount:"]
    assert "    j_c: 0\n" in text and "      normal: [0, 0.6, -0.8]\n" in text
    back = parse_entries(load_yaml_text(text), acts, "x.yaml")
    assert emit_file(back, acts) == text
    assert back[0].joints_involved == ("j_a", "j_b")
    assert back[0].states[0].optional == contact
    text3 = emit_file([mp], acts)
    back3 = parse_entries(load_yaml_text(text3), acts, "y.yaml")
    assert emit_file(back3, acts) == text3 and back3[0].states[0].optional == {"DepthSum": 0.004}


def test_directory_round_trip_and_stale_files(tmp_path: Path) -> None:
    """write → read → write gives identical files; stale primitive files of earlier runs are removed."""
    sj, pl = _tfm_prims()
    ps = PrimitiveSet(actuators=ACTS, available=(sj, pl), fingers=("finger_1", "finger_2"))
    (tmp_path / "primitives").mkdir()
    (tmp_path / "primitives" / "trig.yaml").write_text("stale: 1\n")
    (tmp_path / "primitives" / "notes.txt").write_text("keep me\n")
    write_rosee_dir(ps, tmp_path, {"seed": 0})
    names = sorted(p.name for p in (tmp_path / "primitives").iterdir())
    assert names == ["notes.txt", "pinchLoose.yaml", "singleJointMultipleTips_2.yaml"]
    assert (tmp_path / "primitives" / "pinchLoose.yaml").read_text() == LOOSE_EXAMPLE
    back = read_rosee_dir(tmp_path, ACTS, ["finger_1", "finger_2"])
    ps2 = PrimitiveSet(actuators=ACTS, available=tuple(back), fingers=ps.fingers)
    assert emit_files(ps2) == emit_files(ps)
    assert [p.id for p in back] == ["singleJointMultipleTips_2[base_to_left_finger]",
                                    "pinchLoose[finger_1,finger_2]"]
    assert np.array_equal(ps2.matrix(), ps.matrix())


def test_malformed_files_are_one_line_errors(tmp_path: Path) -> None:
    """Broken YAML, unknown joints or actions → InputError naming the file."""
    d = tmp_path / "primitives"
    d.mkdir()
    f = d / "pinchLoose.yaml"
    f.write_text("[finger_1, finger_2:\n  PrimitiveType: 1\n")
    with pytest.raises(InputError, match=r"pinchLoose\.yaml.*malformed YAML"):
        read_rosee_dir(tmp_path, ACTS)
    f.write_text(LOOSE_EXAMPLE.replace("base_to_left_finger: [0.5]", "other_joint: [0.5]"))
    with pytest.raises(InputError, match="not an actuator"):
        read_rosee_dir(tmp_path, ACTS)
    f.write_text(LOOSE_EXAMPLE.replace("ActionName: pinchLoose", "ActionName: grab"))
    with pytest.raises(InputError, match="unknown action"):
        read_rosee_dir(tmp_path, ACTS)
    f.write_text(LOOSE_EXAMPLE)
    with pytest.raises(InputError, match="not a finger of this hand"):
        read_rosee_dir(tmp_path, ACTS, ["thumb", "index"])

_names = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,8}", fullmatch=True).filter(
    lambda s: s.lower() not in {"true", "false", "yes", "no", "on", "off", "null", "y", "n"})
_nums = st.floats(min_value=-10, max_value=10, allow_nan=False, allow_infinity=False) | st.sampled_from(
    [0.0, -0.0, 1e-12, -3.5e-7, 1.0, 2.0])


@settings(max_examples=60, deadline=None)
@given(acts=st.lists(_names, min_size=1, max_size=4, unique=True),
       fingers=st.lists(_names, min_size=2, max_size=3, unique=True),
       data=st.data())
def test_emit_read_round_trip_property(acts: list[str], fingers: list[str], data: st.DataObject) -> None:
    """For random names and numbers: emit → read → emit is identical and values survive exactly."""
    n_states = data.draw(st.integers(1, 3))
    states = [State(np.array(data.draw(st.lists(_nums, min_size=len(acts), max_size=len(acts)))),
                    optional={"distance": data.draw(_nums)}) for _ in range(n_states)]
    involved = tuple(a for a in acts if data.draw(st.booleans()))
    pl = make_primitive("pinchLoose", tuple(fingers), fingers, involved, states)
    text = emit_file([pl], acts)
    (back,) = parse_entries(load_yaml_text(text), acts, "p.yaml", fingers)
    assert emit_file([back], acts) == text
    assert back.key == tuple(sorted(fingers)) and back.joints_involved == involved
    for s0, s1 in zip(states, back.states, strict=True):
        assert np.array_equal(s0.positions, s1.positions)
        assert s1.optional["distance"] == s0.optional["distance"]
