"""First touch of the hand's collision geometry on a superquadric (issue #11), against hand-computed
geometry: a spherical pad on a flat face, the gripper's box pads on a tilted box, the exact support
point of a superquadric, and the whole-hand clearance rule."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from eegrasp.hand import load_hand
from eegrasp.objects.superquadric import Superquadric
from eegrasp.planner.clearance import link_depths, penetrations
from eegrasp.planner.pad_regions import moving_links, pad_contact_regions
from eegrasp.planner.workspace import fingertip_workspaces, open_configuration
from tests.conftest import PROFILES

JAW = 0.049  # m: each jaw's slide origin from the gripper's centre (profiles/two_finger.yaml)
PAD = 0.004  # m: pad thickness (its inner face 4 mm in front of the jaw)
PAD_Z = 0.095  # m: pad centre height in the palm frame


def rot_z(deg: float) -> np.ndarray:
    """Rotation about palm z."""
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def gripper():
    """The shipped parallel gripper: one slide motor, two box pads 20 × 4 × 30 mm."""
    return load_hand(PROFILES / "two_finger.yaml")


def sphere_gripper(tmp_path: Path, r: float) -> object:
    """The same gripper with spherical pads of radius r centred on each pad frame (the planning frame)."""
    text = (PROFILES / "two_finger.yaml").read_text()
    for side in ("-0.002", "0.002"):
        box = f"        - box: {{size: [0.02, 0.004, 0.03]}}\n          origin: {{xyz: [0.0, {side}, 0.0]}}"
        text = text.replace(box, f"        - sphere: {{radius: {r}}}")
    text = text.replace("offset: [0.0, -0.004, 0.0]", "offset: [0.0, 0.0, 0.0]").replace(
        "offset: [0.0, 0.004, 0.0]", "offset: [0.0, 0.0, 0.0]")
    p = tmp_path / "sphere_gripper.yaml"
    p.write_text(text)
    hand = load_hand(p)
    assert [s.kind for s in hand.collision["left_pad"]] == ["sphere"]
    return hand


@pytest.mark.parametrize("eps", [(1.0, 1.0), (1.0, 0.2), (0.1, 0.1), (0.5, 1.5)])
def test_support_point_is_the_surface_point_with_that_normal(eps):
    """support_point(u): on the surface, u·(x − c) = h(u) (the support function), outward normal = u."""
    rng = np.random.default_rng(7)
    sq = Superquadric([0.03, 0.04, 0.02], eps, [0.01, 0.02, 0.2], rot_z(25.0))
    u = rng.standard_normal((500, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    x = sq.support_point(u)
    np.testing.assert_allclose(np.abs(sq.radial_distance(x)), 0.0, atol=1e-15)
    np.testing.assert_allclose(np.einsum("ij,ij->i", u, x - sq.center), sq.support(u), atol=1e-15)
    assert np.min(np.einsum("ij,ij->i", sq.normals(x), u)) > 1 - 1e-9


def test_spherical_pad_touches_a_flat_face_r_before_its_centre(tmp_path):
    """A pad sphere of radius r closing on the face y = w of a box: it touches when its centre is r
    from the face (motor q = JAW − w − r), at the face point in front of the centre, normal −y —
    while the planning frame (the sphere's centre) would only cross at q = JAW − w."""
    r, w = 0.005, 0.015
    hand = sphere_gripper(tmp_path, r)
    box = Superquadric([0.02, w, 0.02], [0.1, 0.1], [0.0, 0.0, PAD_Z], np.eye(3), "box")
    ws = fingertip_workspaces(hand, 120, 0)
    regions = {reg.finger: reg for reg in pad_contact_regions(hand, ws, box, 0.003)}
    for name, side in (("left", 1.0), ("right", -1.0)):
        reg = regions[name]
        assert reg.qa[0, 0] == pytest.approx(JAW - w - r, abs=1e-9)
        np.testing.assert_allclose(reg.points[0], [0.0, side * w, PAD_Z], atol=1e-9)
        np.testing.assert_allclose(box.normals(reg.points)[0], [0.0, side, 0.0], atol=1e-9)
        assert reg.links == (f"{name}_pad",)
        np.testing.assert_allclose(reg.local_points[0], [0.0, -side * r, 0.0], atol=1e-9)
        assert reg.stroke_at_contact == pytest.approx((JAW - w - r) / 0.047, abs=1e-9)


def test_box_pads_first_touch_a_tilted_box_at_its_rounded_edge(gripper):
    """The box pads' inner faces close on a box turned 10° about z: the box's edge reaches the pad
    face before the face's centre line does. Opening at the touch (pad face to pad face) = 2 h, with
    h the box's extent along y — for ε = 0.1 the dual norm h = ((a sin θ)^p* + (b cos θ)^p*)^(1/p*),
    p* = 20/19 — at x = the edge's position, not at the pad centre."""
    a, b, th = 0.008, 0.015, np.radians(10.0)
    box = Superquadric([a, b, 0.02], [0.1, 0.1], [0.0, 0.0, PAD_Z], rot_z(10.0), "tilted box")
    ps = 20.0 / 19.0
    h = ((a * np.sin(th)) ** ps + (b * np.cos(th)) ** ps) ** (1 / ps)
    # the supporting edge: x_i = a_i sign(v_i) |v_i / h|^(p*−1), v = (a sin θ, b cos θ) (e_y in the box frame)
    v = np.array([a * np.sin(th), b * np.cos(th)])
    edge_obj = np.array([a, b]) * np.sign(v) * np.abs(v / h) ** (ps - 1)
    edge_x = float(rot_z(10.0)[:2, :2][0] @ edge_obj)
    ws = fingertip_workspaces(gripper, 120, 0)
    regions = {reg.finger: reg for reg in pad_contact_regions(gripper, ws, box, 0.003)}
    q = JAW - PAD - h
    for name, side in (("left", 1.0), ("right", -1.0)):
        reg = regions[name]
        assert reg.qa[0, 0] == pytest.approx(q, abs=2e-8)  # the touch is refined to |gap| ≤ 1e-8 m
        opening = 2 * (JAW - reg.qa[0, 0] - PAD)
        assert opening == pytest.approx(2 * h, abs=4e-8)
        # the rounded edge touches along a line over the pad's height: its centre; across the edge the
        # patch (features within touch.PATCH_TOL = 5 µm of the deepest) spreads ~0.1 mm on the fillet
        assert reg.points[0][0] == pytest.approx(side * edge_x, abs=3e-4)
        np.testing.assert_allclose(reg.points[0][1:], [side * h, PAD_Z], atol=1e-6)
        assert reg.local_points[0][1] == pytest.approx(-side * PAD, abs=1e-12)  # on the pad's inner face
    # the frame model (pad-face centre on the surface) would close 0.7 mm further: b/cos θ < h
    assert JAW - PAD - b / np.cos(th) - q > 6e-4


def test_finger_geometry_is_what_its_own_motor_moves(gripper):
    """HERI II's finger_1 moves its three phalanges (not the palm or its passive base); a gripper jaw
    moves its jaw and pad only, not the other jaw on the same motor."""
    heri = load_hand(PROFILES / "heri_ii.yaml")
    assert moving_links(heri, heri.finger("finger_1")) == ("LFP1_1", "LFP1_2", "LFP1_3", "LFP1_3_tip")
    assert moving_links(gripper, gripper.finger("left")) == ("left_jaw", "left_pad")


def test_link_depths_and_the_clearance_verdict(gripper):
    """A box sunk 2 mm into the palm block (top face z = 0.03): the palm is 2 mm deep, the open jaws clear;
    the verdict names the palm; a box 1 mm above the palm is clear."""
    q0 = open_configuration(gripper)
    poses = np.asarray(gripper.fk(q0[None, :]), float)[0]
    sunk = Superquadric([0.01, 0.01, 0.01], [0.1, 0.1], [0.0, 0.0, 0.038], np.eye(3))
    depths = link_depths(gripper, poses, sunk)
    assert depths["palm"] == pytest.approx(0.002, abs=1e-6)
    assert depths["left_pad"] == 0.0 and depths["right_jaw"] == 0.0
    assert [n for n, _ in penetrations(gripper, poses, sunk, 0.0005)] == ["palm"]
    clear = Superquadric([0.01, 0.01, 0.01], [0.1, 0.1], [0.0, 0.0, 0.041], np.eye(3))
    assert penetrations(gripper, poses, clear, 0.0005) == []


@pytest.mark.parametrize("safety", [None, 1.0, 2.0])
def test_spherical_pad_plan_contact_motor_and_force_follow_from_r(tmp_path, safety):
    """The whole plan for the sphere-pad gripper holding a 200 g box by friction: contact at the face
    point in front of each sphere, pre-grasp motor JAW − w − r, each jaw f_n = F·mg/(2μ) and f_z = mg/2,
    slide force 2 f_n (both jaws on one motor), final = pre-grasp + 2 f_n / k, F the friction safety
    factor (the pad model's default 1.25: forces inside μ/1.25; 1: the bare cone). The paper's frame
    model puts the sphere's centre on the face instead: pre-grasp JAW − w, r further."""
    from eegrasp.planner.pipeline import Planner, PlanSettings, PrimitiveColumn

    r, w, m, g = 0.005, 0.015, 0.2, 9.80665
    hand = sphere_gripper(tmp_path, r)
    box = Superquadric([0.02, w, 0.02], [0.1, 0.1], [0.0, 0.0, PAD_Z], np.eye(3), "box")
    prims = [PrimitiveColumn("close", "singleJointMultipleTips_2", ("left", "right"), np.array([0.047]))]
    mu, k = hand.finger("left").friction, float(hand.data.stiffness[0])
    res = Planner(PlanSettings(friction_safety=safety)).plan(hand, box, np.array([0, 0, -m * g, 0, 0, 0]), prims)
    assert res.status == "ok"
    fn = (1.25 if safety is None else safety) * m * g / (2 * mu)
    for c, side in zip(res.contacts, (1.0, -1.0), strict=True):
        np.testing.assert_allclose(c.point, [0.0, side * w, PAD_Z], atol=1e-9)
        np.testing.assert_allclose(c.normal, [0.0, -side, 0.0], atol=1e-9)
        np.testing.assert_allclose(c.force, [0.0, -side * fn, m * g / 2], rtol=1e-7, atol=1e-9)
        assert c.link == f"{'left' if side > 0 else 'right'}_pad"
    assert res.motors["pregrasp"][0] == pytest.approx(JAW - w - r, abs=2e-8)
    assert res.motors["torque"][0] == pytest.approx(2 * fn, rel=1e-7)
    assert res.motors["final"][0] == pytest.approx(JAW - w - r + 2 * fn / k, abs=2e-8)
    frame = Planner(PlanSettings(contact_point="frame")).plan(hand, box, np.array([0, 0, -m * g, 0, 0, 0]), prims)
    assert frame.motors["pregrasp"][0] == pytest.approx(JAW - w, abs=1e-9)


def _cube_hand(kind: str, a: float):
    """A one-link stand-in for a hand (what build_geometry reads): a cube of half side a on link "pad",
    as a primitive box or as a 12-triangle mesh (8 vertices)."""
    from types import SimpleNamespace

    from eegrasp.hand.model import Shape

    if kind == "box":
        shape = Shape("box", np.eye(4), (2 * a, 2 * a, 2 * a))
    else:
        v = np.array([[x, y, z] for x in (-a, a) for y in (-a, a) for z in (-a, a)])
        f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
        shape = Shape("mesh", np.eye(4), (), v, f)
    return SimpleNamespace(collision={"pad": (shape,)}, link_index={"pad": 0})


@pytest.mark.parametrize(("centre", "expected"), [
    # over the top face's centre: the gap is d = 3 mm exactly (a vertex-only model: 4.85 mm, edge midpoints 3.94)
    ((0.0, 0.0, 0.01 + 0.05 + 0.003), 0.003),
    # beyond the edge x = z = a (support point off the top and side faces): √2 u − R
    ((0.01 + 0.052 / 2**0.5, 0.0, 0.01 + 0.052 / 2**0.5), 0.002),
], ids=["face", "edge"])
def test_mesh_cube_first_touch_matches_the_primitive_box(centre, expected):
    """A cube given as a triangle mesh touches a sphere (R = 50 mm) where the primitive box does: at the
    face centre exactly (the hull facet's face feature), beyond an edge within each one's edge sampling
    bound κh²/8 and never early — the face feature must not fire where the support point leaves the polygon."""
    from eegrasp.planner.touch import EDGE_STEP, MESH_STEP, build_geometry, feature_values, touch_at

    a, R = 0.01, 0.05
    ball = Superquadric([R, R, R], [1.0, 1.0], list(centre), np.eye(3), "ball")
    poses = np.eye(4)[None, None]
    got = {}
    for kind in ("box", "mesh"):
        geom = build_geometry(_cube_hand(kind, a), ["pad"])  # type: ignore[arg-type]
        vals, best = feature_values(geom, poses, ball, np.zeros((1, geom.n_shapes)))  # every feature evaluated
        got[kind] = (float(vals[0].min()), touch_at(geom, poses, 0, vals, best, ball))
    for kind, step in (("box", EDGE_STEP), ("mesh", MESH_STEP)):
        h = 2 * a / math.ceil(2 * a / step)  # the edge sample spacing: a sample lies within h/2 of any point
        tol = 1e-9 if expected == 0.003 else h * h / (8 * R) + 1e-9
        assert expected - 1e-9 <= got[kind][0] <= expected + tol, kind
    if expected == 0.003:
        np.testing.assert_allclose(got["mesh"][1].object_point, [0.0, 0.0, a + 0.003], atol=1e-6)
        np.testing.assert_allclose(got["mesh"][1].local_point, [0.0, 0.0, a], atol=1e-6)
        np.testing.assert_allclose(got["mesh"][1].object_point, got["box"][1].object_point, atol=1e-6)


def test_feature_pairs_are_the_masks_nonzero_pairs():
    """_feature_pairs expands (row, shape) pairs to (row, feature) pairs exactly as the mask would."""
    from eegrasp.planner.touch import _feature_pairs

    rng = np.random.default_rng(1)
    shape_of = np.sort(rng.integers(0, 9, 200))
    shape_of = shape_of[shape_of != 4]  # a shape without features of this kind
    count = np.bincount(shape_of, minlength=9)
    live = rng.random((13, 9)) < 0.4
    r, b = np.nonzero(live)
    rows, k = _feature_pairs(r, b, np.cumsum(count) - count, count)
    ref_rows, ref_k = np.nonzero(live[:, shape_of])
    np.testing.assert_array_equal(rows, ref_rows)
    np.testing.assert_array_equal(k, ref_k)
    empty = _feature_pairs(r[:0], b[:0], np.cumsum(count) - count, count)
    assert len(empty[0]) == len(empty[1]) == 0
