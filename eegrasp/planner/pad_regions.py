"""Contact regions of the pad model (`--contact-point pad`, the default): first touch of each finger's
collision geometry, not of its planning frame (issue #11).

A closing finger stops when any of the solids its own motors move — pad, distal, middle or proximal
phalanx — first meets the object. That first touch is the finger's contact: the point on the object
surface (the superquadric's normal there), the link that touches and the touching point in that
link's frame (for the contact Jacobian). When the first solid to touch is not the fingertip link,
the contact is *modelled on that phalanx* (the finger's force acts there) and the plan says so.

1-actuator fingers: the sweep (the workspace's samples, open → closed) is screened with each shape's
bounding-box bound; candidate samples are evaluated in order until the first touching one, and the
touch is refined on the motor value (touch.refine_segments). Multi-actuator fingers: sampled
configurations whose geometry lies within the surface band (topped up to MAX_CANDIDATES with the
least deep configurations inside) are each moved back along the straight path from the open
configuration to where that path first touches (so every kept point is a touch reached from
outside, with no penetration).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from eegrasp.planner.regions import SURFACE_TOL, Crossing, Region
from eegrasp.planner.touch import (
    Geometry,
    Posed,
    Segment,
    Touch,
    build_geometry,
    evaluate_segments,
    feature_values,
    pose_geometry,
    refine_segments,
    shape_bounds,
    touch_at,
)
from eegrasp.planner.workspace import (
    Workspace,
    disjoint_groups,
    finger_samples,
    fingertip_workspaces,
    open_configuration,
)

if TYPE_CHECKING:
    from eegrasp.hand.model import Finger, Hand
    from eegrasp.objects.superquadric import Superquadric

CHUNK = 12  # sweep samples evaluated per batch while looking for the first touch
MAX_CANDIDATES = 16  # multi-actuator fingers: at least this many sampled configurations are moved to a touch
PATH_STEPS = 8


@dataclass(frozen=True)
class HandGeometry:
    """The solids each finger's own motors move, as one geometry (shapes indexed per finger)."""

    geom: Geometry
    shapes: dict[str, np.ndarray]  # finger → indices of its shapes in geom


def moving_links(hand: Hand, finger: Finger) -> tuple[str, ...]:
    """The finger's links moved by its own actuators (a coupled or actuated joint on their path)."""
    acts = {hand.actuators[i] for i in finger.actuator_ids}
    out = []
    for link in finger.links:
        path = hand.path_joints(link)
        if any(hand.mimic_root(hand.joints[i].name) in acts for i in path):
            out.append(link)
    return tuple(out)


_CACHE: dict[int, tuple[Hand, HandGeometry]] = {}


def hand_geometry(hand: Hand) -> HandGeometry:
    """Touch geometry of every finger (built once per hand)."""
    hit = _CACHE.get(id(hand))
    if hit is not None and hit[0] is hand:
        return hit[1]
    links: list[str] = []
    owner: list[str] = []
    for f in hand.fingers:
        mine = moving_links(hand, f) or (f.tip,)
        links += mine
        owner += [f.name] * len(mine)
    geom = build_geometry(hand, links)
    by_link_pos = [owner[i] for i, n in enumerate(links) if (hand.collision or {}).get(n)]
    shape_owner = np.array([by_link_pos[li] for li in geom.shape_link], dtype=object)
    out = HandGeometry(geom, {f.name: np.flatnonzero(shape_owner == f.name) for f in hand.fingers})
    _CACHE.clear()
    _CACHE[id(hand)] = (hand, out)
    return out


def _region(finger: str, touches: list[tuple[np.ndarray, Touch]], crossings: tuple[Crossing, ...],
            stroke: float | None, sampled: int, na: int, note: str = "") -> Region:
    """A Region carrying the touch data (object points, links, link-frame points)."""
    if not touches:
        return Region(finger, np.zeros((0, 3)), np.zeros((0, na)), crossings, stroke, sampled, note)
    return Region(finger, np.array([t.object_point for _, t in touches]), np.array([q for q, _ in touches]),
                  crossings, stroke, sampled, note,
                  tuple(t.link for _, t in touches), np.array([t.local_point for _, t in touches]))


