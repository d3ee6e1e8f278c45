"""Point-cloud and mesh readers for `eegrasp fit`: PLY, PCD, XYZ/CSV text, NPY, STL, OBJ.

Every reader is bounded (the file size is checked before anything is read, counts declared in a
header are checked against the bytes that are really there) and every problem is one `InputError`
line naming the file, the place and the fix. Meshes come back as vertices and triangles; `cloud.py`
turns them into points.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from eegrasp.errors import InputError

MAX_BYTES = 512 * 2**20  # 512 MiB: about 40 million binary float points; refuse anything larger
MAX_ITEMS = 50_000_000  # points, vertices or faces declared in a header
MAX_HEADER = 65536
CLOUD_EXT = (".ply", ".pcd", ".xyz", ".csv", ".txt", ".pts", ".npy")
MESH_EXT = (".stl", ".obj")


@dataclass(frozen=True, eq=False)
class Geometry:
    """What a file holds: points (N,3) and, for a mesh, triangles (F,3) indexing them."""

    points: np.ndarray
    faces: np.ndarray | None
    kind: Literal["cloud", "mesh"]


def read_geometry(path: Path) -> Geometry:
    """Read any supported file by its extension (bounded; one-line errors)."""
    ext = path.suffix.lower()
    if ext not in CLOUD_EXT + MESH_EXT:
        raise InputError.at(
            path,
            None,
            f"unknown extension {ext or '(none)'!r}",
            "give a .ply, .pcd, .xyz, .csv, .txt, .pts, .npy cloud or an .stl, .obj mesh",
        )
    data = _read_bounded(path)
    readers = {".ply": _ply, ".pcd": _pcd, ".npy": _npy, ".stl": _stl, ".obj": _obj}
    geo = readers.get(ext, _text)(path, data)
    if geo.faces is not None and len(geo.faces) and (geo.faces.min() < 0 or geo.faces.max() >= len(geo.points)):
        raise InputError.at(path, "faces", "a face refers to a vertex that does not exist", "re-export the mesh")
    return geo


def _read_bounded(path: Path) -> bytes:
    """The file's bytes, refusing a missing path, a directory, an empty or an oversized file first."""
    if not path.exists():
        raise InputError.at(path, None, "file not found", "check the path")
    if path.is_dir():
        raise InputError.at(path, None, "is a directory, not a file", "give the cloud or mesh file")
    if not path.is_file():  # a FIFO blocks, a device never ends
        raise InputError.at(path, None, "is not a regular file (a FIFO, device or socket)", "give a cloud or mesh file")
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise InputError.at(
                path,
                None,
                f"{size} bytes is over the {MAX_BYTES // 2**20} MiB limit",
                "downsample the cloud (e.g. a voxel grid) or crop it to the object",
            )
        with open(path, "rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise InputError.at(path, None, f"cannot read: {exc.strerror or exc}", "check permissions") from None
    if len(data) > MAX_BYTES:
        raise InputError.at(path, None, "over the size limit", "downsample the cloud")
    if not data.strip():
        raise InputError.at(path, None, "empty file", "give a file with points")
    return data


def _count(path: Path, place: str, text: str) -> int:
    """A non-negative count from a header, bounded."""
    try:
        n = int(text)
    except ValueError:
        raise InputError.at(path, place, f"{text!r} is not a count", "fix the header") from None
    if n < 0 or n > MAX_ITEMS:
        raise InputError.at(path, place, f"count {n} is out of range (0…{MAX_ITEMS})", "fix the header")
    return n


def _numbers(path: Path, place: str, text: str) -> np.ndarray:
    """Whitespace/comma separated numbers → 1-D float array (one-line error on junk)."""
    toks = re.split(r"[\s,;]+", text.strip())
    try:
        return np.array([float(t) for t in toks if t], dtype=float)
    except ValueError as exc:
        raise InputError.at(path, place, f"not a number: {exc}", "give plain numbers") from None


# ------------------------------------------------------------------------------------------ PLY
_PLY_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}


@dataclass
class _PlyElement:
    name: str
    count: int
    props: list[tuple[str, str, str | None]]  # (name, type, list-count type or None)


