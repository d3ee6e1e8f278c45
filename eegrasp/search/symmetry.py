"""Grasps that are one grasp: object poses that differ by a rotation mapping the superquadric onto itself.

Candidates come from points spread over the surface and rolls about the approach, so a symmetric object
gives the same grasp from several candidates: on the shipped cylinder ranks 5 and 9 of the top 10 were
one pose turned 180° about the can's x axis (the same solid in the palm, the same contacts, motors and
forces — when the load, which turns with the object, is the same in the palm too). Such a grasp is
dropped after the first (highest nominal ε, then lowest candidate number).

The proper rotations that map F(x) = (|x/a1|^(2/ε2) + |y/a2|^(2/ε2))^(ε2/ε1) + |z/a3|^(2/ε1) onto itself:
sign changes of two axes (always: F takes absolute values); the x ↔ y swap when a1 = a2; a swap with z
when ε1 = ε2 and the two semi-axes match (then F is symmetric in all three exponents); every rotation
about an axis whose cross-section is a circle (ε = 1 in that pair's exponent, equal semi-axes): about
z when a1 = a2 and ε2 = 1, about x or y when ε1 = ε2 = 1 and the other two semi-axes match. A pose
pair is one grasp when the positions agree within POS_TOL and R1ᵀR2 is such a rotation within ROT_TOL
(numerically the same pose, not nearby poses: `--near` searches millimetres around one pose).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

POS_TOL = 1e-6  # m
LOAD_TOL = 1e-5  # relative: the palm-frame load of both grasps (10 × ROT_TOL: a load turned by ROT_TOL)
ROT_TOL = 1e-6  # Frobenius norm of the rotation difference (≈ rad)
_SAME = 1e-9  # relative: semi-axes or exponents taken as equal


def _equal(u: float, v: float) -> bool:
    return abs(u - v) <= _SAME * max(abs(u), abs(v))


@dataclass(frozen=True)
class Symmetry:
    """The rotation symmetry group of one superquadric: finite signed permutations and round axes."""

    finite: np.ndarray  # (G, 3, 3) proper signed permutation matrices mapping the solid onto itself
    round_axes: tuple[int, ...]  # object axes about which every rotation maps it onto itself

    def same(self, delta: np.ndarray) -> bool:
        """Whether the object-frame rotation delta = R1ᵀ R2 maps the solid onto itself."""
        if len(self.round_axes) >= 2:  # two round axes: a sphere
            return True
        for k in self.round_axes:  # the axis kept (either way), any turn about it, flips of it included
            e = np.eye(3)[k]
            if min(np.linalg.norm(delta @ e - e), np.linalg.norm(delta @ e + e)) < ROT_TOL:
                return True
        return bool(np.min(np.linalg.norm(self.finite - delta[None], axis=(1, 2))) < ROT_TOL)


def symmetry(a: np.ndarray, eps: np.ndarray) -> Symmetry:
    """The symmetry group of the superquadric with semi-axes a and exponents (ε1, ε2)."""
    a1, a2, a3 = (float(v) for v in a)
    e1, e2 = float(eps[0]), float(eps[1])
    xy = _equal(a1, a2)
    same_exp = _equal(e1, e2)
    allowed: set[tuple[int, ...]] = {(0, 1, 2)}
    if xy:
        allowed.add((1, 0, 2))
    if same_exp:  # F is then the same power of every axis: any permutation of equal semi-axes
        for perm in itertools.permutations(range(3)):
            if all(_equal(float(a[i]), float(a[p])) for i, p in enumerate(perm)):
                allowed.add(perm)
    mats = []
    for perm in sorted(allowed):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            m = np.zeros((3, 3))
            m[np.arange(3), perm] = signs
            if np.linalg.det(m) > 0:
                mats.append(m)
    round_axes = []
    if xy and _equal(e2, 1.0):
        round_axes.append(2)
    if same_exp and _equal(e1, 1.0):
        for k, (u, v) in ((0, (a2, a3)), (1, (a1, a3))):
            if _equal(u, v):
                round_axes.append(k)
    return Symmetry(np.array(mats), tuple(sorted(set(round_axes))))


def distinct(order: list[int], poses: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]], sym: Symmetry
             ) -> list[int]:
    """`order` without the grasps that repeat an earlier one: the same object position (R, p: the object
    in the palm frame), a rotation of the object onto itself, and the same load in the palm frame w
    (the load turns with the object: a half-turn that maps the solid onto itself can reverse it).
    Positions are bucketed on the POS_TOL grid (each compared with its 27 neighbouring cells only)."""
    kept: list[int] = []
    cells: dict[tuple[int, int, int], list[int]] = {}
    for i in order:
        R, p, w = poses[i]
        c = np.floor(p / POS_TOL).astype(int)
        near = [j for d in itertools.product((-1, 0, 1), repeat=3)
                for j in cells.get((int(c[0] + d[0]), int(c[1] + d[1]), int(c[2] + d[2])), [])]
        if not any(_same_grasp(poses[j], (R, p, w), sym) for j in near):
            kept.append(i)
            cells.setdefault((int(c[0]), int(c[1]), int(c[2])), []).append(i)
    return kept


def _same_grasp(a: tuple[np.ndarray, np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray, np.ndarray],
                sym: Symmetry) -> bool:
    (Ra, pa, wa), (Rb, pb, wb) = a, b
    scale = max(1.0, float(np.abs(wa).max(initial=0.0)))
    return bool(np.linalg.norm(pa - pb) < POS_TOL and np.abs(wa - wb).max(initial=0.0) <= LOAD_TOL * scale
                and sym.same(Ra.T @ Rb))