def _sweep_poses(hand: Hand, sweeps: list[Workspace]) -> tuple[np.ndarray, dict[str, slice]]:
    """Link poses of every sweep sample, fingers with disjoint actuators sharing rows: ONE FK call."""
    fingers = {f.name: f for f in hand.fingers}
    by_ws = {w.finger: w for w in sweeps}
    n = len(sweeps[0].qa)
    q0 = open_configuration(hand)
    rows, where = [], {}
    for gi, group in enumerate(disjoint_groups([fingers[w.finger] for w in sweeps])):
        combined = np.repeat(q0[None, :], n, axis=0)
        for f in group:
            ids = list(f.actuator_ids)
            combined[:, ids] = by_ws[f.name].qa[:, ids]
            where[f.name] = slice(gi * n, (gi + 1) * n)
        rows.append(combined)
    return np.asarray(hand.fk(np.concatenate(rows)), dtype=float), where


def _first_touches(hg: HandGeometry, poses: np.ndarray, where: dict[str, slice], sq: Superquadric
                   ) -> tuple[dict[str, np.ndarray], dict[str, tuple[int, Callable[[], Touch] | None]]]:
    """Per finger: values along its sweep (bounds where not evaluated) and its first touching sample
    (index, its contact computed on demand: refinement usually moves past it), −1 when none.
    Candidates are evaluated in order, CHUNK at a time, all fingers in one feature evaluation per chunk."""
    geom = hg.geom
    posed = _posed(geom, poses)
    bounds = shape_bounds(geom, poses, sq, posed)
    values: dict[str, np.ndarray] = {}
    cand: dict[str, np.ndarray] = {}
    for name, sl in where.items():
        values[name] = bounds[sl][:, hg.shapes[name]].min(axis=1)
        cand[name] = np.flatnonzero(values[name] <= 0.0)
    found: dict[str, tuple[int, Callable[[], Touch] | None]] = {}
    pos = {name: 0 for name in where}
    while True:
        todo = [nm for nm in where if nm not in found and pos[nm] < len(cand[nm])]
        if not todo:
            break
        need = np.full(bounds.shape, np.inf)
        picks = {}
        for nm in todo:
            rows = cand[nm][pos[nm] : pos[nm] + CHUNK] + where[nm].start
            picks[nm] = rows
            need[np.ix_(rows, hg.shapes[nm])] = bounds[np.ix_(rows, hg.shapes[nm])]
            pos[nm] += CHUNK
        allrows = np.unique(np.concatenate(list(picks.values())))
        at = None if posed is None else posed.at(allrows)
        vals, best = feature_values(geom, poses[allrows], sq, need[allrows], at)
        index = {int(r): i for i, r in enumerate(allrows)}
        for nm, rows in picks.items():
            v = np.array([vals[index[int(r)], hg.shapes[nm]].min() for r in rows])
            values[nm][rows - where[nm].start] = v
            hit = np.flatnonzero(v <= 0.0)
            if len(hit):
                r = int(rows[hit[0]])
                found[nm] = (r - where[nm].start, functools.partial(touch_at, geom, poses[allrows], index[r], vals,
                                                                    best, sq, hg.shapes[nm]))
    for nm in where:
        found.setdefault(nm, (-1, None))
    return values, found


SweepPoses = tuple[np.ndarray, dict[str, slice]]

_POSED: dict[int, tuple[np.ndarray, Geometry, Posed | None]] = {}


def _posed(geom: Geometry, poses: np.ndarray) -> Posed | None:
    """The features placed at memoised (read-only) sweep poses, from the second evaluation of a sweep
    on: they do not depend on the object, and a search evaluates the same sweep against hundreds of
    object poses, while a single plan (`eegrasp plan`) needs only the few pairs the bounds leave and
    would pay for placing all of them (~20 ms). None for poses computed for one plan and for a
    sweep's first use; both paths give the same bits (`feature_values`)."""
    if poses.flags.writeable:
        return None
    hit = _POSED.get(id(poses))
    if hit is None or hit[0] is not poses or hit[1] is not geom:
        _POSED.clear()
        _POSED[id(poses)] = (poses, geom, None)
        return None
    if hit[2] is None:
        _POSED[id(poses)] = (poses, geom, pose_geometry(geom, poses))
    return _POSED[id(poses)][2]


_WS_CACHE: dict[tuple[int, int, int], tuple[Hand, tuple[tuple[Workspace, ...], SweepPoses | None]]] = {}


