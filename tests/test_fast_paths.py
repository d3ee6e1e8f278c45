"""The start-up and speed paths shared by `plan` and `search`: numpy rotations, value-only couplings,
the primitives cache, the object's own friction."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from eegrasp import rotations
from eegrasp.errors import InputError
from eegrasp.hand import load_hand
from eegrasp.hand.expr import Expression
from eegrasp.objects.io import load_object
from eegrasp.planner.friction import with_object_friction
from eegrasp.primitives.cache import cached_primitives, hand_key
from tests.conftest import OBJECTS, PROFILES, run_cli


@pytest.mark.parametrize("seq", ["ZYZ", "xyz", "ZYX", "XYZ", "zyz", "xzy", "YXY"])
def test_euler_matches_scipy(seq):
    rng = np.random.default_rng(7)
    for a in rng.uniform(-3.2, 3.2, size=(40, 3)):
        assert np.allclose(rotations.from_euler(seq, a), Rotation.from_euler(seq, a).as_matrix(), atol=1e-13)


def test_zyz_angles_round_trip_and_gimbal_lock():
    for k in range(100):
        R = Rotation.random(random_state=k).as_matrix()
        e = rotations.as_euler_zyz(R)
        assert np.allclose(rotations.from_euler("ZYZ", e), R, atol=1e-12)
        assert 0.0 <= e[1] <= np.pi
    for theta in (0.0, np.pi):  # gimbal lock: third angle 0, the matrix reproduced
        R = rotations.from_euler("ZYZ", [0.4, theta, 0.3])
        e = rotations.as_euler_zyz(R)
        assert e[2] == 0.0 and np.allclose(rotations.from_euler("ZYZ", e), R, atol=1e-12)


def test_quaternion_axis_angle_align():
    rng = np.random.default_rng(3)
    q = rng.normal(size=4)
    assert np.allclose(rotations.from_quat(q), Rotation.from_quat(q / np.linalg.norm(q)).as_matrix())
    axes = rng.normal(size=(20, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    ang = rng.uniform(-4, 4, 20)
    assert np.allclose(rotations.axis_angle(axes, ang), Rotation.from_rotvec(axes * ang[:, None]).as_matrix())
    u = np.array([0.0, 0.0, 1.0])
    v = np.vstack([axes, -u, u])
    A = rotations.align(u, v)
    assert np.allclose(A @ u, v, atol=1e-12) and np.allclose(np.linalg.det(A), 1.0)


@pytest.mark.parametrize("text", ["0.5*x^2 - sin(x)/3 + min(x, 0.3)", "sqrt(abs(x))*exp(-x) + 2^x",
                                  "-x^-2 + log(x + 2)", "max(1, 2) * x", "x^1.5 - atan(x)*cos(2*x)"])
def test_value_path_equals_the_forward_path(text):
    e = Expression.compile(text)
    x = np.linspace(0.05, 1.3, 11)
    assert np.array_equal(e(x), e.value_and_derivative(x)[0])


def test_joint_positions_equal_the_derivative_path_on_heri():
    hand = load_hand(PROFILES / "heri_ii.yaml")
    qa = np.random.default_rng(0).uniform(hand.actuator_lower, hand.actuator_upper, size=(64, 4))
    q_fast = hand.joint_positions(qa)
    q_full, _ = hand._couple(qa, with_derivative=True)
    assert np.array_equal(q_fast, q_full)


def test_primitives_cache_hit_miss_and_corrupt_entry(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("EEGRASP_NO_CACHE", raising=False)
    hand = load_hand(PROFILES / "two_finger.yaml")
    first = cached_primitives(hand)
    files = list((tmp_path / "eegrasp" / "primitives").glob("*.json"))
    assert len(files) == 1 and files[0].stem == hand_key(hand, __import__(
        "eegrasp.primitives.extract", fromlist=["ExtractSettings"]).ExtractSettings())
    again = cached_primitives(hand)
    assert [p.id for p in again.available] == [p.id for p in first.available]
    assert all(np.array_equal(a.vector, b.vector) for a, b in zip(again.available, first.available, strict=True))
    files[0].write_text("{ not json")  # corrupt: ignored, rebuilt, rewritten
    rebuilt = cached_primitives(hand)
    assert [p.id for p in rebuilt.available] == [p.id for p in first.available]
    assert json.loads(files[0].read_text())["format"] == "eegrasp-primitives/1"
    other = load_hand(PROFILES / "heri_ii.yaml")
    assert hand_key(other) != hand_key(hand)


def test_object_friction_overrides_the_profile(tmp_path):
    src = (OBJECTS / "object01.yaml").read_text() + "friction: 0.9\n"
    obj = tmp_path / "o.yaml"
    obj.write_text(src)
    spec = load_object(obj)
    assert spec.friction == 0.9
    hand = with_object_friction(load_hand(PROFILES / "heri_ii.yaml"), spec.friction)
    assert all(f.friction == 0.9 for f in hand.fingers)
    r = run_cli("plan", "profiles/heri_ii.yaml", str(obj))
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["contacts"] and all(c["friction"] == 0.9 for c in doc["contacts"])
    assert any("friction" in w and "0.9" in w for w in doc["warnings"])
    obj.write_text((OBJECTS / "object01.yaml").read_text() + "friction: -1\n")
    with pytest.raises(InputError, match="friction"):
        load_object(obj)
