"""Fingertip workspaces and contact regions on the shipped hands, against analytic spheres."""

from __future__ import annotations

import numpy as np
import pytest

from eegrasp.hand import load_hand
from eegrasp.planner.regions import (
    INSIDE,
    OUTSIDE,
    SURFACE,
    classify,
    contact_regions,
    first_contact_order,
    penetrating_links,
    shared_actuator_stops,
    validity_reason,
)
from eegrasp.planner.workspace import fingertip_workspaces, open_configuration
from tests.conftest import PROFILES

GAP = 0.003


@pytest.fixture(scope="module")
def heri():
    """The shipped HERI II profile (palm frame = URDF `world`)."""
    return load_hand(PROFILES / "heri_ii.yaml")


def sphere(c, r):
    """Exact signed distance to a sphere: |p − c| − r."""
    c = np.asarray(c, float)
    return lambda p: np.linalg.norm(np.atleast_2d(p) - c, axis=1) - r


def test_classify_band():
    """Inside below −gap, surface in [−gap, tol], outside above tol."""
    labels = classify(np.array([-0.01, -0.003, -0.001, 0.0, 5e-7, 2e-6]), 0.003)
    assert labels.tolist() == [INSIDE, SURFACE, SURFACE, SURFACE, SURFACE, OUTSIDE]


def test_workspaces_sweep_each_motor_from_open(heri):
    """n evenly spaced motor values over the limits, others open; points = the hand's own FK."""
    ws = fingertip_workspaces(heri, 120, 0)
    assert [w.finger for w in ws] == ["finger_1", "finger_2", "finger_3", "thumb"]
    for w in ws:
        (aid,) = w.actuator_ids
        np.testing.assert_allclose(w.qa[:, aid], np.linspace(heri.actuator_lower[aid], heri.actuator_upper[aid], 120))
        others = [i for i in range(4) if i != aid]
        assert np.all(w.qa[:, others] == 0.0)
        np.testing.assert_allclose(w.points, heri.contact_points(w.qa, w.finger), atol=1e-12)


def test_crossings_are_exact_and_first_from_open(heri):
    """Each region point lies on the sphere to 1e-9 m, and every sample before it is outside."""
    dist = sphere([0.0, 0.0, 0.22], 0.035)
    ws = fingertip_workspaces(heri, 120, 0)
    regions = contact_regions(heri, ws, dist, GAP)
    assert all(not r.empty for r in regions)
    for w, r in zip(ws, regions, strict=True):
        (aid,) = w.actuator_ids
        assert len(r.points) == 1
        assert abs(dist(r.points)[0]) < 1e-9
        np.testing.assert_allclose(heri.contact_points(r.qa, r.finger), r.points, atol=1e-12)
        q_hit = r.qa[0, aid]
        before = w.qa[:, aid] < q_hit
        assert np.all(dist(w.points[before]) > 0)
        # the number of crossings is the number of sign changes of d along the sweep
        d = dist(w.points)
        assert len(r.crossings) == int(np.count_nonzero((d[:-1] > 0) != (d[1:] > 0)))
        assert r.crossings[0].entering and r.crossings[0].q == pytest.approx(q_hit)
        assert r.stroke_at_contact == pytest.approx(q_hit / heri.actuator_upper[aid])


def test_far_side_of_the_object_is_not_a_contact(heri):
    """A finger that passes through the object has an exit crossing too; only the entry is kept."""
    dist = sphere([0.0, 0.0, 0.22], 0.035)
    regions = contact_regions(heri, fingertip_workspaces(heri, 120, 0), dist, GAP)
    through = [r for r in regions if len(r.crossings) >= 2]
    assert through, "some fingertip sweeps through this sphere"
    for r in through:
        assert r.crossings[0].entering and not r.crossings[1].entering
        assert r.crossings[1].q > r.crossings[0].q
        np.testing.assert_allclose(r.points[0], r.crossings[0].point)


