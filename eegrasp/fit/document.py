"""The object YAML `eegrasp fit` writes: the reader's structured form, the fit's quality in comments.

The document uses only fields `eegrasp.objects.load_object` knows (docs/objects.md), so `plan` and
`search` read it unchanged; the figures of the fit ride along as comments and in `description`.
Numbers are written with fixed decimals, so the same fit gives the same bytes.
"""

from __future__ import annotations

import re
import warnings

import numpy as np

from eegrasp.fit.quality import FitQuality
from eegrasp.objects.superquadric import Superquadric


def object_name(stem: str) -> str:
    """A tidy object name from a file stem."""
    name = re.sub(r"[^A-Za-z0-9_.-]+", "_", stem).strip("_")
    return name or "object"


def _fmt(values: np.ndarray, decimals: int) -> str:
    """A YAML flow list with fixed decimals (−0 written as 0)."""
    return (
        "["
        + ", ".join(
            f"{v:.{decimals}f}".replace("-0." + "0" * decimals, "0." + "0" * decimals)
            for v in np.asarray(values, dtype=float)
        )
        + "]"
    )


def zyz_degrees(R: np.ndarray) -> np.ndarray:
    """Intrinsic ZYZ angles (deg) reproducing R (any of them at the gimbal lock)."""
    from scipy.spatial.transform import Rotation

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gimbal lock: scipy warns, the angles still reproduce R
        return Rotation.from_matrix(R).as_euler("ZYZ", degrees=True)


def quality_lines(q: FitQuality) -> list[str]:
    """The quality figures as short human lines (stderr and the file's comments)."""
    lines = [
        f"rms {1e3 * q.rms:.3f} mm, p95 {1e3 * q.p95:.3f} mm (distance of the inliers to the surface)",
        f"inliers {100 * q.inlier_fraction:.1f} % of {q.points} points, surface covered {100 * q.coverage:.0f} %, "
        f"{q.iterations} EM iterations, {q.switches} similarity switches",
    ]
    return lines + [f"warning: {w}" for w in q.warnings]


def object_yaml(sq: Superquadric, name: str, source: str, q: FitQuality, mass: float | None) -> str:
    """The object document for a fitted superquadric in the palm frame."""
    euler = zyz_degrees(sq.rotation)
    head = [f"# eegrasp fit: superquadric recovered from {source}", *(f"# {line}" for line in quality_lines(q))]
    desc = (
        f"fitted by eegrasp fit from {source}: rms {1e3 * q.rms:.3f} mm, p95 {1e3 * q.p95:.3f} mm, "
        f"inliers {100 * q.inlier_fraction:.1f} %, coverage {100 * q.coverage:.0f} %"
    )
    body = [
        f"name: {name}",
        f"description: {_quote(desc)}",
        "superquadric:",
        f"  size: {_fmt(sq.a * 1e3, 4)}",
        f"  exponents: {_fmt(sq.eps, 5)}",
        "  unit: mm",
        "pose:",
        f"  position: {_fmt(sq.position, 6)}",
        "  unit: m",
        f"  rotation: {{euler: {_fmt(euler, 5)}, unit: deg, convention: zyz}}",
    ]
    if mass is not None:
        body.append(f"mass: {mass:.6g}")
    return "\n".join(head + body) + "\n"


def _quote(text: str) -> str:
    """A double-quoted YAML scalar."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
