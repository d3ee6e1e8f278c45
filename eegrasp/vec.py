"""Small typed vector values shared by the readers and the simulator (no numpy import at start-up)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import SupportsFloat

Vec3 = tuple[float, float, float]


def vec3(values: Iterable[SupportsFloat]) -> Vec3:
    """Three numbers as a plain float triple (ValueError unless there are exactly three)."""
    x, y, z = (float(v) for v in values)
    return (x, y, z)
