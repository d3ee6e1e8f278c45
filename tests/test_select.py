"""Contact selection: exact search against brute force, the heap search, and the paper's MILP."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eegrasp.objects import Superquadric
from eegrasp.planner.closure import ferrari_canny, hull_distance, primitive_wrenches
from eegrasp.planner.select import farthest_point_sampling, select_contacts

MU = 0.5


def sphere_region(
    rng: np.random.Generator, direction, spread: float, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """k points on the unit sphere scattered around a direction, with inward normals."""
    d = np.asarray(direction, float)
    d /= np.linalg.norm(d)
    P = d + spread * rng.standard_normal((k, 3))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    return P, -P


def box_region(rng: np.random.Generator, s: Superquadric, face: int, sign: float, k: int):
    """k points on one face of a box-like superquadric (ε = 0.1), with inward normals."""
    q = rng.uniform(-0.6, 0.6, (k, 3)) * s.a
    q[:, face] = sign * s.a[face] * 0.999
    # push to the surface along the ray
    q = q / (s.inside_outside(q) ** (s.eps[0] / 2))[:, None]
    return q, -s.normals(q)


def brute_force(P, N, m=4, model="point", gamma=None):
    """Every combination: max ε if any closes, else min hull distance (the oracle for the searches)."""
    best, best_key = None, None
    for combo in itertools.product(*[range(len(p)) for p in P]):
        pts = np.stack([P[f][i] for f, i in enumerate(combo)])
        nrm = np.stack([N[f][i] for f, i in enumerate(combo)])
        W = primitive_wrenches(pts, nrm, MU, np.zeros(3), 1.0, m, model, gamma)
        c = ferrari_canny(W)
        key = (1, c.margin) if c.holds else (0, -hull_distance(W))
        if best_key is None or key > best_key:
            best, best_key = combo, key
    return best, best_key


def region_sets():
    """Synthetic region sets: sphere grips of 2-4 fingers, a box, and random clouds."""
    rng = np.random.default_rng(11)
    sets = {
        "sphere3": [sphere_region(rng, d, 0.3, 4) for d in ([1, 0, 0], [-1, 0.3, 0], [0, -1, 0.2])],
        "sphere4": [
            sphere_region(rng, d, 0.3, 3) for d in ([1, 0, 0], [-0.5, 0.86, 0], [-0.5, -0.86, 0], [0, 0, 1])
        ],
        "pinch2": [sphere_region(rng, d, 0.2, 5) for d in ([1, 0, 0], [-1, 0, 0])],
        "upper3": [sphere_region(rng, d, 0.1, 4) for d in ([1, 0, 2], [0, 1, 2], [-1, -1, 2])],
    }
    box = Superquadric(np.array([1.0, 0.8, 0.6]), np.array([0.1, 0.1]))
    sets["box3"] = [
        box_region(rng, box, 0, 1, 4),
        box_region(rng, box, 0, -1, 4),
        box_region(rng, box, 1, 1, 4),
    ]
    rand = []
    for _ in range(3):
        P = rng.standard_normal((4, 3))
        P /= np.linalg.norm(P, axis=1, keepdims=True)
        rand.append((P, -P))
    sets["random3"] = rand
    return sets


SETS = region_sets()


def split(regions):
    """Regions → (points list, normals list)."""
    return [r[0] for r in regions], [r[1] for r in regions]


@pytest.mark.parametrize("name", sorted(SETS))
def test_exact_equals_brute_force(name: str) -> None:
    """The bound-pruned exhaustive search returns the brute-force optimum, evaluating fewer hulls."""
    P, N = split(SETS[name])
    sel = select_contacts(P, N, MU, np.zeros(3), 1.0, m=4)
    _, key = brute_force(P, N)
    assert sel.method == "exhaustive"
    assert sel.holds == (key[0] == 1)
    if sel.holds:
        assert sel.margin == pytest.approx(key[1], abs=1e-12)
        assert sel.distance == 0.0
    else:
        assert sel.margin == 0.0 and sel.distance == pytest.approx(-key[1], abs=1e-12)
    assert sel.evaluated <= int(np.prod([len(p) for p in P]))


def test_expected_closure_outcomes() -> None:
    """Sphere grips with 3-4 spread fingers close; a two-finger pinch and an upper cap do not."""
    outcome = {n: select_contacts(*split(r), MU, np.zeros(3), 1.0, m=4) for n, r in SETS.items()}
    assert outcome["sphere3"].holds and outcome["sphere4"].holds and outcome["box3"].holds
    assert not outcome["pinch2"].holds and outcome["pinch2"].distance == 0.0  # rank 5: origin in its hull
    assert not outcome["upper3"].holds and outcome["upper3"].distance > 0.0


@pytest.mark.parametrize("name", sorted(SETS))
def test_heap_search_is_valid_and_never_beats_exact(name: str) -> None:
    """The heap search (forced by a tiny exhaustive limit) finds closure when exact does, ε ≤ exact."""
    P, N = split(SETS[name])
    exact = select_contacts(P, N, MU, np.zeros(3), 1.0, m=4)
    heap = select_contacts(P, N, MU, np.zeros(3), 1.0, m=4, exhaustive_limit=1)
    assert heap.method == "heap"
    assert heap.holds == exact.holds
    assert heap.margin <= exact.margin + 1e-12
    if not exact.holds:
        assert heap.distance >= exact.distance - 1e-12


@pytest.mark.parametrize("name", sorted(SETS))
def test_milp_never_beats_exact_and_agrees_on_closure(name: str) -> None:
    """The paper's big-M MILP (HiGHS) on the same thinned inputs: ε ≤ exact's, same verdict."""
    P, N = split(SETS[name])
    exact = select_contacts(P, N, MU, np.zeros(3), 1.0, m=4)
    milp = select_contacts(P, N, MU, np.zeros(3), 1.0, m=4, method="milp")
    assert milp.method == "milp"
    assert milp.holds == exact.holds
    assert milp.margin <= exact.margin + 1e-12
    if not exact.holds:  # eq. 14 minimises the L1 distance: its pick is at least as far in L2
        assert milp.distance >= exact.distance - 1e-12


def test_milp_keeps_stdout_clean(capfd: pytest.CaptureFixture[str]) -> None:
    """Nothing a solver prints reaches stdout."""
    P, N = split(SETS["sphere3"])
    select_contacts(P, N, MU, np.zeros(3), 1.0, m=4, method="milp")
    assert capfd.readouterr().out == ""


def test_soft_finger_pinch_closes() -> None:
    """Two soft-finger regions can be in force closure; point contacts cannot."""
    P, N = split(SETS["pinch2"])
    point = select_contacts(P, N, MU, np.zeros(3), 1.0, m=4)
    soft = select_contacts(P, N, MU, np.zeros(3), 1.0, m=4, model="soft", gamma=0.3)
    assert not point.holds and soft.holds
    _, key = brute_force(P, N, model="soft", gamma=0.3)
    assert soft.margin == pytest.approx(key[1], abs=1e-12)
    P3, N3 = [p[:3] for p in P], [n[:3] for n in N]
    ex3 = select_contacts(P3, N3, MU, np.zeros(3), 1.0, m=4, model="soft", gamma=0.3)
    milp = select_contacts(P3, N3, MU, np.zeros(3), 1.0, m=4, model="soft", gamma=0.3, method="milp")
    assert milp.holds and ex3.holds and milp.margin <= ex3.margin + 1e-12


def test_thinning_keeps_original_indices() -> None:
    """Regions larger than max_points are thinned; the indices still refer to the caller's arrays."""
    rng = np.random.default_rng(4)
    regions = [sphere_region(rng, d, 0.3, 40) for d in ([1, 0, 0], [-1, 0.3, 0], [0, -1, 0.2])]
    P, N = split(regions)
    sel = select_contacts(P, N, MU, np.zeros(3), 1.0, m=4, max_points=5)
    keep = [farthest_point_sampling(p, 5) for p in P]
    assert all(i in k for i, k in zip(sel.indices, keep, strict=True))
    pts = np.stack([P[f][i] for f, i in enumerate(sel.indices)])
    nrm = np.stack([N[f][i] for f, i in enumerate(sel.indices)])
    c = ferrari_canny(primitive_wrenches(pts, nrm, MU, np.zeros(3), 1.0, 4))
    assert c.holds and c.margin == pytest.approx(sel.margin)