def _ply_header(path: Path, data: bytes) -> tuple[str, list[_PlyElement], int]:
    """Parse a PLY header: format, elements, offset of the body."""
    end = data.find(b"end_header", 0, MAX_HEADER)
    if not data.startswith(b"ply") or end < 0:
        raise InputError.at(path, "header", "not a PLY file (no 'ply' … 'end_header')", "give a valid PLY file")
    nl = data.find(b"\n", end)
    body = nl + 1 if nl >= 0 else len(data)
    lines = data[:end].decode("ascii", errors="replace").splitlines()[1:]
    fmt, elements = "", []
    for i, line in enumerate(lines, start=2):
        w = line.split()
        if not w or w[0] in ("comment", "obj_info"):
            continue
        if w[0] == "format" and len(w) >= 2:
            fmt = w[1]
        elif w[0] == "element" and len(w) == 3:
            elements.append(_PlyElement(w[1], _count(path, f"header line {i}", w[2]), []))
        elif w[0] == "property" and elements and len(w) == 3 and w[1] in _PLY_TYPES:
            elements[-1].props.append((w[2], _PLY_TYPES[w[1]], None))
        elif w[0] == "property" and elements and len(w) == 5 and w[1] == "list" and {w[2], w[3]} <= set(_PLY_TYPES):
            elements[-1].props.append((w[4], _PLY_TYPES[w[3]], _PLY_TYPES[w[2]]))
        else:
            raise InputError.at(path, f"header line {i}", f"cannot read {line.strip()!r}", "fix the PLY header")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise InputError.at(path, "header", f"unknown PLY format {fmt!r}", "use ascii or binary_little_endian")
    return fmt, elements, body


def _ply(path: Path, data: bytes) -> Geometry:
    """PLY: the vertex element's x, y, z; a face element makes it a mesh."""
    fmt, elements, off = _ply_header(path, data)
    names = [e.name for e in elements]
    if "vertex" not in names:
        raise InputError.at(path, "header", "no 'element vertex'", "give a PLY with vertices")
    if fmt == "ascii":
        return _ply_ascii(path, data[off:].decode("ascii", errors="replace"), elements)
    bo = "<" if fmt == "binary_little_endian" else ">"
    pts, faces = None, None
    for el in elements:
        if el.name == "face" and any(p[0] in ("vertex_indices", "vertex_index") for p in el.props):
            faces, off = _ply_binary_faces(path, data, off, el, bo)
            continue
        if any(p[2] is not None for p in el.props):
            raise InputError.at(
                path, f"element {el.name}", "list properties are only read in faces", "save the cloud without them"
            )
        dt = np.dtype([(p[0], bo + p[1]) for p in el.props])
        need = dt.itemsize * el.count
        if off + need > len(data):
            raise InputError.at(
                path,
                f"element {el.name}",
                f"the header declares {el.count} items ({need} bytes) but only {len(data) - off} bytes follow it",
                "the file is truncated: re-export it",
            )
        if el.name == "vertex":
            rec = np.frombuffer(data, dtype=dt, count=el.count, offset=off)
            pts = _xyz_fields(path, rec)
        off += need
    assert pts is not None
    return Geometry(pts, faces, "mesh" if faces is not None and len(faces) else "cloud")


def _xyz_fields(path: Path, rec: np.ndarray) -> np.ndarray:
    """The x, y, z fields of a structured array as (N,3) floats."""
    names = rec.dtype.names or ()
    if not {"x", "y", "z"} <= set(names):
        raise InputError.at(path, "vertex", f"no x, y, z properties (has {', '.join(names)})", "export x y z")
    return np.stack([rec["x"], rec["y"], rec["z"]], axis=1).astype(float)


def _ply_binary_faces(path: Path, data: bytes, off: int, el: _PlyElement, bo: str) -> tuple[np.ndarray, int]:
    """Binary face element (triangles fast; polygons fanned); returns faces and the new offset."""
    if len(el.props) != 1:
        raise InputError.at(path, "element face", "only the vertex_indices list is supported", "re-export")
    _, it, ct = el.props[0]
    assert ct is not None
    cdt, idt = np.dtype(bo + ct), np.dtype(bo + it)
    tri = np.dtype([("n", cdt), ("i", idt, 3)])
    if off + tri.itemsize * el.count <= len(data):
        rec = np.frombuffer(data, dtype=tri, count=el.count, offset=off)
        if np.all(rec["n"] == 3):
            return rec["i"].astype(np.int64), off + tri.itemsize * el.count
    faces: list[list[int]] = []
    for _ in range(el.count):
        if off + cdt.itemsize > len(data):
            raise InputError.at(
                path,
                "element face",
                f"the header declares {el.count} faces but the file ends early",
                "the file is truncated: re-export it",
            )
        n = int(np.frombuffer(data, dtype=cdt, count=1, offset=off)[0])
        off += cdt.itemsize
        if off + n * idt.itemsize > len(data) or n < 3:
            raise InputError.at(path, "element face", "a face is cut off or has fewer than 3 vertices", "re-export")
        idx = np.frombuffer(data, dtype=idt, count=n, offset=off).astype(int).tolist()
        off += n * idt.itemsize
        faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, n - 1)]
    return np.array(faces, dtype=np.int64).reshape(-1, 3), off


