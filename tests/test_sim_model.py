"""The generated MuJoCo model: structure, couplings, kinematics against the Hand, and compilation."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from eegrasp.sim.mjcf import build_mjcf, fit_couplings, mat_to_quat
from tests.conftest import PROFILES, REPO, run_cli
from tests.sim_tree import TreeHand

SIM_DATA = REPO / "tests" / "data" / "sim"


def _hand(path, **kw):
    from eegrasp.hand import load_hand

    return load_hand(path, **kw)


def test_quaternion_of_known_rotations() -> None:
    """Identity, 90° about z, 180° about x (MuJoCo order w, x, y, z; w ≥ 0)."""
    assert np.allclose(mat_to_quat(np.eye(3)), [1, 0, 0, 0])
    Rz = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]], dtype=float)
    assert np.allclose(mat_to_quat(Rz), [np.sqrt(0.5), 0, 0, np.sqrt(0.5)])
    Rx = np.diag([1.0, -1.0, -1.0])
    assert np.allclose(mat_to_quat(Rx), [0, 1, 0, 0])


def test_tree_hand_couplings_and_xml() -> None:
    """The linear mimic is exact (y = x); the xml names every body, joint, equality and motor."""
    h = TreeHand()
    (fit,) = fit_couplings(h)
    assert fit.joint == "right" and fit.source == "left" and fit.exact and fit.kind == "linear"
    assert np.allclose(fit.coef, [0, 1, 0, 0, 0], atol=1e-12)
    m = build_mjcf(h)
    for s in (
        '<body name="left_finger"',
        'joint1="right" joint2="left"',
        '<position name="left"',
        'kp="400"',
        'type="slide"',
        'forcerange="-50 50"',
    ):
        assert s in m.xml, s
    assert m.warnings == ()
    assert build_mjcf(h).xml == m.xml  # deterministic


def test_heri_ii_polynomial_couplings_are_reproduced_exactly() -> None:
    """The thumb's quartic nlFunPos comes back with its own coefficients; the Gaussian fit error is reported."""
    h = _hand(PROFILES / "heri_ii.yaml")
    fits = {c.joint: c for c in fit_couplings(h)}
    thumb = fits["SFB1__SFP1_1"]
    assert thumb.source == "motor_thumb"
    assert np.allclose(thumb.coef, [0.01468, 0.7363, 1.103, -1.179, 0.3378], atol=1e-9)
    assert thumb.max_error < 1e-12
    prox = fits["LFB1__LFP1_1"]  # sum of 4 Gaussians: not a polynomial
    assert prox.kind == "polynomial" and 1e-4 < prox.max_error < 0.02
    distal = fits["LFP1_2__LFP1_3"]  # quintic: small residual
    assert distal.max_error < 1e-3
    for j in ("BASE__LFB1", "BASE__LFB2", "BASE__LFB3", "BASE__SFB1"):
        assert fits[j].kind == "rest" and fits[j].source is None


@pytest.mark.parametrize("profile", sorted(p.name for p in PROFILES.glob("*.yaml")))
def test_every_shipped_profile_compiles_and_matches_fk(profile: str) -> None:
    """MuJoCo compiles the model, and its body poses equal the Hand's FK at random motor values."""
    mujoco = pytest.importorskip("mujoco")
    h = _hand(PROFILES / profile)
    built = build_mjcf(h)
    m = mujoco.MjModel.from_xml_string(built.xml)
    d = mujoco.MjData(m)
    assert m.nu == h.n_actuators
    rng = np.random.default_rng(0)
    lo, hi = np.asarray(h.actuator_lower), np.asarray(h.actuator_upper)
    qa = lo + (hi - lo) * rng.random((5, h.n_actuators))
    q = h.joint_positions(qa)
    poses = h.fk(qa)
    for k in range(len(qa)):
        for jidx, joint in enumerate(h.joints):
            if joint.type == "fixed":
                continue
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, joint.name)
            d.qpos[m.jnt_qposadr[jid]] = q[k, jidx]
        mujoco.mj_kinematics(m, d)
        for li, link in enumerate(h.links):
            if link == h.root:
                continue
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, built.body_of_link[link])
            assert np.allclose(d.xpos[bid], poses[k, li, :3, 3], atol=1e-9), link
            assert np.allclose(d.xmat[bid].reshape(3, 3), poses[k, li, :3, :3], atol=1e-9), link
            for n, shape in enumerate(h.collision.get(link, ())):
                if shape.kind == "mesh":
                    continue  # hull vertices are inlined in the link frame: covered by the body pose
                gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{link}/{n}")
                T = poses[k, li] @ shape.origin
                assert np.allclose(d.geom_xpos[gid], T[:3, 3], atol=1e-9), (link, n)
                assert np.allclose(d.geom_xmat[gid].reshape(3, 3), T[:3, :3], atol=1e-9), (link, n)
                size = np.asarray(shape.size, dtype=float)
                half = {"box": size / 2, "sphere": size[:1]}.get(shape.kind, size[:2] / [1, 2])
                assert np.allclose(m.geom_size[gid][: len(half)], half), (link, n)


