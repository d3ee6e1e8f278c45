"""Tip–tip collision backend on the hand's collision shapes (box, cylinder, sphere, mesh).

Built on coal (the maintained successor of hpp-fcl). Why coal: its GJK/EPA gives the exact
penetration depth of convex solids (checked against the Minkowski-difference hull, see
docs/extract.md), whereas python-fcl's libccd EPA overestimated HERI II tip depths by up to 2×, and
neither library's mesh–mesh (BVH) query returns a meaningful depth (only per-triangle values).

Model, per tip link:
- every primitive shape is a coal primitive; every mesh is its convex hull (coal `Convex`), plus the
  triangle BVH when the mesh is not convex (volume < 99 % of its hull);
- *contact* = the hulls/primitives intersect and, for a non-convex mesh, the triangle surfaces
  intersect too (the test MoveIt/ROSEE make), so a concave notch does not report a false contact;
- *depth* = the EPA penetration depth of the convex solids (exact for convex tips, the depth of the
  hulls otherwise), with the contact normal and point in the root frame;
- a vectorised bounding-sphere broad phase in numpy prunes pairs before any narrow-phase call;
- collision objects are built once and reused; only transforms change.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from eegrasp.vec import vec3

if TYPE_CHECKING:
    from eegrasp.hand.model import Shape

CONVEX_VOLUME_RATIO = 0.99  # a mesh whose volume is ≥ 99 % of its hull's is treated as convex


@dataclass(frozen=True)
class Contact:
    """A tip–tip contact: positive penetration depth (m), unit normal and point in the root frame."""

    depth: float
    normal: tuple[float, float, float]
    pos: tuple[float, float, float]


@dataclass
class _Solid:
    """One collision shape ready for coal: convex geometry, optional BVH, and its link-frame origin."""

    origin: np.ndarray
    convex: Any
    bvh: Any | None  # OBB triangle BVH (collision queries), None for convex solids
    points: np.ndarray  # (K, 3) points in the link frame bounding the shape (for the broad phase)
    bvh_dist: Any | None = None  # OBBRSS triangle BVH (distance queries), built on first use
    mesh: tuple[np.ndarray, np.ndarray] | None = None  # (vertices, faces) of a concave mesh

    def distance_geometry(self) -> Any:
        """The geometry for exact surface distances: the OBBRSS BVH of a concave mesh, else the convex."""
        if self.mesh is None:
            return self.convex
        if self.bvh_dist is None:
            self.bvh_dist = _bvh(*self.mesh)
        return self.bvh_dist


def _coal() -> Any:
    """Import coal lazily (heavy C++ extension) so importing eegrasp.hand stays light."""
    import coal

    return coal


def _bvh(vertices: np.ndarray, faces: np.ndarray, kind: str = "OBBRSS") -> Any:
    """A coal triangle BVH: OBBRSS (collision and distance) or OBB (collision only; as fast here)."""
    coal = _coal()
    g = coal.BVHModelOBB() if kind == "OBB" else coal.BVHModelOBBRSS()
    g.beginModel(len(faces), len(vertices))
    g.addVertices(np.ascontiguousarray(vertices, dtype=float))
    g.addTriangles(np.ascontiguousarray(faces, dtype=np.int64))
    g.endModel()
    return g


_HULL_CACHE: dict[bytes, tuple[Any, Any | None, np.ndarray]] = {}


def mesh_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume of a closed, outward-wound triangle mesh (divergence theorem)."""
    v = np.asarray(vertices, dtype=float)[np.asarray(faces, dtype=int)]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def _mesh_solid(vertices: np.ndarray, faces: np.ndarray) -> tuple[Any, Any | None, np.ndarray]:
    """Convex hull (coal Convex via qhull), BVH if concave, and hull points; cached by mesh content."""
    import hashlib

    v = np.ascontiguousarray(vertices, dtype=float)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    key = hashlib.sha1(v.tobytes() + f.tobytes()).digest()
    hit = _HULL_CACHE.get(key)
    if hit is not None:
        return hit
    if len(v) == 0 or len(f) == 0:
        raise ValueError("mesh has no triangles")
    bvh = _bvh(v, f, "OBB")
    # qhull (inside coal) crashes on flat input: give a flat or linear mesh a 1 µm thickness
    hull_src = bvh
    centred = v - v.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    if len(v) < 4 or sv[-1] <= 1e-9 * max(sv[0], 1e-300):
        extra = [v]
        for axis in vt[1:] if sv[1] <= 1e-9 * max(sv[0], 1e-300) else vt[2:]:
            extra += [v + 1e-6 * axis, v - 1e-6 * axis]
        pts = np.concatenate(extra)
        hull_src = _bvh(pts, np.array([[0, 1, 2]]) if len(pts) >= 3 else f, "OBB")
    hull_src.buildConvexHull(True, "Qt")
    convex = hull_src.convex
    hv = np.array(convex.points(), dtype=float).reshape(-1, 3)
    hull_volume = float(convex.computeVolume())
    volume = abs(mesh_volume(v, f))
    concave = not (hull_volume > 0 and volume >= CONVEX_VOLUME_RATIO * hull_volume)
    out = (convex, bvh if concave else None, hv)
    _HULL_CACHE[key] = out
    return out


