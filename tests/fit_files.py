"""Writers of every cloud and mesh format `eegrasp fit` reads, for round-trip tests (independent of the readers)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_ply(
    path: Path,
    pts: np.ndarray,
    fmt: str = "ascii",
    faces: np.ndarray | None = None,
    declared: int | None = None,
    extra: bool = False,
) -> None:
    """PLY with x y z (float32, or double for ascii), optional extra property, optional faces."""
    n = len(pts) if declared is None else declared
    head = [
        "ply",
        f"format {fmt} 1.0",
        "comment test",
        f"element vertex {n}",
        "property float x",
        "property float y",
        "property float z",
    ]
    if extra:
        head.append("property uchar red")
    if faces is not None:
        head += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    head.append("end_header")
    hb = ("\n".join(head) + "\n").encode()
    if fmt == "ascii":
        rows = [" ".join(repr(float(v)) for v in p) + (" 7" if extra else "") for p in pts]
        rows += [f"3 {a} {b} {c}" for a, b, c in (faces if faces is not None else [])]
        path.write_bytes(hb + ("\n".join(rows) + "\n").encode())
        return
    bo = "<" if fmt == "binary_little_endian" else ">"
    fields = [("x", bo + "f4"), ("y", bo + "f4"), ("z", bo + "f4")] + ([("r", "u1")] if extra else [])
    rec = np.zeros(len(pts), dtype=fields)
    rec["x"], rec["y"], rec["z"] = pts.T
    body = rec.tobytes()
    if faces is not None:
        fr = np.zeros(len(faces), dtype=[("n", "u1"), ("i", bo + "i4", 3)])
        fr["n"], fr["i"] = 3, faces
        body += fr.tobytes()
    path.write_bytes(hb + body)


def write_pcd(path: Path, pts: np.ndarray, binary: bool = False) -> None:
    """PCD v0.7 with x y z float32 and an rgb field."""
    head = [
        "# .PCD v0.7",
        "VERSION 0.7",
        "FIELDS x y z rgb",
        "SIZE 4 4 4 4",
        "TYPE F F F F",
        "COUNT 1 1 1 1",
        f"WIDTH {len(pts)}",
        "HEIGHT 1",
        "VIEWPOINT 0 0 0 1 0 0 0",
        f"POINTS {len(pts)}",
        f"DATA {'binary' if binary else 'ascii'}",
    ]
    hb = ("\n".join(head) + "\n").encode()
    if binary:
        arr = np.hstack([pts, np.zeros((len(pts), 1))]).astype("<f4")
        path.write_bytes(hb + arr.tobytes())
    else:
        path.write_bytes(hb + ("\n".join(" ".join(repr(float(v)) for v in p) + " 0" for p in pts) + "\n").encode())


def write_stl(path: Path, verts: np.ndarray, faces: np.ndarray, binary: bool = True) -> None:
    """STL, binary or ASCII."""
    tri = verts[faces]
    if binary:
        rec = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        rec["v"] = tri
        path.write_bytes(b"solid binary header".ljust(80, b" ") + np.uint32(len(tri)).tobytes() + rec.tobytes())
        return
    out = ["solid t"]
    for t in tri:
        out += [
            "facet normal 0 0 0",
            "outer loop",
            *(f"vertex {a!r} {b!r} {c!r}" for a, b, c in t.tolist()),
            "endloop",
            "endfacet",
        ]
    path.write_text("\n".join([*out, "endsolid t"]) + "\n")


def write_obj(path: Path, verts: np.ndarray, faces: np.ndarray) -> None:
    """Wavefront OBJ with `f a/b c/d e/f` style indices."""
    lines = [f"v {a!r} {b!r} {c!r}" for a, b, c in verts.tolist()]
    lines += [f"f {a + 1}/1 {b + 1}/1 {c + 1}/1" for a, b, c in faces.tolist()]
    path.write_text("\n".join(lines) + "\n")