def pad_workspaces(hand: Hand, n: int, seed: int) -> tuple[tuple[Workspace, ...], SweepPoses | None]:
    """Workspaces (eqs. 10, 11) and, when every finger has one actuator, the link poses of the sweeps
    from the SAME single FK call (the planning points are read off those poses).

    They depend on the hand, n and seed only, not on the object: memoised for the last hand (a search
    plans hundreds of poses with one hand; the arrays are read-only so no caller can change them)."""
    key = (id(hand), n, seed)
    hit = _WS_CACHE.get(key)
    if hit is not None and hit[0] is hand:
        return hit[1]
    out = _pad_workspaces(hand, n, seed)
    for w in out[0]:
        w.qa.flags.writeable = False
        w.points.flags.writeable = False
    if out[1] is not None:
        out[1][0].flags.writeable = False
    if len(_WS_CACHE) >= 8 or any(k[0] != id(hand) for k in _WS_CACHE):
        _WS_CACHE.clear()
    _WS_CACHE[key] = (hand, out)
    return out


def _pad_workspaces(hand: Hand, n: int, seed: int) -> tuple[tuple[Workspace, ...], SweepPoses | None]:
    """pad_workspaces, computed."""
    fingers = [f for f in hand.fingers if len(f.actuator_ids) > 0]
    if any(len(f.actuator_ids) != 1 for f in fingers):
        return fingertip_workspaces(hand, n, seed), None
    bare = [Workspace(f.name, tuple(int(i) for i in f.actuator_ids),
                      finger_samples(hand, tuple(int(i) for i in f.actuator_ids), n, seed + k), np.zeros((0, 3)))
            for k, f in enumerate(fingers)]
    poses, where = _sweep_poses(hand, bare)
    out = []
    for f, w in zip(fingers, bare, strict=True):
        T = poses[where[f.name], hand.link_index[f.contact_link]]
        pts = T[:, :3, :3] @ np.asarray(f.contact_offset, dtype=float) + T[:, :3, 3]
        out.append(Workspace(w.finger, w.actuator_ids, w.qa, pts))
    return tuple(out), (poses, where)


def sweep_regions(hand: Hand, sweeps: list[Workspace], sq: Superquadric, gap: float,
                  sweep_poses: SweepPoses | None = None, base: np.ndarray | None = None) -> dict[str, Region]:
    """Regions of 1-actuator fingers: the first touch of each finger's geometry along its sweep.
    `base`: the values the other actuators hold during refinement (default open; planner.shared holds
    a shared motor at a candidate value, the sweeps' rows carry the same value)."""
    if not sweeps:
        return {}
    hg = hand_geometry(hand)
    na = hand.n_actuators
    poses, where = sweep_poses if sweep_poses is not None else _sweep_poses(hand, sweeps)
    values, found = _first_touches(hg, poses, where, sq)
    out: dict[str, Region] = {}
    segs: dict[str, Segment] = {}
    for w in sweeps:
        v = values[w.finger]
        sampled = int(np.count_nonzero((v >= -gap) & (v <= SURFACE_TOL)))
        k, t = found[w.finger]
        if k < 0:
            kc, tc = _closest(hg, w.finger, poses[where[w.finger]], sq)
            if tc.value <= SURFACE_TOL:  # grazes the surface without entering: a touch at that sample
                (aid,) = w.actuator_ids
                stroke = float(w.qa[kc, aid] - w.qa[0, aid]) / float(w.qa[-1, aid] - w.qa[0, aid])
                out[w.finger] = _region(w.finger, [(w.qa[kc].copy(), tc)], (), stroke, sampled, na)
            else:
                out[w.finger] = _region(w.finger, [], (), None, sampled, na,
                                        f"closest approach {tc.value * 1e3:.1f} mm from the surface")
        elif k == 0:
            assert t is not None
            t0 = t()
            if t0.value >= -gap:
                out[w.finger] = _region(w.finger, [(w.qa[0].copy(), t0)], (), 0.0, sampled, na)
            else:
                out[w.finger] = _region(w.finger, [], (), None, sampled, na, "inside the object at the open pose")
        else:
            segs[w.finger] = Segment(w.actuator_ids, hg.shapes[w.finger], w.qa[k - 1].copy(), w.qa[k].copy(),
                                     0.0, 1.0, float(v[k - 1]), float(v[k]), pending=t)
            out[w.finger] = _region(w.finger, [], (), None, sampled, na)
    refine_segments(hand, hg.geom, list(segs.values()), sq, open_configuration(hand) if base is None else base)
    by_ws = {w.finger: w for w in sweeps}
    for name, seg in segs.items():
        (aid,) = by_ws[name].actuator_ids
        qa = by_ws[name].qa
        start, end = float(qa[0, aid]), float(qa[-1, aid])
        q = seg.config(np.array([seg.b]))[0]
        assert seg.touch is not None
        cross = (Crossing(float(q[aid]), seg.touch.object_point.copy(), True),)
        out[name] = _region(name, [(q, seg.touch)], cross, (float(q[aid]) - start) / (end - start),
                            out[name].sampled_on_surface, na)
    return out