def _box_corners(half: Sequence[float]) -> np.ndarray:
    """The 8 corners of an origin-centred box of half-extents `half`."""
    hx, hy, hz = half
    return np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def make_solid(shape: Shape) -> _Solid:
    """Turn a hand `Shape` (kind box|cylinder|sphere|mesh) into a reusable coal solid."""
    coal = _coal()
    origin = np.asarray(shape.origin, dtype=float)
    kind = shape.kind
    if kind == "box":
        sx, sy, sz = (float(v) for v in shape.size)
        geom, bvh, pts = coal.Box(sx, sy, sz), None, _box_corners((sx / 2, sy / 2, sz / 2))
    elif kind == "cylinder":
        r, length = (float(v) for v in shape.size)
        geom, bvh, pts = coal.Cylinder(r, length), None, _box_corners((r, r, length / 2))
    elif kind == "sphere":
        r = float(shape.size[0])
        geom, bvh, pts = coal.Sphere(r), None, _box_corners((r, r, r)) / math.sqrt(3.0)
    elif kind == "mesh":
        if shape.vertices is None or shape.faces is None:
            raise ValueError(f"mesh {shape.source!r} has no vertices: load the hand with its collision meshes")
        geom, bvh, pts = _mesh_solid(shape.vertices, shape.faces)
    else:
        raise ValueError(f"unknown collision shape kind {kind!r}")
    pts_link = pts @ origin[:3, :3].T + origin[:3, 3]
    mesh = (np.asarray(shape.vertices, float), np.asarray(shape.faces, np.int64)) if bvh is not None else None
    return _Solid(origin=origin, convex=geom, bvh=bvh, points=pts_link, mesh=mesh)


def obb_overlap(Ra: np.ndarray, ca: np.ndarray, ea: np.ndarray,
                Rb: np.ndarray, cb: np.ndarray, eb: np.ndarray) -> np.ndarray:
    """(M,) bool: oriented boxes (axes R (M,3,3) columns, centre c (M,3), half-extents e (M,3))
    overlap, by the 15-axis separating-axis test (Gottschalk), vectorised over M."""
    R = np.einsum("mki,mkj->mij", Ra, Rb)  # B's axes in A's frame
    t = np.einsum("mki,mk->mi", Ra, cb - ca)
    A = np.abs(R) + 1e-12
    sep = np.any(np.abs(t) > ea + np.einsum("mij,mj->mi", A, eb), axis=1)
    tb = np.einsum("mi,mij->mj", t, R)
    sep |= np.any(np.abs(tb) > np.einsum("mi,mij->mj", ea, A) + eb, axis=1)
    for i in range(3):
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            ra = ea[:, i1] * A[:, i2, j] + ea[:, i2] * A[:, i1, j]
            rb = eb[:, j1] * A[:, i, j2] + eb[:, j2] * A[:, i, j1]
            sep |= np.abs(t[:, i2] * R[:, i1, j] - t[:, i1] * R[:, i2, j]) > ra + rb
    return ~sep


