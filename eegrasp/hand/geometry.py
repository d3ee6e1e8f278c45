"""Collision geometry: primitive solids and meshes (STL, OBJ read with numpy; DAE, GLB via trimesh)
with URDF scale; capsules and ellipsoids become closed triangle meshes.

Meshes are loaded once per file; URDF `scale` is applied to the vertices, and a scale with an
odd number of negative factors mirrors the mesh, so the face winding is flipped to keep the
normals outward. COLLADA `<unit meter=…>` is honoured (trimesh records it but does not scale).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from eegrasp.errors import InputError
from eegrasp.hand.model import PrimitiveKind, Shape
from eegrasp.vec import vec3

MAX_MESH_BYTES = 64 * 1024 * 1024  # one collision mesh file; real hand meshes are far smaller
MAX_MESH_FACES = 2_000_000
_UNIT = re.compile(rb"<unit\b[^>]*\bmeter\s*=\s*[\"']([^\"']*)[\"']")
MIN_EXTENT_M = 1e-5  # a collision mesh smaller than 10 µm in every direction is a point
MAX_EXTENT_M = 10.0  # a hand link's geometry lies within 10 m of its frame
MIN_SCALE, MAX_SCALE = 1e-6, 1e6


def validate_mesh(vertices: np.ndarray, faces: np.ndarray, path: object, file: object, place: str,
                  in_metres: bool = True) -> None:
    """The safety rules every collision mesh passes before any collision library sees it.

    Finite coordinates, at least one triangle with indices in range, a bounded face count, a size
    between 10 µm and 10 m (a degenerate mesh or an absurd scale makes qhull/coal crash or spin).
    Every mesh reader (STL, DAE, OBJ, GLB, …) calls this on the file's vertices (`in_metres=False`:
    structure and finiteness only) and again on the vertices in metres, after scaling.
    """
    v = np.asarray(vertices)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) < 3 or f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
        raise InputError.at(file, place, f"mesh {path} has no triangles", "export the mesh with faces")
    if len(f) > MAX_MESH_FACES:
        raise InputError.at(file, place, f"mesh {path} has {len(f)} triangles (limit {MAX_MESH_FACES})",
                            "decimate the collision mesh")
    if f.min() < 0 or f.max() >= len(v):
        raise InputError.at(file, place, f"mesh {path} has face indices outside its {len(v)} vertices",
                            "repair the mesh")
    if not np.all(np.isfinite(v)):
        raise InputError.at(file, place, f"mesh {path} has non-finite (NaN or infinite) vertices", "repair the mesh")
    if not in_metres:
        return
    extent = float(np.max(np.ptp(v, axis=0)))
    reach = float(np.max(np.abs(v)))
    if extent < MIN_EXTENT_M:
        raise InputError.at(file, place, f"mesh {path} is degenerate: all vertices lie within {extent:.3g} m "
                            f"(under {MIN_EXTENT_M} m)", "check the mesh, its scale and its unit")
    if reach > MAX_EXTENT_M:
        raise InputError.at(file, place, f"mesh {path} reaches {reach:.3g} m from its frame (over {MAX_EXTENT_M} m)",
                            "check the mesh's scale and unit (meshes are in metres)")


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


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a Wavefront OBJ's vertices and faces with numpy (polygons fan-triangulated, negative
    indices resolved, `v/vt/vn` references accepted); materials and texture data are ignored."""
    text = Path(path).read_bytes().decode("utf-8", errors="replace")
    verts: list[list[str]] = []
    faces: list[tuple[int, int, int]] = []
    for n, line in enumerate(text.splitlines(), 1):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            if len(parts) < 4:
                raise ValueError(f"line {n}: a vertex needs x y z")
            verts.append(parts[1:4])
        elif parts[0] == "f":
            if len(parts) < 4:
                raise ValueError(f"line {n}: a face needs at least 3 vertices")
            try:
                idx = [int(p.split("/")[0]) for p in parts[1:]]
            except ValueError:
                raise ValueError(f"line {n}: face indices are not integers") from None
            nv = len(verts)
            idx = [i - 1 if i > 0 else nv + i for i in idx]
            if any(i < 0 or i >= nv for i in idx) or 0 in (int(p.split("/")[0]) for p in parts[1:]):
                raise ValueError(f"line {n}: face index out of range (the file has {nv} vertices so far)")
            faces.extend((idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1))
            if len(faces) > MAX_MESH_FACES:
                raise ValueError(f"more than {MAX_MESH_FACES} triangles")
    try:
        v = np.array(verts, dtype=float).reshape(-1, 3)
    except ValueError:
        raise ValueError("vertex coordinates are not numbers") from None
    return v, np.array(faces, dtype=np.int64).reshape(-1, 3)