def _ply_ascii(path: Path, text: str, elements: list[_PlyElement]) -> Geometry:
    """ASCII PLY body: one line per item, elements in header order."""
    lines = text.splitlines()
    pos, pts, faces = 0, None, None
    for el in elements:
        block = lines[pos : pos + el.count]
        if len(block) < el.count:
            raise InputError.at(
                path,
                f"element {el.name}",
                f"the header declares {el.count} items but only {len(block)} lines follow",
                "the file is truncated: re-export it",
            )
        if el.name == "vertex":
            names = [p[0] for p in el.props]
            if not {"x", "y", "z"} <= set(names) or any(p[2] is not None for p in el.props):
                raise InputError.at(path, "vertex", "needs scalar x, y, z properties", "export x y z")
            vals = _numbers(path, "vertex", " ".join(block)).reshape(el.count, -1) if el.count else np.zeros((0, 3))
            if vals.shape[1] != len(names):
                raise InputError.at(path, "vertex", "lines do not match the properties", "fix the file")
            pts = vals[:, [names.index("x"), names.index("y"), names.index("z")]]
        elif el.name == "face":
            tris: list[list[int]] = []
            for k, line in enumerate(block):
                v = _numbers(path, f"face {k}", line).astype(int).tolist()
                if len(v) < 4 or v[0] != len(v) - 1:
                    raise InputError.at(path, f"face {k}", "count does not match the indices", "fix the file")
                tris += [[v[1], v[j], v[j + 1]] for j in range(2, len(v) - 1)]
            faces = np.array(tris, dtype=np.int64).reshape(-1, 3)
        pos += el.count
    assert pts is not None
    return Geometry(pts, faces, "mesh" if faces is not None and len(faces) else "cloud")


# ------------------------------------------------------------------------------------------ PCD
_PCD_TYPES = {
    ("F", 4): "f4",
    ("F", 8): "f8",
    ("I", 1): "i1",
    ("I", 2): "i2",
    ("I", 4): "i4",
    ("I", 8): "i8",
    ("U", 1): "u1",
    ("U", 2): "u2",
    ("U", 4): "u4",
    ("U", 8): "u8",
}


def _pcd(path: Path, data: bytes) -> Geometry:
    """PCD (PCL) v0.7: DATA ascii or binary (binary_compressed is refused with a fix)."""
    head: dict[str, list[str]] = {}
    off = 0
    while off < min(len(data), MAX_HEADER):
        nl = data.find(b"\n", off)
        line = data[off : nl if nl >= 0 else len(data)].decode("ascii", errors="replace").strip()
        off = nl + 1 if nl >= 0 else len(data)
        if not line or line.startswith("#"):
            continue
        key, *vals = line.split()
        head[key.upper()] = vals
        if key.upper() == "DATA":
            break
    for k in ("FIELDS", "SIZE", "TYPE", "POINTS", "DATA"):
        if k not in head:
            raise InputError.at(path, "header", f"no {k} line", "give a PCD v0.7 file")
    fields, sizes, types = head["FIELDS"], head["SIZE"], head["TYPE"]
    counts = head.get("COUNT", ["1"] * len(fields))
    n = _count(path, "POINTS", (head["POINTS"] or ["x"])[0])
    if not (len(fields) == len(sizes) == len(types) == len(counts)) or not {"x", "y", "z"} <= set(fields):
        raise InputError.at(path, "FIELDS", "needs x y z with one SIZE, TYPE and COUNT each", "fix the header")
    mode = (head["DATA"] or [""])[0].lower()
    if mode == "ascii":
        cols = sum(_count(path, "COUNT", c) for c in counts)
        lines = data[off:].decode("ascii", errors="replace").splitlines()[:n]
        arr = _numbers(path, "data", " ".join(lines)) if n else np.zeros(0)
        if arr.size != n * cols:
            raise InputError.at(
                path,
                "data",
                f"POINTS says {n} points of {cols} values but the data holds {arr.size} values",
                "fix POINTS or the data",
            )
        arr = arr.reshape(n, cols)
        starts = np.cumsum([0] + [int(c) for c in counts])
        return Geometry(arr[:, [starts[fields.index(c)] for c in "xyz"]], None, "cloud")
    if mode != "binary":
        raise InputError.at(
            path, "DATA", f"DATA {mode} is not supported", "save it as binary or ascii (pcl_convert_pcd_ascii_binary)"
        )
    try:
        dt = np.dtype(
            [
                (f, "<" + _PCD_TYPES[(t, int(s))], (int(c),))
                for f, s, t, c in zip(fields, sizes, types, counts, strict=True)
            ]
        )
    except (KeyError, ValueError):
        raise InputError.at(path, "TYPE/SIZE", "unknown type/size pair", "use F 4, F 8, I or U types") from None
    if off + dt.itemsize * n > len(data):
        raise InputError.at(
            path,
            "POINTS",
            f"the header declares {n} points ({dt.itemsize * n} bytes) but only {len(data) - off} bytes follow it",
            "the file is truncated: re-export it",
        )
    rec = np.frombuffer(data, dtype=dt, count=n, offset=off)
    return Geometry(np.stack([rec[c][:, 0] for c in "xyz"], axis=1).astype(float), None, "cloud")