def _transform(T: np.ndarray) -> Any:
    """numpy 4×4 → coal Transform3s."""
    return _coal().Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


class TipCollider:
    """Collision queries between the collision geometry of a set of links (the fingertips).

    `links[i]`'s shapes come from `collision[links[i]]`; poses are (N, L, 4, 4) root-frame link
    transforms in that order (e.g. `hand.fk(q)[:, link_ids]`).
    """

    def __init__(self, links: Sequence[str], collision: Mapping[str, Sequence[Shape]]) -> None:
        self.links = tuple(links)
        self.solids: list[list[_Solid]] = []
        centres, radii = [], []
        for name in self.links:
            shapes = collision.get(name, ())
            if not shapes:
                raise ValueError(f"link {name!r} has no collision geometry")
            solids = [make_solid(s) for s in shapes]
            self.solids.append(solids)
            pts = np.concatenate([s.points for s in solids])
            c = (pts.min(axis=0) + pts.max(axis=0)) / 2
            centres.append(c)
            radii.append(float(np.linalg.norm(pts - c, axis=1).max()) * (1 + 1e-9) + 1e-12)
        self.centres = np.array(centres)  # (L, 3) in each link's frame
        self.radii = np.array(radii)  # (L,)
        boxes = [np.concatenate([s.points for s in solids]) for solids in self.solids]
        self.box_centres = np.array([(b.min(axis=0) + b.max(axis=0)) / 2 for b in boxes])  # (L, 3)
        self.box_half = np.array([(b.max(axis=0) - b.min(axis=0)) / 2 * (1 + 1e-9) + 1e-12 for b in boxes])
        coal = _coal()
        self._req = coal.CollisionRequest()
        self._req.enable_contact = True
        self._req.num_max_contacts = 1
        self._req_bool = coal.CollisionRequest()
        self._req_bool.enable_contact = False
        self._req_bool.num_max_contacts = 1
        self._dreq = coal.DistanceRequest()
        self.narrow_calls = 0  # convex/primitive queries
        self.mesh_calls = 0  # triangle (BVH) queries, the expensive ones

    # --------------------------------------------------------------------------- broad phase
    def broad_phase(self, poses: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        """(N, P) bool: bounding spheres overlap and then the link-frame bounding boxes (OBBs) overlap.

        Conservative: a pair that can touch is never pruned. Both tests are vectorised numpy.
        """
        pairs = np.asarray(pairs, dtype=int).reshape(-1, 2)
        n, npairs = poses.shape[0], len(pairs)
        c = np.einsum("nlij,lj->nli", poses[:, :, :3, :3], self.centres) + poses[:, :, :3, 3]
        d = np.linalg.norm(c[:, pairs[:, 0]] - c[:, pairs[:, 1]], axis=-1)
        mask = d <= self.radii[pairs[:, 0]] + self.radii[pairs[:, 1]]
        rows, cols = np.nonzero(mask)
        if len(rows):
            i, j = pairs[cols, 0], pairs[cols, 1]
            Ra, Rb = poses[rows, i, :3, :3], poses[rows, j, :3, :3]
            ca = np.einsum("mij,mj->mi", Ra, self.box_centres[i]) + poses[rows, i, :3, 3]
            cb = np.einsum("mij,mj->mi", Rb, self.box_centres[j]) + poses[rows, j, :3, 3]
            mask[rows, cols] = obb_overlap(Ra, ca, self.box_half[i], Rb, cb, self.box_half[j])
        assert mask.shape == (n, npairs)
        return mask

    # -------------------------------------------------------------------------- narrow phase
    def collides(self, i: int, j: int, Ti: np.ndarray, Tj: np.ndarray) -> bool:
        """Boolean contact between link i at pose Ti and link j at pose Tj."""
        return self.query(i, j, Ti, Tj, want_depth=False) is not None

    def contact(self, i: int, j: int, Ti: np.ndarray, Tj: np.ndarray) -> Contact | None:
        """The deepest contact between link i (pose Ti) and link j (pose Tj), or None."""
        return self.query(i, j, Ti, Tj, want_depth=True)

    def query(self, i: int, j: int, Ti: np.ndarray, Tj: np.ndarray, want_depth: bool) -> Contact | None:
        """Contact (with depth, normal, point when `want_depth`, else a zero-depth marker) or None."""
        coal = _coal()
        best: Contact | None = None
        for a in self.solids[i]:
            Ta = Ti @ a.origin
            ta = _transform(Ta)
            for b in self.solids[j]:
                Tb = Tj @ b.origin
                tb = _transform(Tb)
                self.narrow_calls += 1
                res = coal.CollisionResult()
                if not coal.collide(a.convex, ta, b.convex, tb, self._req_bool if not want_depth else self._req, res):
                    continue
                if a.bvh is not None or b.bvh is not None:
                    # a concave mesh: its triangles must really intersect the other solid
                    ga = a.bvh if a.bvh is not None else a.convex
                    gb = b.bvh if b.bvh is not None else b.convex
                    r2 = coal.CollisionResult()
                    self.mesh_calls += 1
                    if not coal.collide(ga, ta, gb, tb, self._req_bool, r2):
                        continue
                if not want_depth:
                    return Contact(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
                c = res.getContact(0)
                depth = -float(c.penetration_depth)  # coal: signed distance, negative inside
                if best is None or depth > best.depth:
                    n = np.asarray(c.normal, dtype=float)
                    p = np.asarray(c.pos, dtype=float)
                    best = Contact(max(depth, 0.0), vec3(n), vec3(p))
        return best

    def hull_distance(self, i: int, j: int, Ti: np.ndarray, Tj: np.ndarray) -> float:
        """Distance (m) between the convex hulls/primitives: a lower bound of `surface_distance`."""
        coal = _coal()
        best = math.inf
        for a in self.solids[i]:
            ta = _transform(Ti @ a.origin)
            for b in self.solids[j]:
                self.narrow_calls += 1
                res = coal.DistanceResult()
                d = float(coal.distance(a.convex, ta, b.convex, _transform(Tj @ b.origin), self._dreq, res))
                best = min(best, max(d, 0.0))
        return best

    def needs_mesh_test(self, i: int) -> bool:
        """True when link i has a concave mesh (its contact needs the triangle test)."""
        return any(s.bvh is not None for s in self.solids[i])

    def depth_bound(self, i: int, j: int, Ti: np.ndarray, Tj: np.ndarray) -> float | None:
        """Upper bound of `contact(...).depth`: the deepest convex (hull/primitive) penetration, or
        None when the convex solids are apart (then there is no contact). Equal to the contact depth
        when neither link has a concave mesh."""
        coal = _coal()
        best: float | None = None
        for a in self.solids[i]:
            ta = _transform(Ti @ a.origin)
            for b in self.solids[j]:
                self.narrow_calls += 1
                res = coal.CollisionResult()
                if coal.collide(a.convex, ta, b.convex, _transform(Tj @ b.origin), self._req, res):
                    d = max(-float(res.getContact(0).penetration_depth), 0.0)
                    best = d if best is None else max(best, d)
        return best

    def surface_distance(self, i: int, j: int, Ti: np.ndarray, Tj: np.ndarray) -> float:
        """Minimum distance (m) between the surfaces of links i and j; 0 when they touch."""
        coal = _coal()
        best = math.inf
        for a in self.solids[i]:
            ta = _transform(Ti @ a.origin)
            for b in self.solids[j]:
                tb = _transform(Tj @ b.origin)
                self.narrow_calls += 1
                ga, gb = a.distance_geometry(), b.distance_geometry()
                res = coal.DistanceResult()
                d = float(coal.distance(ga, ta, gb, tb, self._dreq, res))
                best = min(best, max(d, 0.0))
        return best
