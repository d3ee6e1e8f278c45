"""Where the hand's collision geometry first touches a superquadric (issue #11).

The paper places a fingertip's *planning point* (a frame) on the object. A real finger stops where
its collision solids (pad, phalanges) first meet the object, earlier than its frame would cross the
surface. This module answers, batched over many configurations: how far is a set of links' geometry
from the object (positive: separated, ≤ 0: touching or inside), and where is the contact.

Every collision shape is reduced to *features*, each with a value that is zero exactly when the
feature touches the object and negative only when the shapes overlap:

- **points** on the shape's surface (box vertices and edge samples every `EDGE_STEP`, cylinder rims
  and side lines every `RIM_POINTS`-th of a turn, sphere samples; a mesh's convex hull — what MuJoCo
  collides — by every hull vertex and samples every `MESH_STEP` along its facets' edges): the
  object's radial distance d (superquadric.radial_distance, exact zero set, negative inside);
- **faces** (box faces, cylinder caps, and each mesh-hull facet wider than `MESH_STEP` as a convex
  polygon, coplanar triangles merged), exact: the object's support point x* in the direction into
  the face (closed form, `Superquadric.support_point`) lies over the face and at signed height
  `gap = m·(x* − c)` above its plane; `gap` is then the exact distance between face and object
  (≥ 0) or an overlap certificate (< 0). A box face touching a curved object is found to ~1e-15 m.
- **sphere support**: the sphere's point `s − r n` toward the object (n the object's normal at the
  radial projection of s): exact for a sphere on a flat face.

A shape whose oriented bounding box is separated from the object (a separating plane among the
box's face normals and the centre direction, tested with the object's support function) is not
evaluated: its features take that positive lower bound instead. The first touch along a path of
configurations is refined on the path parameter to |value| ≤ `TOUCH_TOL` by bracketed secant
steps, one FK batch per step for all paths.

Sampling error: an edge or side line touching a curved object between samples is found late by at
most κh²/8 (κ the object's curvature, h the sample step): < 0.02 mm for HERI II's pads on the
shipped objects; a cylinder's side by r(1 − cos(π/RIM_POINTS)) = 0.04 mm at r = 11.2 mm; a mesh
hull's edge by κ·MESH_STEP²/8 < 0.04 mm on a 35 mm ball (its vertices and large facets are exact, a
facet narrower than MESH_STEP is found through its vertices and edges within the same bound).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from eegrasp.arrays import norms

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand, Shape
    from eegrasp.objects.superquadric import Superquadric

EDGE_STEP = 0.004  # m between samples along box edges and cylinder side lines
RIM_POINTS = 24  # samples around a cylinder rim
SPHERE_POINTS = 64  # Fibonacci samples on a sphere (plus its support point toward the object)
MESH_HULL_VERTICES = 2000  # a mesh hull with more vertices is rebuilt on this many (farthest-point subset)
MESH_CELL = 0.012  # m: a mesh's hull is split into pieces of about this size, each pruned by its own box
MESH_STEP = 0.003  # m between samples along a mesh hull's edges (κh²/8 < 0.04 mm at κ = 1/35 mm)
TOUCH_TOL = 1e-8  # m: |value| at a refined first touch
STEPS = np.array([-1e-2, -1e-3, -1e-4, 0.0, 1e-4, 1e-3, 1e-2])  # probe offsets (fractions of the bracket)


# --------------------------------------------------------------------------------- geometry
@dataclass(frozen=True)
class Geometry:
    """The collision solids of some links as features, each owned by one link, in link frames."""

    links: tuple[str, ...]
    link_ids: np.ndarray  # (L,) indices into hand.links (FK outputs)
    points: np.ndarray  # (P, 3) surface samples
    point_shape: np.ndarray  # (P,)
    face_centre: np.ndarray  # (F, 3)
    face_normal: np.ndarray  # (F, 3) outward
    face_axes: np.ndarray  # (F, 2, 3) in-plane unit axes
    face_half: np.ndarray  # (F, 2) half extents (a disk: radius, radius)
    face_disk: np.ndarray  # (F,) bool
    face_depth: np.ndarray  # (F,) thickness of the solid behind the face
    face_shape: np.ndarray  # (F,)
    face_poly: np.ndarray  # (F, K, 3) a polygon face's edges (nu, nv, o): inside where nu·u + nv·v ≤ o (rows 0: none)
    sphere_centre: np.ndarray  # (S, 3)
    sphere_radius: np.ndarray  # (S,)
    sphere_shape: np.ndarray  # (S,)
    box_centre: np.ndarray  # (B, 3) bounding box of each shape
    box_axes: np.ndarray  # (B, 3, 3) rows: unit axes
    box_half: np.ndarray  # (B, 3)
    shape_link: np.ndarray  # (B,) index into links

    @property
    def n_shapes(self) -> int:
        """Number of collision shapes."""
        return len(self.shape_link)

    @functools.cached_property
    def feature_runs(self) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """Per kind (points, faces, spheres): each shape's first feature and count (features are stored
        shape by shape, in shape order)."""
        out = []
        for shape_of in (self.point_shape, self.face_shape, self.sphere_shape):
            count = np.bincount(shape_of, minlength=self.n_shapes)
            out.append((np.cumsum(count) - count, count))
        return tuple(out)

    @functools.cached_property
    def link_features(self) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
        """Per link: indices of its points, faces and spheres (derived from the tables once, on first use)."""
        out = []
        for link in range(len(self.links)):
            shapes = np.flatnonzero(self.shape_link == link)
            out.append((np.flatnonzero(np.isin(self.point_shape, shapes)),
                        np.flatnonzero(np.isin(self.face_shape, shapes)),
                        np.flatnonzero(np.isin(self.sphere_shape, shapes))))
        return tuple(out)


def _box_points(h: np.ndarray) -> np.ndarray:
    """Vertices and edge samples of an origin-centred box of half extents h."""
    out = [np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float) * h]
    for k in range(3):
        n = max(2, math.ceil(2 * h[k] / EDGE_STEP) + 1)
        t = np.linspace(-h[k], h[k], n)[1:-1]
        i, j = (k + 1) % 3, (k + 2) % 3
        for si in (-1, 1):
            for sj in (-1, 1):
                e = np.zeros((len(t), 3))
                e[:, k], e[:, i], e[:, j] = t, si * h[i], sj * h[j]
                out.append(e)
    return np.vstack(out)


def _box_faces(h: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool, float]]:
    """The six faces of a box: (centre, normal, axes (2,3), half extents (2,), disk?, depth)."""
    faces = []
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        for s in (-1.0, 1.0):
            n = np.zeros(3)
            n[k] = s
            faces.append((n * h[k], n, np.eye(3)[[i, j]], np.array([h[i], h[j]]), False, 2 * h[k]))
    return faces


def _cylinder_points(r: float, length: float) -> np.ndarray:
    """Rims and side lines of a z-axis cylinder."""
    th = 2 * np.pi * np.arange(RIM_POINTS) / RIM_POINTS
    n = max(2, math.ceil(length / EDGE_STEP) + 1)
    z = np.linspace(-length / 2, length / 2, n)
    Z, T = np.meshgrid(z, th, indexing="ij")
    return np.stack([r * np.cos(T.ravel()), r * np.sin(T.ravel()), Z.ravel()], axis=1)


def _fibonacci(r: float, n: int) -> np.ndarray:
    """n nearly uniform points on a sphere of radius r (Fibonacci lattice, poles included)."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    s = np.sqrt(1 - z * z)
    pts = np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)
    return r * np.vstack([pts, np.eye(3), -np.eye(3)])


