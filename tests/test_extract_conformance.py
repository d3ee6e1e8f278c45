"""§6 conformance of `extract_primitives` on the ROSEE reference hands, plus ROSEE's own suite properties.

Expectations are the hand-checked values of ../shared/design/primitives.md §6 (not values produced
by this code): joint values of the kinematic primitives, which pinch keys exist, state counts.
"""

from __future__ import annotations

import itertools
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROSEE, ROSEE_CONFIGS, rosee_or_skip

pytestmark = pytest.mark.shared


@cache
def _hand(name: str, collision: bool = True):
    from eegrasp.hand import load_hand

    rosee_or_skip()
    return load_hand(ROSEE_CONFIGS / "urdf" / f"{name}.urdf", packages={"end_effector": ROSEE}, collision=collision)


@cache
def _extract(name: str, seed: int = 0):
    from eegrasp.primitives import ExtractSettings, extract_primitives

    return extract_primitives(_hand(name), ExtractSettings(seed=seed))


def _values(pset, p) -> dict[str, float]:
    """Non-rest actuator values of the first state (rest is 0 on these hands)."""
    return {a: float(v) for a, v in zip(pset.actuators, p.vector, strict=True) if v != 0.0}


def _types(pset) -> set[str]:
    return {p.type for p in pset.available}


def test_test_ee(rosee: Path) -> None:
    """test_ee: 3 fingers (finger_4 dropped), Trig/TipFlex/FingFlex ×3, nothing else, a no-collision hint."""
    hand = _hand("test_ee")
    assert [(f.name, f.tip) for f in hand.fingers] == [
        ("finger_1", "left_fingertip"), ("finger_2", "right_fingertip1"), ("finger_3", "right_fingertip2")]
    assert hand.n_actuators == 6
    ps = _extract("test_ee")
    assert _types(ps) == {"trig", "tipFlex", "fingFlex"}
    trig = {p.fingers: _values(ps, p) for p in ps.of_type("trig")}
    assert trig == {
        ("finger_1",): {"base_to_left_finger": 0.7, "left_finger_to_left_fingertip": 0.9},
        ("finger_2",): {"base_to_right_finger1": -0.7, "right_finger1_to_right_fingertip1": -0.9},
        ("finger_3",): {"base_to_right_finger2": -0.7, "right_finger2_to_right_fingertip2": -0.9},
    }
    tip = {p.fingers: _values(ps, p) for p in ps.of_type("tipFlex")}
    assert tip == {("finger_1",): {"left_finger_to_left_fingertip": 0.9},
                   ("finger_2",): {"right_finger1_to_right_fingertip1": -0.9},
                   ("finger_3",): {"right_finger2_to_right_fingertip2": -0.9}}
    fing = {p.fingers: _values(ps, p) for p in ps.of_type("fingFlex")}
    assert fing == {("finger_1",): {"base_to_left_finger": 0.7}, ("finger_2",): {"base_to_right_finger1": -0.7},
                    ("finger_3",): {"base_to_right_finger2": -0.7}}
    assert any("no tip collisions" in w for w in ps.warnings)


def test_two_finger(rosee: Path) -> None:
    """two_finger: Trig/TipFlex/FingFlex ×2 and PinchTight [finger_1, finger_2] with 3 states."""
    ps = _extract("two_finger")
    assert _types(ps) == {"trig", "tipFlex", "fingFlex", "pinchTight"}
    trig = {p.fingers: _values(ps, p) for p in ps.of_type("trig")}
    assert trig == {("finger_1",): {"base_to_left_finger": 0.7, "left_finger_to_left_fingertip": 0.9},
                    ("finger_2",): {"base_to_right_finger": -0.7, "right_finger_to_right_fingertip": -0.9}}
    assert {p.fingers: _values(ps, p) for p in ps.of_type("tipFlex")} == {
        ("finger_1",): {"left_finger_to_left_fingertip": 0.9}, ("finger_2",): {"right_finger_to_right_fingertip": -0.9}}
    assert {p.fingers: _values(ps, p) for p in ps.of_type("fingFlex")} == {
        ("finger_1",): {"base_to_left_finger": 0.7}, ("finger_2",): {"base_to_right_finger": -0.7}}
    (pt,) = ps.of_type("pinchTight")
    assert pt.key == ("finger_1", "finger_2") and len(pt.states) == 3
    assert set(pt.joints_involved) == set(ps.actuators)


