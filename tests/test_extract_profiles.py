"""Extraction on the shipped profiles: HERI II matches §6, the gripper and tri_dex give the expected sets.

Expected values come from the profiles' joint limits through the §1 bound rule (bigger = the bound
of larger magnitude), computed here independently of the rules module.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from tests.conftest import PROFILES


@cache
def _run(name: str, seed: int = 0):
    from eegrasp.hand import load_hand
    from eegrasp.primitives import ExtractSettings, extract_primitives

    hand = load_hand(PROFILES / f"{name}.yaml")
    return hand, extract_primitives(hand, ExtractSettings(seed=seed))


def _bigger(hand, joint: str) -> float:
    j = hand.joint(joint)
    return j.upper if abs(j.upper) > abs(j.lower) else j.lower


def test_heri_ii_profile_matches_reference() -> None:
    """profiles/heri_ii.yaml: Trig ×4 (0.9/0.9/0.9/1.3) and only PinchTight [finger_2, thumb] (§6)."""
    _, ps = _run("heri_ii")
    assert ps.ids() == ("trig[finger_1]", "trig[finger_2]", "trig[finger_3]", "trig[thumb]",
                        "pinchTight[finger_2,thumb]")
    assert np.array_equal(ps.matrix()[:, :4], np.diag([0.9, 0.9, 0.9, 1.3]))
    pt = ps.by_id("pinchTight[finger_2,thumb]")
    assert pt.joints_involved == ("motor_finger2", "motor_thumb") and len(pt.states) == 3


def test_two_finger_gripper_profile() -> None:
    """The parallel gripper: one motor moving both jaws → SJMT_2 (0.047 / 0) and a tight pad pinch."""
    _, ps = _run("two_finger")
    assert ps.ids() == ("singleJointMultipleTips_2[left_slide]", "pinchTight[left,right]")
    sj = ps.by_id("singleJointMultipleTips_2[left_slide]")
    assert [float(s.positions[0]) for s in sj.states] == [0.047, 0.0]
    pt = ps.by_id("pinchTight[left,right]")
    # the pads (4 mm thick) meet at 45 mm per jaw, so only strokes above 0.045 m can touch
    assert len(pt.states) == 3 and all(s.positions[0] > 0.045 for s in pt.states)
    assert pt.states[0].positions[0] == 0.047  # deepest: fully closed (grid endpoint)


def test_tri_dex_profile() -> None:
    """tri_dex: per finger a Trig of its 3 actuators, TipFlex (pip) and FingFlex (abduction), thumb pinches."""
    hand, ps = _run("tri_dex")
    for f in ("index", "middle", "thumb"):
        trig = ps.by_id(f"trig[{f}]")
        joints = (f"{f}_abd", f"{f}_mcp", f"{f}_pip")
        assert trig.joints_involved == joints
        for j in joints:
            assert trig.vector[hand.actuator_index[j]] == _bigger(hand, j)
        tip = ps.by_id(f"tipFlex[{f}]")
        assert tip.joints_involved == (f"{f}_pip",)
        fing = ps.by_id(f"fingFlex[{f}]")
        assert fing.joints_involved == (f"{f}_abd",)
    assert {"pinchTight[index,thumb]", "pinchTight[middle,thumb]"} <= set(ps.ids())


@pytest.mark.parametrize("name", ["heri_ii", "two_finger", "tri_dex"])
def test_profiles_other_seed_same_set(name: str) -> None:
    """A different seed finds the same primitives on the shipped profiles."""
    assert _run(name, 0)[1].ids() == _run(name, 11)[1].ids()