def _shape_parts(shape: Shape) -> list[Parts]:
    """(points, faces, spheres, bbox centre, bbox half) of one shape in its own frame: one piece, or
    several for a mesh (each pruned by its own bounding box)."""
    kind = shape.kind
    if kind == "box":
        h = np.asarray(shape.size, float) / 2.0
        return [(_box_points(h), _box_faces(h), [], np.zeros(3), h)]
    if kind == "cylinder":
        r, length = float(shape.size[0]), float(shape.size[1])
        caps = [(np.array([0, 0, s * length / 2]), np.array([0, 0, s]), np.eye(3)[:2], np.array([r, r]), True, length)
                for s in (-1.0, 1.0)]
        return [(_cylinder_points(r, length), caps, [], np.zeros(3), np.array([r, r, length / 2]))]
    if kind == "sphere":
        r = float(shape.size[0])
        return [(_fibonacci(r, SPHERE_POINTS), [], [(np.zeros(3), r)], np.zeros(3), np.full(3, r))]
    return cached_mesh_parts(np.asarray(shape.vertices, float))


def _cross(a: np.ndarray, b: np.ndarray | list[float]) -> np.ndarray:
    """a × b for two 3-vectors: numpy.cross's own formula (the same bits), without its ~60 µs of
    argument handling (the mesh-hull loops call it once or twice per facet)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _farthest_points(v: np.ndarray, k: int) -> np.ndarray:
    """k of the points v spread by farthest-point selection from the first (deterministic)."""
    keep = [0]
    d = np.linalg.norm(v - v[0], axis=1)
    for _ in range(k - 1):
        keep.append(int(np.argmax(d)))
        d = np.minimum(d, np.linalg.norm(v - v[keep[-1]], axis=1))
    return v[np.sort(keep)]


def _hull(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(vertices, triangles, plane equations) of the convex hull of v (at most MESH_HULL_VERTICES
    vertices: a larger hull is rebuilt on its farthest-point subset), None for a flat or degenerate v."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        h = ConvexHull(v)
        if len(h.vertices) > MESH_HULL_VERTICES:
            h = ConvexHull(_farthest_points(v[h.vertices], MESH_HULL_VERTICES))
    except (QhullError, ValueError):
        return None
    used = np.unique(h.simplices)
    index = np.full(len(h.points), -1)
    index[used] = np.arange(len(used))
    return h.points[used], index[h.simplices], h.equations


def _polygon(p2: np.ndarray) -> np.ndarray:
    """Indices of the convex polygon of the 2-D points p2, counter-clockwise (monotone chain)."""
    order = np.lexsort((p2[:, 1], p2[:, 0]))

    def chain(idx: np.ndarray) -> list[int]:
        out: list[int] = []
        for i in idx:
            while len(out) >= 2:
                a, b = p2[out[-2]], p2[out[-1]]
                if (b[0] - a[0]) * (p2[i][1] - a[1]) - (b[1] - a[1]) * (p2[i][0] - a[0]) > 1e-18:
                    break
                out.pop()
            out.append(int(i))
        return out

    lower, upper = chain(order), chain(order[::-1])
    return np.array(lower[:-1] + upper[:-1], dtype=int)


def _mesh_facets(v: np.ndarray, tri: np.ndarray, eq: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The hull's planar facets: coplanar triangles merged, each (outward unit normal, vertex indices
    of its polygon, counter-clockwise about the normal)."""
    key = np.round(eq / np.array([1e-7, 1e-7, 1e-7, 1e-9]))
    _, group = np.unique(key, axis=0, return_inverse=True)
    order = np.argsort(group.ravel(), kind="stable")
    out = []
    for members in np.split(order, np.flatnonzero(np.diff(group.ravel()[order])) + 1):
        n = eq[members[0], :3] / np.linalg.norm(eq[members[0], :3])
        ids = np.unique(tri[members])
        a = _cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        p2 = np.stack([v[ids] @ a, v[ids] @ _cross(n, a)], axis=1)
        out.append((n, ids[_polygon(p2)]))
    return out