def _merge(tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    verts, inverse = np.unique(tris.reshape(-1, 3), axis=0, return_inverse=True)
    return verts, inverse.reshape(-1, 3).astype(np.int64)


def load_mesh_arrays(path: Path, file: object, place: str, cache: dict) -> tuple[np.ndarray, np.ndarray]:
    """Load a mesh file to (vertices (V,3) in metres, faces (F,3)); errors name file and place."""
    key = str(Path(path).resolve())
    if key in cache:
        return cache[key]
    from eegrasp.textfile import check_input_file

    check_input_file(path, "mesh file", MAX_MESH_BYTES)  # regular file (no FIFO, no /dev/zero), bounded
    suffix = Path(path).suffix.lower()
    if suffix in (".stl", ".obj"):
        try:
            vertices, faces = read_stl(Path(path)) if suffix == ".stl" else read_obj(Path(path))
        except (ValueError, OSError) as exc:
            raise InputError.at(file, place, f"cannot load mesh {path}: {exc}", "check the mesh file") from None
    else:
        vertices, faces = _cached_trimesh_arrays(Path(path), file, place)
    validate_mesh(vertices, faces, path, file, place, in_metres=False)
    cache[key] = (vertices, faces)
    return vertices, faces


def _dae_unit(path: Path, file: object, place: str) -> float:
    """COLLADA `<unit meter=…>` (1 when absent); must be a finite factor in [1e-6, 1e6]."""
    with open(path, "rb") as fh:
        head = fh.read(1 << 16)
    m = _UNIT.search(head)
    if not m:
        return 1.0
    try:
        unit = float(m.group(1))
    except ValueError:
        unit = float("nan")
    if not (np.isfinite(unit) and MIN_SCALE <= unit <= MAX_SCALE):
        raise InputError.at(file, place, f"mesh {path} declares <unit meter={m.group(1).decode(errors='replace')!r}>, "
                            f"not a finite factor in [{MIN_SCALE}, {MAX_SCALE}]", "fix the COLLADA unit")
    return unit


SELF_CONTAINED = (".dae", ".glb")  # trimesh formats whose geometry is all in the one file (cached by its bytes)


def _cached_trimesh_arrays(path: Path, file: object, place: str) -> tuple[np.ndarray, np.ndarray]:
    """_trimesh_arrays, read from the user's cache for a DAE/GLB file of the same bytes (a COLLADA file takes
    trimesh ~40 ms to parse, and its import ~0.2 s: 0.9 s of every Schunk SVH `plan`). An entry that
    fails validate_mesh is rebuilt from the file."""
    from eegrasp.arraycache import cached_arrays, content_key, library_versions, source_digest

    if path.suffix.lower() not in SELF_CONTAINED:  # e.g. a .gltf's buffers live in other files
        return _trimesh_arrays(path, file, place)
    try:
        data = path.read_bytes()
    except OSError:
        return _trimesh_arrays(path, file, place)  # its error names the file
    key = content_key("mesh-files", source_digest(__file__), library_versions("trimesh", "pycollada", "numpy"),
                      path.suffix.lower().encode(), data)

    def build() -> dict[str, np.ndarray]:
        v, f = _trimesh_arrays(path, file, place)
        return {"vertices": v, "faces": f}

    def valid(z: dict[str, np.ndarray]) -> bool:  # a damaged entry is rebuilt, never blamed on the file
        if z["vertices"].dtype != float or z["faces"].dtype != np.int64:
            return False
        try:
            validate_mesh(z["vertices"], z["faces"], path, file, place, in_metres=False)
        except InputError:
            return False
        return True

    z = cached_arrays("mesh-files", key, ("vertices", "faces"), build, valid)
    return z["vertices"], z["faces"]


def _trimesh_arrays(path: Path, file: object, place: str) -> tuple[np.ndarray, np.ndarray]:
    """Any trimesh-readable mesh (DAE, GLB, PLY, …) as float vertices in metres and int faces."""
    import warnings

    import trimesh

    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            mesh = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for bad files
        msg = " ".join(str(exc).split())[:200]
        raise InputError.at(file, place, f"cannot load mesh {path}: {msg}", "check the mesh file") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError.at(file, place, f"mesh {path} has no triangles", "export the mesh with faces")
    vertices = np.asarray(mesh.vertices, dtype=float)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if path.suffix.lower() == ".dae":
        vertices = vertices * _dae_unit(path, file, place)
    return vertices, faces


def mesh_shape(
    origin: np.ndarray, path: Path, scale: tuple[float, float, float], file: object, place: str, cache: dict
) -> Shape:
    """A mesh Shape with URDF scale applied; mirroring scales flip the face winding."""
    if any(s == 0 for s in scale):
        raise InputError.at(file, place, f"mesh scale {scale} has a zero factor", "use non-zero scale factors")
    if not all(np.isfinite(s) and MIN_SCALE <= abs(s) <= MAX_SCALE for s in scale):
        raise InputError.at(file, place, f"mesh scale {list(scale)} is not finite or outside "
                            f"[{MIN_SCALE}, {MAX_SCALE}]", "give the scale that turns the mesh's unit into metres")
    v, f = load_mesh_arrays(path, file, place, cache)
    v = v * np.asarray(scale, dtype=float)
    validate_mesh(v, f, path, file, place)
    if sum(1 for s in scale if s < 0) % 2 == 1:
        f = f[:, ::-1]
    return Shape(kind="mesh", origin=origin, vertices=v, faces=np.ascontiguousarray(f), source=str(path),
                 scale=vec3(scale))


def inline_mesh_shape(origin: np.ndarray, vertices: np.ndarray, faces: np.ndarray, file: object,
                      place: str) -> Shape:
    """A mesh Shape from arrays (an MJCF's compiled mesh), after checking them."""
    v, f = np.asarray(vertices, dtype=float).reshape(-1, 3), np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(f) == 0 or not np.all(np.isfinite(v)) or f.min(initial=0) < 0 or f.max(initial=0) >= len(v):
        raise InputError.at(file, place, "mesh has no valid triangles or non-finite vertices", "repair the mesh")
    return Shape(kind="mesh", origin=origin, vertices=v, faces=f, source=place)


def primitive_shape(kind: PrimitiveKind, origin: np.ndarray, size: tuple[float, ...], file: object,
                    place: str) -> Shape:
    """A box/cylinder/sphere Shape after checking its dimensions are finite and positive."""
    if not size or any(not np.isfinite(s) or s <= 0 for s in size):
        raise InputError.at(file, place, f"{kind} dimensions {list(size)} must be finite and > 0",
                            "give positive sizes in metres")
    if max(size) > MAX_EXTENT_M or max(size) < MIN_EXTENT_M:
        raise InputError.at(file, place, f"{kind} dimensions {list(size)} are outside [{MIN_EXTENT_M}, "
                            f"{MAX_EXTENT_M}] m", "give sizes in metres")
    return Shape(kind=kind, origin=origin, size=tuple(float(s) for s in size))


def _round_mesh(radius: float, half: float, axes: tuple[float, float, float], n: int = 16) -> tuple[
        np.ndarray, np.ndarray]:
    """A closed UV mesh, faces wound outward: an ellipsoid (`radius`·`axes`) or, with `half` > 0, a
    capsule (two hemispheres `2·half` apart along z, the equator ring doubled for the cylinder)."""
    rings = 2 * (n // 4)
    ks = list(range(1, rings // 2 + 1)) + list(range(rings // 2 if half > 0 else rings // 2 + 1, rings))
    shifts = [half] * (rings // 2) + [-half] * (len(ks) - rings // 2)
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ax = np.asarray(axes, dtype=float) * radius
    rows = []
    for k, dz in zip(ks, shifts, strict=True):
        t = k * np.pi / rings
        rows.append(np.stack([np.sin(t) * np.cos(phi) * ax[0], np.sin(t) * np.sin(phi) * ax[1],
                              np.full(n, np.cos(t) * ax[2] + dz)], axis=-1))
    v = np.concatenate([[[0.0, 0.0, ax[2] + half]], np.concatenate(rows), [[0.0, 0.0, -ax[2] - half]]])
    m, last = len(rows), len(v) - 1
    faces: list[tuple[int, int, int]] = []
    for k in range(n):
        k1 = (k + 1) % n
        faces.append((0, 1 + k, 1 + k1))
        for r in range(m - 1):
            a, b = 1 + r * n + k, 1 + r * n + k1
            faces += [(a, a + n, b), (b, a + n, b + n)]
        base = 1 + (m - 1) * n
        faces.append((last, base + k1, base + k))
    return v, np.array(faces, dtype=np.int64)


def capsule_shape(origin: np.ndarray, radius: float, length: float, file: object, place: str) -> Shape:
    """A capsule along z (cylinder `length` between hemispheres of `radius`) as a closed mesh."""
    for x, what in ((radius, "radius"), (length, "length")):
        if not np.isfinite(x) or x < 0 or (what == "radius" and x == 0):
            raise InputError.at(file, place, f"capsule {what} {x} must be finite and > 0", "give sizes in metres")
    v, f = _round_mesh(float(radius), 0.5 * float(length), (1.0, 1.0, 1.0))
    return Shape(kind="mesh", origin=origin, vertices=v, faces=f, source=f"capsule r={radius:g} l={length:g}")


def ellipsoid_shape(origin: np.ndarray, semi_axes: tuple[float, ...], file: object, place: str) -> Shape:
    """An ellipsoid with the given semi-axes (m) as a closed mesh."""
    if len(semi_axes) != 3 or any(not np.isfinite(a) or a <= 0 for a in semi_axes):
        raise InputError.at(file, place, f"ellipsoid semi-axes {list(semi_axes)} must be finite and > 0",
                            "give three sizes in metres")
    v, f = _round_mesh(1.0, 0.0, vec3(semi_axes))
    return Shape(kind="mesh", origin=origin, vertices=v, faces=f, source="ellipsoid " + " ".join(
        f"{a:g}" for a in semi_axes))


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