def test_two_finger_collision_rate(rosee: Path) -> None:
    """≈ 6.7 % of uniform two_finger samples make the tips collide (design §6)."""
    from eegrasp.primitives.extract import ExtractContext, ExtractSettings, pair_hits
    from eegrasp.primitives.sampling import uniform

    ctx = ExtractContext(_hand("two_finger"), ExtractSettings(), None)
    Q = uniform(np.random.default_rng(123), ctx.lo, ctx.hi, 6000)
    hits = pair_hits(ctx, ctx.tip_poses(Q), [(0, 1)], depth=False)[(0, 1)]
    assert 0.058 < len(hits) / len(Q) < 0.076


def test_two_finger_mimic(rosee: Path) -> None:
    """two_finger_mimic: SJMT_2 (0.5 / 0) and PinchLoose with the grid endpoint best at 0.77367 m."""
    hand = _hand("two_finger_mimic")
    assert hand.actuators == ("base_to_left_finger",)
    ps = _extract("two_finger_mimic")
    assert _types(ps) == {"singleJointMultipleTips_2", "pinchLoose"}
    (sj,) = ps.of_type("singleJointMultipleTips_2")
    assert sj.key == "base_to_left_finger" and sj.fingers == ("finger_1", "finger_2")
    assert [float(s.positions[0]) for s in sj.states] == [0.5, 0.0]
    (pl,) = ps.of_type("pinchLoose")
    assert pl.key == ("finger_1", "finger_2") and len(pl.states) == 3
    assert float(pl.states[0].positions[0]) == 0.5
    assert pl.states[0].optional["distance"] == pytest.approx(0.7736735356642443, abs=1e-9)


def test_two_finger_mimic_reference_distances(rosee: Path) -> None:
    """Tip-origin distances 1.4000 m at x = 0 and 1.1153 m at x = 0.25 (design §6 reference)."""
    hand = _hand("two_finger_mimic")
    poses = hand.fk(np.array([[0.0], [0.25], [0.5]]))
    a, b = (hand.link_index[f.tip] for f in hand.fingers)
    d = np.linalg.norm(poses[:, a, :3, 3] - poses[:, b, :3, 3], axis=1)
    assert d == pytest.approx([1.4, 1.1153, 0.77367], abs=1e-4)


def test_heri_ii(rosee: Path) -> None:
    """heri_II: Trig ×4 (0.9/0.9/0.9/1.3), only PinchTight [finger_2, thumb] with 3 states, nothing else."""
    hand = _hand("heri_II")
    assert [(f.name, f.tip) for f in hand.fingers] == [
        ("finger_1", "LFP1_3"), ("finger_2", "LFP2_3"), ("finger_3", "LFP3_3"), ("thumb", "SFP1_2")]
    ps = _extract("heri_II")
    assert _types(ps) == {"trig", "pinchTight"}
    assert {p.fingers: _values(ps, p) for p in ps.of_type("trig")} == {
        ("finger_1",): {"motor_finger1": 0.9}, ("finger_2",): {"motor_finger2": 0.9},
        ("finger_3",): {"motor_finger3": 0.9}, ("thumb",): {"motor_thumb": 1.3}}
    (pt,) = ps.of_type("pinchTight")
    assert pt.key == ("finger_2", "thumb") and len(pt.states) == 3
    assert pt.joints_involved == ("motor_finger2", "motor_thumb")
    c = pt.states[0].optional["MoveItContact"]
    assert (c["body_name_1"], c["body_name_2"]) == ("LFP2_3", "SFP1_2")


