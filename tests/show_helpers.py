"""Shared helpers of the `eegrasp show` tests: plans made once, PNG camera projection, colour masks."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tests.conftest import OBJECTS, REPO, run_cli

OBJECT_RGB = (51, 115, 230)  # the object colour (scene.COLOURS["object"]) in 0–255
CONTACT_RGB = (242, 13, 13)


def make_plan(out: Path, obj: str = "object01.yaml", *extra: str) -> Path:
    """`eegrasp plan profiles/heri_ii.yaml objects/OBJ -o out` (profile path relative to the repo)."""
    r = run_cli("plan", "profiles/heri_ii.yaml", str(OBJECTS / obj), "-o", str(out), "--no-timing", *extra, cwd=REPO)
    assert r.returncode == 0, r.stderr
    return out


def png_camera(path: Path) -> dict:
    """The camera JSON `eegrasp show` stores in its PNG."""
    from PIL import Image

    with Image.open(path) as im:
        return json.loads(im.text["eegrasp:camera"])


def project(cam: dict, points: np.ndarray) -> np.ndarray:
    """Pixel (column, row) of palm-frame points by the pinhole model, written here from the camera's stated
    position, axes and vertical field of view (independent of the renderer's code)."""
    R = np.asarray(cam["axes"], float)
    c = (np.atleast_2d(points) - np.asarray(cam["position"], float)) @ R.T
    left, top, w, h = cam["viewport"]
    f = (h / 2) / np.tan(np.radians(cam["fovy_deg"]) / 2)
    return np.c_[left + w / 2 + f * c[:, 0] / -c[:, 2], top + h / 2 - f * c[:, 1] / -c[:, 2]]


def hue_mask(img: np.ndarray, kind: str) -> np.ndarray:
    """Pixels of the object's blue or the contacts' red (shading changes brightness, not the dominance)."""
    r, g, b = (img[..., i].astype(int) for i in range(3))
    if kind == "object":
        return (b > r + 50) & (b > g + 25)
    if kind == "contact":
        return (r > 140) & (r > g + 90) & (r > b + 90)
    raise ValueError(kind)


def load_rgb(path: Path) -> np.ndarray:
    """A PNG as an (H, W, 3) uint8 array."""
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))