def test_coarse_sweep_still_finds_the_crossing(heri):
    """With 8 samples (≈ 19 mm steps, far beyond the 3 mm band) the crossing is still found exactly."""
    dist = sphere([0.0, 0.0, 0.22], 0.035)
    ws = fingertip_workspaces(heri, 8, 0)
    regions = contact_regions(heri, ws, dist, GAP)
    for w, r in zip(ws, regions, strict=True):
        assert not r.empty and abs(dist(r.points)[0]) < 1e-9
        assert np.min(np.linalg.norm(w.points - r.points[0], axis=1)) > 1e-4  # between samples


def test_validity_names_the_missing_finger(heri):
    """No region at all: the thumb is named; only the thumb: it needs a second region."""
    ws = fingertip_workspaces(heri, 120, 0)
    far = contact_regions(heri, ws, sphere([0.0, 0.0, 0.6], 0.03), GAP)
    reason = validity_reason(far, "thumb")
    assert reason is not None and reason.startswith("thumb") and "no contact region" in reason
    thumb_ws = next(w for w in ws if w.finger == "thumb")
    tiny = sphere(thumb_ws.points[60], 0.004)
    only = contact_regions(heri, ws, tiny, GAP)
    assert [r.finger for r in only if not r.empty] == ["thumb"]
    reason = validity_reason(only, "thumb")
    assert reason is not None and "only thumb" in reason
    assert validity_reason(contact_regions(heri, ws, sphere([0.0, 0.0, 0.22], 0.035), GAP), "thumb") is None


def test_first_contact_order_follows_stroke(heri):
    """Fingers are ranked by the fraction of their stroke at first contact."""
    regions = contact_regions(heri, fingertip_workspaces(heri, 120, 0), sphere([0.0, 0.0, 0.22], 0.035), GAP)
    order = first_contact_order(regions)
    strokes = {r.finger: r.stroke_at_contact for r in regions}
    assert sorted(order, key=lambda f: strokes[f]) == list(order)


def test_palm_penetration_is_reported(heri):
    """A sphere sunk into the palm block: base_link is reported, excluded links are not."""
    q0 = open_configuration(heri)
    dist = sphere([0.0, 0.0, 0.13], 0.02)  # palm block top at z = 0.015 + 0.115 = 0.13
    links = dict(penetrating_links(heri, q0, dist, GAP, exclude=set()))
    assert links["base_link"] == pytest.approx(0.02, abs=1e-3)
    assert "base_link" not in dict(penetrating_links(heri, q0, dist, GAP, exclude={"base_link"}))


def test_parallel_jaws_sharing_a_motor_stop_at_the_first_touch():
    """One slide motor: an off-centre box is touched first by one jaw; the other never reaches it."""
    hand = load_hand(PROFILES / "two_finger.yaml")
    dist = sphere([0.0, 0.01, 0.095], 0.015)  # nearer the left jaw (which closes from y = +0.045)
    regions = shared_actuator_stops(hand, contact_regions(hand, fingertip_workspaces(hand, 120, 0), dist, GAP))
    by = {r.finger: r for r in regions}
    assert not by["left"].empty and by["right"].empty
    assert "left touches first" in by["right"].note


def test_multi_actuator_regions_keep_only_points_reached_from_outside():
    """tri_dex: every kept point is in the band and its straight path's midpoint is not deep inside."""
    hand = load_hand(PROFILES / "tri_dex.yaml")
    dist = sphere([0.0, 0.0, 0.075], 0.025)
    ws = fingertip_workspaces(hand, 256, 3)
    regions = contact_regions(hand, ws, dist, GAP)
    q0 = open_configuration(hand)
    assert sum(not r.empty for r in regions) >= 2
    for w, r in zip(ws, regions, strict=True):
        d = dist(r.points)
        assert np.all((d >= -GAP) & (d <= 1e-6))
        mid = q0 + 0.5 * (r.qa - q0)
        assert np.all(dist(hand.contact_points(mid, r.finger)) >= -GAP)
        band = np.count_nonzero(classify(dist(w.points), GAP) == SURFACE)
        assert r.sampled_on_surface == band >= len(r.points)
