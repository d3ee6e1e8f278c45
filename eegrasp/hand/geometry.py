"""Collision geometry: primitive solids and meshes (STL, DAE, OBJ via trimesh) with URDF scale.

Meshes are loaded once per file; URDF `scale` is applied to the vertices, and a scale with an
odd number of negative factors mirrors the mesh, so the face winding is flipped to keep the
normals outward. COLLADA `<unit meter=…>` is honoured (trimesh records it but does not scale).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from eegrasp.errors import InputError
from eegrasp.hand.model import Shape

_UNIT = re.compile(rb"<unit\b[^>]*\bmeter\s*=\s*[\"']([0-9.eE+-]+)[\"']")


def read_stl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a binary or ASCII STL with numpy (importing trimesh costs ~0.8 s): merged vertices, faces."""
    data = Path(path).read_bytes()
    tris: np.ndarray
    if len(data) >= 84:
        count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
        if 84 + 50 * count == len(data):
            rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
            tris = np.frombuffer(data, dtype=rec, count=count, offset=84)["v"].astype(float)
            return _merge(tris)
    text = data.decode("ascii", errors="replace")
    if not text.lstrip().lower().startswith("solid"):
        raise ValueError("not a binary or ASCII STL file")
    nums = [line.split()[1:4] for line in text.splitlines() if line.strip().lower().startswith("vertex")]
    if not nums or len(nums) % 3:
        raise ValueError("ASCII STL without complete facets")
    tris = np.array(nums, dtype=float).reshape(-1, 3, 3)
    return _merge(tris)


def _merge(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    verts, inverse = np.unique(tris.reshape(-1, 3), axis=0, return_inverse=True)
    return verts, inverse.reshape(-1, 3).astype(np.int64)


def load_mesh_arrays(path: Path, file: object, place: str, cache: dict) -> tuple[np.ndarray, np.ndarray]:
    """Load a mesh file to (vertices (V,3) in metres, faces (F,3)); errors name file and place."""
    key = str(Path(path).resolve())
    if key in cache:
        return cache[key]
    if Path(path).suffix.lower() == ".stl":
        try:
            vertices, faces = read_stl(Path(path))
        except (ValueError, OSError) as exc:
            raise InputError.at(file, place, f"cannot load mesh {path}: {exc}", "check the mesh file") from None
        if len(faces) == 0:
            raise InputError.at(file, place, f"mesh {path} has no triangles", "export the mesh with faces")
        cache[key] = (vertices, faces)
        return vertices, faces
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for bad files
        raise InputError.at(file, place, f"cannot load mesh {path}: {exc}", "check the mesh file") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError.at(file, place, f"mesh {path} has no triangles", "export the mesh with faces")
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if path.suffix.lower() == ".dae":
        with open(path, "rb") as fh:
            head = fh.read(1 << 16)
        m = _UNIT.search(head)
        if m:
            vertices = vertices * float(m.group(1))
    if not np.all(np.isfinite(vertices)):
        raise InputError.at(file, place, f"mesh {path} has non-finite vertices", "repair the mesh")
    cache[key] = (vertices, faces)
    return vertices, faces


def mesh_shape(
    origin: np.ndarray, path: Path, scale: tuple[float, float, float], file: object, place: str, cache: dict
) -> Shape:
    """A mesh Shape with URDF scale applied; mirroring scales flip the face winding."""
    if any(s == 0 for s in scale):
        raise InputError.at(file, place, f"mesh scale {scale} has a zero factor", "use non-zero scale factors")
    v, f = load_mesh_arrays(path, file, place, cache)
    v = v * np.asarray(scale, dtype=float)
    if sum(1 for s in scale if s < 0) % 2 == 1:
        f = f[:, ::-1]
    return Shape(kind="mesh", origin=origin, vertices=v, faces=np.ascontiguousarray(f), source=str(path),
                 scale=tuple(float(s) for s in scale))  # type: ignore[arg-type]


def primitive_shape(kind: str, origin: np.ndarray, size: tuple[float, ...], file: object, place: str) -> Shape:
    """A box/cylinder/sphere Shape after checking its dimensions are finite and positive."""
    if not size or any(not np.isfinite(s) or s <= 0 for s in size):
        raise InputError.at(file, place, f"{kind} dimensions {list(size)} must be finite and > 0",
                            "give positive sizes in metres")
    return Shape(kind=kind, origin=origin, size=tuple(float(s) for s in size))


def shape_bounding_radius(shape: Shape) -> float:
    """Radius of a sphere about the shape's origin that encloses it (for broad phases)."""
    if shape.kind == "sphere":
        return shape.size[0]
    if shape.kind == "box":
        return 0.5 * float(np.linalg.norm(shape.size))
    if shape.kind == "cylinder":
        return float(np.hypot(shape.size[0], 0.5 * shape.size[1]))
    assert shape.vertices is not None
    return float(np.max(np.linalg.norm(shape.vertices, axis=1)))
