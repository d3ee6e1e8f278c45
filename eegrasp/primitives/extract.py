"""`extract_primitives`: every ROSEE primitive of a hand, by rules and seeded collision sampling.

Stages (timed in `PrimitiveSet.stats["timings"]`): `setup` (tip map, collision objects),
`kinematic` (Trig/TipFlex/FingFlex/SJMT), `tight` (PinchTight), `loose` (PinchLoose: widened
check, then distances) and `multi` (MultiplePinchTight_N). FK is batched over all samples of a
stage; a numpy bounding-sphere broad phase prunes (sample, pair) candidates before coal.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from eegrasp.errors import InputError
from eegrasp.hand.model import _all_rotations, _rodrigues_terms
from eegrasp.primitives.model import Primitive, PrimitiveSet, State, make_primitive, sort_key
from eegrasp.primitives.rules import TipMap, kinematic_primitives, tip_map
from eegrasp.primitives.sampling import grid, stage_rng, uniform, widened_limits

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand
    from eegrasp.jsonio import JsonObject

KEEP = 3  # states kept per pinch (ROSEE)
Progress = Callable[[str, int, int], None]


LooseDistance = Literal["origin", "surface"]  # pinchLoose distance: between the tips' origins or their surfaces


@dataclass(frozen=True)
class ExtractSettings:
    """Knobs of one extraction run (defaults = ROSEE's sample counts, seed 0, 31-point grid)."""

    seed: int = 0
    samples_tight: int = 5000
    samples_loose: int = 5000
    samples_loose_distance: int = 5000
    samples_multi: int = 3000
    grid_points: int = 31
    grid_max_dof: int = 3
    strict: bool = True
    loose_distance: LooseDistance = "origin"
    whole_finger: bool = False
    collision: bool = True

    def __post_init__(self) -> None:
        """Validate once, at construction: reject counts outside their bounds and unknown modes (exit 2)."""
        for name in ("samples_tight", "samples_loose", "samples_loose_distance", "samples_multi"):
            v = getattr(self, name)
            if not isinstance(v, int) or not 0 < v <= MAX_SAMPLES:
                flag = "--" + name.replace("_", "-")
                raise InputError.at(flag, None, f"sample count must be a positive integer up to {MAX_SAMPLES}, "
                                    f"got {v}", f"give {flag} N with 1 ≤ N ≤ {MAX_SAMPLES}")
        if not isinstance(self.grid_points, int) or not 2 <= self.grid_points <= MAX_GRID_POINTS:
            raise InputError.at("--grid-points", None, f"must be 2 to {MAX_GRID_POINTS}, got {self.grid_points}",
                                "give --grid-points 31 (endpoints included)")
        if not isinstance(self.grid_max_dof, int) or not 0 <= self.grid_max_dof <= MAX_GRID_DOF:
            raise InputError.at("--grid-max-dof", None, f"must be 0 to {MAX_GRID_DOF}, got {self.grid_max_dof}",
                                "give 0 to disable the grid, 3 by default")
        if self.grid_points ** self.grid_max_dof > MAX_GRID_TOTAL:
            raise InputError.at("--grid-points", None, f"{self.grid_points} points per axis on up to "
                                f"{self.grid_max_dof} joints is {self.grid_points ** self.grid_max_dof} grid points "
                                f"(limit {MAX_GRID_TOTAL})", "lower --grid-points or --grid-max-dof")
        if self.loose_distance not in ("origin", "surface"):
            raise InputError.at("--loose-distance", None, f"unknown mode {self.loose_distance!r}",
                                "use origin or surface")
        if not isinstance(self.seed, int) or not 0 <= self.seed < 2**63:
            raise InputError.at("--seed", None, f"seed must be a non-negative integer, got {self.seed}",
                                "give --seed 0")


MAX_SAMPLES = 200_000  # per sampling stage: 40× the defaults, bounded time and memory
MAX_GRID_POINTS = 1001
MAX_GRID_DOF = 6
MAX_GRID_TOTAL = 2_000_000


@dataclass
class _Cand:
    """A candidate state: quality, generation order, stored positions and optional data."""

    quality: float
    order: int
    q: np.ndarray
    optional: JsonObject


def _select(cands: list[_Cand], descending: bool, keep: int = KEEP) -> list[_Cand]:
    """Best `keep` candidates by quality (ties: generation order, grid first), distinct configs only."""
    cands = sorted(cands, key=lambda c: ((-c.quality if descending else c.quality), c.order))
    out: list[_Cand] = []
    seen: set[bytes] = set()
    for c in cands:
        k = c.q.tobytes()
        if k in seen:
            continue
        seen.add(k)
        out.append(c)
        if len(out) == keep:
            break
    return out


class ExtractContext:
    """Shared per-run data: hand, tip map, colliders, limits, timings."""

    def __init__(self, hand: Hand, settings: ExtractSettings, progress: Progress | None) -> None:
        from eegrasp.hand.collision import TipCollider

        self.hand = hand
        self.s = settings
        self.progress = progress
        self.tm: TipMap = tip_map(hand)
        self.fingers = self.tm.fingers
        self.tips = self.tm.tips
        self.nf = len(self.fingers)
        self.na = hand.n_actuators
        self.rest = np.asarray(hand.actuator_rest, dtype=float)
        self.lo = np.asarray(hand.actuator_lower, dtype=float)
        self.hi = np.asarray(hand.actuator_upper, dtype=float)
        self.aidx = hand.actuator_index
        self.tip_ids = np.array([hand.link_index[t] for t in self.tips], dtype=int)
        self.fk = TipFK(hand, self.tips)
        self.collider = TipCollider(self.tips, hand.collision)
        self.fjoints = [np.array([self.aidx[a] for a in self.tm.joints_of(f)], dtype=int) for f in self.fingers]
        self.pairs = list(itertools.combinations(range(self.nf), 2))
        self.pair_cols = {p: np.union1d(self.fjoints[p[0]], self.fjoints[p[1]]).astype(int) for p in self.pairs}
        self.whole = _WholeFinger(hand, self) if settings.whole_finger else None
        self.narrow_calls = 0
        self.samples = 0

    def tick(self, stage: str, done: int, total: int) -> None:
        """Report progress if a callback was given."""
        if self.progress is not None:
            self.progress(stage, done, total)

    def tip_poses(self, Q: np.ndarray) -> np.ndarray:
        """(N, nf, 4, 4) tip link poses (FK batched over all rows, only the joints above the tips)."""
        self.samples += len(Q)
        if len(Q) == 0:
            return np.zeros((0, self.nf, 4, 4))
        chunk = 16384  # bounds the FK intermediates (per-link (N, 4, 4) arrays) for large counts
        return np.concatenate([self.fk.poses(self.hand.joint_positions(Q[i:i + chunk]))
                               for i in range(0, len(Q), chunk)])

    def keep_cols(self, q: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Rest pose with `cols` taken from q (joints that cannot affect the contact go to rest)."""
        out = self.rest.copy()
        out[cols] = q[cols]
        return out

    def grid_for(self, cols: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Grid rows over `cols` when small enough (≤ grid_max_dof), else an empty (0, na) array."""
        if len(cols) == 0 or len(cols) > self.s.grid_max_dof:
            return np.zeros((0, self.na))
        return grid(self.rest, lo, hi, cols.tolist(), self.s.grid_points)


class TipFK:
    """Batched forward kinematics of a few links only: the joints on their root paths, in order."""

    def __init__(self, hand: Hand, links: Sequence[str]) -> None:
        self.links = tuple(links)
        plan = sorted({i for ln in self.links for i in hand.path_joints(ln)})
        self.steps = [(i, hand.joints[i]) for i in plan]
        self.root = hand.root
        self.joints = np.array(plan, dtype=int)
        self.rodrigues = np.stack([_rodrigues_terms(np.asarray(j.axis, float)) for _, j in self.steps]
                                  ) if plan else np.zeros((0, 3, 9))  # (len(plan), 3, 9), once

    def poses(self, q: np.ndarray) -> np.ndarray:
        """Joint positions (N, nj) → (N, len(links), 4, 4) root-frame poses of the links."""

        n = q.shape[0]
        eye = np.broadcast_to(np.eye(4), (n, 4, 4))
        pose: dict[str, np.ndarray] = {self.root: eye}
        rot = _all_rotations(self.rodrigues, q[:, self.joints])  # (N, len(steps), 3, 3), as Hand.fk_joints
        for k, (i, j) in enumerate(self.steps):
            base = pose[j.parent] @ j.origin
            if j.type == "fixed":
                pose[j.child] = base
                continue
            out = base.copy()
            if j.type == "prismatic":
                out[:, :3, 3] += (base[:, :3, :3] @ j.axis) * q[:, i, None]
            else:
                out[:, :3, :3] = base[:, :3, :3] @ rot[:, k]
            pose[j.child] = out
        return np.stack([pose[ln] if ln in pose else eye for ln in self.links], axis=1)


class _WholeFinger:
    """Optional whole-finger filter: reject a pinch state in which any link of an involved finger
    penetrates another finger's link (other than the intended tip–tip contacts).

    Links shared by all fingers (the palm) are ignored; so are pairs within one finger (neighbouring
    phalanges touch at their joints). Fingers not in the pinch stay at rest and are checked too.
    """

    CHUNK = 64

    def __init__(self, hand: Hand, ctx: ExtractContext) -> None:
        from eegrasp.hand.collision import TipCollider

        self.hand = hand
        per_finger = [[ln for ln in f.links if hand.collision.get(ln)] for f in hand.fingers]
        count: dict[str, int] = {}
        for x in per_finger:
            for ln in set(x):
                count[ln] = count.get(ln, 0) + 1
        owner: dict[str, int] = {}
        for k, x in enumerate(per_finger):
            for ln in x:
                if count[ln] == 1:
                    owner[ln] = k
        self.links = sorted(owner, key=lambda ln: hand.link_index[ln])
        self.owner = np.array([owner[ln] for ln in self.links], dtype=int)
        self.collider = TipCollider(self.links, hand.collision) if self.links else None
        self.is_tip = np.array([ln == hand.fingers[owner[ln]].tip for ln in self.links], dtype=bool)
        self.fk = TipFK(hand, self.links) if self.links else None

    def _pairs(self, fingers: Sequence[int]) -> np.ndarray:
        """Link index pairs to check for a pinch of `fingers`."""
        inv = set(fingers)
        out = []
        for x, y in itertools.combinations(range(len(self.links)), 2):
            fx, fy = self.owner[x], self.owner[y]
            if fx == fy or (fx not in inv and fy not in inv):
                continue
            if fx in inv and fy in inv and self.is_tip[x] and self.is_tip[y]:
                continue  # the intended contact
            out.append((x, y))
        return np.array(out, dtype=int).reshape(-1, 2)

    def first_ok(self, ranked: list[_Cand], fingers: Sequence[int], keep: int) -> list[_Cand]:
        """The first `keep` candidates (rank order) with no other link–link penetration."""
        if self.collider is None or self.fk is None:
            return ranked[:keep]
        pairs = self._pairs(fingers)
        if len(pairs) == 0:
            return ranked[:keep]
        out: list[_Cand] = []
        for start in range(0, len(ranked), self.CHUNK):
            chunk = ranked[start:start + self.CHUNK]
            Q = np.stack([c.q for c in chunk])
            poses = self.fk.poses(self.hand.joint_positions(Q))
            mask = self.collider.broad_phase(poses, pairs)
            for k, c in enumerate(chunk):
                clash = any(self.collider.collides(int(x), int(y), poses[k, x], poses[k, y])
                            for x, y in pairs[mask[k]].tolist())
                if not clash:
                    out.append(c)
                    if len(out) == keep:
                        return out
        return out


def pair_hits(ctx: ExtractContext, poses: np.ndarray, pairs: Sequence[tuple[int, int]], depth: bool,
                 rows: np.ndarray | None = None) -> dict[tuple[int, int], list[tuple[int, Any]]]:
    """Colliding (sample, Contact) per pair; rows limits which samples each pair considers."""
    out: dict[tuple[int, int], list[tuple[int, Any]]] = {p: [] for p in pairs}
    if not pairs or len(poses) == 0:
        return out
    arr = np.array(pairs, dtype=int)
    mask = ctx.collider.broad_phase(poses, arr)
    if rows is not None:
        mask &= rows
    col = ctx.collider
    for k, (a, b) in enumerate(pairs):
        hits = out[(a, b)]
        for n in np.flatnonzero(mask[:, k]).tolist():
            c = col.query(a, b, poses[n, a], poses[n, b], depth)
            if c is not None:
                hits.append((n, c))
    ctx.narrow_calls = col.narrow_calls
    return out


def _stage_tight(ctx: ExtractContext) -> tuple[list[Primitive], set[tuple[int, int]]]:
    """PinchTight: grid (small pairs) then random samples; keep the 3 deepest per pair."""
    s = ctx.s
    Qr = uniform(stage_rng(s.seed, "tight"), ctx.lo, ctx.hi, s.samples_tight)
    grids = [ctx.grid_for(ctx.pair_cols[p], ctx.lo, ctx.hi) for p in ctx.pairs]
    owner = np.concatenate([np.full(len(g), k) for k, g in enumerate(grids)]) if grids else np.zeros(0, int)
    Qg = np.concatenate(grids) if grids else np.zeros((0, ctx.na))
    Q = np.concatenate([Qg, Qr])
    poses = ctx.tip_poses(Q)
    ng = len(Qg)
    rows = np.ones((len(Q), len(ctx.pairs)), dtype=bool)
    rows[:ng] = owner[:, None] == np.arange(len(ctx.pairs))[None, :]
    ctx.tick("PinchTight", 0, len(ctx.pairs))
    mask = ctx.collider.broad_phase(poses, np.array(ctx.pairs, dtype=int)) & rows
    prims: list[Primitive] = []
    tight: set[tuple[int, int]] = set()
    for k, p in enumerate(ctx.pairs):
        cols = ctx.pair_cols[p]
        chosen = _tight_pair(ctx, p, Q, poses, np.flatnonzero(mask[:, k]).tolist())
        ctx.tick("PinchTight", k + 1, len(ctx.pairs))
        if chosen:
            tight.add(p)
            prims.append(_pinch("pinchTight", ctx, p, cols, chosen))
    ctx.narrow_calls = ctx.collider.narrow_calls
    return prims, tight


def _tight_pair(ctx: ExtractContext, p: tuple[int, int], Q: np.ndarray, poses: np.ndarray,
                rows: list[int]) -> list[_Cand]:
    """The (up to) 3 deepest distinct tight states of pair p among the sample rows.

    With concave meshes, candidates are visited by decreasing convex depth bound and the exact
    test (triangles) runs only until the 3rd best exact depth exceeds the next bound: the result
    is the one an exhaustive pass gives, at a fraction of the mesh queries.
    """
    a, b = p
    col = ctx.collider
    cols = ctx.pair_cols[p]

    def cand(n: int) -> _Cand | None:
        c = col.contact(a, b, poses[n, a], poses[n, b])
        if c is None:
            return None
        opt = {"MoveItContact": {
            "body_name_1": ctx.tips[a], "body_name_2": ctx.tips[b], "body_type_1": 0, "body_type_2": 0,
            "depth": c.depth, "normal": list(c.normal), "pos": list(c.pos)}}
        return _Cand(c.depth, n, ctx.keep_cols(Q[n], cols), opt)

    if ctx.whole is not None or not (col.needs_mesh_test(a) or col.needs_mesh_test(b)):
        cands = [c for c in (cand(n) for n in rows) if c is not None]
        return _filtered(ctx, cands, p, descending=True)
    bounds = []
    for n in rows:
        ub = col.depth_bound(a, b, poses[n, a], poses[n, b])
        if ub is not None:
            bounds.append((ub, n))
    bounds.sort(key=lambda t: (-t[0], t[1]))
    found: list[_Cand] = []
    for ub, n in bounds:
        if len(found) >= KEEP:
            best = _select(found, descending=True)
            if len(best) == KEEP and best[-1].quality > ub:
                break
        c = cand(n)
        if c is not None:
            found.append(c)
    return _select(found, descending=True)


def _filtered(ctx: ExtractContext, cands: list[_Cand], fingers: Sequence[int], descending: bool) -> list[_Cand]:
    """`_select`, applying the whole-finger filter (if on) to candidates in rank order."""
    if ctx.whole is None:
        return _select(cands, descending)
    ranked = _select(cands, descending, keep=len(cands))
    return ctx.whole.first_ok(ranked, fingers, KEEP)


def _pinch(action: str, ctx: ExtractContext, fidx: Sequence[int], cols: np.ndarray, chosen: list[_Cand]) -> Primitive:
    """Build a pinch primitive from the chosen candidates."""
    names = [ctx.fingers[i] for i in fidx]
    involved = tuple(a for i, a in enumerate(ctx.tm.actuators) if i in set(cols.tolist()))
    states = [State(c.q, optional=c.optional) for c in chosen]
    return make_primitive(action, tuple(sorted(names)), names, involved, states)


def _stage_loose(ctx: ExtractContext, tight: set[tuple[int, int]]) -> list[Primitive]:
    """PinchLoose: pairs with no tight state that collide with widened limits; 3 nearest states."""
    s = ctx.s
    cands_pairs = [p for p in ctx.pairs if p not in tight]
    if not cands_pairs:
        return []
    widen = sorted({ctx.tm.actuators[c] for p in cands_pairs for c in ctx.pair_cols[p]})
    wlo, whi = widened_limits(ctx.hand, widen)
    Qr = uniform(stage_rng(s.seed, "loose_widened"), wlo, whi, s.samples_loose)
    grids = [ctx.grid_for(ctx.pair_cols[p], wlo, whi) for p in cands_pairs]
    owner = np.concatenate([np.full(len(g), k) for k, g in enumerate(grids)])
    Qg = np.concatenate(grids)
    Q = np.concatenate([Qg, Qr])
    poses = ctx.tip_poses(Q)
    rows = np.ones((len(Q), len(cands_pairs)), dtype=bool)
    rows[: len(Qg)] = owner[:, None] == np.arange(len(cands_pairs))[None, :]
    ctx.tick("PinchLoose", 0, 2)
    # boolean check; stop at the first hit of each pair (one is enough)
    arr = np.array(cands_pairs, dtype=int)
    mask = ctx.collider.broad_phase(poses, arr) & rows
    survivors = []
    for k, (a, b) in enumerate(cands_pairs):
        for n in np.flatnonzero(mask[:, k]).tolist():
            if ctx.collider.collides(a, b, poses[n, a], poses[n, b]):
                survivors.append((a, b))
                break
    ctx.narrow_calls = ctx.collider.narrow_calls
    ctx.tick("PinchLoose", 1, 2)
    if not survivors:
        return []
    Qr = uniform(stage_rng(s.seed, "loose_distance"), ctx.lo, ctx.hi, s.samples_loose_distance)
    grids = [ctx.grid_for(ctx.pair_cols[p], ctx.lo, ctx.hi) for p in survivors]
    prims = []
    poses_r = ctx.tip_poses(Qr)
    for k, p in enumerate(survivors):
        Qg = grids[k]
        poses_g = ctx.tip_poses(Qg)
        Qp = np.concatenate([Qg, Qr])
        P = np.concatenate([poses_g, poses_r]) if len(Qg) else poses_r
        a, b = p
        cols = ctx.pair_cols[p]
        if s.loose_distance == "origin":
            d = np.linalg.norm(P[:, a, :3, 3] - P[:, b, :3, 3], axis=1)
            order = np.argsort(d, kind="stable")[: 50 * KEEP].tolist()
            cands = [_Cand(float(d[n]), n, ctx.keep_cols(Qp[n], cols), {"distance": float(d[n])}) for n in order]
        else:
            cands = _surface_candidates(ctx, a, b, P, Qp, cols)
        chosen = _select(cands, descending=False)
        prims.append(_pinch("pinchLoose", ctx, p, cols, chosen))
    ctx.tick("PinchLoose", 2, 2)
    return prims


def _surface_candidates(ctx: ExtractContext, a: int, b: int, P: np.ndarray, Qp: np.ndarray,
                        cols: np.ndarray) -> list[_Cand]:
    """Nearest samples by true surface distance, exactly, with few mesh queries (branch and bound).

    The distance between the convex hulls is a lower bound of the surface distance; samples are
    visited by increasing bound and exact distances computed until the bound exceeds the
    (KEEP + 5)-th exact value (the margin covers duplicate configurations).
    """
    col = ctx.collider
    lb = np.array([col.hull_distance(a, b, P[n, a], P[n, b]) for n in range(len(P))])
    exact: list[tuple[float, int]] = []
    for n in np.argsort(lb, kind="stable").tolist():
        if len(exact) >= KEEP + 5 and lb[n] > sorted(exact)[KEEP + 4][0]:
            break
        exact.append((col.surface_distance(a, b, P[n, a], P[n, b]), n))
    ctx.narrow_calls = col.narrow_calls
    return [_Cand(d, n, ctx.keep_cols(Qp[n], cols), {"distance": d}) for d, n in exact]


def _connected(n_nodes: Sequence[int], edges: Sequence[tuple[int, int]]) -> bool:
    """True when the graph on `n_nodes` with `edges` is connected."""
    nodes = list(n_nodes)
    adj: dict[int, set[int]] = {v: set() for v in nodes}
    for a, b in edges:
        adj[a].add(b)
        adj[b].add(a)
    seen = {nodes[0]}
    stack = [nodes[0]]
    while stack:
        v = stack.pop()
        for w in adj[v] - seen:
            seen.add(w)
            stack.append(w)
    return len(seen) == len(nodes)


def _stage_multi(ctx: ExtractContext) -> list[Primitive]:
    """MultiplePinchTight_N for N in 3..n_fingers from one seeded batch (each sample has one |T|)."""
    s = ctx.s
    if ctx.nf < 3:
        return []
    Q = uniform(stage_rng(s.seed, "multi"), ctx.lo, ctx.hi, s.samples_multi)
    poses = ctx.tip_poses(Q)
    ctx.tick("MultiplePinchTight", 0, 1)
    col = ctx.collider
    mask = col.broad_phase(poses, np.array(ctx.pairs, dtype=int))
    # convex pass first: a sample needs ≥ 2 convex contacts (N − 1 ≥ 2) before exact tests are worth it
    per_sample: dict[int, list[tuple[tuple[int, int], float]]] = {}
    for n in np.flatnonzero(mask.sum(axis=1) >= 2).tolist():
        maybe = []
        for k in np.flatnonzero(mask[n]).tolist():
            a, b = ctx.pairs[k]
            if col.needs_mesh_test(a) or col.needs_mesh_test(b):
                if col.depth_bound(a, b, poses[n, a], poses[n, b]) is None:
                    continue
            maybe.append((a, b))
        if len(maybe) < 2:
            continue
        got = []
        for a, b in maybe:
            c = col.contact(a, b, poses[n, a], poses[n, b])
            if c is not None:
                got.append(((a, b), c.depth))
        if got:
            per_sample[n] = got
    ctx.narrow_calls = col.narrow_calls
    groups: dict[tuple[int, ...], list[_Cand]] = {}
    for n in sorted(per_sample):
        P = per_sample[n]
        T = sorted({i for p, _ in P for i in p})
        N = len(T)
        if N < 3:
            continue
        edges = [p for p, _ in P]
        if s.strict:
            if len(edges) != math.comb(N, 2):
                continue
        elif len(edges) < N - 1 or not _connected(T, edges):
            continue
        cols = np.unique(np.concatenate([ctx.fjoints[i] for i in T])).astype(int)
        total = float(sum(d for _, d in P))
        groups.setdefault(tuple(T), []).append(_Cand(total, n, ctx.keep_cols(Q[n], cols), {"DepthSum": total}))
    prims = []
    for tips, cands in sorted(groups.items()):
        chosen = _filtered(ctx, cands, tips, descending=False)
        if not chosen:
            continue
        cols = np.unique(np.concatenate([ctx.fjoints[i] for i in tips])).astype(int)
        prims.append(_pinch(f"multiplePinchTight_{len(tips)}", ctx, tips, cols, chosen))
    ctx.tick("MultiplePinchTight", 1, 1)
    return prims


def possible_types(n_fingers: int, collision: bool) -> list[str]:
    """Every action name a hand with `n_fingers` fingers could produce."""
    out = ["trig", "tipFlex", "fingFlex"] + [f"singleJointMultipleTips_{n}" for n in range(2, n_fingers + 1)]
    if collision:
        out += ["pinchTight", "pinchLoose"] + [f"multiplePinchTight_{n}" for n in range(3, n_fingers + 1)]
    return out


def validate_hand(hand: Hand, s: ExtractSettings) -> bool:
    """Check the hand before any work (exit 2; the settings checked themselves); returns whether pinches
    will be searched."""
    src = hand.source or hand.name
    if not hand.fingers:
        raise InputError.at(src, "fingers", "the hand has no fingers",
                            "define SRDF groups (chains ending on a link with <collision>) for the fingers")
    collision = s.collision and bool(hand.collision)
    if collision:
        for f in hand.fingers:
            if not hand.collision.get(f.tip):
                raise InputError.at(src, f"finger {f.name}", f"fingertip {f.tip} has no collision geometry",
                                    "add a <collision> element to the tip link, or run with --no-collision")
    return collision


def extract_primitives(hand: Hand, settings: ExtractSettings | None = None,
                       progress: Progress | None = None) -> PrimitiveSet:
    """Find every primitive of `hand` (rules + seeded collision sampling); see docs/extract.md."""
    s = settings or ExtractSettings()
    collision = validate_hand(hand, s)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    warnings: list[str] = []
    tm = tip_map(hand)
    kin, w = kinematic_primitives(hand, tm)
    warnings += w
    timings["kinematic"] = time.perf_counter() - t0
    prims = list(kin)
    stats: JsonObject = {"timings": timings}
    if collision:
        t = time.perf_counter()
        ctx = ExtractContext(hand, s, progress)
        timings["setup"] = time.perf_counter() - t
        t = time.perf_counter()
        tight_prims, tight = _stage_tight(ctx)
        timings["tight"] = time.perf_counter() - t
        t = time.perf_counter()
        loose_prims = _stage_loose(ctx, tight)
        timings["loose"] = time.perf_counter() - t
        t = time.perf_counter()
        multi_prims = _stage_multi(ctx)
        timings["multi"] = time.perf_counter() - t
        prims += tight_prims + loose_prims + multi_prims
        stats["narrow_calls"] = ctx.collider.narrow_calls
        stats["mesh_calls"] = ctx.collider.mesh_calls
        stats["fk_samples"] = ctx.samples
        if not (tight_prims or loose_prims or multi_prims):
            warnings.append("no tip collisions: add collision geometry to the fingertips or raise the sample "
                            "counts")
    timings["total"] = time.perf_counter() - t0
    prims.sort(key=sort_key)
    present = {p.type for p in prims}
    empty = tuple(t for t in possible_types(len(hand.fingers), collision) if t not in present)
    meta = run_meta(hand, s, collision)
    return PrimitiveSet(actuators=tuple(hand.actuators), available=tuple(prims),
                        fingers=tuple(f.name for f in hand.fingers), meta=meta, empty_types=empty,
                        warnings=tuple(warnings), stats=stats)


def run_meta(hand: Hand, s: ExtractSettings, collision: bool) -> JsonObject:
    """Deterministic run record: version, input hashes, seed, sample counts, modes."""
    import hashlib
    from pathlib import Path

    from eegrasp import __version__

    inputs: dict[str, str] = {}
    for p in hand.sources:
        path = Path(p)
        if path.is_file():
            inputs[path.name] = "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()
    d = asdict(s)
    return {
        "version": __version__,
        "hand": hand.name,
        "inputs": inputs,
        "seed": s.seed,
        "samples": {"tight": s.samples_tight, "loose": s.samples_loose,
                    "loose_distance": s.samples_loose_distance, "multi": s.samples_multi},
        "grid": {"points": s.grid_points, "max_dof": s.grid_max_dof},
        "strict": d["strict"],
        "loose_distance": s.loose_distance,
        "whole_finger": s.whole_finger,
        "collision": collision,
    }
