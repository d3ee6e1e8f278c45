"""Fixed cameras (`--view front|side|top|iso`) as pinhole models: where each palm-frame point lands."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

View = Literal["front", "side", "top", "iso"]
VIEWS: tuple[View, ...] = ("front", "side", "top", "iso")
FOVY_DEG = 35.0
# direction from the scene centre to the camera, and the image's up direction, in the palm frame
_DIRECTIONS: dict[View, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "front": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    "side": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    "iso": ((1.0, -1.0, 0.8), (0.0, 0.0, 1.0)),
}


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: position, axes (rows x right, y up, z backwards: it looks along −z), vertical fov."""

    position: np.ndarray
    axes: np.ndarray  # (3, 3) rows: x, y, z of the camera in the palm frame
    fovy_deg: float
    width: int
    height: int

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates (N, 2) (column, row from the top-left) of palm-frame points (N, 3)."""
        c = (np.atleast_2d(points) - self.position) @ self.axes.T
        f = (self.height / 2) / math.tan(math.radians(self.fovy_deg) / 2)
        depth = -c[:, 2]
        return np.c_[self.width / 2 + f * c[:, 0] / depth, self.height / 2 - f * c[:, 1] / depth]


def camera_for(view: View, centre: np.ndarray, radius: float, width: int, height: int) -> Camera:
    """A camera looking at a sphere (centre, radius) from `view`, framing it with a small margin."""
    d, up = (np.asarray(v, float) for v in _DIRECTIONS[view])
    z = d / np.linalg.norm(d)
    x = np.cross(up, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    half_v = math.radians(FOVY_DEG) / 2
    half_h = math.atan(math.tan(half_v) * width / height)
    dist = 1.08 * radius / math.sin(min(half_v, half_h))
    return Camera(np.asarray(centre, float) + dist * z, np.vstack([x, y, z]), FOVY_DEG, width, height)
