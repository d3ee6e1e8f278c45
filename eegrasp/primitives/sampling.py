"""Seeded uniform sampling of actuator configurations and the exhaustive grid (primitives.md §3).

Each stage draws from its own generator `default_rng([seed, stage])`, so changing one stage's
sample count leaves the other stages' samples unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand

STAGES = {"tight": 1, "loose_widened": 2, "loose_distance": 3, "multi": 4}


def stage_rng(seed: int, stage: str) -> np.random.Generator:
    """The generator of one sampling stage."""
    return np.random.default_rng([int(seed), STAGES[stage]])


def uniform(rng: np.random.Generator, lower: np.ndarray, upper: np.ndarray, n: int) -> np.ndarray:
    """(n, na) actuator vectors drawn uniformly in [lower, upper] per column."""
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    return lower + rng.random((int(n), lower.size)) * (upper - lower)


def grid(
    rest: np.ndarray, lower: np.ndarray, upper: np.ndarray, cols: Sequence[int], points: int
) -> np.ndarray:
    """Exhaustive grid over `cols` (`points` per axis, endpoints included), others at rest.

    Rows are in C order (the last listed column varies fastest), so generation order is fixed.
    """
    cols = list(cols)
    rest = np.asarray(rest, dtype=float)
    if not cols:
        return rest[None, :].copy()
    axes = [np.linspace(lower[c], upper[c], int(points)) for c in cols]
    mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(cols))
    out = np.repeat(rest[None, :], len(mesh), axis=0)
    out[:, cols] = mesh
    return out


def widened_limits(hand: Hand, actuators: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """Copy of the actuator limits with `actuators` widened: revolute → [−π, π] (or wider if already wider); prismatic →
    [lower − range, upper + range] (primitives.md §2 PinchLoose (b), §5)."""
    lo = np.array(hand.actuator_lower, dtype=float)
    hi = np.array(hand.actuator_upper, dtype=float)
    idx = hand.actuator_index
    for a in actuators:
        i = idx[a]
        j = hand.joint(a)
        if j.type == "prismatic":
            r = hi[i] - lo[i]
            lo[i], hi[i] = lo[i] - r, hi[i] + r
        else:
            lo[i], hi[i] = min(lo[i], -np.pi), max(hi[i], np.pi)
    return lo, hi
