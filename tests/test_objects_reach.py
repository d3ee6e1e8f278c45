"""The shipped test objects sit where HERI II's fingertips can grasp them (a check of the data)."""

from __future__ import annotations

import numpy as np
import pytest

from eegrasp.hand import load_hand
from eegrasp.objects import load_object
from eegrasp.planner.closure import ferrari_canny, primitive_wrenches
from tests.conftest import OBJECTS, PROFILES


@pytest.fixture(scope="module")
def sweeps() -> dict[str, np.ndarray]:
    """Each HERI II fingertip's planning point over its full stroke (400 samples, open first)."""
    hand = load_hand(PROFILES / "heri_ii.yaml")
    out = {}
    for f in hand.fingers:
        qa = np.zeros((400, hand.n_actuators))
        for a in f.actuator_ids:
            qa[:, a] = np.linspace(hand.actuator_lower[a], hand.actuator_upper[a], 400)
        out[f.name] = hand.contact_points(qa, f.name)
    return out


def first_contacts(sq, sweeps):
    """First outside→inside crossing of each sweep (linear interpolation) and its inward normal."""
    pts, nrm, names = [], [], []
    for name, p in sweeps.items():
        d = sq.radial_distance(p)
        assert d[0] > 0, f"{name} starts inside {sq.name}"
        hit = np.flatnonzero(d <= 0)
        if len(hit):
            i = hit[0]
            t = d[i - 1] / (d[i - 1] - d[i])
            pt = p[i - 1] + t * (p[i] - p[i - 1])
            pts.append(pt)
            nrm.append(-sq.normals(pt[None])[0])
            names.append(name)
    return np.array(pts), np.array(nrm), names


@pytest.mark.parametrize("name", ["sphere", "cylinder", "box", "ellipsoid"])
def test_every_fingertip_reaches_the_shipped_shapes_in_force_closure(name: str, sweeps) -> None:
    """All four fingertips meet the shape on their way in, and those contacts are in force closure."""
    sq = load_object(OBJECTS / f"{name}.yaml").superquadric
    P, N, names = first_contacts(sq, sweeps)
    assert sorted(names) == ["finger_1", "finger_2", "finger_3", "thumb"]
    c = ferrari_canny(primitive_wrenches(P, N, 0.5, sq.center, sq.max_semi_axis, 8))
    assert c.holds and c.margin > 0.05


def test_paper_objects_reach(sweeps) -> None:
    """The paper's objects: 01 and 02 are reached by the thumb and ≥ 2 fingers; 03 by two fingertips."""
    reached = {n: first_contacts(load_object(OBJECTS / f"{n}.yaml").superquadric, sweeps)[2]
               for n in ("object01", "object02", "object03")}
    assert "thumb" in reached["object01"] and len(reached["object01"]) >= 3
    assert len(reached["object02"]) == 4
    assert sorted(reached["object03"]) == ["finger_2", "thumb"]