def test_heri_ii_grid_count(rosee: Path) -> None:
    """On a 31×31 grid over motor_finger2 × motor_thumb, 87 of 961 points make LFP2_3 and SFP1_2 collide."""
    from eegrasp.primitives.extract import ExtractContext, ExtractSettings, pair_hits

    ctx = ExtractContext(_hand("heri_II"), ExtractSettings(), None)
    p = (1, 3)
    G = ctx.grid_for(ctx.pair_cols[p], ctx.lo, ctx.hi)
    assert len(G) == 961
    assert len(pair_hits(ctx, ctx.tip_poses(G), [p], depth=False)[p]) == 87


ALL = ("test_ee", "two_finger", "two_finger_mimic", "heri_II")


@pytest.mark.parametrize("name", ALL)
def test_suite_properties(rosee: Path, name: str) -> None:
    """ROSEE suite: one finger per trig-type action; Tip/FingFlex one joint with its Trig value;
    tight ∩ loose = ∅; states ordered; ≤ 3 states."""
    ps = _extract(name)
    trig = {p.fingers: p for p in ps.of_type("trig")}
    for p in ps.available:
        if p.type in ("trig", "tipFlex", "fingFlex"):
            assert len(p.fingers) == 1 and len(p.states) == 1
        if p.type in ("tipFlex", "fingFlex"):
            nz = [a for a, v in zip(ps.actuators, p.vector, strict=True) if v != 0.0]
            assert len(nz) == 1 and p.joints_involved == tuple(nz)
            t = trig[p.fingers]
            assert p.vector[ps.actuators.index(nz[0])] == t.vector[ps.actuators.index(nz[0])]
        assert 1 <= len(p.states) <= 3
    tight = {p.key for p in ps.of_type("pinchTight")}
    loose = {p.key for p in ps.of_type("pinchLoose")}
    assert not tight & loose
    for p in ps.of_type("pinchTight"):
        d = [s.optional["MoveItContact"]["depth"] for s in p.states]
        assert d == sorted(d, reverse=True)
    for p in ps.of_type("pinchLoose"):
        d = [s.optional["distance"] for s in p.states]
        assert d == sorted(d)
    for p in ps.available:
        if p.type.startswith("multiplePinchTight"):
            d = [s.optional["DepthSum"] for s in p.states]
            assert d == sorted(d)


@pytest.mark.parametrize("name", ALL)
def test_states_revalidate(rosee: Path, name: str) -> None:
    """Every stored pinch state re-validates: limits, contact and depth, loose distance, no tight touch."""
    from eegrasp.primitives.extract import ExtractContext, ExtractSettings

    hand = _hand(name)
    ps = _extract(name)
    ctx = ExtractContext(hand, ExtractSettings(), None)
    lo, hi = hand.actuator_lower, hand.actuator_upper
    fidx = {f: i for i, f in enumerate(ctx.fingers)}
    for p in ps.available:
        for s in p.states:
            assert np.all(s.positions >= lo - 1e-12) and np.all(s.positions <= hi + 1e-12)
        if p.type == "pinchTight":
            a, b = (fidx[f] for f in p.key)
            for s in p.states:
                P = ctx.tip_poses(s.positions[None, :])[0]
                c = ctx.collider.contact(a, b, P[a], P[b])
                assert c is not None
                assert c.depth == pytest.approx(s.optional["MoveItContact"]["depth"], rel=1e-6, abs=1e-9)
        elif p.type == "pinchLoose":
            a, b = (fidx[f] for f in p.key)
            for s in p.states:
                P = ctx.tip_poses(s.positions[None, :])[0]
                d = float(np.linalg.norm(P[a, :3, 3] - P[b, :3, 3]))
                assert d == pytest.approx(s.optional["distance"], rel=1e-9)
        elif p.type.startswith("multiplePinchTight"):
            T = [fidx[f] for f in p.key]
            for s in p.states:
                P = ctx.tip_poses(s.positions[None, :])[0]
                for a, b in itertools.combinations(T, 2):
                    assert ctx.collider.collides(a, b, P[a], P[b])


