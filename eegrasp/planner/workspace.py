"""Fingertip workspaces (paper eqs. 10, 11): sampled actuator values → fingertip points.

A finger with one actuator is swept with `n` evenly spaced values over that actuator's limits, from
the open end; a finger with several actuators gets `n` points of a scrambled Sobol set (seeded)
over its actuators' box. Every other actuator stays at the open configuration: each actuator at
0 clamped into its limits (the 0 % of every primitive, ROSEE's rest). The sampled configurations
go through the couplings and the FK (`hand.contact_points`) to the finger's planning point.

The points are in the palm frame; `palm_pose` (4 × 4, palm → world) maps them elsewhere and only
matters once the hand pose is searched.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from eegrasp.hand.model import Finger, Hand


@dataclass(frozen=True)
class Workspace:
    """One finger's sampled workspace Ψ_i: configurations and planning points, open pose first."""

    finger: str
    actuator_ids: tuple[int, ...]
    qa: np.ndarray  # (n, na) actuator values
    points: np.ndarray  # (n, 3) planning points


def open_configuration(hand: Hand) -> np.ndarray:
    """The fully open hand: each actuator at 0 clamped into its limits."""
    return np.clip(0.0, np.asarray(hand.actuator_lower, float), np.asarray(hand.actuator_upper, float))


def open_end(lower: float, upper: float) -> tuple[float, float]:
    """(start, end) of a 1-actuator sweep: from the limit nearest the open value to the other."""
    rest = min(max(0.0, lower), upper)
    return (lower, upper) if abs(rest - lower) <= abs(upper - rest) else (upper, lower)


def finger_samples(hand: Hand, actuator_ids: tuple[int, ...], n: int, seed: int) -> np.ndarray:
    """`n` actuator configurations (n, na) for a finger moving `actuator_ids`, the rest open."""
    q0 = open_configuration(hand)
    qa = np.repeat(q0[None, :], n, axis=0)
    lo = np.asarray(hand.actuator_lower, float)[list(actuator_ids)]
    hi = np.asarray(hand.actuator_upper, float)[list(actuator_ids)]
    if len(actuator_ids) == 1:
        start, end = open_end(float(lo[0]), float(hi[0]))
        qa[:, actuator_ids[0]] = np.linspace(start, end, n)
        return qa
    u = sobol_points(len(actuator_ids), n, seed)
    qa[:, list(actuator_ids)] = lo + u * (hi - lo)
    qa[0, list(actuator_ids)] = q0[list(actuator_ids)]  # the open pose first, as for 1-actuator sweeps
    return qa


def sobol_points(d: int, n: int, seed: int) -> np.ndarray:
    """n scrambled Sobol points in [0, 1)^d (scipy.stats.qmc, seeded), read from the user's cache when
    this (d, n, seed) and scipy version were drawn before: importing scipy.stats costs ~0.3 s, paid by
    every plan of a hand with a multi-actuator finger (Allegro, Schunk SVH, Barrett)."""
    from eegrasp.arraycache import cached_arrays, content_key, library_versions

    key = content_key("sobol", library_versions("scipy"), f"{d} {n} {seed}".encode())

    def draw() -> dict[str, np.ndarray]:
        from scipy.stats import qmc  # lazy: scipy.stats costs ~0.3 s to import

        with warnings.catch_warnings():  # Sobol warns when n is not a power of two; balance is not needed
            warnings.simplefilter("ignore", UserWarning)
            return {"u": qmc.Sobol(d=d, scramble=True, seed=np.random.default_rng(seed)).random(n)}

    def valid(z: dict[str, np.ndarray]) -> bool:
        u = z["u"]
        return bool(u.shape == (n, d) and u.dtype == float and np.all((u >= 0.0) & (u < 1.0)))

    return cached_arrays("sobol", key, ("u",), draw, valid)["u"]


