"""Candidate object poses in the palm frame (where the arm should put the hand), generated in order.

Surface approach (Simox's ApproachMovementSurfaceNormal idea): pick a point s on the superquadric
with outward normal n (object frame); the hand approaches along the inward normal −n with its
approach axis u (HandCache) through s, rolled by ψ about that axis; the stand-off is the depth δ of
the hand's grasp centre g behind s along −n (g_obj = s − δ n). Each approach (s, n, ψ) is tried at
`depths` stand-offs: the centred one (g at the foot of the object centre on the approach line,
δ = s·n: face-centre approaches put g at the centre) and the rest spanning the object's width along
n, from just outside (−¼ width: the sweeps reach in front of the surface) to the far side; the
screen later keeps, per approach, the deepest stand-offs where no link of the open hand touches
the object ("back off until nothing touches") and the sweeps still reach it.

Surface points: the six face centres (±a_k along the object axes, with rolls 0°, 90°, 180°, 270°)
come first — the approaches a person tries first, and the ones where symmetric hands touch the object
simultaneously — then surface points drawn area-weighted (uniform parameters (η, ω) crowd a box's
edges) with uniform rolls, from the seeded generator. `--approach-cone` keeps approaches within a
cone around a direction.
The random approaches' line passes beside the hand's grasp centre by a random offset (uniform in
a disc of 0.5 × the fingertips' reach, ⊥ the approach): on a sphere every normal line runs through
the centre, and the hand's best grip is rarely exactly on its workspace centroid.

The object file's own pose is candidate 0 (unless an approach cone excludes it), so a search never
answers worse than `plan` on that pose.

Near mode (`--near MM,DEG`): the file's pose first, then random perturbations of it (translation
uniform in a ±MM cube, rotation about a uniform axis by up to DEG).

Candidate i depends only on (seed, i): a longer budget extends the list without changing its prefix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eegrasp import rotations
from eegrasp.objects.superquadric import Superquadric

PRINCIPAL_ROLLS = (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi)
BATCH = 4096  # random surface samples drawn per round when an approach cone rejects most of them


@dataclass(frozen=True)
class Space:
    """The search space: how candidates are made (the CLI options, in SI units)."""

    depths: int = 12  # stand-offs per approach
    lateral: float = 0.5  # random approaches: the line passes up to this × the hand's reach beside the grasp centre
    cone: float = np.pi  # rad: half-angle around `direction` (π: every approach)
    direction: np.ndarray | None = None  # object frame, the direction the hand moves (unit)
    near: tuple[float, float] | None = None  # (m, rad) around the file's pose


@dataclass(frozen=True)
class Candidates:
    """A block of candidate poses: object → palm rotations and positions, and what made them."""

    index: np.ndarray  # (C,) global candidate numbers
    rotation: np.ndarray  # (C, 3, 3) object → palm
    position: np.ndarray  # (C, 3) object centre in the palm frame
    approach: np.ndarray  # (C,) approach number (candidates of one approach differ only in depth)
    depth: np.ndarray  # (C,) δ (m), NaN in near mode

    def __len__(self) -> int:
        return int(self.index.shape[0])

    def take(self, rows: slice | np.ndarray) -> Candidates:
        """The candidates at `rows` (a slice or positions), in that order."""
        return Candidates(self.index[rows], self.rotation[rows], self.position[rows], self.approach[rows],
                          self.depth[rows])


def _approach_pool(shape: Superquadric, rng: np.random.Generator, count: int, space: Space) -> tuple[
        np.ndarray, np.ndarray, np.ndarray, int]:
    """The first `count` approaches: surface points (k, 3), outward normals (k, 3), rolls (k,), and how
    many of them are principal (face-centre) approaches."""
    a = np.asarray(shape.a, float)
    pts, nrm, rolls = [], [], []
    for k in range(3):
        for sgn in (1.0, -1.0):
            e = np.zeros(3)
            e[k] = sgn
            for psi in PRINCIPAL_ROLLS:
                pts.append(e * a)
                nrm.append(e)
                rolls.append(psi)
    P, N, Psi = np.array(pts), np.array(nrm), np.array(rolls)
    keep = _in_cone(N, space)
    P, N, Psi = P[keep], N[keep], Psi[keep]
    out_p, out_n, out_r = [P], [N], [Psi]
    have = len(P)
    rounds = 0
    while have < count and rounds < 64:
        eta, omega = _area_weighted(shape, rng, BATCH)
        roll = rng.uniform(0.0, 2.0 * np.pi, BATCH)
        sp = shape.surface_object(eta, omega)
        sn = shape.normals_object(sp)
        ok = _in_cone(sn, space)
        out_p.append(sp[ok])
        out_n.append(sn[ok])
        out_r.append(roll[ok])
        have += int(ok.sum())
        rounds += 1
    return (np.concatenate(out_p)[:count], np.concatenate(out_n)[:count], np.concatenate(out_r)[:count],
            min(len(P), count))


def _lateral(axis: np.ndarray, count: int, radius: float, principal: int, seed: int) -> np.ndarray:
    """(count, 3) palm-frame offsets ⊥ the approach axis, uniform in a disc; none for the principal ones."""
    rng = np.random.default_rng([seed, 0x1A7])
    r = radius * np.sqrt(rng.uniform(0.0, 1.0, count))
    th = rng.uniform(0.0, 2.0 * np.pi, count)
    e1 = np.cross(axis, np.eye(3)[int(np.argmin(np.abs(axis)))])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    off = (r * np.cos(th))[:, None] * e1 + (r * np.sin(th))[:, None] * e2
    off[:principal] = 0.0
    return off


def _area_weighted(shape: Superquadric, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n surface parameters (η, ω) drawn with probability ∝ the surface area element |∂x/∂η × ∂x/∂ω|.

    Uniform parameters crowd a box-like superquadric's edges and corners (ε = 0.1: most samples land
    within a few degrees of an edge); weighting by area puts them on the faces, where a hand grasps.
    Drawn from 4n uniform proposals (central differences for the area element).
    """
    m = 4 * n
    eta = rng.uniform(-0.5 * np.pi, 0.5 * np.pi, m)
    omega = rng.uniform(-np.pi, np.pi, m)
    h = 1e-4
    de = shape.surface_object(eta + h, omega) - shape.surface_object(eta - h, omega)
    do = shape.surface_object(eta, omega + h) - shape.surface_object(eta, omega - h)
    area = np.linalg.norm(np.cross(de, do), axis=1)
    area = np.where(np.isfinite(area), area, 0.0) + 1e-300
    pick = rng.choice(m, size=n, replace=False, p=area / area.sum())
    return eta[pick], omega[pick]


