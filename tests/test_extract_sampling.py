"""Sampling machinery: the exhaustive grid, widened limits, per-stage seeded generators, bounds."""

from __future__ import annotations

import math

import numpy as np

from eegrasp.primitives.rules import bounds
from eegrasp.primitives.sampling import grid, stage_rng, uniform, widened_limits
from tests.conftest import PROFILES


def test_grid_endpoints_order_and_rest() -> None:
    """31 points per axis with both endpoints; last listed column fastest; other columns at rest."""
    rest = np.array([0.1, 0.2, 0.3])
    lo, hi = np.array([0.0, -1.0, -2.0]), np.array([1.0, 1.0, 2.0])
    G = grid(rest, lo, hi, [0, 2], 31)
    assert G.shape == (961, 3)
    assert np.all(G[:, 1] == 0.2)
    assert G[0, 0] == 0.0 and G[-1, 0] == 1.0 and G[0, 2] == -2.0 and G[-1, 2] == 2.0
    assert G[1, 0] == 0.0 and G[1, 2] == -2.0 + 4.0 / 30  # column 2 varies fastest
    assert len({tuple(r) for r in G}) == 961


def test_uniform_within_limits_and_stage_streams() -> None:
    """Samples stay inside the limits; each stage has its own reproducible stream."""
    lo, hi = np.array([0.0, -0.7]), np.array([0.9, 0.0])
    a = uniform(stage_rng(0, "tight"), lo, hi, 1000)
    assert np.all(a >= lo) and np.all(a <= hi)
    assert np.array_equal(a, uniform(stage_rng(0, "tight"), lo, hi, 1000))
    assert not np.array_equal(a, uniform(stage_rng(0, "multi"), lo, hi, 1000))
    assert not np.array_equal(a, uniform(stage_rng(1, "tight"), lo, hi, 1000))
    # a longer draw starts with the same rows: changing a count does not reshuffle the others
    assert np.array_equal(a, uniform(stage_rng(0, "tight"), lo, hi, 2000)[:1000])


def test_widened_limits_prismatic_and_revolute() -> None:
    """Prismatic [lower − range, upper + range]; revolute [−π, π]; other joints untouched."""
    from eegrasp.hand import load_hand

    grip = load_hand(PROFILES / "two_finger.yaml")
    lo, hi = widened_limits(grip, ["left_slide"])
    assert lo[0] == -0.047 and hi[0] == 0.094
    heri = load_hand(PROFILES / "heri_ii.yaml")
    lo, hi = widened_limits(heri, ["motor_thumb"])
    i = heri.actuator_index["motor_thumb"]
    assert lo[i] == -math.pi and hi[i] == math.pi
    others = [k for k in range(heri.n_actuators) if k != i]
    assert np.array_equal(lo[others], heri.actuator_lower[others])
    assert np.array_equal(hi[others], heri.actuator_upper[others])


def test_bigger_smaller_rule() -> None:
    """bigger = bound of larger magnitude, ties → lower; smaller = the other bound."""
    from types import SimpleNamespace

    h = SimpleNamespace(actuator_lower=np.array([0.0, -0.7, -1.0, -0.5]),
                        actuator_upper=np.array([0.9, 0.0, 1.0, 2.0]))
    big, small = bounds(h)
    assert big.tolist() == [0.9, -0.7, -1.0, 2.0]
    assert small.tolist() == [0.0, 0.0, 1.0, -0.5]