def test_other_seed_same_primitives(rosee: Path) -> None:
    """A different seed gives the same set of primitives on the reference hands."""
    for name in ALL:
        assert _extract(name, 0).ids() == _extract(name, 7).ids(), name


def test_same_seed_same_bytes(rosee: Path) -> None:
    """Same seed → byte-identical JSON (two independent runs)."""
    from eegrasp.primitives import ExtractSettings, dumps_set, extract_primitives

    hand = _hand("heri_II")
    s = ExtractSettings(seed=3, samples_tight=800, samples_loose=500, samples_loose_distance=300, samples_multi=300)
    assert dumps_set(extract_primitives(hand, s)) == dumps_set(extract_primitives(hand, s))


def test_matrix_columns(rosee: Path) -> None:
    """P has one column per primitive, in hand actuator order (HERI: Trig columns are 0.9/0.9/0.9/1.3 · e_i)."""
    ps = _extract("heri_II")
    P = ps.matrix()
    assert P.shape == (4, len(ps.available))
    trig_cols = [ps.ids().index(f"trig[{f}]") for f in ("finger_1", "finger_2", "finger_3", "thumb")]
    assert np.array_equal(P[:, trig_cols], np.diag([0.9, 0.9, 0.9, 1.3]))


def test_no_collision_mode(rosee: Path) -> None:
    """--no-collision runs only the kinematic rules (HERI: the 4 Trigs)."""
    from eegrasp.primitives import ExtractSettings, extract_primitives

    ps = extract_primitives(_hand("heri_II", collision=False), ExtractSettings(collision=False))
    assert [p.type for p in ps.available] == ["trig"] * 4
    assert "pinchTight" not in ps.empty_types  # not attempted, so not reported empty


def _rect_distance_2d(A: np.ndarray, B: np.ndarray) -> float:
    """Distance between two disjoint convex polygons (vertices, any order): min vertex–edge distance."""
    from scipy.spatial import ConvexHull

    def edges(P):
        h = P[ConvexHull(P).vertices]
        return list(zip(h, np.roll(h, -1, axis=0), strict=True))

    def pt_seg(p, a, b):
        t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1)
        return float(np.linalg.norm(p - (a + t * (b - a))))

    return min(min(pt_seg(p, a, b) for p in A for a, b in edges(B)),
               min(pt_seg(p, a, b) for p in B for a, b in edges(A)))