Parts = tuple[np.ndarray, list, list, np.ndarray, np.ndarray]  # points, faces, spheres, bbox centre, bbox half


def _polygon_face(hv: np.ndarray, n: np.ndarray, poly: np.ndarray) -> tuple:
    """The face feature of a hull facet: (centre, normal, axes, half (∞: no rectangle), disk?, depth,
    edge table (K, 3): the outward edge normals (u, v) and offsets, inside where n·uv ≤ o)."""
    c = hv[poly].mean(axis=0)
    a = hv[poly[1]] - hv[poly[0]]
    a = a - (a @ n) * n
    a /= np.linalg.norm(a)
    axes = np.stack([a, _cross(n, a)])  # right-handed about n: the polygon stays counter-clockwise
    p2 = (hv[poly] - c) @ axes.T
    e = np.roll(p2, -1, axis=0) - p2
    out = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]
    edges = np.column_stack([out, np.einsum("kj,kj->k", out, p2)])
    return c, n, axes, np.full(2, np.inf), False, float(((c - hv) @ n).max()), edges


def _mesh_parts(v: np.ndarray) -> list[Parts]:
    """Points and faces of a mesh's convex hull (what a physics engine collides too): every hull
    vertex, samples every MESH_STEP along every edge of its planar facets, and an exact face feature
    (a convex polygon, `Geometry.face_poly`) for each facet wider than MESH_STEP (a smaller facet is
    covered by its vertices and edges within the sampling bound). The facets are grouped by the
    MESH_CELL cell of their centre, one piece (with its own bounding box, so pruned alone) per cell."""
    hull = _hull(v)
    if hull is None:  # flat or degenerate mesh: its vertices
        lo, hi = v.min(axis=0), v.max(axis=0)
        return [(v, [], [], (lo + hi) / 2, (hi - lo) / 2 + 1e-9)]
    hv, tri, eq = hull
    facets = _mesh_facets(hv, tri, eq)
    lo = hv.min(axis=0)
    extent = hv.max(axis=0) - lo
    cells = np.maximum(1, np.ceil(extent / MESH_CELL)).astype(int)
    width = extent / cells + 1e-12
    centres = [hv[p].mean(axis=0) for _, p in facets]
    cell = [tuple(np.minimum((c - lo) // width, cells - 1).astype(int)) for c in centres]
    by_cell: dict[tuple[int, ...], list[int]] = {}
    for f, ck in enumerate(cell):
        by_cell.setdefault(ck, []).append(f)
    out: list[Parts] = []
    for key in sorted(by_cell):
        mine = by_cell[key]
        ids = np.unique(np.concatenate([facets[f][1] for f in mine]))
        pts, faces, edges = [hv[ids]], [], set()
        for f in mine:
            n, poly = facets[f]
            ring = [int(i) for i in poly]
            for i, j in zip(ring, ring[1:] + ring[:1], strict=True):
                edges.add((min(i, j), max(i, j)))
            if np.linalg.norm(hv[poly] - centres[f], axis=1).max() > MESH_STEP / 2:
                faces.append(_polygon_face(hv, n, poly))
        for i, j in sorted(edges):
            k = math.ceil(np.linalg.norm(hv[j] - hv[i]) / MESH_STEP)
            pts.append(hv[i] + (np.arange(1, k)[:, None] / k) * (hv[j] - hv[i]))
        plo, phi = hv[ids].min(axis=0), hv[ids].max(axis=0)
        out.append((np.vstack(pts), faces, [], (plo + phi) / 2, (phi - plo) / 2 + 1e-9))
    return out


_MESH_FIELDS = ("points", "point_count", "box_centre", "box_half", "face_count", "face_centre", "face_normal",
                "face_axes", "face_depth", "edges", "edge_count")


def cached_mesh_parts(v: np.ndarray) -> list[Parts]:
    """_mesh_parts(v), read from the user's cache when these vertices were seen before (a mesh hull's
    features take ~60 ms each: 1.3 s for the Schunk SVH's 23 meshes, on every `plan`)."""
    from eegrasp.arraycache import cached_arrays, content_key, library_versions, source_digest

    v = np.ascontiguousarray(v, dtype=float)
    key = content_key("mesh-features", source_digest(__file__), library_versions("scipy", "numpy"),
                      repr((MESH_HULL_VERTICES, MESH_CELL, MESH_STEP, v.shape)).encode(), v.tobytes())
    return _unpack_parts(cached_arrays("mesh-features", key, _MESH_FIELDS, lambda: _pack_parts(_mesh_parts(v)),
                                       _parts_consistent))


def _pack_parts(parts: list[Parts]) -> dict[str, np.ndarray]:
    """A mesh's parts as flat arrays (its faces are all hull polygons: no rectangle, no disk)."""
    faces = [f for _, fs, _, _, _ in parts for f in fs]
    return {"points": np.vstack([p for p, *_ in parts]),
            "point_count": np.array([len(p) for p, *_ in parts], dtype=np.int64),
            "box_centre": np.array([c for *_, c, _ in parts]).reshape(-1, 3),
            "box_half": np.array([h for *_, h in parts]).reshape(-1, 3),
            "face_count": np.array([len(fs) for _, fs, *_ in parts], dtype=np.int64),
            "face_centre": np.array([f[0] for f in faces]).reshape(-1, 3),
            "face_normal": np.array([f[1] for f in faces]).reshape(-1, 3),
            "face_axes": np.array([f[2] for f in faces]).reshape(-1, 2, 3),
            "face_depth": np.array([f[5] for f in faces], dtype=float),
            "edges": np.vstack([f[6] for f in faces]) if faces else np.zeros((0, 3)),
            "edge_count": np.array([len(f[6]) for f in faces], dtype=np.int64)}


def _parts_consistent(z: dict[str, np.ndarray]) -> bool:
    """Whether a cache entry's arrays have the dtypes, shapes and counts _pack_parts gives (else rebuilt)."""
    counts = ("point_count", "face_count", "edge_count")
    if any(z[k].dtype != np.int64 or z[k].ndim != 1 or z[k].min(initial=0) < 0 for k in counts) or any(
            z[k].dtype != np.float64 for k in _MESH_FIELDS if k not in counts):
        return False
    n, f = len(z["point_count"]), len(z["edge_count"])
    shapes_ok = (z["points"].shape == (int(z["point_count"].sum()), 3) and z["box_centre"].shape == (n, 3)
                 and z["box_half"].shape == (n, 3) and z["face_count"].shape == (n,)
                 and z["face_centre"].shape == z["face_normal"].shape == (f, 3) and z["face_axes"].shape == (f, 2, 3)
                 and z["face_depth"].shape == (f,) and z["edges"].shape == (int(z["edge_count"].sum()), 3))
    return bool(shapes_ok and int(z["face_count"].sum()) == f and z["point_count"].min(initial=1) > 0
                and z["edge_count"].min(initial=3) >= 3 and all(np.isfinite(a).all() for a in z.values()))


def _unpack_parts(z: dict[str, np.ndarray]) -> list[Parts]:
    """_pack_parts' arrays back to parts (the same values, bit for bit)."""
    pts = np.split(z["points"], np.cumsum(z["point_count"])[:-1])
    edges = np.split(z["edges"], np.cumsum(z["edge_count"])[:-1]) if len(z["edge_count"]) else []
    faces = [(z["face_centre"][i], z["face_normal"][i], z["face_axes"][i], np.full(2, np.inf), False,
              float(z["face_depth"][i]), edges[i]) for i in range(len(edges))]
    bounds = np.cumsum(np.concatenate([[0], z["face_count"]]))
    return [(pts[k], faces[bounds[k] : bounds[k + 1]], [], z["box_centre"][k], z["box_half"][k])
            for k in range(len(pts))]


_PARTS: dict[int, tuple[Hand, dict[int, list[Parts]]]] = {}  # the last hand: id(shape) → its parts


def _parts_memo(hand: Hand) -> dict[int, list[Parts]]:
    """The shape parts already built for `hand` (one hand kept, as the pad model's caches do): a mesh
    hull's features take ~0.3 s, and the pad model and the clearance check both build them."""
    hit = _PARTS.get(id(hand))
    if hit is not None and hit[0] is hand:
        return hit[1]
    _PARTS.clear()
    memo: dict[int, list[Parts]] = {}
    _PARTS[id(hand)] = (hand, memo)
    return memo


def build_geometry(hand: Hand, links: Sequence[str]) -> Geometry:
    """Features of every collision shape of `links` (links without geometry are skipped)."""
    memo = _parts_memo(hand)  # the hand keeps its shapes alive, so their ids stay theirs
    names: list[str] = []
    pts, pshape, faces, spheres, boxes = [], [], [], [], []
    n_shapes = 0
    for link in links:
        shapes = (hand.collision or {}).get(link) or ()
        if not shapes:
            continue
        names.append(link)
        for s in shapes:
            o = np.asarray(s.origin, float)
            R, t = o[:3, :3], o[:3, 3]
            parts = memo.get(id(s))
            if parts is None:
                parts = memo[id(s)] = _shape_parts(s)
            for p, fs, sps, bc, bh in parts:
                pts.append(p @ R.T + t)
                pshape.append(np.full(len(p), n_shapes))
                for c, n, ax, half, disk, depth, *poly in fs:
                    faces.append((R @ c + t, R @ n, ax @ R.T, half, disk, depth, n_shapes, *poly))
                for c, r in sps:
                    spheres.append((R @ c + t, r, n_shapes))
                boxes.append((R @ bc + t, R.T, bh, len(names) - 1))
                n_shapes += 1
    z3 = np.zeros((0, 3))
    return Geometry(
        links=tuple(names), link_ids=np.array([hand.link_index[n] for n in names], dtype=int),
        points=np.vstack(pts) if pts else z3, point_shape=np.concatenate(pshape) if pshape else np.zeros(0, int),
        face_centre=np.array([f[0] for f in faces]).reshape(-1, 3),
        face_normal=np.array([f[1] for f in faces]).reshape(-1, 3),
        face_axes=np.array([f[2] for f in faces]).reshape(-1, 2, 3),
        face_half=np.array([f[3] for f in faces]).reshape(-1, 2),
        face_disk=np.array([f[4] for f in faces], dtype=bool),
        face_depth=np.array([f[5] for f in faces], dtype=float),
        face_shape=np.array([f[6] for f in faces], dtype=int),
        face_poly=_face_polygons([f[7] if len(f) > 7 else np.zeros((0, 3)) for f in faces]),
        sphere_centre=np.array([s[0] for s in spheres]).reshape(-1, 3),
        sphere_radius=np.array([s[1] for s in spheres], dtype=float),
        sphere_shape=np.array([s[2] for s in spheres], dtype=int),
        box_centre=np.array([b[0] for b in boxes]).reshape(-1, 3),
        box_axes=np.array([b[1] for b in boxes]).reshape(-1, 3, 3),
        box_half=np.array([b[2] for b in boxes]).reshape(-1, 3),
        shape_link=np.array([b[3] for b in boxes], dtype=int),
    )


def _face_polygons(polys: list[np.ndarray]) -> np.ndarray:
    """(F, K, 3) edge table of the faces, padded with rows that every point satisfies (0 ≤ 0)."""
    out = np.zeros((len(polys), max([len(p) for p in polys], default=0), 3))
    for i, p in enumerate(polys):
        out[i, : len(p)] = p
    return out


# ------------------------------------------------------------------------------ evaluation
@dataclass(frozen=True)
class Touch:
    """The nearest feature of some geometry at one configuration, and the contact it makes."""

    value: float  # m: > 0 separated (a distance or a lower bound), ≤ 0 touching / inside
    link: str  # the link the feature belongs to
    object_point: np.ndarray  # (3,) palm frame, on the object surface
    local_point: np.ndarray  # (3,) the touching point of the link, in the link frame


def _shape_poses(geom: Geometry, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (N, L, 3, 3) and translation (N, L, 3) of each geometry link."""
    T = poses[:, geom.link_ids]
    return T[..., :3, :3], T[..., :3, 3]


@dataclass(frozen=True)
class Posed:
    """The object-independent part of the evaluation at fixed poses: every feature and bounding box
    placed in the palm frame, once (a memoised sweep is evaluated against every object pose).
    `rows` maps the rows of the poses a caller passes to rows of these tables (None: the same)."""

    points: np.ndarray  # (N, P, 3)
    face_centre: np.ndarray  # (N, F, 3)
    face_normal: np.ndarray  # (N, F, 3)
    face_axes: np.ndarray  # (N, F, 2, 3)
    sphere_centre: np.ndarray  # (N, S, 3)
    box_centre: np.ndarray  # (N, B, 3)
    box_axes: np.ndarray  # (N, B, 3, 3)
    box_ext: np.ndarray  # (N, B, 6) half-widths of the boxes along ± their own axes (shape_bounds' first six)
    rows: np.ndarray | None = None

    def at(self, rows: np.ndarray) -> Posed:
        """The same tables for the caller's poses[rows]."""
        rows = np.asarray(rows, dtype=int)
        return Posed(self.points, self.face_centre, self.face_normal, self.face_axes, self.sphere_centre,
                     self.box_centre, self.box_axes, self.box_ext, rows if self.rows is None else self.rows[rows])

    def map(self, rows: np.ndarray) -> np.ndarray:
        """Table rows of the caller's rows."""
        return rows if self.rows is None else self.rows[rows]


def pose_geometry(geom: Geometry, poses: np.ndarray) -> Posed:
    """Posed tables of `geom` at `poses`, by the same expressions feature_values and shape_bounds use
    on their pairs (so the same bits)."""
    R, t = _shape_poses(geom, poses)
    N = len(poses)
    Rl, tl = R[:, geom.shape_link], t[:, geom.shape_link]
    box_c = np.einsum("nbij,bj->nbi", Rl, geom.box_centre) + tl
    box_axes = np.einsum("nbij,bkj->nbki", Rl, geom.box_axes)

    def pairs(shape_of: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rows, k = np.nonzero(np.ones((N, len(shape_of)), dtype=bool))
        li = geom.shape_link[shape_of[k]]
        return k, R[rows, li], t[rows, li]

    pts = _place_by_link(R, t, geom.shape_link[geom.point_shape], geom.points)
    k, Rf, tf = pairs(geom.face_shape)
    fc, fm, fa = _face_frames(geom, Rf, tf, k)
    k, Rs, ts = pairs(geom.sphere_shape)
    sc = (np.einsum("mij,mj->mi", Rs, geom.sphere_centre[k]) + ts).reshape(N, -1, 3)
    F = len(geom.face_shape)
    ext = _box_extent(np.concatenate([box_axes, -box_axes], axis=2), box_axes, geom.box_half)
    return Posed(pts, fc.reshape(N, F, 3), fm.reshape(N, F, 3), fa.reshape(N, F, 2, 3), sc, box_c, box_axes, ext)


def _apply(R: np.ndarray, p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """R p + t for rotations R (..., 3, 3), points p (..., 3), shifts t (..., 3) (broadcast), as explicit
    products and sums: the same bits for a point whether it is placed in a table or alone."""
    return R[..., 0] * p[..., None, 0] + R[..., 1] * p[..., None, 1] + R[..., 2] * p[..., None, 2] + t


def _place_by_link(R: np.ndarray, t: np.ndarray, link_of: np.ndarray, local: np.ndarray) -> np.ndarray:
    """(N, M, 3) palm positions of features `local` (M, 3) owned by links `link_of` (M,), at link poses
    R (N, L, 3, 3), t (N, L, 3): one broadcast per link (no (N·M, 3, 3) gather)."""
    out = np.empty((R.shape[0], len(link_of), 3))
    for link in np.unique(link_of):
        sel = np.flatnonzero(link_of == link)
        out[:, sel] = _apply(R[:, link, None], local[sel][None], t[:, link, None])
    return out


def _box_extent(dirs: np.ndarray, axes: np.ndarray, half: np.ndarray) -> np.ndarray:
    """(N, B, D) half-width of each bounding box along directions dirs (N, B, D, 3)."""
    return np.einsum("nbdk,bk->nbd", np.abs(np.einsum("nbdi,nbki->nbdk", dirs, axes)), half)


def shape_bounds(geom: Geometry, poses: np.ndarray, sq: Superquadric, posed: Posed | None = None,
                 shapes: np.ndarray | None = None) -> np.ndarray:
    """(N, B) lower bounds on each shape's distance to the object (≤ 0: may touch). `shapes`: only
    these columns are computed (the others are +inf: a finger's own geometry of a hand of 500)."""
    cols = np.arange(geom.n_shapes) if shapes is None else np.asarray(shapes, dtype=int)
    ext6 = None
    if posed is None:
        R, t = _shape_poses(geom, poses)
        Rl, tl = R[:, geom.shape_link[cols]], t[:, geom.shape_link[cols]]  # (N, B, ...)
        c = np.einsum("nbij,bj->nbi", Rl, geom.box_centre[cols]) + tl
        axes = np.einsum("nbij,bkj->nbki", Rl, geom.box_axes[cols])  # (N, B, 3, 3) world axes as rows
    else:
        rows = slice(None) if posed.rows is None else posed.rows
        c, axes, ext6 = posed.box_centre[rows][:, cols], posed.box_axes[rows][:, cols], posed.box_ext[rows][:, cols]
    half = geom.box_half[cols]
    rel = c - sq.center
    nrm = norms(rel, axis=-1, keepdims=True)
    radial = rel / np.where(nrm > 0, nrm, 1.0)
    normal = sq.normals(sq.radial_projection(c.reshape(-1, 3))).reshape(c.shape)
    # of each box axis ±a only the sign facing away from the object can separate: the superquadric is
    # centrally symmetric (h(−a) = h(a)) and so is the box, so that gap is the larger of the two
    side = np.where(np.einsum("nbki,nbi->nbk", axes, rel) < 0.0, -1.0, 1.0)[..., None]
    dirs = np.concatenate([side * axes, radial[:, :, None, :], normal[:, :, None, :]], axis=2)  # (N, B, 5, 3)
    if ext6 is None:
        ext = _box_extent(dirs, axes, half)
    else:  # the axis directions do not depend on the object: only the last two are new (same bits)
        ext = np.concatenate([ext6[..., :3], _box_extent(np.stack([radial, normal], axis=2), axes, half)], axis=2)
    h = sq.support(dirs.reshape(-1, 3)).reshape(dirs.shape[:3])
    gap = np.einsum("nbdi,nbi->nbd", dirs, rel) - ext - h
    if shapes is None:
        return gap.max(axis=2)
    out = np.full((len(poses), geom.n_shapes), np.inf)
    out[:, cols] = gap.max(axis=2)
    return out


def _face_frames(geom: Geometry, Rf: np.ndarray, tf: np.ndarray, faces: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres, normals and in-plane axes (palm) of faces `faces` (M,) at link poses (M, ...)."""
    c = np.einsum("mij,mj->mi", Rf, geom.face_centre[faces]) + tf
    m = np.einsum("mij,mj->mi", Rf, geom.face_normal[faces])
    ax = np.einsum("mij,mkj->mki", Rf, geom.face_axes[faces])
    return c, m, ax


def _face_values(geom: Geometry, Rf: np.ndarray, tf: np.ndarray, sq: Superquadric, faces: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Values (M,), object points and face points (palm) of faces `faces` (M,) at link poses (M, ...)."""
    return _face_values_at(geom, *_face_frames(geom, Rf, tf, faces), sq, faces)


def _face_values_at(geom: Geometry, c: np.ndarray, m: np.ndarray, ax: np.ndarray, sq: Superquadric,
                    faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """_face_values from placed face frames."""
    x = sq.support_point(-m)
    gap = np.einsum("mi,mi->m", m, x - c)
    uv = np.einsum("mki,mi->mk", ax, x - c)
    half = geom.face_half[faces]
    over = np.where(geom.face_disk[faces], np.hypot(uv[:, 0], uv[:, 1]) <= half[:, 0] * (1 + 1e-12),
                    np.all(np.abs(uv) <= half * (1 + 1e-12), axis=1))
    poly = geom.face_poly[faces]
    if poly.shape[1]:  # convex polygon faces (mesh hull facets); other faces have only 0 ≤ 0 rows
        over &= np.all(np.einsum("mkj,mj->mk", poly[..., :2], uv) <= poly[..., 2] + 1e-10, axis=1)
    valid = over & (gap >= -geom.face_depth[faces])
    return np.where(valid, gap, np.inf), x, x - gap[:, None] * m


def _run_min(rows: np.ndarray, shapes: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                             np.ndarray]:
    """Min and argmin of v over runs of equal (row, shape) — pairs come row-major, shapes contiguous."""
    start = np.flatnonzero(np.concatenate(([True], (rows[1:] != rows[:-1]) | (shapes[1:] != shapes[:-1]))))
    mins = np.minimum.reduceat(v, start)
    run = np.repeat(np.arange(len(start)), np.diff(np.append(start, len(v))))
    idx = np.where(v == mins[run], np.arange(len(v)), len(v))
    arg = np.minimum.reduceat(idx, start)
    return rows[start], shapes[start], mins, arg


def feature_values(geom: Geometry, poses: np.ndarray, sq: Superquadric, bounds: np.ndarray | None = None,
                   posed: Posed | None = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(N, B) value of each shape at each configuration (min over its features) and the argmin data.

    Shapes whose bound is positive keep the bound (they are certainly apart); the others are
    evaluated feature by feature, all pairs of a kind in one vectorised pass. The second result
    lets `touch_at` recover the contact. `posed`: the features already placed at these poses.
    (A bound is not a bound on a touching shape's value, an overlap certificate; nor, on a mesh, on
    an apart piece's face value, whose depth is the whole hull's: evaluate such shapes by giving them
    a negative bound, as path_regions does for an exact least value.)
    """
    if bounds is None:
        bounds = shape_bounds(geom, poses, sq, posed)
    N, B = bounds.shape
    R, t = _shape_poses(geom, poses)
    vals = bounds.copy()
    best: dict[str, np.ndarray] = {"kind": np.full((N, B), -1), "world": np.zeros((N, B, 3)),
                                   "obj": np.zeros((N, B, 3))}
    _evaluate(geom, R, t, sq, posed, bounds <= 0.0, vals, best)
    return vals, best


def _feature_pairs(r: np.ndarray, b: np.ndarray, start: np.ndarray, count: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """(row, feature) of every feature of the (row, shape) pairs r, b (row-major): the same pairs, in
    the same order, as np.nonzero(live[:, feature_shape]), without the (N, features) mask."""
    n = count[b]
    ends = np.cumsum(n)
    return np.repeat(r, n), np.repeat(start[b] - ends + n, n) + np.arange(int(ends[-1]) if len(ends) else 0)


def _evaluate(geom: Geometry, R: np.ndarray, t: np.ndarray, sq: Superquadric, posed: Posed | None,
              live: np.ndarray, vals: np.ndarray, best: dict[str, np.ndarray]) -> None:
    """Evaluate the (row, shape) pairs of `live` exactly into vals and best (each pair's min feature)."""
    if not live.any():
        return
    vals[live] = np.inf

    def take(rows: np.ndarray, shp: np.ndarray, v: np.ndarray, world: np.ndarray, obj: np.ndarray | None,
             kind: int) -> None:
        r, b, m, arg = _run_min(rows, shp, v)
        better = m < vals[r, b]
        r, b, arg = r[better], b[better], arg[better]
        vals[r, b] = m[better]
        best["kind"][r, b] = kind
        best["world"][r, b] = world[arg]
        if obj is not None:
            best["obj"][r, b] = obj[arg]

    r, b = np.nonzero(live)
    rows, pk = _feature_pairs(r, b, *geom.feature_runs[0])
    if len(rows):
        if posed is None:
            li = geom.shape_link[geom.point_shape[pk]]
            w = _apply(R[rows, li], geom.points[pk], t[rows, li])
        else:
            w = posed.points[posed.map(rows), pk]
        take(rows, geom.point_shape[pk], sq.radial_distance(w), w, None, 0)
    rows, fk = _feature_pairs(r, b, *geom.feature_runs[1])
    if len(rows):
        if posed is None:
            li = geom.shape_link[geom.face_shape[fk]]
            v, x, w = _face_values(geom, R[rows, li], t[rows, li], sq, fk)
        else:
            pr = posed.map(rows)
            v, x, w = _face_values_at(geom, posed.face_centre[pr, fk], posed.face_normal[pr, fk],
                                      posed.face_axes[pr, fk], sq, fk)
        take(rows, geom.face_shape[fk], v, w, x, 1)
    rows, sk = _feature_pairs(r, b, *geom.feature_runs[2])
    if len(rows):
        if posed is None:
            li = geom.shape_link[geom.sphere_shape[sk]]
            c = np.einsum("mij,mj->mi", R[rows, li], geom.sphere_centre[sk]) + t[rows, li]
        else:
            c = posed.sphere_centre[posed.map(rows), sk]
        w = c - geom.sphere_radius[sk][:, None] * sq.normals(sq.radial_projection(c))
        take(rows, geom.sphere_shape[sk], sq.radial_distance(w), w, None, 0)


def _link_features(geom: Geometry, poses: np.ndarray, row: int, link: int, sq: Superquadric
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every feature of one link at one row: values (K,), link-side points and object points (K, 3)."""
    T = poses[row, geom.link_ids[link]]
    R, t = T[:3, :3], T[:3, 3]
    vals, pad, obj = [], [], []
    pk, fk, sk = geom.link_features[link]
    if len(pk):
        w = geom.points[pk] @ R.T + t
        vals.append(sq.radial_distance(w))
        pad.append(w)
        obj.append(sq.radial_projection(w))
    if len(fk):
        v, x, w = _face_values(geom, np.repeat(R[None], len(fk), 0), np.repeat(t[None], len(fk), 0), sq, fk)
        vals.append(v)
        pad.append(w)
        obj.append(x)
    if len(sk):
        c = geom.sphere_centre[sk] @ R.T + t
        w = c - geom.sphere_radius[sk][:, None] * sq.normals(sq.radial_projection(c))
        vals.append(sq.radial_distance(w))
        pad.append(w)
        obj.append(sq.radial_projection(w))
    return np.concatenate(vals), np.vstack(pad), np.vstack(obj)


PATCH_TOL = 5e-6  # m: features within this of the deepest one form the contact patch


def touch_at(geom: Geometry, poses: np.ndarray, row: int, vals: np.ndarray, best: dict[str, np.ndarray],
             sq: Superquadric, shapes: np.ndarray | None = None) -> Touch:
    """The contact of the nearest shape (among `shapes`, default all) at one row.

    A flat pad on a flat or straight stretch of the object touches along a patch or a line, not
    at a point: every feature of the touching link within PATCH_TOL of the deepest one belongs to
    the patch, and the contact is its centroid (projected onto the surface; the resultant of a
    uniform pressure), which is where a physical engine's contact points average out too.
    """
    cand = np.arange(geom.n_shapes) if shapes is None else shapes
    b = int(cand[np.argmin(vals[row, cand])])
    link = int(geom.shape_link[b])
    T = poses[row, geom.link_ids[link]]
    if int(best["kind"][row, b]) < 0:  # never evaluated (apart): the shape's centre direction
        world = T[:3, :3] @ geom.box_centre[b] + T[:3, 3]
        obj = sq.radial_projection(world[None, :])[0]
        return Touch(float(vals[row, b]), geom.links[link], obj, T[:3, :3].T @ (world - T[:3, 3]))
    v, pad, obj = _link_features(geom, poses, row, link, sq)
    patch = v <= float(vals[row, b]) + PATCH_TOL
    o = sq.radial_projection(obj[patch].mean(axis=0)[None, :])[0]
    w = pad[patch].mean(axis=0)
    return Touch(float(vals[row, b]), geom.links[link], o, T[:3, :3].T @ (w - T[:3, 3]))


# ------------------------------------------------------------------------------ first touch
@dataclass
class Segment:
    """A path piece for one finger: its actuators move from `qa` (s = 0) to `qb` (s = 1), and its
    shapes (indices into the shared geometry) first touch the object in the bracket [a, b]."""

    actuators: tuple[int, ...]
    shapes: np.ndarray
    qa: np.ndarray
    qb: np.ndarray
    a: float
    b: float
    va: float  # value at a (> 0)
    vb: float  # value at b (≤ 0)
    touch: Touch | None = None  # the contact at b
    pending: Callable[[], Touch] | None = None  # computes `touch` once the bracket is final
    hist: list[tuple[float, float]] = field(default_factory=list)

    def config(self, s: np.ndarray) -> np.ndarray:
        """Actuator vectors (len(s), na) of this segment's finger at path parameters s."""
        return self.qa[None, :] + np.asarray(s, float)[:, None] * (self.qb - self.qa)[None, :]

    def guess(self) -> float:
        """Next estimate of the root: cubic inverse interpolation inside the bracket, else false position."""
        lo, hi = min(self.a, self.b), max(self.a, self.b)
        pts = sorted({*self.hist, (self.a, self.va), (self.b, self.vb)}, key=lambda p: abs(p[1]))[:4]
        ds = np.array([p[1] for p in pts])
        if len(pts) >= 3 and len(set(ds.tolist())) == len(ds):
            xs = np.array([p[0] for p in pts])
            x = 0.0
            for i in range(len(ds)):
                others = np.delete(ds, i)
                x += xs[i] * float(np.prod(others / (others - ds[i])))
            if lo < x < hi:
                return x
        return self.a - self.va * (self.b - self.a) / (self.vb - self.va)


def slots(segs: Sequence[Segment]) -> list[list[int]]:
    """Groups of segments with pairwise disjoint actuators: each group shares one configuration row."""
    out: list[list[int]] = []
    for i, g in enumerate(segs):
        for slot in out:
            if all(not set(segs[j].actuators) & set(g.actuators) for j in slot):
                slot.append(i)
                break
        else:
            out.append([i])
    return out


def evaluate_segments(hand: Hand, geom: Geometry, segs: Sequence[Segment], s: np.ndarray, sq: Superquadric,
                      q0: np.ndarray) -> tuple[np.ndarray, Callable[[int, int], Touch]]:
    """Values (len(segs), K) and contacts of every segment at its path parameters s[i] (K each), with
    ONE FK batch and ONE feature evaluation for all."""
    K = s.shape[1]
    groups = slots(segs)
    qa = np.repeat(q0[None, :], len(groups) * K, axis=0)
    row = np.empty(len(segs), dtype=int)
    for gi, slot in enumerate(groups):
        for i in slot:
            ids = list(segs[i].actuators)
            qa[gi * K : (gi + 1) * K, ids] = segs[i].config(s[i])[:, ids]
            row[i] = gi
    poses = np.asarray(hand.fk(qa), dtype=float)
    bounds = shape_bounds(geom, poses, sq, shapes=np.unique(np.concatenate([g.shapes for g in segs])))
    need = np.zeros(bounds.shape, dtype=bool)
    for i, g in enumerate(segs):
        need[row[i] * K : (row[i] + 1) * K, g.shapes] = True
    vals, best = feature_values(geom, poses, sq, np.where(need, bounds, np.inf))
    out = np.empty((len(segs), K))
    for i, g in enumerate(segs):
        out[i] = vals[row[i] * K : (row[i] + 1) * K, g.shapes].min(axis=1)

    def touch(i: int, k: int) -> Touch:
        return touch_at(geom, poses, row[i] * K + k, vals, best, sq, segs[i].shapes)

    return out, touch


def refine_segments(hand: Hand, geom: Geometry, segs: list[Segment], sq: Superquadric, q0: np.ndarray,
                    tol: float = TOUCH_TOL, max_iter: int = 12) -> None:
    """Narrow every bracket (va > 0 ≥ vb) until |vb| ≤ tol: a uniform split first, then secant steps
    with probes around the estimate; each step is one FK batch and one evaluation for all segments."""
    for it in range(max_iter):
        live = [g for g in segs if abs(g.vb) > tol and abs(g.b - g.a) > 1e-15]
        if not live:
            break
        if it == 0:
            s = np.array([g.a + (g.b - g.a) * FIRST_SPLIT for g in live])
        else:
            s = np.array([np.clip(g.guess() + STEPS * abs(g.b - g.a), min(g.a, g.b), max(g.a, g.b)) for g in live])
        vals, touch = evaluate_segments(hand, geom, live, s, sq, q0)
        for i, g in enumerate(live):
            _narrow(g, s[i], vals[i], functools.partial(touch, i))
    for g in segs:  # the contact only where the bracket ended (a touch costs a patch evaluation)
        if g.pending is not None:
            g.touch, g.pending = g.pending(), None


FIRST_SPLIT = np.linspace(0.0, 1.0, 12)[1:-1]


def _narrow(seg: Segment, xs: np.ndarray, vs: np.ndarray, touch: Callable[[int], Touch]) -> None:
    """Keep the first sign change of the value in [a, xs…, b] as the new bracket (and b's contact)."""
    order = np.argsort((xs - seg.a) / (seg.b - seg.a))
    X = np.concatenate([[seg.a], xs[order], [seg.b]])
    V = np.concatenate([[seg.va], vs[order], [seg.vb]])
    pos = V > 0.0
    k = int(np.flatnonzero(pos[:-1] != pos[1:])[0])
    if k + 1 <= len(xs):  # b moved onto a probe
        seg.pending = functools.partial(touch, int(order[k]))
    seg.a, seg.b, seg.va, seg.vb = float(X[k]), float(X[k + 1]), float(V[k]), float(V[k + 1])
    seg.hist += [(float(x), float(v)) for x, v in zip(xs, vs, strict=True) if np.isfinite(v)]