# ------------------------------------------------------------------------------------- XYZ / CSV
def _text(path: Path, data: bytes) -> Geometry:
    """Text: one point per line, x y z first (space, comma or semicolon separated); '#' comments, one header line."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError.at(path, None, "not UTF-8 text", "give a text file of x y z lines") from None
    rows: list[list[float]] = []
    for i, line in enumerate(text.splitlines(), start=1):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        toks = [t for t in re.split(r"[\s,;]+", s) if t]
        try:
            vals = [float(t) for t in toks[:3]]
        except ValueError:
            if not rows and i <= 2:
                continue  # a header line such as "x,y,z"
            raise InputError.at(path, f"line {i}", f"{s[:40]!r} is not three numbers", "write x y z per line") from None
        if len(vals) < 3:
            raise InputError.at(path, f"line {i}", f"{len(vals)} values, need x y z", "write x y z per line")
        rows.append(vals)
    return Geometry(np.array(rows, dtype=float).reshape(-1, 3), None, "cloud")


def _npy(path: Path, data: bytes) -> Geometry:
    """NPY of shape (N,3), any real dtype; no pickles."""
    import io

    try:
        arr = np.load(io.BytesIO(data), allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise InputError.at(path, None, f"not a readable .npy array: {exc}", "save with numpy.save(points)") from None
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.dtype.kind not in "fiu":
        raise InputError.at(
            path,
            None,
            f"array of shape {arr.shape} and dtype {arr.dtype}, need (N, 3) numbers",
            "save an (N, 3) float array",
        )
    return Geometry(arr.astype(float), None, "cloud")


# ------------------------------------------------------------------------------------- STL / OBJ
def _stl(path: Path, data: bytes) -> Geometry:
    """Binary STL (size checked against its triangle count) or ASCII STL."""
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0]) if len(data) >= 84 else -1
    ascii_like = data.lstrip()[:5].lower() == b"solid" and b"\0" not in data[:4096]
    if not ascii_like or 84 + 50 * count == len(data):
        if 84 + 50 * count != len(data):
            raise InputError.at(
                path,
                "header",
                f"declares {max(count, 0)} triangles ({84 + 50 * max(count, 0)} "
                f"bytes) but the file has {len(data)} bytes",
                "the file is truncated: re-export it",
            )
        rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
        tris = np.frombuffer(data, dtype=rec, count=count, offset=84)["v"].astype(float)
    else:
        text = data.decode("ascii", errors="replace")
        nums = [ln.split()[1:4] for ln in text.splitlines() if ln.strip().lower().startswith("vertex")]
        if not nums or len(nums) % 3 or any(len(v) != 3 for v in nums):
            raise InputError.at(path, None, "ASCII STL without complete facets", "re-export the mesh")
        try:
            tris = np.array(nums, dtype=float).reshape(-1, 3, 3)
        except ValueError:
            raise InputError.at(path, None, "a vertex line is not three numbers", "re-export the mesh") from None
    return Geometry(tris.reshape(-1, 3), np.arange(len(tris) * 3, dtype=np.int64).reshape(-1, 3), "mesh")


def _obj(path: Path, data: bytes) -> Geometry:
    """Wavefront OBJ: `v x y z` and `f a b c …` (a/b/c forms, negative indices), polygons fanned."""
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    for i, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), start=1):
        w = line.split()
        if not w:
            continue
        try:
            if w[0] == "v":
                verts.append([float(t) for t in w[1:4]])
                if len(verts[-1]) != 3:
                    raise ValueError
            elif w[0] == "f":
                idx = [int(t.split("/")[0]) for t in w[1:]]
                idx = [k - 1 if k > 0 else len(verts) + k for k in idx]
                if len(idx) < 3:
                    raise ValueError
                faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
        except ValueError:
            raise InputError.at(path, f"line {i}", f"cannot read {line.strip()[:40]!r}", "fix the OBJ file") from None
    pts = np.array(verts, dtype=float).reshape(-1, 3)
    f = np.array(faces, dtype=np.int64).reshape(-1, 3)
    return Geometry(pts, f if len(f) else None, "mesh" if len(f) else "cloud")