def test_two_finger_mimic_surface_distance(rosee: Path) -> None:
    """--loose-distance surface: nearest state x = 0.5, distance = the planar box–box gap computed by hand."""
    from eegrasp.primitives import ExtractSettings, extract_primitives

    hand = _hand("two_finger_mimic")
    ps = extract_primitives(hand, ExtractSettings(loose_distance="surface", samples_tight=500, samples_loose=500,
                                                  samples_loose_distance=500))
    (pl,) = ps.of_type("pinchLoose")
    assert float(pl.states[0].positions[0]) == 0.5
    corners = []
    poses = hand.fk(np.array([[0.5]]))[0]
    for f in hand.fingers:
        (box,) = hand.collision[f.tip]
        h = np.array(box.size) / 2
        c = np.array([[sx * h[0], sy * h[1], sz * h[2], 1] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        w = (poses[hand.link_index[f.tip]] @ box.origin @ c.T).T[:, :3]
        assert np.allclose(np.abs(w[:, 2]), 0.05)  # both boxes span the same z slab: the gap is planar
        corners.append(w[:, :2])
    expected = _rect_distance_2d(*corners)
    assert pl.states[0].optional["distance"] == pytest.approx(expected, abs=1e-9)
    assert 0 < expected < 0.7736


def test_whole_finger_filter(rosee: Path) -> None:
    """--whole-finger: stored two_finger pinch states have no finger–finger link penetration but the tips."""
    from eegrasp.hand.collision import TipCollider
    from eegrasp.primitives import ExtractSettings, extract_primitives

    hand = _hand("two_finger")
    ps = extract_primitives(hand, ExtractSettings(whole_finger=True, samples_tight=2000))
    (pt,) = ps.of_type("pinchTight")
    links = ["left_finger", "left_fingertip", "right_finger", "right_fingertip"]
    col = TipCollider(links, hand.collision)
    for s in pt.states:
        P = hand.fk(s.positions[None, :])[0]
        T = [P[hand.link_index[ln]] for ln in links]
        assert col.collides(1, 3, T[1], T[3])  # the pinch itself
        for i, j in ((0, 2), (0, 3), (1, 2)):
            assert not col.collides(i, j, T[i], T[j]), (links[i], links[j])


def test_schunk_properties_and_non_strict(rosee: Path) -> None:
    """Schunk SVH: suite properties hold; non-strict MultiPinch keys ⊇ strict keys (same samples)."""
    from eegrasp.primitives import ExtractSettings, extract_primitives

    hand = _hand("schunk")
    small = dict(samples_tight=1500, samples_loose=1000, samples_loose_distance=1000)
    strict = extract_primitives(hand, ExtractSettings(**small))
    loose = extract_primitives(hand, ExtractSettings(strict=False, **small))
    sk = {p.id for p in strict.available if p.type.startswith("multiplePinchTight")}
    nk = {p.id for p in loose.available if p.type.startswith("multiplePinchTight")}
    assert sk and sk <= nk
    assert {p.key for p in strict.of_type("pinchTight")}.isdisjoint({p.key for p in strict.of_type("pinchLoose")})
    for p in strict.available:
        if p.type.startswith("multiplePinchTight"):
            n = int(p.type.rpartition("_")[2])
            assert len(p.fingers) == n and len(p.states) <= 3
            d = [s.optional["DepthSum"] for s in p.states]
            assert d == sorted(d)


def test_tight_branch_and_bound_equals_exhaustive(rosee: Path) -> None:
    """HERI II (concave meshes): the bounded search keeps exactly the exhaustive pass's 3 deepest states."""
    from eegrasp.primitives.extract import ExtractContext, ExtractSettings, _tight_pair
    from eegrasp.primitives.sampling import uniform

    ctx = ExtractContext(_hand("heri_II"), ExtractSettings(), None)
    p = (1, 3)
    Q = np.concatenate([ctx.grid_for(ctx.pair_cols[p], ctx.lo, ctx.hi),
                        uniform(np.random.default_rng(9), ctx.lo, ctx.hi, 3000)])
    poses = ctx.tip_poses(Q)
    rows = np.flatnonzero(ctx.collider.broad_phase(poses, np.array([p]))[:, 0]).tolist()
    fast = _tight_pair(ctx, p, Q, poses, rows)
    mesh_fast = ctx.collider.mesh_calls
    full = []
    for n in rows:
        c = ctx.collider.contact(1, 3, poses[n, 1], poses[n, 3])
        if c is not None:
            full.append((c.depth, n))
    assert len(full) > 50
    best = sorted(full, key=lambda t: (-t[0], t[1]))[:3]
    assert [(c.quality, c.order) for c in fast] == best
    assert 10 * mesh_fast < ctx.collider.mesh_calls - mesh_fast  # and it saved most mesh queries


def test_two_finger_mimic_without_grid(rosee: Path) -> None:
    """Without the grid the best loose state is within 1e-3 m of 0.77367 m (design §6)."""
    from eegrasp.primitives import ExtractSettings, extract_primitives

    for seed in (0, 1, 2):
        ps = extract_primitives(_hand("two_finger_mimic"), ExtractSettings(seed=seed, grid_max_dof=0))
        (pl,) = ps.of_type("pinchLoose")
        assert len(pl.states) == 3
        assert pl.states[0].optional["distance"] == pytest.approx(0.77367, abs=1e-3)
        assert float(pl.states[0].positions[0]) < 0.5
