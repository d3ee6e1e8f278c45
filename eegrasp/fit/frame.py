"""The input → palm transform of `eegrasp fit --frame`: a pose string or a 4×4 matrix file."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from eegrasp.errors import InputError

MAX_FRAME_BYTES = 4096


def parse_frame(text: str) -> np.ndarray:
    """`"px,py,pz,φ,θ,ψ[,convention]"` (m, deg; zyz default) or a file holding a 4×4 matrix → (4,4)."""
    path = Path(text)
    if path.suffix.lower() in (".txt", ".csv", ".npy", ".mat", ".tf") or path.is_file():
        return _matrix_file(path)
    from eegrasp.objects.io import parse_pose

    pose = parse_pose(text, place="--frame")
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = pose.rotation, pose.position
    return T


def _matrix_file(path: Path) -> np.ndarray:
    """A 4×4 homogeneous matrix (16 numbers, metres) from a small text or .npy file, checked to be rigid."""
    if not path.is_file():
        raise InputError.at(path, "--frame", "matrix file not found", "give a 4×4 matrix file or a pose string")
    if path.stat().st_size > MAX_FRAME_BYTES:
        raise InputError.at(path, "--frame", "too large for a 4×4 matrix", "give 16 numbers")
    if path.suffix.lower() == ".npy":
        import io

        try:
            M = np.load(io.BytesIO(path.read_bytes()), allow_pickle=False).astype(float)
        except (ValueError, OSError, TypeError) as exc:
            raise InputError.at(path, "--frame", f"not a numeric .npy: {exc}", "save a 4×4 float array") from None
    else:
        import re

        toks = [t for t in re.split(r"[\s,;\[\]]+", path.read_text(errors="replace")) if t]
        try:
            M = np.array([float(t) for t in toks])
        except ValueError:
            raise InputError.at(path, "--frame", "not a list of numbers", "write 4 lines of 4 numbers") from None
    if M.size != 16:
        raise InputError.at(path, "--frame", f"{M.size} numbers, need 16 (a 4×4 matrix)", "write 4 lines of 4 numbers")
    M = M.reshape(4, 4)
    if not np.all(np.isfinite(M)):
        raise InputError.at(path, "--frame", "NaN or infinite entries", "give finite numbers")
    if not np.allclose(M[3], [0, 0, 0, 1], atol=1e-9):
        raise InputError.at(path, "--frame", f"last row {M[3].tolist()} is not [0, 0, 0, 1]", "give a rigid transform")
    R = M[:3, :3]
    err = float(np.abs(R.T @ R - np.eye(3)).max())
    if err > 1e-6 or np.linalg.det(R) <= 0:
        what = "a reflection" if np.linalg.det(R) < 0 else f"not orthonormal (error {err:.2g})"
        raise InputError.at(
            path,
            "--frame",
            f"the 3×3 block is not a rotation: {what}",
            "give a proper rotation (orthonormal, determinant +1) with the translation in metres",
        )
    return M
