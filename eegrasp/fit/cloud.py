"""A validated point cloud in metres, in the palm frame: read, sampled (meshes), checked, transformed.

The checks are the ones a fit needs to be meaningful: enough points, all finite, spread in three
dimensions (not on a line or a plane). Each failure is one `InputError` line (exit 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from eegrasp.errors import InputError
from eegrasp.fit.readers import read_geometry
from eegrasp.fit.sampling import sample_triangles

MIN_POINTS = 20
FLAT = 1e-3  # a principal spread below this fraction of the largest is "no extent"
LENGTH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
MAX_COORD = 1e3  # m from the palm: beyond, a unit or frame mistake (1e160 overflowed the cluster search)
MIN_SPAN = 1e-5  # m: a cloud smaller than 10 µm is a unit mistake (its fitted size rounds to 0)


@dataclass(frozen=True, eq=False)
class Cloud:
    """Points (N,3) in metres in the palm frame, where they came from and how many the file held."""

    points: np.ndarray
    kind: Literal["cloud", "mesh"]
    source: str
    file_count: int  # points (cloud) or triangles (mesh) in the file
    dropped: int = 0  # invalid (NaN/inf) points left out (--drop-invalid)


def load_cloud(
    path: Path,
    unit: str = "m",
    samples: int = 4000,
    seed: int = 0,
    frame: np.ndarray | None = None,
    drop_invalid: bool = False,
) -> Cloud:
    """Read a cloud or mesh (mesh surfaces sampled, seeded), convert to metres, move by `frame`, validate.

    NaN or infinite coordinates are refused, or with `drop_invalid` left out (a depth camera's
    organised cloud marks missing pixels with NaN; a mesh loses the triangles that use them).
    """
    if unit not in LENGTH_UNITS:
        raise InputError.at("--unit", unit, "unknown unit", "use m, cm or mm")
    geo = read_geometry(path)
    pts, faces = geo.points, geo.faces
    finite = np.isfinite(pts).all(axis=1)
    dropped = int(np.count_nonzero(~finite))
    if not drop_invalid:
        _check_finite(path, pts)
    elif faces is not None:
        keep = finite[faces].all(axis=1)
        dropped, faces = int(np.count_nonzero(~keep)), faces[keep]
        if not len(faces):
            raise InputError.at(path, "faces", "every triangle uses an invalid vertex", "give a real mesh")
    else:
        pts = pts[finite]
    count = len(pts)
    if faces is not None:
        count = len(faces)
        try:
            pts = sample_triangles(pts, faces, samples, np.random.default_rng(seed))
        except ValueError:
            raise InputError.at(path, "faces", "every triangle has zero area", "give a real mesh") from None
    pts = pts * LENGTH_UNITS[unit]
    if frame is not None:
        pts = pts @ frame[:3, :3].T + frame[:3, 3]
    check_points(path, pts)
    return Cloud(pts, geo.kind, str(path), count, dropped if drop_invalid else 0)


def _check_finite(path: Path, pts: np.ndarray) -> None:
    """Reject NaN and infinite coordinates, naming the first one."""
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError.at(
            path,
            f"point {i}",
            f"{int(bad.sum())} points have NaN or infinite coordinates",
            "give --drop-invalid to leave them out, or remove them first (e.g. PCL removeNaNFromPointCloud)",
        )


def check_points(src: object, pts: np.ndarray) -> None:
    """Enough points, spread in 3-D: fewer than 20, or all on a line or a plane, is refused."""
    if len(pts) < MIN_POINTS:
        raise InputError.at(
            src,
            None,
            f"{len(pts)} points; a superquadric needs at least {MIN_POINTS}",
            "give a denser cloud of the object",
        )
    far = float(np.max(np.abs(pts)))
    if far > MAX_COORD:
        raise InputError.at(src, None, f"a coordinate is {far:.3g} m from the palm (more than {MAX_COORD:g} m)",
                            "check --unit and --frame: the cloud must be in the palm frame, near the hand")
    span = float(np.max(np.ptp(pts, axis=0)))
    if span < MIN_SPAN:
        raise InputError.at(src, None, f"the cloud spans only {span:.3g} m (less than {MIN_SPAN:g} m)",
                            "check --unit (m, cm or mm): no hand grasps an object this small")
    c = pts - pts.mean(axis=0)
    s = np.linalg.svd(c[:: max(1, len(c) // 20000)], compute_uv=False)
    if s[0] <= 0 or s[1] < FLAT * s[0]:
        raise InputError.at(src, None, "all points lie on a line (or are one point)", "give a cloud of a solid")
    if s[2] < FLAT * s[0]:
        raise InputError.at(
            src,
            None,
            "all points lie on a plane: no depth to fit a solid to",
            "give a cloud that sees the object's depth (two faces or more)",
        )
