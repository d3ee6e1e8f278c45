"""MJCF hands read through mujoco: FK equal to the URDF/profile reading, data from actuators, refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from eegrasp.errors import InputError
from eegrasp.hand import load_hand
from eegrasp.hand.loader import load_hand_detail
from eegrasp.hand.model import Hand
from tests.conftest import PROFILES, run_cli
from tests.test_hand_infer import ALLEGRO, dex_or_skip

mujoco = pytest.importorskip("mujoco")


def fk_by_name(a: Hand, b: Hand, n: int = 20, seed: int = 0) -> float:
    """Largest difference of the link poses both hands share, for random joint positions set by name."""
    rng = np.random.default_rng(seed)
    qa = rng.uniform(-1.0, 1.0, (n, len(a.joints)))
    qb = np.zeros((n, len(b.joints)))
    for i, j in enumerate(a.joints):
        if j.name in b.joint_index:
            qb[:, b.joint_index[j.name]] = qa[:, i]
    common = [ln for ln in a.links if ln in b.link_index]
    assert len(common) >= len(a.links) - 1
    Ta = a.fk_joints(qa)[:, [a.link_index[ln] for ln in common]]
    Tb = b.fk_joints(qb)[:, [b.link_index[ln] for ln in common]]
    return float(np.max(np.abs(Ta - Tb)))


@pytest.mark.parametrize("name", ["heri_ii", "two_finger", "tri_dex"])
def test_model_mjcf_reads_back(tmp_path: Path, name: str) -> None:
    """`eegrasp model` writes an MJCF for every shipped hand: same FK (1e-9), same fingers and motors,
    the profile's stiffness and torque limits back from the position actuators."""
    out = tmp_path / f"{name}.xml"
    r = run_cli("model", str(PROFILES / f"{name}.yaml"), "--mjcf", str(out))
    assert r.returncode == 0, r.stderr
    prof = load_hand(PROFILES / f"{name}.yaml")
    mj = load_hand_detail(out)
    assert fk_by_name(prof, mj.hand) < 1e-9
    assert sorted(mj.hand.actuators) == sorted(prof.actuators)
    assert sorted(f.tip for f in mj.hand.fingers) == sorted(f.tip for f in prof.fingers)
    order = [mj.hand.actuator_index[a] for a in prof.actuators]
    assert prof.data.stiffness is not None and mj.hand.data.stiffness is not None
    np.testing.assert_allclose(mj.hand.data.stiffness[order], prof.data.stiffness, rtol=1e-6)
    assert mj.estimates is not None and "MJCF position actuator kp" in mj.estimates.summary()
    coupled = {j.name: j.mimic.joint for j in prof.joints if j.mimic is not None}
    assert {j.name: mj.hand.mimic_root(j.name) for j in mj.hand.joints if j.mimic is not None} == {
        k: prof.mimic_root(k) for k in coupled}


def test_mujoco_compiled_urdf_matches_the_urdf(tmp_path: Path) -> None:
    """mujoco compiles the Allegro URDF: read from memory, FK equals the URDF reading to 1e-9; saved as
    MJCF, the file's reading equals mujoco's own FK of it to 1e-9 (and the URDF to 2e-6: mujoco's XML
    writer keeps 6 significant digits of the rpy → quaternion conversion)."""
    dex_or_skip()
    from eegrasp.hand.build import HandSpec, assemble
    from eegrasp.hand.infer import infer_fingers
    from eegrasp.hand.mjcf_reader import model_to_raw

    text = ALLEGRO.read_text().replace(
        '<robot name="allegro_right">', '<robot name="allegro_right"><mujoco><compiler meshdir="'
        f'{ALLEGRO.parent}" discardvisual="true" fusestatic="false" balanceinertia="true"/></mujoco>')
    src = tmp_path / "allegro.urdf"
    src.write_text(text)
    model = mujoco.MjModel.from_xml_path(str(src))
    urdf = load_hand(ALLEGRO)
    raw = model_to_raw(model, src).raw
    in_memory = assemble(raw, HandSpec(fingers=list(infer_fingers(raw).fingers), fingers_file=src))
    assert fk_by_name(urdf, in_memory) < 1e-9
    out = tmp_path / "allegro.xml"
    mujoco.mj_saveLastXML(str(out), model)
    mj = load_hand(out)
    assert fk_by_name(urdf, mj) < 2e-6
    assert max_error_vs_mujoco(mj, out) < 1e-9
    assert [f.tip for f in mj.fingers] == [f.tip for f in urdf.fingers]
    assert mj.opposing_finger == urdf.opposing_finger == "link_15.0_tip"
    assert mj.data.torque_limit is not None and np.all(mj.data.torque_limit == 10.0)  # actuatorfrcrange


def max_error_vs_mujoco(h: Hand, path: Path, n: int = 5) -> float:
    """Largest difference between the hand's FK and mujoco's (mj_kinematics) over every named body."""
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, h.root)
    rng = np.random.default_rng(1)
    err = 0.0
    for _ in range(n):
        q = rng.uniform(0.0, 1.0, len(h.joints))
        for i, j in enumerate(h.joints):
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.name)
            if jid >= 0:
                data.qpos[model.jnt_qposadr[jid]] = q[i]
        mujoco.mj_kinematics(model, data)
        T = h.fk_joints(q)[0]
        R0, p0 = data.xmat[root].reshape(3, 3), data.xpos[root]
        for ln in h.links:
            b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ln)
            if b < 0:
                continue
            Tl = T[h.link_index[ln]]
            err = max(err, float(np.max(np.abs(Tl[:3, 3] - R0.T @ (data.xpos[b] - p0)))),
                      float(np.max(np.abs(Tl[:3, :3] - R0.T @ data.xmat[b].reshape(3, 3)))))
    return err


