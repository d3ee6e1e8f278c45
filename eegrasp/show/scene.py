"""The scene `eegrasp show` draws: typed items on named layers, the hand at named postures, text.

A scene is built from what a hand, plan, search result or simulation report holds (the hand's
collision geometry placed by its own forward kinematics, every other item a value of the
document) and is then drawn by one of two back ends: an interactive page (`show.html`) or a
picture (`show.png`). Both draw exactly these items, so the layers are the same.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

Layer = Literal["hand", "skeleton", "object", "sweeps", "crossings", "contacts", "normals", "cones", "forces",
                "palm", "path"]
LAYERS: tuple[Layer, ...] = ("hand", "skeleton", "object", "sweeps", "crossings", "contacts", "normals", "cones",
                             "forces", "palm", "path")
LAYER_TITLES: dict[Layer, str] = {
    "hand": "hand (collision geometry)", "skeleton": "joints and links", "object": "object (superquadric)",
    "sweeps": "fingertip sweeps", "crossings": "surface crossings", "contacts": "chosen contacts",
    "normals": "inward normals", "cones": "friction pyramids", "forces": "contact forces",
    "palm": "palm frame", "path": "object path (simulation)",
}
RGBA = tuple[float, float, float, float]

# One colour per role, chosen to stay apart in hue (the tests look for them in the pictures).
COLOURS: dict[str, RGBA] = {
    "hand": (0.72, 0.72, 0.70, 0.5),
    "skeleton": (0.35, 0.35, 0.35, 1.0),
    "object": (0.20, 0.45, 0.90, 0.55),
    "crossings": (0.85, 0.15, 0.85, 1.0),
    "contacts": (0.95, 0.05, 0.05, 1.0),
    "normals": (0.05, 0.55, 0.20, 1.0),
    "cones": (1.00, 0.80, 0.10, 0.40),
    "forces": (1.00, 0.50, 0.00, 1.0),
    "path": (0.10, 0.10, 0.10, 1.0),
}
SWEEP_COLOURS: tuple[RGBA, ...] = ((0.55, 0.25, 0.75, 1.0), (0.00, 0.60, 0.60, 1.0), (0.60, 0.45, 0.10, 1.0),
                                   (0.30, 0.30, 0.80, 1.0), (0.60, 0.20, 0.40, 1.0), (0.20, 0.50, 0.20, 1.0))
AXIS_COLOURS: tuple[RGBA, RGBA, RGBA] = ((0.9, 0.1, 0.1, 1.0), (0.1, 0.7, 0.1, 1.0), (0.1, 0.2, 0.9, 1.0))


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh in the palm frame."""

    layer: Layer
    name: str
    vertices: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 3) int
    rgba: RGBA


@dataclass(frozen=True, eq=False)
class Arrows:
    """Arrows from `tails` to `heads` (N, 3), shaft radius `width` in metres."""

    layer: Layer
    name: str
    tails: np.ndarray
    heads: np.ndarray
    rgba: RGBA
    width: float
    labels: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Points:
    """Balls of radius `radius` (m) at points (N, 3)."""

    layer: Layer
    name: str
    points: np.ndarray
    rgba: RGBA
    radius: float
    labels: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Polyline:
    """A connected line through points (N, 3), drawn `width` metres thick."""

    layer: Layer
    name: str
    points: np.ndarray
    rgba: RGBA
    width: float


Item = Mesh | Arrows | Points | Polyline


@dataclass(frozen=True, eq=False)
class HandGeometry:
    """The hand's collision meshes merged into one mesh, at each named posture (same faces)."""

    faces: np.ndarray  # (F, 3)
    vertices: dict[str, np.ndarray]  # posture → (V, 3)
    skeleton: dict[str, np.ndarray]  # posture → (S, 2, 3) parent-to-child link segments
    motors: dict[str, np.ndarray]  # posture → actuator values it was placed at


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything one view shows: static items, the hand at its postures, a title and text lines."""

    title: str
    items: tuple[Item, ...]
    hand: HandGeometry | None
    postures: tuple[str, ...]
    posture: str  # the one shown first
    text: tuple[str, ...]
    legend: tuple[str, ...] = ()
    scale: float = 0.1  # a length for sizing markers (m): the scene's bounding radius
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def hand_mesh(self, posture: str) -> Mesh | None:
        """The hand's merged mesh at `posture` (None when the scene has no hand geometry)."""
        if self.hand is None or len(self.hand.faces) == 0:
            return None
        return Mesh("hand", f"hand ({posture})", self.hand.vertices[posture], self.hand.faces, COLOURS["hand"])

    def skeleton_segments(self, posture: str) -> np.ndarray:
        """(S, 2, 3) link segments at `posture` (empty without a hand)."""
        if self.hand is None:
            return np.zeros((0, 2, 3))
        return self.hand.skeleton[posture]

    def layers(self) -> tuple[Layer, ...]:
        """The layers this scene has something on, in the fixed order of LAYERS."""
        used: set[str] = {it.layer for it in self.items}
        if self.hand is not None:
            used.add("skeleton")
            if len(self.hand.faces):
                used.add("hand")
        return tuple(name for name in LAYERS if name in used)


def bounds(points: list[np.ndarray]) -> tuple[np.ndarray, float]:
    """Centre and radius of the axis-aligned box around point sets (a unit-ish default when empty)."""
    pts = [np.asarray(p, float).reshape(-1, 3) for p in points if np.size(p)]
    if not pts:
        return np.zeros(3), 0.1
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 1e-3)
