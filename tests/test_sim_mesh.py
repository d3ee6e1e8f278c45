"""Superquadric mesh and volume for the simulated object: closed forms and the surface equation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eegrasp.sim.sqmesh import mesh_volume, superquadric_mesh, superquadric_volume


def test_volume_closed_form_matches_known_values() -> None:
    """Ellipsoid 4/3·π·abc, cube limit 8abc, the paper's object 01 (planner.md: 1.72996e-4 m³)."""
    assert superquadric_volume([1, 2, 3], [1, 1]) == pytest.approx(4 / 3 * math.pi * 6, rel=1e-12)
    assert superquadric_volume([1, 1, 1], [1e-3, 1e-3]) == pytest.approx(8.0, rel=1e-4)
    assert superquadric_volume([0.0325, 0.0375, 0.027], [1.0, 0.2]) == pytest.approx(1.72996e-4, rel=1e-5)


@pytest.mark.parametrize("eps", [(1.0, 0.2), (1.0, 1.0), (0.1, 0.1), (0.5, 1.5)])
def test_mesh_is_closed_outward_and_on_the_surface(eps: tuple[float, float]) -> None:
    """Positive signed volume near the closed form; every vertex satisfies F = 1."""
    a = np.array([0.0325, 0.0375, 0.027])
    V, F = superquadric_mesh(a, eps, 40, 80)
    vol = mesh_volume(V, F)
    exact = superquadric_volume(a, eps)
    assert 0 < vol <= exact * (1 + 1e-9)
    assert vol == pytest.approx(exact, rel=0.01)
    e1, e2 = eps
    x, y, z = np.abs(V / a).T
    Fv = (x ** (2 / e2) + y ** (2 / e2)) ** (e2 / e1) + z ** (2 / e1)
    assert np.allclose(Fv, 1.0, atol=1e-9)
    edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)  # watertight: every edge shared by exactly two triangles


def test_mesh_is_deterministic() -> None:
    """Same parameters, same bytes."""
    V1, F1 = superquadric_mesh([0.02, 0.02, 0.03], [0.3, 0.7])
    V2, F2 = superquadric_mesh([0.02, 0.02, 0.03], [0.3, 0.7])
    assert V1.tobytes() == V2.tobytes() and F1.tobytes() == F2.tobytes()


@settings(max_examples=40, deadline=None)
@given(
    a=st.tuples(*[st.floats(0.005, 0.1)] * 3),
    e1=st.floats(0.1, 2.0),
    e2=st.floats(0.1, 2.0),
    k=st.floats(0.2, 5.0),
)
def test_mesh_volume_bounds_and_scaling(a: tuple[float, float, float], e1: float, e2: float, k: float) -> None:
    """The inscribed mesh never exceeds the closed-form volume, stays within 5 % of it (worst on a
    20 × 20 grid of ε: 0.7 %), and scales as k³."""
    V, F = superquadric_mesh(a, (e1, e2))
    vol, exact = mesh_volume(V, F), superquadric_volume(a, (e1, e2))
    assert 0.95 * exact <= vol <= exact * (1 + 1e-9)
    Vk, Fk = superquadric_mesh([k * x for x in a], (e1, e2))
    assert mesh_volume(Vk, Fk) == pytest.approx(k**3 * vol, rel=1e-9)
