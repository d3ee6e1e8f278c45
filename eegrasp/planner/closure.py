"""Friction cones, primitive contact wrenches and force-closure tests (paper eqs. 7, 16; planner.md §4).

Conventions (stated in every plan):
- Friction-cone edges use a UNIT NORMAL FORCE: edge j of contact i is
  `f_ij = n_i + μ_i (cos θ_j t1_i + sin θ_j t2_i)`, θ_j = phase + 2πj/m, with n_i the inward
  normal (GraspIt!, Dex-Net, Simox). The edges are not normalised to unit length (that would
  divide every ε by √(1+μ²)).
- Primitive wrenches are `w = [f ; (p − c) × f / ρ]`, c the object centre and ρ a characteristic
  length (the planner uses the object's largest semi-axis) so forces and torques are commensurable.
  A soft-finger contact adds the two torsional wrenches `[n ; ((p − c) × n ± γ n) / ρ]`.
- The margin is the Ferrari–Canny ε (L1 version): the radius of the largest origin-centred ball
  inside the convex hull of all primitive wrenches, from qhull's facet offsets (no joggle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from eegrasp.arrays import cross, norms

RANK_TOL = 1e-9  # relative singular-value tolerance for the wrench-space rank
MARGIN_TOL = 1e-9  # ε at or below this is "on the boundary": not in force closure

METRIC = (
    "Ferrari-Canny epsilon (L1): radius of the largest origin-centred ball inside the convex hull "
    "of the primitive wrenches [f; (p-c) x f / rho], friction pyramid of m edges n + mu t with unit "
    "normal force, rho = the object's largest semi-axis"
)


def metric(model: str = "point", m: int | None = None) -> str:
    """The `force_closure.metric` text for a plan: METRIC, with the edge count and soft-finger terms."""
    text = METRIC if m is None else METRIC.replace("of m edges", f"of {m} edges")
    if model == "soft":
        text += "; soft finger: plus [n; ((p-c) x n +/- gamma n) / rho] per contact (torsion about the normal)"
    return text


@dataclass(frozen=True)
class Closure:
    """Result of a force-closure test: whether it holds, the ε margin (0 when not) and the wrench rank."""

    holds: bool
    margin: float
    rank: int


def default_tangents(normals: np.ndarray) -> np.ndarray:
    """A deterministic first tangent t1 per normal: the least-aligned coordinate axis, projected.

    Ties go to the lower axis index, so a normal along ±x gets t1 = e_y, along ±y or ±z gets e_x
    and a normal in the xy-plane gets e_z (the §9 oracles' "edges along the other two axes").
    """
    n = np.atleast_2d(np.asarray(normals, dtype=float))
    k = np.argmin(np.abs(n) + np.arange(3) * 1e-12, axis=1)
    e = np.eye(3)[k]
    t = e - np.sum(e * n, axis=1, keepdims=True) * n
    return t / norms(t, axis=1, keepdims=True)


def _unit(v: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length."""
    v = np.atleast_2d(np.asarray(v, dtype=float))
    return v / norms(v, axis=1, keepdims=True)


def cone_edges(
    normals_in: np.ndarray,
    mu: np.ndarray | float,
    m: int,
    phase: float = 0.0,
    tangents: np.ndarray | None = None,
) -> np.ndarray:
    """Edges (n, m, 3) of the inscribed friction pyramid, unit normal force: n + μ(cos θ t1 + sin θ t2)."""
    n = _unit(normals_in)
    mu = np.broadcast_to(np.asarray(mu, dtype=float), (n.shape[0],))
    if m < 1:
        raise ValueError("a friction pyramid needs at least one edge")
    t1 = default_tangents(n) if tangents is None else np.atleast_2d(np.asarray(tangents, dtype=float))
    t1 = _unit(t1 - np.sum(t1 * n, axis=1, keepdims=True) * n)
    t2 = cross(n, t1)
    th = phase + 2.0 * np.pi * np.arange(m) / m
    dirs = np.cos(th)[None, :, None] * t1[:, None, :] + np.sin(th)[None, :, None] * t2[:, None, :]
    return n[:, None, :] + mu[:, None, None] * dirs


def primitive_wrenches(
    points: np.ndarray,
    normals_in: np.ndarray,
    mu: np.ndarray | float,
    center: np.ndarray,
    rho: float,
    m: int,
    model: str = "point",
    gamma: np.ndarray | float | None = None,
    phase: float = 0.0,
    tangents: np.ndarray | None = None,
) -> np.ndarray:
    """Primitive wrenches (K,6) of all contacts: m cone edges each, plus 2 torsional ones if soft.

    Rows are grouped by contact: contact i owns rows [i·r, (i+1)·r) with r = m (point) or m + 2
    (soft: the last two are ±γ torsion about the normal with unit normal force).
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    n = _unit(normals_in)
    if rho <= 0:
        raise ValueError("the characteristic length rho must be > 0")
    edges = cone_edges(n, mu, m, phase, tangents)  # (n, m, 3)
    arm = p - np.asarray(center, dtype=float)
    torque = cross(arm[:, None, :], edges) / rho
    w = np.concatenate([edges, torque], axis=2)  # (n, m, 6)
    if model == "soft":
        if gamma is None:
            raise ValueError("the soft-finger model needs a torsional friction coefficient gamma (m)")
        g = np.broadcast_to(np.asarray(gamma, dtype=float), (n.shape[0],))
        base = cross(arm, n)
        tors = [np.concatenate([n, (base + s * g[:, None] * n) / rho], axis=1) for s in (1.0, -1.0)]
        w = np.concatenate([w, np.stack(tors, axis=1)], axis=1)
    elif model != "point":
        raise ValueError(f"unknown contact model {model!r} (use point or soft)")
    return w.reshape(-1, 6)


def wrench_rank(W: np.ndarray) -> int:
    """Dimension of the linear span of the wrench set (relative SVD tolerance)."""
    W = np.atleast_2d(np.asarray(W, dtype=float))
    if W.size == 0:
        return 0
    s = np.linalg.svd(W, compute_uv=False)
    return int(np.sum(s > RANK_TOL * max(1.0, float(s[0]))))


def _hull_equations(W: np.ndarray) -> np.ndarray | None:
    """qhull facet equations [unit normal, offset] (offset < 0 when the origin is inside), or None."""
    for opts in ("Q0", "Qt", "Qt QbB", "Qt Q12 Qs"):
        try:
            return ConvexHull(W, qhull_options=opts).equations
        except (QhullError, ValueError):
            continue
    return None


def _hull_offsets(W: np.ndarray) -> np.ndarray | None:
    """qhull facet offsets (distance of the origin to each facet plane, negative inside), or None."""
    eq = _hull_equations(W)
    return None if eq is None else eq[:, -1]


def ferrari_canny_facets(W: np.ndarray, k: int = 6) -> tuple[Closure, np.ndarray]:
    """`ferrari_canny` plus the outward unit normals (≤ k, 6) of the hull's k facets nearest the origin.

    The normals are the directions in which the hull is thinnest: the selection search reuses them
    as support directions to bound ε of neighbouring combinations.
    """
    W = np.atleast_2d(np.asarray(W, dtype=float))
    rank = wrench_rank(W)
    if rank < 6 or W.shape[0] < 7:
        return Closure(False, 0.0, rank), np.zeros((0, 6))
    eq = _hull_equations(W)
    if eq is None:
        t = lp_closure_margin(W)
        eps = t / np.sqrt(6.0)
        normals = np.zeros((0, 6))
    else:
        order = np.argsort(-eq[:, -1], kind="stable")[:k]
        normals = eq[order, :6]
        eps = float(np.min(-eq[:, -1]))
    if eps <= MARGIN_TOL:
        return Closure(False, 0.0, rank), normals
    return Closure(True, eps, rank), normals


def ferrari_canny(W: np.ndarray) -> Closure:
    """Force closure and the Ferrari–Canny ε of a primitive-wrench set (K,6).

    The rank is checked first: a set spanning fewer than 6 dimensions (any two point contacts) is
    not in force closure whatever qhull says. The hull is built WITHOUT joggle (QJ would return a
    tiny positive ε for such sets). If qhull fails on a numerically degenerate full-rank set, the
    exact LP margin t is used, reporting its guaranteed lower bound t/√6.
    """
    return ferrari_canny_facets(W, 0)[0]


def lp_closure_margin(W: np.ndarray) -> float:
    """Exact LP margin t: the largest t such that every ±t·e_k is a combination of W with weights summing ≤ 1.

    {Wᵀα : α ≥ 0, Σα ≤ 1} = conv(W ∪ {0}); when the origin is strictly inside conv(W) that is
    conv(W). It then contains the cross-polytope of radius t, hence the ball of radius t/√6; and
    the ball of radius ε contains every ε·e_k, hence ε ≤ t. So t/√6 ≤ ε ≤ t, and t = 0 exactly when
    the grasp is not in force closure. One HiGHS LP with 12 weight vectors sharing t.
    """
    from scipy.optimize import linprog  # lazy: only qhull's rare failures come here (0.15 s of import)

    W = np.atleast_2d(np.asarray(W, dtype=float))
    K = W.shape[0]
    if K == 0:
        return 0.0
    nd = 12
    nv = nd * K + 1  # 12 α blocks, then t
    A_eq = np.zeros((nd * 6, nv))
    b_eq = np.zeros(nd * 6)
    A_ub = np.zeros((nd, nv))
    for d in range(nd):
        k, s = d // 2, (1.0 if d % 2 == 0 else -1.0)
        A_eq[d * 6 : (d + 1) * 6, d * K : (d + 1) * K] = W.T
        A_eq[d * 6 + k, -1] = -s
        A_ub[d, d * K : (d + 1) * K] = 1.0
    c = np.zeros(nv)
    c[-1] = -1.0
    res = linprog(
        c, A_ub=A_ub, b_ub=np.ones(nd), A_eq=A_eq, b_eq=b_eq, bounds=[(0, None)] * nv, method="highs"
    )
    if res.status != 0 or res.x is None:
        return 0.0
    t = float(res.x[-1])
    return t if t > MARGIN_TOL else 0.0


def min_norm_point(W: np.ndarray, tol: float = 1e-12, max_iter: int = 1000) -> tuple[np.ndarray, np.ndarray]:
    """The point of conv(W) nearest the origin and its convex weights, by Wolfe's algorithm (1976).

    Exact and finite: major cycles add the point most opposed to the current iterate, minor cycles
    take the affine minimum-norm point of the active set, stepping back to the simplex when it
    leaves it. (scipy's NNLS, the other textbook route, returns non-optimal points on such sets.)
    """
    W = np.atleast_2d(np.asarray(W, dtype=float))
    K = W.shape[0]
    scale = max(1.0, float(np.max(np.sum(W * W, axis=1))))
    first = int(np.argmin(np.sum(W * W, axis=1)))
    S = [first]
    lam = np.array([1.0])
    x = W[first].copy()
    for _ in range(max_iter):
        if float(x @ x) <= tol * scale:
            break
        j = int(np.argmin(W @ x))
        if float(x @ x - W[j] @ x) <= tol * scale or j in S:
            break
        S.append(j)
        lam = np.append(lam, 0.0)
        while True:
            P = W[S]
            G = P @ P.T
            n = len(S)
            A = np.block([[G, np.ones((n, 1))], [np.ones((1, n)), np.zeros((1, 1))]])
            rhs = np.zeros(n + 1)
            rhs[-1] = 1.0
            alpha = np.linalg.lstsq(A, rhs, rcond=None)[0][:n]
            if np.all(alpha > tol):
                lam = alpha
                x = alpha @ P
                break
            neg = alpha <= tol
            theta = float(np.min(lam[neg] / (lam[neg] - alpha[neg])))
            lam = theta * alpha + (1.0 - theta) * lam
            keep = lam > tol
            keep[np.argmax(lam)] = True
            S = [s for s, k in zip(S, keep, strict=True) if k]
            lam = lam[keep] / lam[keep].sum()
            x = lam @ W[S]
    weights = np.zeros(K)
    weights[S] = lam
    return x, weights


def nearest_point(W: np.ndarray) -> tuple[float, np.ndarray]:
    """(distance, point) of conv(W) nearest the origin; distances below 1e-9·scale count as 0."""
    x, _ = min_norm_point(W)
    d = float(np.linalg.norm(x))
    scale = max(1.0, float(np.max(np.linalg.norm(np.atleast_2d(W), axis=1))))
    return (d, x) if d > 1e-9 * scale else (0.0, np.zeros_like(x))


def hull_distance(W: np.ndarray) -> float:
    """Smallest Euclidean distance from the origin to conv(W) (0 when the origin is inside).

    The QP over the simplex min ‖Wᵀλ‖, λ ≥ 0, Σλ = 1, solved exactly by Wolfe's algorithm.
    """
    return nearest_point(W)[0]


def span_margin(W: np.ndarray) -> float:
    """ε measured inside the linear span of W (for ranking rank-deficient sets, e.g. two-finger pinches).

    Zero when the origin is not strictly inside the hull relative to the span. Not a force-closure
    margin: a tie-breaker among combinations that are all at distance 0 but rank < 6.
    """
    W = np.atleast_2d(np.asarray(W, dtype=float))
    r = wrench_rank(W)
    if r < 1:
        return 0.0
    _, _, Vt = np.linalg.svd(W, full_matrices=False)
    P = W @ Vt[:r].T
    if r == 1:
        return float(max(0.0, min(P.max(), -P.min())))
    if P.shape[0] <= r:
        return 0.0
    off = _hull_offsets(P)
    if off is None:
        return 0.0
    e = float(np.min(-off))
    return e if e > MARGIN_TOL else 0.0
