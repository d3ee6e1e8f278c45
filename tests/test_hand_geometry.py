"""Collision geometry: STL reading, URDF scale with mirroring, COLLADA units."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from eegrasp.hand.geometry import load_mesh_arrays, mesh_shape, read_stl
from tests.conftest import rosee_or_skip

# a unit tetrahedron with outward faces: signed volume +1/6
TET_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TET_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def write_binary_stl(path: Path, v: np.ndarray, f: np.ndarray) -> None:
    with open(path, "wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", len(f)))
        for tri in f:
            fh.write(struct.pack("<3f", 0, 0, 0) + v[tri].astype("<f4").tobytes() + b"\0\0")


def test_binary_and_ascii_stl(tmp_path: Path) -> None:
    assert signed_volume(TET_V, TET_F) == pytest.approx(1 / 6)
    write_binary_stl(tmp_path / "t.stl", TET_V, TET_F)
    v, f = read_stl(tmp_path / "t.stl")
    assert len(v) == 4 and len(f) == 4 and signed_volume(v, f) == pytest.approx(1 / 6)
    lines = ["solid t"]
    for tri in TET_F:
        lines += ["facet normal 0 0 0", "outer loop", *[f"vertex {a} {b} {c}" for a, b, c in TET_V[tri]],
                  "endloop", "endfacet"]
    (tmp_path / "a.stl").write_text("\n".join([*lines, "endsolid t"]))
    v2, f2 = read_stl(tmp_path / "a.stl")
    assert signed_volume(v2, f2) == pytest.approx(1 / 6)


@pytest.mark.parametrize("scale", [(1, 1, 1), (-1, 1, 1), (1, -1, -1), (2, 0.5, -3)])
def test_scale_mirrors_and_keeps_outward_winding(tmp_path: Path, scale) -> None:
    write_binary_stl(tmp_path / "t.stl", TET_V, TET_F)
    s = mesh_shape(np.eye(4), tmp_path / "t.stl", scale, "f", "p", {})
    assert s.vertices is not None and s.faces is not None
    assert signed_volume(s.vertices, s.faces) == pytest.approx(abs(np.prod(scale)) / 6)


def test_collada_unit_is_honoured(tmp_path: Path) -> None:
    root = rosee_or_skip()
    src = (root / "configs" / "meshes" / "f13.dae").read_text()
    assert 'meter="1"' in src
    (tmp_path / "mm.dae").write_text(src.replace('<unit name="meter" meter="1"/>',
                                                 '<unit name="millimeter" meter="0.001"/>'))
    v1, _ = load_mesh_arrays(root / "configs" / "meshes" / "f13.dae", "f", "p", {})
    v2, _ = load_mesh_arrays(tmp_path / "mm.dae", "f", "p", {})
    np.testing.assert_allclose(v2, v1 * 0.001)


def test_schunk_mirrored_meshes_load() -> None:
    root = rosee_or_skip()
    from eegrasp.hand import load_hand

    hand = load_hand(root / "configs" / "urdf" / "schunk.urdf", packages={"end_effector": root})
    mirrored = [s for shapes in hand.collision.values() for s in shapes if s.kind == "mesh" and np.prod(s.scale) < 0]
    assert mirrored, "schunk.urdf has scale='-1 1 1' meshes"
    for s in mirrored:
        assert s.vertices is not None and s.faces is not None
        assert signed_volume(s.vertices, s.faces) > 0
