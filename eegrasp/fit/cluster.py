"""Several objects in one cloud: the support plane by RANSAC, then Euclidean clusters of the rest."""

from __future__ import annotations

import numpy as np

MIN_CLUSTER = 20
MAJOR = 0.1  # a cluster with at least this fraction of the points counts as an object


def spacing(points: np.ndarray) -> float:
    """Median nearest-neighbour distance (on at most 2,000 query points)."""
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    q = points[:: max(1, len(points) // 2000)]
    nn = np.asarray(tree.query(q, k=2)[0])
    return float(np.median(nn[:, 1]))


def ransac_plane(
    points: np.ndarray, tol: float, rng: np.random.Generator, iters: int = 300
) -> tuple[np.ndarray, float, np.ndarray]:
    """The plane n·p = c with the most points within `tol` (unit n), refined by least squares; and its inliers."""
    n_pts = len(points)
    best, best_count = (np.array([0.0, 0.0, 1.0]), 0.0), -1
    for _ in range(iters):
        a, b, c = points[rng.choice(n_pts, 3, replace=False)]
        n = np.cross(b - a, c - a)
        norm = float(np.linalg.norm(n))
        if norm < 1e-12:
            continue
        n /= norm
        count = int(np.count_nonzero(np.abs(points @ n - n @ a) < tol))
        if count > best_count:
            best, best_count = (n, float(n @ a)), count
    n, c = best
    inl = np.abs(points @ n - c) < tol
    if inl.sum() >= 3:  # refine: the least-spread axis of the inliers
        m = points[inl].mean(axis=0)
        n = np.linalg.svd(points[inl] - m, full_matrices=False)[2][2]
        c = float(n @ m)
        inl = np.abs(points @ n - c) < tol
    return n, c, inl


def euclidean_clusters(points: np.ndarray, gap: float) -> np.ndarray:
    """Labels (N,) of the connected components when points closer than `gap` are linked; −1 for tiny ones.

    Labels are ordered by size, largest first.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    n = len(points)
    pairs = cKDTree(points).query_pairs(gap, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, lab = connected_components(graph, directed=False)
    counts = np.bincount(lab)
    order = np.argsort(-counts, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    out = rank[lab]
    out[counts[lab] < MIN_CLUSTER] = -1
    return out


def segment(
    points: np.ndarray, plane_tol: float, gap: float | None, rng: np.random.Generator
) -> tuple[list[np.ndarray], int]:
    """Split a scene into objects: drop the dominant plane and what lies beyond it, cluster the rest.

    Returns the object clouds (largest first, each ≥ 20 points and ≥ 2 % of the rest) and the number
    of plane points removed.
    """
    n, c, inl = ransac_plane(points, plane_tol, rng)
    rest = points[~inl]
    side = np.sign(np.median(rest @ n - c)) if len(rest) else 1.0
    rest = rest[(rest @ n - c) * side > 0]
    if len(rest) < MIN_CLUSTER:
        return [], int(inl.sum())
    gap = gap if gap is not None else 4.0 * spacing(rest)
    lab = euclidean_clusters(rest, gap)
    keep = max(MIN_CLUSTER, int(0.02 * len(rest)))
    objs = [rest[lab == k] for k in range(int(lab.max()) + 1) if np.count_nonzero(lab == k) >= keep]
    return objs, int(inl.sum())


def several_objects(points: np.ndarray, rng: np.random.Generator) -> str | None:
    """A warning when a cloud is clearly not one object (two big clusters, or a dominant plane), else None."""
    sub = points[np.sort(rng.choice(len(points), 20000, replace=False))] if len(points) > 20000 else points
    lab = euclidean_clusters(sub, 4.0 * spacing(sub))
    big = [k for k in range(int(lab.max()) + 1) if np.count_nonzero(lab == k) >= MAJOR * len(sub)]
    if len(big) >= 2:
        return (
            f"the cloud falls apart into {len(big)} separate groups of points: it looks like several objects "
            "(use --cluster to fit each one)"
        )
    ext = float(np.ptp(sub, axis=0).max())
    _, _, inl = ransac_plane(sub, 0.01 * ext, rng, iters=100)
    rest = sub[~inl]
    if (
        inl.mean() > 0.3
        and len(rest) >= MIN_CLUSTER
        and np.ptp(sub[inl], axis=0).max() > 1.5 * np.ptp(rest, axis=0).max()
    ):
        return (
            f"{100 * inl.mean():.0f} % of the points lie on one plane (a table?): use --cluster to remove the "
            "support plane and fit the objects on it"
        )
    return None