def transform_points(points: np.ndarray, pose: np.ndarray | None) -> np.ndarray:
    """Apply a 4 × 4 pose to (..., 3) points (identity when None)."""
    if pose is None:
        return points
    pose = np.asarray(pose, dtype=float)
    return points @ pose[:3, :3].T + pose[:3, 3]


def planning_points(hand: Hand, qa: np.ndarray, fingers: list[Finger]) -> np.ndarray:
    """Planning points (len(fingers), N, 3) of several fingers from ONE batched FK call."""
    poses = np.asarray(hand.fk(np.asarray(qa, dtype=float)), dtype=float)
    out = np.empty((len(fingers), poses.shape[0], 3))
    for i, f in enumerate(fingers):
        T = poses[:, hand.link_index[f.contact_link]]
        out[i] = T[:, :3, :3] @ np.asarray(f.contact_offset, dtype=float) + T[:, :3, 3]
    return out


def disjoint_groups(fingers: list[Finger]) -> list[list[Finger]]:
    """Greedy groups of fingers whose actuator sets are pairwise disjoint (or identical)."""
    groups: list[tuple[set[int], list[Finger]]] = []
    for f in fingers:
        ids = set(int(i) for i in f.actuator_ids)
        for used, members in groups:
            if all(set(int(i) for i in g.actuator_ids) == ids or not (used & ids) for g in members):
                used |= ids
                members.append(f)
                break
        else:
            groups.append((set(ids), [f]))
    return [members for _, members in groups]


def fingertip_workspaces(
    hand: Hand, n: int, seed: int = 0, palm_pose: np.ndarray | None = None
) -> tuple[Workspace, ...]:
    """Ψ = {Ψ_1 … Ψ_nf} (eqs. 10, 11): one workspace per finger that some actuator moves.

    Fingers whose actuator sets do not overlap are swept together in one FK batch: a finger's
    planning point depends only on its own actuators, so each finger's points are those of its own
    sweep with every other actuator open (which is what each `Workspace.qa` records). The result
    depends only on (hand, n, seed): it is computed once and reused (read-only arrays) — the planner
    of a pose search calls this for every candidate.
    """
    key = (id(hand), n, seed)
    hit = _WORKSPACES.get(key)
    if palm_pose is None and hit is not None and hit[0] is hand:
        return hit[1]
    out = _sample_workspaces(hand, n, seed, palm_pose)
    if palm_pose is None:  # pure in (hand, n, seed): keep the last few, read-only
        for w in out:
            w.qa.setflags(write=False)
            w.points.setflags(write=False)
        if len(_WORKSPACES) >= 8:
            _WORKSPACES.clear()
        _WORKSPACES[key] = (hand, out)
    return out


_WORKSPACES: dict[tuple[int, int, int], tuple[Hand, tuple[Workspace, ...]]] = {}


def _sample_workspaces(hand: Hand, n: int, seed: int, palm_pose: np.ndarray | None) -> tuple[Workspace, ...]:
    """The sampling behind `fingertip_workspaces` (one FK batch per group of disjoint fingers)."""
    fingers = [f for f in hand.fingers if len(f.actuator_ids) > 0]
    qa_of = {f.name: finger_samples(hand, tuple(int(i) for i in f.actuator_ids), n, seed + k)
             for k, f in enumerate(fingers)}
    pts_of: dict[str, np.ndarray] = {}
    for group in disjoint_groups(fingers):
        combined = open_configuration(hand)[None, :].repeat(n, axis=0)
        for f in group:
            ids = list(int(i) for i in f.actuator_ids)
            combined[:, ids] = qa_of[f.name][:, ids]
        pts = planning_points(hand, combined, group)
        for f, p in zip(group, pts, strict=True):
            pts_of[f.name] = transform_points(p, palm_pose)
    return tuple(Workspace(f.name, tuple(int(i) for i in f.actuator_ids), qa_of[f.name], pts_of[f.name])
                 for f in fingers)