def test_single_combination_and_determinism() -> None:
    """One point per region: nothing to choose; the same input gives the same answer."""
    P = [np.array([[1.0, 0, 0]]), np.array([[-0.5, 0.86, 0]]), np.array([[-0.5, -0.86, 0]])]
    N = [-p / np.linalg.norm(p) for p in P]
    sel = select_contacts(P, N, MU, np.zeros(3), 1.0, m=8)
    assert sel.method == "single" and sel.indices == (0, 0, 0) and sel.holds
    A, B = split(SETS["sphere4"])
    assert select_contacts(A, B, MU, np.zeros(3), 1.0) == select_contacts(A, B, MU, np.zeros(3), 1.0)


def test_farthest_point_sampling_spreads() -> None:
    """On a line of points FPS keeps the middle and both ends first; it is deterministic."""
    p = np.stack([np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)], axis=1)
    assert farthest_point_sampling(p, 3).tolist() == [0, 5, 10]
    assert farthest_point_sampling(p, 20).tolist() == list(range(11))


def test_bad_arguments() -> None:
    """Unknown methods and mismatched arrays are programming errors."""
    P, N = split(SETS["sphere3"])
    with pytest.raises(ValueError):
        select_contacts(P, N, MU, np.zeros(3), 1.0, method="greedy")
    with pytest.raises(ValueError):
        select_contacts(P, N[:2], MU, np.zeros(3), 1.0)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), nf=st.integers(2, 4), k=st.integers(1, 5))
def test_exact_beats_every_combination_on_random_regions(seed: int, nf: int, k: int) -> None:
    """On random regions the exact pick is at least as good as any combination (sampled)."""
    rng = np.random.default_rng(seed)
    P = []
    for _ in range(nf):
        p = rng.standard_normal((k, 3))
        P.append(p / np.linalg.norm(p, axis=1, keepdims=True))
    N = [-p for p in P]
    sel = select_contacts(P, N, MU, np.zeros(3), 1.0, m=4)
    for _ in range(6):
        combo = tuple(int(rng.integers(k)) for _ in range(nf))
        pts = np.stack([P[f][i] for f, i in enumerate(combo)])
        W = primitive_wrenches(pts, -pts, MU, np.zeros(3), 1.0, 4)
        c = ferrari_canny(W)
        if c.holds:
            assert sel.holds and sel.margin >= c.margin - 1e-12
        elif not sel.holds:
            assert sel.distance <= hull_distance(W) + 1e-12