@pytest.mark.shared
def test_reference_heri_ii_urdf_compiles(rosee) -> None:
    """The reference URDF with its STL meshes (as convex hulls) compiles; stiffness defaults with a warning."""
    mujoco = pytest.importorskip("mujoco")
    h = _hand(rosee / "configs" / "urdf" / "heri_II.urdf", packages={"end_effector": rosee})
    built = build_mjcf(h)
    m = mujoco.MjModel.from_xml_string(built.xml)
    assert m.nu == 4 and m.nmesh == 16
    assert any("stiffness" in w for w in built.warnings)
    assert max(c.max_error for c in built.couplings) < 0.02


def test_model_command_writes_a_compilable_file(tmp_path) -> None:
    """`eegrasp model PROFILE --mjcf OUT.xml` writes the file and a JSON summary on stdout."""
    mujoco = pytest.importorskip("mujoco")
    out = tmp_path / "heri.xml"
    r = run_cli("model", str(PROFILES / "heri_ii.yaml"), "--mjcf", str(out))
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["hand"] == "heri_ii" and summary["actuators"][0] == "motor_finger1"
    assert summary["couplings"]["max_fit_error"] == pytest.approx(
        max(c["max_fit_error"] for c in summary["couplings"]["joints"])
    )
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.nu == 4 and m.neq == 15


def test_missing_mujoco_is_a_clear_exit_2(tmp_path) -> None:
    """With mujoco unimportable, both commands exit 2 with the install hint, no traceback."""
    code = (
        "import sys; sys.modules['mujoco'] = None; "
        f"sys.argv = ['eegrasp', 'model', {str(PROFILES / 'heri_ii.yaml')!r}, '--mjcf', {str(tmp_path / 'x.xml')!r}]; "
        "from eegrasp.cli import main; main()"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 2
    assert "MuJoCo is not installed" in r.stderr and "eegrasp-planner[sim]" in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "x.xml").exists()


def test_mimic_chains_resolve_to_the_actuated_root() -> None:
    """b = 2a + 0.1, c = −0.5 b, d = b²: fitted against a, exact, and enforced by MuJoCo's equalities."""
    h = _hand(SIM_DATA / "chain.yaml")
    fits = {c.joint: c for c in fit_couplings(h)}
    assert all(c.source == "a" for c in fits.values())
    assert np.allclose(fits["b"].coef, [0.1, 2, 0, 0, 0], atol=1e-12) and fits["b"].kind == "linear"
    assert np.allclose(fits["c"].coef, [-0.05, -1, 0, 0, 0], atol=1e-12) and fits["c"].kind == "linear"
    assert np.allclose(fits["d"].coef, [0.01, 0.4, 4, 0, 0], atol=1e-9) and fits["d"].max_error < 1e-12
    mujoco = pytest.importorskip("mujoco")
    m = mujoco.MjModel.from_xml_string(build_mjcf(h).xml)
    d = mujoco.MjData(m)
    d.ctrl[0] = 0.6
    for _ in range(1500):  # 3 s at 2 ms: the position loop settles in ~0.1 s
        mujoco.mj_step(m, d)
    q = {name: d.joint(name).qpos[0] for name in "abcd"}
    assert q["a"] == pytest.approx(0.6, abs=1e-4)
    assert q["b"] == pytest.approx(1.3, abs=1e-4)
    assert q["c"] == pytest.approx(-0.65, abs=1e-4)
    assert q["d"] == pytest.approx(1.69, abs=1e-3)


@pytest.mark.shared
def test_mirrored_meshes_land_where_the_hand_puts_them(rosee) -> None:
    """Schunk SVH (negative mesh scales): each MuJoCo mesh, placed by its geom, covers the Hand's vertices."""
    mujoco = pytest.importorskip("mujoco")
    from scipy.spatial import ConvexHull

    h = _hand(rosee / "configs" / "urdf" / "schunk.urdf", packages={"end_effector": rosee})
    built = build_mjcf(h)
    m = mujoco.MjModel.from_xml_string(built.xml)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    poses = h.fk(np.clip(np.zeros((1, h.n_actuators)), h.actuator_lower, h.actuator_upper))[0]
    checked = 0
    for li, link in enumerate(h.links):
        for n, shape in enumerate(h.collision.get(link, ())):
            if shape.kind != "mesh":
                continue
            gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"{link}/{n}")
            mid = m.geom_dataid[gid]
            v = m.mesh_vert[m.mesh_vertadr[mid] : m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
            world_mj = v @ d.geom_xmat[gid].reshape(3, 3).T + d.geom_xpos[gid]
            T = poses[li] @ shape.origin
            world_hand = shape.vertices @ T[:3, :3].T + T[:3, 3]
            hull = ConvexHull(world_hand)
            assert np.allclose(world_mj.min(0), world_hand.min(0), atol=1e-6), (link, n)
            assert np.allclose(world_mj.max(0), world_hand.max(0), atol=1e-6), (link, n)
            # every MuJoCo vertex lies on or inside the hull of the Hand's vertices
            assert np.all(hull.equations[:, :3] @ world_mj.T + hull.equations[:, 3:] <= 1e-6), (link, n)
            checked += 1
    assert checked == sum(s.kind == "mesh" for shapes in h.collision.values() for s in shapes) > 10
