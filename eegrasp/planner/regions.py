"""Independent contact regions (paper eqs. 12, 13) with exact crossings and first-contact order.

Each workspace point is classified by the object's radial distance d (negative inside): inside
`d < −g`, on the surface `−g ≤ d ≤ tol`, outside `d > tol` — the paper's "virtual inner
superquadric" with gap g.

1-actuator fingers: every sign change of d along the sweep (open → closed) is a crossing, refined on
the actuator value to |d| ≤ 1e-12 m by a batched Brent-style search (bracketed secant steps; every
step is ONE FK batch for all fingers, since FK calls dominate the cost). A finger
closing on an object stops at its first contact, so its region is that first entering crossing
(sampled points past it are reachable only through the object; they are counted, not kept). A
finger that is already inside at the open pose has no region.

Multi-actuator fingers: the region is every sampled surface point whose straight path in actuator
space from the open configuration does not pass inside (d ≥ −g at `PATH_STEPS` intermediate points).

First-contact order: 1-actuator fingers ranked by the fraction of their stroke at first contact
(fingers closing together touch in that order); multi-actuator fingers after them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from eegrasp.planner.workspace import Workspace, open_configuration, planning_points

if TYPE_CHECKING:
    from eegrasp.hand.model import Finger, Hand, Shape

DistanceFn = Callable[[np.ndarray], np.ndarray]
SURFACE_TOL = 1e-6  # m: "on the surface" includes points up to 1 µm outside
PATH_STEPS = 8
INSIDE, SURFACE, OUTSIDE = -1, 0, 1


def classify(d: np.ndarray, gap: float, tol: float = SURFACE_TOL) -> np.ndarray:
    """Label radial distances: −1 inside (d < −gap), 0 on the surface, +1 outside (d > tol)."""
    d = np.asarray(d, dtype=float)
    out = np.zeros(d.shape, dtype=np.int8)
    out[d < -gap] = INSIDE
    out[d > tol] = OUTSIDE
    return out


@dataclass(frozen=True)
class Crossing:
    """One sign change of d along a 1-actuator sweep, refined on the actuator value."""

    q: float  # actuator value at d = 0
    point: np.ndarray  # (3,)
    entering: bool  # outside → inside (closing direction)


@dataclass(frozen=True)
class Region:
    """The independent contact region of one finger: candidate points and their configurations."""

    finger: str
    points: np.ndarray  # (k, 3) palm frame
    qa: np.ndarray  # (k, na) actuator values that put the planning point there
    crossings: tuple[Crossing, ...]  # every sign change along a 1-actuator sweep
    stroke_at_contact: float | None  # fraction of the stroke at first contact (1-actuator fingers)
    sampled_on_surface: int  # how many sampled workspace points lie in the surface band
    note: str  # why the region is empty, or ""
    links: tuple[str, ...] = ()  # pad model: the link touching at each point (empty: the planning frame)
    local_points: np.ndarray | None = None  # pad model: (k, 3) the touching point in that link's frame

    @property
    def empty(self) -> bool:
        """True when the finger reaches no contact."""
        return len(self.points) == 0


@dataclass
class _Bracket:
    """A sign change of d between two actuator values of one 1-actuator finger, being refined."""

    finger: Finger
    aid: int
    a: float
    b: float
    da: float
    db: float
    entering: bool
    x: float = float("nan")
    dx: float = float("inf")
    point: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))
    hist: list[tuple[float, float]] = field(default_factory=list)  # every (q, d) evaluated

    def guess(self) -> float:
        """Next estimate of the root: inverse interpolation (q as a cubic in d) through the 4 evaluated
        points nearest the root when it falls inside the bracket, else the false-position point."""
        lo, hi = min(self.a, self.b), max(self.a, self.b)
        pts = sorted({*self.hist, (self.a, self.da), (self.b, self.db)}, key=lambda t: abs(t[1]))[:4]
        ds = np.array([t[1] for t in pts])
        if len(pts) >= 3 and len(set(ds.tolist())) == len(ds):
            xs = np.array([t[0] for t in pts])
            x = 0.0
            for i in range(len(ds)):  # Lagrange form at d = 0
                others = np.delete(ds, i)
                x += xs[i] * float(np.prod(others / (others - ds[i])))
            if lo < x < hi:
                return x
        return self.a - self.da * (self.b - self.a) / (self.db - self.da)


def _evaluate(hand: Hand, brackets: list[_Bracket], values: np.ndarray, distance: DistanceFn) -> tuple[
        np.ndarray, np.ndarray]:
    """d and points at `values` (len(brackets), K) with ONE FK batch: brackets share a configuration
    row when their actuators differ (a planning point depends on its own finger's actuators only)."""
    nb, K = values.shape
    slots: list[list[int]] = []
    for i, br in enumerate(brackets):
        for slot in slots:
            if all(brackets[j].aid != br.aid for j in slot):
                slot.append(i)
                break
        else:
            slots.append([i])
    q0 = open_configuration(hand)
    qa = np.repeat(q0[None, :], len(slots) * K, axis=0)
    row = np.empty(nb, dtype=int)
    for si, slot in enumerate(slots):
        for i in slot:
            qa[si * K : (si + 1) * K, brackets[i].aid] = values[i]
            row[i] = si
    poses = np.asarray(hand.fk(qa), dtype=float)
    pts = np.empty((nb, K, 3))
    for i, br in enumerate(brackets):
        T = poses[row[i] * K : (row[i] + 1) * K, hand.link_index[br.finger.contact_link]]
        pts[i] = T[:, :3, :3] @ np.asarray(br.finger.contact_offset, dtype=float) + T[:, :3, 3]
    d = np.asarray(distance(pts.reshape(-1, 3)), dtype=float).reshape(nb, K)
    return d, pts


def _narrow(br: _Bracket, xs: np.ndarray, ds: np.ndarray, pts: np.ndarray) -> None:
    """Keep the first sign change of d in [a, xs…, b] (ordered from a) as the new bracket."""
    order = np.argsort((xs - br.a) / (br.b - br.a))
    X = np.concatenate([[br.a], xs[order], [br.b]])
    D = np.concatenate([[br.da], ds[order], [br.db]])
    pos = D > 0.0
    k = int(np.flatnonzero(pos[:-1] != pos[1:])[0])
    br.a, br.b, br.da, br.db = float(X[k]), float(X[k + 1]), float(D[k]), float(D[k + 1])
    br.hist += [(float(x), float(v)) for x, v in zip(xs, ds, strict=True)]
    best = int(np.argmin(np.abs(ds)))
    if abs(ds[best]) < abs(br.dx):
        br.x, br.dx, br.point = float(xs[best]), float(ds[best]), pts[best].copy()


STEPS = np.array([-1e-2, -1e-3, -1e-4, 0.0, 1e-4, 1e-3, 1e-2])  # probe offsets around the secant point


def refine_crossings(
    hand: Hand, brackets: list[_Bracket], distance: DistanceFn, d_tol: float = 1e-12, max_iter: int = 12,
) -> list[tuple[float, np.ndarray, float]]:
    """Refine every bracket to |d| ≤ d_tol by bracketed secant steps, all fingers in one FK batch per step.

    A Brent-style root search: each step evaluates, per bracket, an inverse-interpolation estimate
    (false position on the first step, a cubic through the nearest evaluated points afterwards) and
    probes at ±10⁻⁴, 10⁻³, 10⁻² of the bracket width around it, so the sign change stays bracketed
    while the estimate converges superlinearly (typically 2 steps from a 120-sample sweep, i.e. 2 FK
    calls for the whole hand). Returns (q, point, d) per bracket.
    """
    for _ in range(max_iter):
        live = [br for br in brackets if abs(br.dx) > d_tol and abs(br.b - br.a) > 1e-15]
        if not live:
            break
        vals = np.empty((len(live), len(STEPS)))
        for i, br in enumerate(live):
            x = br.guess()
            lo, hi = min(br.a, br.b), max(br.a, br.b)
            vals[i] = np.clip(x + STEPS * abs(br.b - br.a), lo, hi)
        d, pts = _evaluate(hand, live, vals, distance)
        for i, br in enumerate(live):
            _narrow(br, vals[i], d[i], pts[i])
    return [(br.x, br.point, br.dx) for br in brackets]


def _sweep_brackets(finger: Finger, ws: Workspace, d: np.ndarray) -> list[_Bracket]:
    """Every sign change of d along a 1-actuator sweep, as brackets on the actuator value."""
    (aid,) = ws.actuator_ids
    pos = d > 0.0
    return [
        _Bracket(finger, aid, float(ws.qa[k, aid]), float(ws.qa[k + 1, aid]), float(d[k]), float(d[k + 1]),
                 entering=bool(pos[k]))
        for k in np.flatnonzero(pos[:-1] != pos[1:])
    ]


def _sweep_region(
    ws: Workspace, d: np.ndarray, crossings: list[Crossing], refined: list[tuple[float, np.ndarray, float]],
    gap: float, tol: float,
) -> Region:
    """Region of a 1-actuator finger: its first entering crossing (the finger stops there)."""
    (aid,) = ws.actuator_ids
    labels = classify(d, gap, tol)
    sampled = int(np.count_nonzero(labels == SURFACE))
    start, end = float(ws.qa[0, aid]), float(ws.qa[-1, aid])
    span = end - start
    na = ws.qa.shape[1]
    none = (np.zeros((0, 3)), np.zeros((0, na)))
    if d[0] <= 0.0:
        if d[0] >= -gap:  # touching already at the open pose
            return Region(ws.finger, ws.points[:1].copy(), ws.qa[:1].copy(), tuple(crossings),
                          0.0, sampled, "")
        return Region(ws.finger, *none, tuple(crossings), None, sampled, "inside the object at the open pose")
    first = next((i for i, c in enumerate(crossings) if c.entering), None)
    if first is None:
        k = int(np.argmin(d))
        if d[k] <= tol:  # grazes the surface without entering
            sl = slice(k, k + 1)
            return Region(ws.finger, ws.points[sl].copy(), ws.qa[sl].copy(), (),
                          (float(ws.qa[k, aid]) - start) / span, sampled, "")
        return Region(ws.finger, *none, (), None, sampled,
                      f"closest approach {d[k] * 1e3:.1f} mm from the surface")
    qv, point, _ = refined[first]
    q = ws.qa[0].copy()
    q[aid] = qv
    return Region(ws.finger, point[None, :].copy(), q[None, :], tuple(crossings),
                  (qv - start) / span, sampled, "")


def _path_regions(hand: Hand, ws: Workspace, distance: DistanceFn, gap: float, tol: float) -> Region:
    """Region of a multi-actuator finger: surface samples reachable on a straight path from open."""
    d = np.asarray(distance(ws.points), dtype=float)
    labels = classify(d, gap, tol)
    idx = np.flatnonzero(labels == SURFACE)
    na = ws.qa.shape[1]
    if len(idx) == 0:
        note = f"closest approach {np.min(d) * 1e3:.1f} mm from the surface" if np.min(d) > 0 else (
            "every sampled surface point lies behind the object")
        return Region(ws.finger, np.zeros((0, 3)), np.zeros((0, na)), (), None, 0, note)
    q0 = open_configuration(hand)
    s = np.arange(1, PATH_STEPS) / PATH_STEPS
    path = q0[None, None, :] + s[None, :, None] * (ws.qa[idx] - q0)[:, None, :]
    finger = next(f for f in hand.fingers if f.name == ws.finger)
    pd = np.asarray(distance(planning_points(hand, path.reshape(-1, na), [finger])[0]), float)
    clear = np.all(pd.reshape(len(idx), -1) >= -gap, axis=1)
    keep = idx[clear]
    note = "" if len(keep) else "every sampled surface point lies behind the object"
    return Region(ws.finger, ws.points[keep].copy(), ws.qa[keep].copy(), (), None,
                  len(idx), note)


def contact_regions(
    hand: Hand, workspaces: tuple[Workspace, ...], distance: DistanceFn, gap: float, tol: float = SURFACE_TOL
) -> tuple[Region, ...]:
    """ℛ (eq. 12): one region per workspace, in the hand's finger order."""
    fingers = {f.name: f for f in hand.fingers}
    dist = {ws.finger: np.asarray(distance(ws.points), dtype=float) for ws in workspaces}
    sweeps = [ws for ws in workspaces if len(ws.actuator_ids) == 1]
    per: dict[str, list[_Bracket]] = {ws.finger: _sweep_brackets(fingers[ws.finger], ws, dist[ws.finger])
                                      for ws in sweeps}
    flat = [br for ws in sweeps for br in per[ws.finger]]
    refined = refine_crossings(hand, flat, distance)
    out: dict[str, Region] = {}
    k = 0
    for ws in sweeps:
        mine = refined[k : k + len(per[ws.finger])]
        k += len(per[ws.finger])
        crossings = [Crossing(qv, pt, br.entering)
                     for (qv, pt, _), br in zip(mine, per[ws.finger], strict=True)]
        out[ws.finger] = _sweep_region(ws, dist[ws.finger], crossings, mine, gap, tol)
    for ws in workspaces:
        if ws.finger not in out:
            out[ws.finger] = _path_regions(hand, ws, distance, gap, tol)
    return tuple(out[ws.finger] for ws in workspaces)


def first_contact_order(regions: tuple[Region, ...]) -> tuple[str, ...]:
    """Fingers with a region, in the order they touch when closing together from the open pose."""
    touching = [r for r in regions if not r.empty]
    return tuple(r.finger for r in sorted(
        touching, key=lambda r: (r.stroke_at_contact is None, r.stroke_at_contact or 0.0)))


def validity_reason(regions: tuple[Region, ...], opposing: str) -> str | None:
    """Section VI-A-2: ≥ 2 regions, the opposing finger among them; else a one-line reason."""
    by_name = {r.finger: r for r in regions}
    touching = [r.finger for r in regions if not r.empty]
    opp = by_name.get(opposing)
    if opp is None or opp.empty:
        why = f" ({opp.note})" if opp is not None and opp.note else ""
        return f"{opposing} (the opposing finger) reaches no contact region{why}"
    if len(touching) < 2:
        others = "; ".join(f"{r.finger}: {r.note}" for r in regions if r.empty and r.note)
        if len(regions) < 2:
            return f"only {touching[0]} reaches the object: a grasp needs two contact regions (the hand has one finger)"
        return f"only {touching[0]} reaches the object: a grasp needs two contact regions" + (
            f" ({others})" if others else "")
    return None


def _shape_points(shape: Shape) -> np.ndarray:
    """Points on a collision shape in its own frame: corners/rims/poles or (subsampled) vertices."""
    kind = shape.kind
    if kind == "box":
        h = np.asarray(shape.size, float) / 2.0
        c = np.array([[x, y, z] for x in (-1, 0, 1) for y in (-1, 0, 1) for z in (-1, 0, 1)], float)
        return c * h
    if kind == "cylinder":
        r, length = float(shape.size[0]), float(shape.size[1])
        th = 2 * np.pi * np.arange(12) / 12
        rim = np.stack([r * np.cos(th), r * np.sin(th), np.zeros(12)], axis=1)
        ends = [rim + np.array([0.0, 0.0, z]) for z in (-length / 2, 0.0, length / 2)]
        return np.vstack([*ends, np.zeros((1, 3))])
    if kind == "sphere":
        r = float(shape.size[0])
        return np.vstack([np.zeros((1, 3)), r * np.eye(3), -r * np.eye(3)])
    v = np.asarray(shape.vertices, float)
    step = max(1, len(v) // 400)
    return v[::step]


_LINK_POINTS: dict[int, tuple[Any, tuple[str, ...], np.ndarray, np.ndarray]] = {}


def _link_points(hand: Hand) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """Every link's collision sample points in its own frame, stacked once per hand (cached)."""
    hit = _LINK_POINTS.get(id(hand))
    if hit is not None and hit[0] is hand:
        return hit[1], hit[2], hit[3]
    names: list[str] = []
    owner: list[np.ndarray] = []
    local: list[np.ndarray] = []
    for link, shapes in (hand.collision or {}).items():
        if not shapes:
            continue
        for s in shapes:
            o = np.asarray(s.origin, float)
            pts = _shape_points(s) @ o[:3, :3].T + o[:3, 3]
            local.append(pts)
            owner.append(np.full(len(pts), len(names)))
        names.append(link)
    if not local:
        entry: tuple[Any, tuple[str, ...], np.ndarray, np.ndarray] = (hand, (), np.zeros((0, 3)), np.zeros(0, int))
    else:
        entry = (hand, tuple(names), np.vstack(local), np.concatenate(owner))
    _LINK_POINTS.clear()  # one hand at a time is the common case; keep the cache small
    _LINK_POINTS[id(hand)] = entry
    return entry[1], entry[2], entry[3]


def link_sample_points(hand: Hand) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """(link names, (P, 3) collision sample points in their link's frame, (P,) owner index), cached per hand."""
    return _link_points(hand)


def penetrating_links(
    hand: Hand, qa: np.ndarray, distance: DistanceFn, gap: float, exclude: set[str],
    poses: np.ndarray | None = None,
) -> list[tuple[str, float]]:
    """Links (not in `exclude`) whose collision geometry is deeper than `gap` inside the object.

    `poses` (n_links, 4, 4): the link poses at `qa` when the caller already has them.
    """
    if poses is None:
        poses = np.asarray(hand.fk(np.asarray(qa, float)[None, :]), float)[0]
    names, local, owner = _link_points(hand)
    if not names:
        return []
    T = poses[[hand.link_index[n] for n in names]][owner]  # (P, 4, 4) pose of each point's link
    world = np.einsum("pij,pj->pi", T[:, :3, :3], local) + T[:, :3, 3]
    d = np.asarray(distance(world), float)
    depth = np.full(len(names), -np.inf)
    np.maximum.at(depth, owner, -d)
    out = [(n, float(depth[k])) for k, n in enumerate(names) if n not in exclude and depth[k] > gap]
    return sorted(out, key=lambda t: hand.link_index[t[0]])


def shared_actuator_stops(hand: Hand, regions: tuple[Region, ...], tol: float = 1e-6) -> tuple[Region, ...]:
    """Fingers sharing one actuator stop together: only those touching at the earliest stroke keep contact.

    A parallel gripper's two jaws close on one motor; the motor stops when the first jaw touches, so a
    jaw whose own first contact lies further along the stroke never reaches the object.
    """
    fingers = {f.name: f for f in hand.fingers}
    out = list(regions)
    groups: dict[tuple[int, ...], list[tuple[int, float]]] = {}  # motor → (region, stroke at contact)
    for i, r in enumerate(regions):
        ids = tuple(int(a) for a in fingers[r.finger].actuator_ids)
        if len(ids) == 1 and not r.empty and r.stroke_at_contact is not None:
            groups.setdefault(ids, []).append((i, r.stroke_at_contact))
    for members in groups.values():
        first = min(stroke for _, stroke in members)
        leader = next(regions[i].finger for i, stroke in members if stroke == first)
        for i, stroke in members:
            r = regions[i]
            if stroke - first > tol:
                na = r.qa.shape[1]
                out[i] = Region(r.finger, np.zeros((0, 3)), np.zeros((0, na)), r.crossings, None,
                                r.sampled_on_surface, f"its motor stops when {leader} touches first")
    return tuple(out)
