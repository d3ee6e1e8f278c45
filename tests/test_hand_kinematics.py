"""Hand model kinematics against independent computations: yourdfpy, the HERI II coupling
table of primitives.md §7, hand-computed distances, and finite differences."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eegrasp.errors import InputError
from eegrasp.hand import load_hand
from tests.conftest import PROFILES, rosee_or_skip

REFERENCE_URDFS = ["test_ee", "two_finger", "two_finger_mimic", "heri_II", "schunk"]


def reference_hand(name: str, collision: bool = False):
    root = rosee_or_skip()
    return load_hand(root / "configs" / "urdf" / f"{name}.urdf", packages={"end_effector": root}, collision=collision)


@pytest.mark.parametrize("name", [n for n in REFERENCE_URDFS if n != "two_finger_mimic"])
def test_fk_matches_yourdfpy(name: str, tmp_path) -> None:
    """yourdfpy computes FK from the same URDF with mimics stripped and every joint set directly."""
    yourdfpy = pytest.importorskip("yourdfpy")
    root = rosee_or_skip()
    hand = reference_hand(name)
    text = (root / "configs" / "urdf" / f"{name}.urdf").read_text()
    stripped = tmp_path / f"{name}.urdf"
    stripped.write_text(re.sub(r"<mimic[^>]*/>", "", text))
    model = yourdfpy.URDF.load(str(stripped), build_scene_graph=True, load_meshes=False,
                               build_collision_scene_graph=False, load_collision_meshes=False)
    rng = np.random.default_rng(7)
    qa = rng.uniform(hand.actuator_lower, hand.actuator_upper, size=(20, hand.n_actuators))
    q = hand.joint_positions(qa)
    poses = hand.fk_joints(q)
    movable = [j for j in hand.joints if j.type != "fixed"]
    for k in range(len(qa)):
        model.update_cfg({j.name: float(q[k, hand.joint_index[j.name]]) for j in movable})
        for link in hand.links:
            expected = model.get_transform(link, hand.root)
            np.testing.assert_allclose(poses[k, hand.link_index[link]], expected, atol=1e-9)


@pytest.mark.parametrize(("x", "distance"), [(0.0, 1.4000), (0.25, 1.1153), (0.5, 0.7737)])
def test_two_finger_mimic_chain(x: float, distance: float) -> None:
    """The right tip mimics a mimic: 0.85·(−x); tip-frame distances from primitives.md §6."""
    hand = reference_hand("two_finger_mimic")
    poses = hand.fk(np.array([[x]]))[0]
    a = poses[hand.link_index["left_fingertip"], :3, 3]
    b = poses[hand.link_index["right_fingertip"], :3, 3]
    assert np.linalg.norm(a - b) == pytest.approx(distance, abs=5e-5)
    q = hand.joint_positions([[x]])[0]
    assert q[hand.joint_index["right_finger_to_right_fingertip"]] == pytest.approx(0.85 * -x)


HERI_TABLE = {  # primitives.md §7: coupled joint → values at motor 0, 0.5, 0.9
    "LFB{i}__LFP{i}_1": (0.005, 0.257, 0.509),
    "LFP{i}_1__LFP{i}_2": (-0.011, 0.354, 0.591),
    "LFP{i}_2__LFP{i}_3": (0.007, 0.228, 0.340),
    "SFB1__SFP1_1": (0.015, 0.532, 0.933),
    "SFP1_1__SFP1_2": (-0.028, 0.310, 0.338),
}


@pytest.mark.parametrize("source", ["reference", "profile"])
def test_heri_couplings_match_table(source: str) -> None:
    hand = reference_hand("heri_II") if source == "reference" else load_hand(PROFILES / "heri_ii.yaml")
    q = hand.joint_positions(np.array([[x] * 4 for x in (0.0, 0.5, 0.9)]))
    for pattern, values in HERI_TABLE.items():
        for i in ("1", "2", "3") if "{i}" in pattern else ("",):
            name = pattern.format(i=i)
            np.testing.assert_allclose(q[:, hand.joint_index[name]], values, atol=6e-4, err_msg=name)
    # thumb proximal at 1.3 is 1.210; the long proximal saturates at its 0.56 limit beyond 0.9
    q13 = hand.joint_positions(np.array([[1.3, 1.3, 1.3, 1.3]]))[0]
    assert q13[hand.joint_index["SFB1__SFP1_1"]] == pytest.approx(1.210, abs=6e-4)
    assert q13[hand.joint_index["LFB1__LFP1_1"]] == pytest.approx(0.56)
    for p in ("BASE__LFB1", "BASE__LFB2", "BASE__LFB3", "BASE__SFB1"):
        assert hand.joint(p).passive and q13[hand.joint_index[p]] == 0.0


def test_heri_profile_equals_reference_urdf() -> None:
    """profiles/heri_ii.yaml and the reference heri_II.urdf give the same tips (1e-9 m)."""
    ref = reference_hand("heri_II")
    prof = load_hand(PROFILES / "heri_ii.yaml")
    assert prof.actuators == ref.actuators == ("motor_finger1", "motor_finger2", "motor_finger3", "motor_thumb")
    np.testing.assert_allclose(prof.actuator_upper, [0.9, 0.9, 0.9, 1.3])
    assert prof.root == ref.root == "world"
    rng = np.random.default_rng(2024)
    qa = rng.uniform(ref.actuator_lower, ref.actuator_upper, size=(1000, 4))
    for f in ref.fingers:
        g = prof.finger(f.name)
        assert (g.tip, g.contact_link) == (f.tip, f.contact_link)
        np.testing.assert_allclose(prof.contact_points(qa, g), ref.contact_points(qa, f), atol=1e-9, rtol=0)
    # palm frame: base_link is 15 mm above world
    np.testing.assert_allclose(prof.fk(np.zeros((1, 4)))[0, prof.link_index["base_link"], :3, 3], [0, 0, 0.015])
    assert prof.data.stiffness is not None and np.allclose(prof.data.stiffness, 1.981511)
    assert prof.data.torque_limit is not None and np.allclose(prof.data.torque_limit, 3.3)
    assert prof.opposing_finger == "thumb" and all(f.friction == 0.5 for f in prof.fingers)


def test_heri_tip_offset_from_distal_joint() -> None:
    """The tip frame sits 0.0207 m from the distal joint (x 0.0175, y −0.0111), all fingers."""
    hand = load_hand(PROFILES / "heri_ii.yaml")
    poses = hand.fk(np.array([[0.3, 0.6, 0.9, 1.1]]))[0]
    for f in hand.fingers:
        d = np.linalg.norm(poses[hand.link_index[f.contact_link], :3, 3] - poses[hand.link_index[f.tip], :3, 3])
        assert d == pytest.approx(np.hypot(0.0175, 0.0111), abs=1e-9)


def _jacobian_cases():
    cases = [("tri_dex", lambda: load_hand(PROFILES / "tri_dex.yaml")),
             ("two_finger", lambda: load_hand(PROFILES / "two_finger.yaml")),
             ("heri_ii", lambda: load_hand(PROFILES / "heri_ii.yaml"))]
    return cases


@pytest.mark.parametrize(("name", "make"), _jacobian_cases(), ids=[c[0] for c in _jacobian_cases()])
@settings(max_examples=25, deadline=None)
@given(u=st.lists(st.floats(min_value=0.02, max_value=0.98), min_size=9, max_size=9))
def test_jacobians_match_central_differences(name: str, make, u: list[float]) -> None:
    hand = make()
    lo, hi = hand.actuator_lower, hand.actuator_upper
    qa = lo + (hi - lo) * np.array(u[: hand.n_actuators])
    h = 1e-6
    T = hand.transmission(qa[None])[0]
    for f in hand.fingers:
        p, J = hand.point_jacobian(qa[None], f.contact_link, f.contact_offset)
        np.testing.assert_allclose(p[0], hand.contact_points(qa[None], f)[0], atol=1e-12)
        for a in range(hand.n_actuators):
            dq = np.zeros(hand.n_actuators)
            dq[a] = h
            fd = (hand.contact_points((qa + dq)[None], f)[0] - hand.contact_points((qa - dq)[None], f)[0]) / (2 * h)
            np.testing.assert_allclose(J[0, :, a], fd, atol=2e-7, err_msg=f"{f.name} d/d{hand.actuators[a]}")
            tfd = (hand.joint_positions((qa + dq)[None])[0] - hand.joint_positions((qa - dq)[None])[0]) / (2 * h)
            np.testing.assert_allclose(T[:, a], tfd, atol=1e-6)
        # geometric joint Jacobian times T equals the actuator Jacobian
        Jq = hand.joint_point_jacobian(hand.joint_positions(qa[None]), f.contact_link, f.contact_offset)
        np.testing.assert_allclose(Jq[0] @ T, J[0], atol=1e-12)


def test_fk_is_batched_and_consistent() -> None:
    hand = load_hand(PROFILES / "tri_dex.yaml")
    rng = np.random.default_rng(3)
    qa = rng.uniform(hand.actuator_lower, hand.actuator_upper, size=(50, hand.n_actuators))
    batch = hand.fk(qa)
    assert batch.shape == (50, len(hand.links), 4, 4)
    for k in (0, 17, 49):
        np.testing.assert_allclose(hand.fk(qa[k])[0], batch[k], atol=1e-14)
    R = batch[..., :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)


def test_tri_dex_multi_actuator_fingers() -> None:
    hand = load_hand(PROFILES / "tri_dex.yaml")
    assert hand.n_actuators == 9
    for f in hand.fingers:
        assert len(f.actuator_ids) == 3
    # straight fingers: index tip at palm top + 40 + 30 + 17 mm, 6 mm towards +y
    p = hand.contact_points(np.zeros((1, 9)), "index")[0]
    np.testing.assert_allclose(p, [-0.022, -0.035 + 0.006, 0.02 + 0.04 + 0.03 + 0.017], atol=1e-12)
    # abduction by 0.3 rad about +y swings the straight finger towards +x
    qa = np.zeros((1, 9))
    qa[0, hand.actuator_index["index_abd"]] = 0.3
    p2 = hand.contact_points(qa, "index")[0]
    r = 0.04 + 0.03 + 0.017
    np.testing.assert_allclose(p2[[0, 2]], [-0.022 + r * np.sin(0.3), 0.02 + r * np.cos(0.3)], atol=1e-12)


def test_two_finger_gripper_closes_symmetrically() -> None:
    hand = load_hand(PROFILES / "two_finger.yaml")
    for s in (0.0, 0.02, 0.045):
        left = hand.contact_points([[s]], "left")[0]
        right = hand.contact_points([[s]], "right")[0]
        assert left[1] == pytest.approx(0.045 - s) and right[1] == pytest.approx(-(0.045 - s))


def _heri_reference_profile(tmp_path: Path, data: str) -> Path:
    """A YAML profile for the reference HERI II URDF + SRDF, with `data` (YAML) after its kinematics."""
    root = rosee_or_skip()
    prof = tmp_path / "heri_ref.yaml"
    prof.write_text(
        f"name: heri_ref\nkinematics:\n  urdf: {root}/configs/urdf/heri_II.urdf\n"
        f"  srdf: {root}/configs/srdf/heri_II.srdf\n  packages: {{end_effector: {root}}}\n" + data
    )
    return prof


def test_profile_referencing_urdf_takes_fingers_from_srdf(tmp_path) -> None:
    """A YAML profile that points at a URDF: kinematics and fingers from URDF+SRDF, data from YAML."""
    hand = load_hand(_heri_reference_profile(
        tmp_path, "opposing_finger: thumb\ndefaults: {friction: 0.5, stiffness: 1.981511, torque_limit: 3.3}\n"
        "actuators:\n  - {name: motor_finger1}\n  - {name: motor_finger2}\n  - {name: motor_finger3}\n"
        "  - {name: motor_thumb}\n"))
    assert [f.name for f in hand.fingers] == ["finger_1", "finger_2", "finger_3", "thumb"]
    assert [f.tip for f in hand.fingers] == ["LFP1_3", "LFP2_3", "LFP3_3", "SFP1_2"]
    assert all(f.friction == 0.5 for f in hand.fingers) and hand.opposing_finger == "thumb"
    assert hand.data.stiffness is not None and hand.collision["LFP2_3"][0].kind == "mesh"
    assert sorted(j.name for j in hand.joints if j.passive) == ["BASE__LFB1", "BASE__LFB2", "BASE__LFB3",
                                                                 "BASE__SFB1"]


def test_profile_defaults_give_every_actuator_its_data_without_an_actuators_list(tmp_path) -> None:
    """docs/profiles.md: `defaults:` apply to every actuator that sets no value — also when the profile
    lists no actuators (the motors are then the actuated joints in document order); it used to be dropped."""
    text = (PROFILES / "two_finger.yaml").read_text()
    head = text[: text.index("\nactuators:")]  # the shipped profile without its actuators list
    assert "stiffness:" not in head
    prof = tmp_path / "no_list.yaml"
    prof.write_text(head.replace("defaults:\n", "defaults:\n  stiffness: 2000.0\n  torque_limit: 35.0\n") + "\n")
    hand = load_hand(prof)
    assert hand.actuators == load_hand(PROFILES / "two_finger.yaml").actuators
    assert hand.data.stiffness is not None and hand.data.stiffness.tolist() == [2000.0] * hand.n_actuators
    assert hand.data.torque_limit is not None and hand.data.torque_limit.tolist() == [35.0] * hand.n_actuators
    bad = tmp_path / "bad.yaml"
    bad.write_text(head.replace("defaults:\n", "defaults:\n  stiffness: -1.0\n") + "\n")
    with pytest.raises(InputError, match=r"defaults\.stiffness"):
        load_hand(bad)


def test_urdf_profile_without_actuators_list_takes_stiffness_from_defaults(tmp_path) -> None:
    hand = load_hand(_heri_reference_profile(
        tmp_path, "opposing_finger: thumb\ndefaults: {friction: 0.5, stiffness: 2.0, torque_limit: 3.0}\n"))
    assert hand.n_actuators == 4
    assert hand.data.stiffness is not None and hand.data.stiffness.tolist() == [2.0] * 4
    assert hand.data.torque_limit is not None and hand.data.torque_limit.tolist() == [3.0] * 4


def test_reference_fingers_follow_srdf_rules() -> None:
    """primitives.md §1/§6: finger names and tips of the reference hands."""
    assert [(f.name, f.tip) for f in reference_hand("test_ee").fingers] == [
        ("finger_1", "left_fingertip"), ("finger_2", "right_fingertip1"), ("finger_3", "right_fingertip2")]
    assert [(f.name, f.tip) for f in reference_hand("heri_II").fingers] == [
        ("finger_1", "LFP1_3"), ("finger_2", "LFP2_3"), ("finger_3", "LFP3_3"), ("thumb", "SFP1_2")]
    assert reference_hand("test_ee").n_actuators == 6 and reference_hand("two_finger").n_actuators == 4
    mimic = reference_hand("two_finger_mimic")
    assert mimic.actuators == ("base_to_left_finger",)
    assert mimic.mimic_root("right_finger_to_right_fingertip") == "base_to_left_finger"