SCENE = """<mujoco model="m"><worldbody><body name="palm"><geom type="box" size="0.03 0.03 0.005"/>
{bodies}</body></worldbody>{extra}</mujoco>"""
FINGER = """<body name="{n}_base" pos="{x} 0 0.01"><joint name="{n}_j1" axis="0 1 0" range="0 1.5"/>
<geom type="capsule" fromto="0 0 0 0 0 0.04" size="0.006"/>
<body name="{n}_tip" pos="0 0 0.04"><joint name="{n}_j2" pos="0 0 0.002" axis="0 1 0" range="0 1.5"/>
<joint name="{n}_j3" axis="1 0 0" range="-0.2 0.2"/>
<geom type="ellipsoid" size="0.006 0.006 0.012" pos="0 0 0.012" friction="0.7"/></body></body>"""


def test_menagerie_style_tendon_equality_and_multi_joint_bodies(tmp_path: Path) -> None:
    """Capsules, ellipsoids, a body with two joints (one off-centre), a fixed tendon driven by one
    position actuator, a polynomial joint equality; mujoco's own FK is the reference."""
    bodies = FINGER.format(n="a", x=0.02) + FINGER.format(n="b", x=-0.02).replace('axis="0 1 0"', 'axis="0 -1 0"')
    extra = """<tendon><fixed name="ta"><joint joint="a_j1" coef="1"/><joint joint="a_j2" coef="2"/></fixed></tendon>
<equality><joint joint1="b_j2" joint2="b_j1" polycoef="0 0.5 0.1 0 0"/></equality>
<actuator><position tendon="ta" kp="3" forcerange="-2 2"/><position joint="b_j1" kp="4"/>
<motor joint="a_j3"/><motor joint="b_j3"/></actuator>"""
    p = tmp_path / "hand.xml"
    p.write_text(SCENE.format(bodies=bodies, extra=extra))
    d = load_hand_detail(p)
    h = d.hand
    assert sorted(h.actuators) == ["a_j1", "a_j3", "b_j1", "b_j3"]
    assert h.joint("a_j2").mimic is not None and h.joint("a_j2").mimic.multiplier == 0.5
    assert h.joint("b_j2").mimic is not None and h.joint("b_j2").mimic.expression is not None
    assert [f.tip for f in h.fingers] == ["a_tip", "b_tip"] and all(f.friction == 0.7 for f in h.fingers)
    assert h.collision["a_base"][0].kind == "mesh"  # the capsule, as a closed mesh
    k = dict(zip(h.actuators, h.data.stiffness, strict=True))
    assert k["a_j1"] == pytest.approx(3.0) and k["b_j1"] == pytest.approx(4.0)
    assert max_error_vs_mujoco(h, p) < 1e-9


def test_mjcf_refusals(tmp_path: Path) -> None:
    """mujoco's own message in one line, exit 2; oversize refused before mujoco; nothing written."""
    bad = tmp_path / "bad.xml"
    bad.write_text('<mujoco><worldbody><body name="a"><geom type="box"/><joint type="hinge" range="1"/>'
                   "</body></worldbody></mujoco>")
    with pytest.raises(InputError) as exc:
        load_hand(bad)
    assert "mujoco refuses the model" in exc.value.message and "\n" not in exc.value.message
    r = run_cli("init", str(bad), "-o", str(tmp_path / "p.yaml"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and not (tmp_path / "p.yaml").exists()
    big = tmp_path / "big.xml"
    big.write_text("<mujoco>" + "<!--" + "x" * (17 * 2**20) + "--></mujoco>")
    r = run_cli("check", str(big))
    assert r.returncode == 2 and "too large" in r.stderr and r.stderr.count("\n") == 1
    with open(tmp_path / "huge.stl", "wb") as fh:  # sparse: 65 MiB without writing them
        fh.truncate(65 * 2**20)
    asset = tmp_path / "asset.xml"
    asset.write_text('<mujoco><asset><mesh file="huge.stl"/></asset><worldbody/></mujoco>')
    with pytest.raises(InputError) as exc:
        load_hand(asset)
    assert "over the 64 MiB limit" in exc.value.message


def test_init_on_an_mjcf_hand(tmp_path: Path) -> None:
    """`eegrasp init` on an MJCF writes `kinematics.mjcf`; the profile loads with nothing left to infer."""
    xml = tmp_path / "tri.xml"
    assert run_cli("model", str(PROFILES / "tri_dex.yaml"), "--mjcf", str(xml)).returncode == 0
    prof = tmp_path / "tri.yaml"
    r = run_cli("init", str(xml), "-o", str(prof))
    assert r.returncode == 0, r.stderr
    text = prof.read_text()
    assert 'mjcf: "tri.xml"' in text and "stiffness from the file: the MJCF position actuator kp" in text
    h = load_hand(prof)
    assert h.warnings == () and h.notes == () and h.opposing_finger == "thumb"
    assert h.data.stiffness is not None and np.allclose(h.data.stiffness, 0.8)
    assert all(f.friction == pytest.approx(0.6) for f in h.fingers)  # the MJCF geoms' friction