def _closest(hg: HandGeometry, finger: str, poses: np.ndarray, sq: Superquadric) -> tuple[int, Touch]:
    """The sweep sample of smallest bound and the finger's nearest feature there (evaluated exactly)."""
    b = shape_bounds(hg.geom, poses, sq, shapes=hg.shapes[finger])[:, hg.shapes[finger]].min(axis=1)
    k = int(np.argmin(b))
    force = np.full((1, hg.geom.n_shapes), np.inf)
    force[0, hg.shapes[finger]] = -1.0
    vals, best = feature_values(hg.geom, poses[k : k + 1], sq, force)
    return k, touch_at(hg.geom, poses[k : k + 1], 0, vals, best, sq, hg.shapes[finger])


def path_regions(hand: Hand, ws: Workspace, sq: Superquadric, gap: float) -> Region:
    """Region of a multi-actuator finger: band samples moved back to their path's first touch."""
    hg = hand_geometry(hand)
    mine = hg.shapes[ws.finger]
    na = hand.n_actuators
    poses = np.asarray(hand.fk(ws.qa), dtype=float)
    bounds = shape_bounds(hg.geom, poses, sq, shapes=mine)
    values = bounds[:, mine].min(axis=1)
    live = np.flatnonzero(values <= gap)
    if len(live):
        force = np.where(np.isfinite(bounds[live]), np.minimum(bounds[live], 0.0) - 1.0, np.inf)  # every shape exactly
        vals, _ = feature_values(hg.geom, poses[live], sq, force)
        values[live] = vals[:, mine].min(axis=1)
    band = np.flatnonzero((values >= -gap) & (values <= SURFACE_TOL))
    if len(band) < MAX_CANDIDATES:  # few samples in the band: move inside ones back to their first touch too
        inside = np.flatnonzero(values < -gap)
        band = np.concatenate([band, inside[np.argsort(-values[inside], kind="stable")][: MAX_CANDIDATES - len(band)]])
    if len(band) == 0:
        note = (f"closest approach {np.min(values) * 1e3:.1f} mm from the surface" if np.min(values) > 0
                else "every sampled surface point lies behind the object")
        return _region(ws.finger, [], (), None, 0, na, note)
    q0 = open_configuration(hand)
    steps = np.arange(0, PATH_STEPS + 1) / PATH_STEPS
    probe = [Segment(ws.actuator_ids, mine, q0, ws.qa[c].copy(), 0.0, 1.0, 1.0, -1.0) for c in band]
    pv, touch = evaluate_segments(hand, hg.geom, probe, np.tile(steps, (len(band), 1)), sq, q0)
    segs = []
    for i, g in enumerate(probe):
        if not pv[i, 0] > 0:
            continue  # touching at the open configuration already: no path from outside
        hits = np.flatnonzero(pv[i] <= 0.0)
        if len(hits):
            j = int(hits[0])
            g.a, g.b = float(steps[j - 1]), float(steps[j])
            g.va, g.vb = float(pv[i, j - 1]), float(pv[i, j])
        else:  # grazing within SURFACE_TOL but outside: the sample itself (a bracket of width 0, not refined)
            j = PATH_STEPS
            g.a = g.b = float(steps[j])
            g.va = g.vb = float(pv[i, j])
        g.pending = functools.partial(touch, i, j)
        segs.append(g)
    refine_segments(hand, hg.geom, segs, sq, q0)
    touches = [(g.config(np.array([g.b]))[0], g.touch) for g in segs if g.touch is not None and g.vb <= SURFACE_TOL]
    note = "" if touches else "every sampled surface point lies behind the object"
    return _region(ws.finger, touches, (), None, len(band), na, note)


def pad_contact_regions(hand: Hand, workspaces: tuple[Workspace, ...], sq: Superquadric, gap: float,
                        sweep_poses: SweepPoses | None = None) -> tuple[Region, ...]:
    """ℛ (eq. 12) of the pad model: one region per workspace, in the hand's finger order."""
    sweeps = [w for w in workspaces if len(w.actuator_ids) == 1]
    out = sweep_regions(hand, sweeps, sq, gap, sweep_poses if len(sweeps) == len(workspaces) else None)
    for w in workspaces:
        if w.finger not in out:
            out[w.finger] = path_regions(hand, w, sq, gap)
    return tuple(out[w.finger] for w in workspaces)
