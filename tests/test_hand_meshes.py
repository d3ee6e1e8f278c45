"""Collision readers: OBJ (numpy, with scale), GLB (trimesh), capsules; visuals never block loading."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from eegrasp.errors import InputError
from eegrasp.hand import load_hand
from tests.conftest import SHARED

CUBE_OBJ = """# unit cube, quads, mixed v/vt/vn references and negative indices
mtllib cube.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vt 0 0
vn 0 0 1
f 1 4 3 2
f 5/1 6/1 7/1 8/1
f 1//1 2//1 6//1 5//1
f -5 -1 -2 -6
f 2 3 7 6
f 1 5 8 4
"""


def volume(v: np.ndarray, f: np.ndarray) -> float:
    """Signed volume of a closed triangle mesh (positive when the faces are wound outward)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def urdf(tmp_path: Path, geometry: str, visual: str = "") -> Path:
    """A two-finger URDF whose fingertips carry `geometry` (and the palm `visual`)."""
    tip = f'<collision><geometry>{geometry}</geometry></collision>'
    joints = "".join(
        f'<link name="{n}">{tip}</link><joint name="j{n}" type="revolute"><parent link="palm"/><child link="{n}"/>'
        f'<origin xyz="{x} 0 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>'
        for n, x in (("a", 0.02), ("b", -0.02)))
    p = tmp_path / "hand.urdf"
    p.write_text(f'<robot name="m"><link name="palm">{visual}<collision><geometry><box size="0.05 0.05 0.01"/>'
                 f'</geometry></collision></link>{joints}</robot>')
    return p


def test_obj_quads_negative_indices_and_scale(tmp_path: Path) -> None:
    """A cube OBJ with quads and negative indices is a closed 1×2×3 cm box once scaled: volume 6 cm³."""
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    hand = load_hand(urdf(tmp_path, '<mesh filename="cube.obj" scale="0.01 0.02 0.03"/>'))
    s = hand.collision["a"][0]
    assert s.kind == "mesh" and s.vertices is not None and s.faces is not None
    assert len(s.faces) == 12
    assert np.allclose(s.vertices.max(axis=0), [0.01, 0.02, 0.03])
    assert abs(volume(s.vertices, s.faces)) == pytest.approx(6e-6)
    mirrored = load_hand(urdf(tmp_path, '<mesh filename="cube.obj" scale="-0.01 0.02 0.03"/>')).collision["a"][0]
    assert mirrored.vertices is not None and mirrored.faces is not None
    assert volume(mirrored.vertices, mirrored.faces) == pytest.approx(volume(s.vertices, s.faces))


@pytest.mark.parametrize(("text", "needle"), [
    ("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "face index out of range"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "face index out of range"),
    ("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "non-finite"),
    ("v 0 0 x\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "not numbers"),
    ("v 0 0 0\n", "no triangles"),
])
def test_bad_obj_one_line(tmp_path: Path, text: str, needle: str) -> None:
    (tmp_path / "bad.obj").write_text(text)
    with pytest.raises(InputError) as exc:
        load_hand(urdf(tmp_path, '<mesh filename="bad.obj"/>'))
    assert needle in exc.value.message and "bad.obj" in exc.value.message


def test_capsule_is_a_closed_mesh(tmp_path: Path) -> None:
    """URDF `<capsule>` (written by converters): a closed mesh within 5 % of πr²l + 4/3πr³."""
    hand = load_hand(urdf(tmp_path, '<capsule radius="0.008" length="0.03"/>'))
    s = hand.collision["a"][0]
    assert s.vertices is not None and s.faces is not None
    r, ln = 0.008, 0.03
    exact = np.pi * r * r * ln + 4 / 3 * np.pi * r**3
    assert volume(s.vertices, s.faces) == pytest.approx(exact, rel=0.05)
    assert np.isclose(s.vertices[:, 2].max(), ln / 2 + r) and np.isclose(s.vertices[:, 2].min(), -ln / 2 - r)


def test_missing_visual_mesh_never_blocks(tmp_path: Path) -> None:
    visual = '<visual><geometry><mesh filename="does/not/exist.glb"/></geometry></visual>'
    hand = load_hand(urdf(tmp_path, '<sphere radius="0.01"/>', visual))
    assert [f.name for f in hand.fingers] == ["a", "b"]


def test_glb_collision_mesh(tmp_path: Path) -> None:
    """A URDF pointing its collision at a GLB (the Allegro's visual tip mesh) loads it through trimesh."""
    glb = SHARED / "reference" / "dex" / "allegro_hand" / "meshes" / "visual" / "link_tip.glb"
    if not glb.is_file():
        pytest.skip(f"{glb} not found")
    hand = load_hand(urdf(tmp_path, f'<mesh filename="{glb}"/>'))
    s = hand.collision["a"][0]
    assert s.vertices is not None and np.all(np.isfinite(s.vertices))
    assert 0.005 < float(np.ptp(s.vertices, axis=0).max()) < 0.1  # a fingertip, in metres


def test_mjcf_without_mujoco_gives_the_install_hint(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """mujoco is in the `sim` extra: without it an MJCF hand is refused with the install hint, exit 2."""
    import sys

    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` raises ImportError
    p = tmp_path / "hand.xml"
    p.write_text('<mujoco model="m"><worldbody><body name="palm"/></worldbody></mujoco>')
    with pytest.raises(InputError) as exc:
        load_hand(p)
    assert "pip install 'eegrasp[sim]'" in exc.value.message