def _in_cone(normals: np.ndarray, space: Space) -> np.ndarray:
    """Approaches (along −n) within the cone around `space.direction`."""
    if space.direction is None or space.cone >= np.pi:
        return np.ones(len(normals), dtype=bool)
    cos = -normals @ np.asarray(space.direction, float)
    return cos >= np.cos(space.cone) - 1e-12


def widths(shape: Superquadric, normals: np.ndarray) -> np.ndarray:
    """The object's width along each normal (support function both ways), (k,)."""
    return shape.support(normals) + shape.support(-normals)


def surface_candidates(shape: Superquadric, axis: np.ndarray, centre: np.ndarray, reach: float, seed: int,
                       budget: int, space: Space) -> Candidates:
    """The first `budget` surface-approach candidates (shape at the identity pose = object frame)."""
    n_app = -(-budget // space.depths)
    rng = np.random.default_rng([seed, 0x5EA2C4])
    P, N, Psi, n_principal = _approach_pool(shape, rng, n_app, space)
    n_app = len(P)
    # palm → object rotation: approach axis onto −n, then the roll about −n
    A = rotations.axis_angle(-N, Psi) @ rotations.align(axis, -N)
    R = np.transpose(A, (0, 2, 1))  # object → palm
    h = max(space.depths - 1, 1)
    frac = -0.25 + 1.25 * np.arange(h) / max(h - 1, 1)
    delta = widths(shape, N)[:, None] * frac[None, :]  # (k, H − 1) spread over the width
    centred = np.sum(P * N, axis=1)[:, None]  # the grasp centre at the foot of the object centre on the line
    delta = np.concatenate([centred, delta], axis=1)[:, : space.depths]
    g_obj = P[:, None, :] - delta[..., None] * N[:, None, :]  # (k, H, 3)
    pos = (centre + _lateral(axis, n_app, reach * space.lateral, n_principal, seed))[:, None, :] - np.einsum(
        "kij,khj->khi", R, g_obj)
    C = min(budget, n_app * space.depths)
    return Candidates(
        index=np.arange(C),
        rotation=np.repeat(R, space.depths, axis=0)[:C],
        position=pos.reshape(-1, 3)[:C],
        approach=np.repeat(np.arange(n_app), space.depths)[:C],
        depth=delta.reshape(-1)[:C],
    )


def with_file_pose(cand: Candidates, rotation: np.ndarray, position: np.ndarray, axis: np.ndarray,
                   space: Space, budget: int) -> Candidates:
    """The object file's own pose as candidate 0 (approach −1), then `cand` (renumbered), `budget` in all.

    The pose the user gave is the first one tried: a search never answers worse than `plan` on it.
    Left out when an approach cone excludes it.
    """
    R0 = np.asarray(rotation, float)
    if not _in_cone((-(R0.T @ np.asarray(axis, float)))[None, :], space)[0]:
        return cand.take(slice(0, budget))
    C = min(budget, len(cand) + 1)
    return Candidates(
        index=np.arange(C),
        rotation=np.concatenate([R0[None], cand.rotation])[:C],
        position=np.concatenate([np.asarray(position, float)[None], cand.position])[:C],
        approach=np.concatenate([[-1], cand.approach])[:C],
        depth=np.concatenate([[np.nan], cand.depth])[:C],
    )


def near_candidates(rotation: np.ndarray, position: np.ndarray, seed: int, budget: int, space: Space) -> Candidates:
    """The file's pose, then `budget − 1` random perturbations within ±mm, ±deg (`space.near`)."""
    assert space.near is not None
    dx, dth = space.near
    rng = np.random.default_rng([seed, 0x4EA2])
    n = max(budget - 1, 0)
    shift = rng.uniform(-dx, dx, size=(n, 3))
    dR = rotations.random_rotations(rng, n, dth)
    R = np.concatenate([np.asarray(rotation, float)[None], dR @ np.asarray(rotation, float)])[:budget]
    p = np.concatenate([np.asarray(position, float)[None], np.asarray(position, float) + shift])[:budget]
    C = len(R)
    return Candidates(np.arange(C), R, p, np.arange(C), np.full(C, np.nan))
