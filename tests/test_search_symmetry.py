"""Symmetric duplicates: the rotations that map a superquadric onto itself, checked against its own
inside–outside function (not against the rules that built them), and a search that prints each grasp
once on the shipped cylinder, where ranks 5 and 9 of the top 10 were one pose turned 180°."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eegrasp import rotations
from eegrasp.objects.superquadric import Superquadric
from eegrasp.search.symmetry import distinct, symmetry
from tests.conftest import OBJECTS, PROFILES, run_cli

RNG = np.random.default_rng(11)
POINTS = RNG.uniform(-0.05, 0.05, size=(400, 3))


def _maps_onto_itself(a, eps, R) -> bool:
    """F(R x) = F(x) at random points (object frame at the origin)."""
    sq = Superquadric(a, eps, np.zeros(3), np.eye(3))
    f, g = sq.log_inside_outside(POINTS), sq.log_inside_outside(POINTS @ np.asarray(R).T)
    return bool(np.allclose(f, g, rtol=1e-9, atol=1e-9))


def _all_signed_permutations() -> list[np.ndarray]:
    out = []
    for perm in ([0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]):
        for signs in np.array(np.meshgrid([1, -1], [1, -1], [1, -1])).T.reshape(-1, 3):
            m = np.zeros((3, 3))
            m[np.arange(3), perm] = signs
            if np.linalg.det(m) > 0:
                out.append(m)
    return out


@pytest.mark.parametrize(("a", "eps", "finite", "round_axes"), [
    ((0.03, 0.02, 0.04), (0.6, 0.8), 4, ()),          # generic: the three half-turns and the identity
    ((0.03, 0.03, 0.04), (0.6, 0.8), 8, ()),          # square cross-section: quarter-turns about z
    ((0.03, 0.03, 0.045), (0.1, 1.0), 8, (2,)),       # the shipped cylinder: any turn about its axis
    ((0.03, 0.03, 0.03), (0.4, 0.4), 24, ()),         # a rounded cube: the cube's 24 rotations
    ((0.03, 0.03, 0.03), (0.4, 0.7), 8, ()),          # equal semi-axes, unequal exponents: z is special
    ((0.02, 0.03, 0.03), (1.0, 1.0), 8, (0,)),        # an ellipsoid of revolution about x
    ((0.035, 0.035, 0.035), (1.0, 1.0), 24, (0, 1, 2)),  # a sphere
])
def test_symmetry_group_is_what_the_inside_outside_function_allows(a, eps, finite, round_axes):
    sym = symmetry(np.array(a), np.array(eps))
    assert len(sym.finite) == finite and sym.round_axes == round_axes
    for m in _all_signed_permutations():  # each of the 24 is in the group exactly when F is invariant
        assert sym.same(m) == _maps_onto_itself(a, eps, m), m
    for k in range(3):  # a generic turn about each axis
        turn = rotations.axis_angle(np.eye(3)[k][None], np.array([0.7]))[0]
        assert sym.same(turn) == _maps_onto_itself(a, eps, turn), (k, a, eps)
    tilt = rotations.axis_angle(np.array([[1.0, 2.0, 3.0]]) / 14**0.5, np.array([1e-4]))[0]
    assert sym.same(tilt) == (len(round_axes) >= 2)  # 0.1 mrad off: another pose unless a sphere


def test_distinct_keeps_the_first_of_each_symmetric_pose():
    sym = symmetry(np.array([0.03, 0.03, 0.045]), np.array([0.1, 1.0]))
    R = rotations.axis_angle(np.array([[0.0, 1.0, 0.0]]), np.array([np.pi / 2]))[0]
    flip = np.diag([1.0, -1.0, -1.0])  # half-turn about the can's x axis
    spin = rotations.axis_angle(np.array([[0.0, 0.0, 1.0]]), np.array([0.3]))[0]  # about its axis
    p = np.array([0.0, 0.0, 0.22])
    rots = {0: R, 1: R @ flip, 2: R @ spin, 3: R @ spin,
            4: rotations.axis_angle(np.array([[0.0, 1.0, 0.0]]), np.array([0.05]))[0] @ R,  # tilted
            5: rotations.axis_angle(np.array([[1.0, 0.0, 0.0]]), np.array([0.05]))[0] @ R}  # palm x: its axis
    pos = {i: p.copy() for i in rots} | {2: p + 1e-3}
    no_load = {i: (rots[i], pos[i], np.zeros(6)) for i in rots}
    assert distinct([0, 1, 2, 3, 4, 5], no_load, sym) == [0, 2, 4]
    assert distinct([2, 1, 0], no_load, sym) == [2, 1]
    # the load turns with the object (the search keeps it fixed in the object frame): gravity along the
    # can's x axis is kept by the half-turn about x but reversed by the half-turn about y (and turned by
    # a spin about the can's axis), so those are other grasps, with other forces
    g_obj = np.array([2.0, 0.0, 0.0, 0.0, 0.0, 0.0])

    def loaded(i: int, Rm: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return Rm, p.copy(), np.concatenate([Rm @ g_obj[:3], Rm @ g_obj[3:]])

    half_y = np.diag([-1.0, 1.0, -1.0])
    poses = {0: loaded(0, R), 1: loaded(1, R @ flip), 2: loaded(2, R @ half_y), 3: loaded(3, R @ spin)}
    assert distinct([0, 1, 2, 3], poses, sym) == [0, 2, 3]
    assert distinct([0, 1, 2, 3], {i: (Rm, pp, np.zeros(6)) for i, (Rm, pp, _) in poses.items()}, sym) == [0]


def test_distinct_compares_only_grasps_at_the_same_place(monkeypatch):
    """Bucketed by position: 20,000 distinct grasps (a long --time run) are filtered with a pair comparison
    only for the 100 copies, not the 2·10^8 of comparing every pair."""
    from eegrasp.search import symmetry as symmetry_module

    sym = symmetry(np.array([0.03, 0.03, 0.03]), np.array([1.0, 1.0]))  # a sphere: every rotation is one
    rng = np.random.default_rng(2)
    n = 20000
    poses = {i: (np.eye(3), rng.uniform(-0.05, 0.05, 3), np.zeros(6)) for i in range(n)}
    poses |= {n + i: (rotations.axis_angle(np.array([[0.0, 0.0, 1.0]]), np.array([1.0]))[0], poses[i][1].copy(),
                      np.zeros(6)) for i in range(100)}  # 100 copies, turned
    calls = []
    real = symmetry_module._same_grasp
    monkeypatch.setattr(symmetry_module, "_same_grasp", lambda a, b, s: calls.append(1) or real(a, b, s))
    assert distinct(list(range(n + 100)), poses, sym) == list(range(n))
    assert len(calls) == 100


def test_search_prints_each_cylinder_grasp_once(tmp_path):
    out, summary = tmp_path / "g.jsonl", tmp_path / "s.json"
    r = run_cli("search", str(PROFILES / "heri_ii.yaml"), str(OBJECTS / "cylinder.yaml"), "--top", "10",
                "--perturbations", "0", "-o", str(out), "--summary", str(summary))
    assert r.returncode == 0, r.stderr
    docs = [json.loads(line) for line in out.read_text().splitlines()]
    s = json.loads(summary.read_text())
    assert len(docs) == 10 and s["symmetric_duplicates"] > 0
    assert "repeating another under the object's symmetry" in r.stderr
    o = docs[0]["object"]
    sym = symmetry(np.array(o["a"]), np.array(o["epsilon"]))
    poses = [(np.array(d["object"]["rotation"]), np.array(d["object"]["position"]), np.array(d["wrench"]))
             for d in docs]
    for i in range(len(poses)):
        for j in range(i):
            same_place = np.linalg.norm(poses[i][1] - poses[j][1]) < 1e-6
            same_load = np.allclose(poses[i][2], poses[j][2], rtol=0, atol=1e-9)
            assert not (same_place and same_load and sym.same(poses[j][0].T @ poses[i][0])), (i, j)
